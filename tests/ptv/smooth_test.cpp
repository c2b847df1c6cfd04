// Track smoothing by the tricube-weighted local polynomial (ptv/smooth.hpp).
#include "chutelab/ptv/smooth.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "chutelab/ptv/track.hpp"

namespace chutelab::ptv {
namespace {

constexpr double kFps = 2000.0;

Eigen::Vector3d quadratic_path(int k) {
  const double s = k / kFps;
  return {0.01 + 0.1 * s, 0.004, 0.3 + 1.5 * s + 0.5 * 9.0 * s * s};
}

// A local quadratic is exact on a quadratic path: positions and velocities to rounding, at the
// ends too, where the window is shifted inwards.
TEST(SmoothTrack, LocalPolynomialIsExactOnAQuadratic) {
  std::vector<Eigen::Vector3d> p;
  for (int k = 0; k < 30; ++k) p.push_back(quadratic_path(k));
  const std::vector<std::uint8_t> flag(p.size(), kMeasured);
  const SmoothedTrack sm = smooth_track(p, flag, kFps, 7, 2);
  for (int k = 0; k < 30; ++k) {
    const double s = k / kFps;
    EXPECT_NEAR((sm.position[k] - p[k]).norm(), 0.0, 1e-10);
    EXPECT_NEAR(sm.velocity[k].x(), 0.1, 1e-7);
    EXPECT_NEAR(sm.velocity[k].y(), 0.0, 1e-7);
    EXPECT_NEAR(sm.velocity[k].z(), 1.5 + 9.0 * s, 1e-7);
  }
}

// A bridged point is a prediction: it must not pull the fit, and it gets the fit's value.
TEST(SmoothTrack, BridgedPointsWeighNothing) {
  std::vector<Eigen::Vector3d> p;
  for (int k = 0; k < 20; ++k) p.push_back(quadratic_path(k));
  std::vector<std::uint8_t> flag(p.size(), kMeasured);
  flag[9] = kBridged;
  p[9].y() += 1e-3;  // a straight-line fill 1 mm off the path
  const SmoothedTrack sm = smooth_track(p, flag, kFps, 11, 2);
  for (int k = 0; k < 20; ++k) {
    EXPECT_NEAR((sm.position[k] - quadratic_path(k)).norm(), 0.0, 1e-10) << k;
  }
}

// The filters solved once per offset give the fit solved afresh at every point: at the ends and
// in the middle of a track, beside a bridged point (solved afresh), for windows longer and
// shorter than the track, odd and even, of orders 1 to 3.
TEST(SmoothTrack, FiltersMatchTheReference) {
  constexpr double kRounding = 1e-12;  // m: a few ulps of positions near 1 m
  std::mt19937_64 rng(9);
  std::normal_distribution<double> noise(0.0, 1e-4);
  for (int length : {3, 8, 40}) {
    std::vector<Eigen::Vector3d> p;
    std::vector<std::uint8_t> flag;
    for (int k = 0; k < length; ++k) {
      p.push_back(quadratic_path(k) + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
      flag.push_back(k == 14 ? kBridged : (k % 5 == 1 ? kRecovered : kMeasured));
    }
    for (int points : {3, 6, 7, 11}) {
      for (int order : {1, 2, 3}) {
        const SmoothedTrack fast = smooth_track(p, flag, kFps, points, order);
        const SmoothedTrack ref = smooth_track_reference(p, flag, kFps, points, order);
        for (int k = 0; k < length; ++k) {
          const std::string at = std::to_string(length) + "/" + std::to_string(points) + "/" +
                                 std::to_string(order) + " at " + std::to_string(k);
          EXPECT_NEAR((fast.position[k] - ref.position[k]).norm(), 0.0, kRounding) << at;
          ASSERT_EQ(fast.velocity[k].allFinite(), ref.velocity[k].allFinite()) << at;
          if (!ref.velocity[k].allFinite()) continue;  // too few measured points in the window
          EXPECT_NEAR((fast.velocity[k] - ref.velocity[k]).norm(), 0.0, kRounding * kFps) << at;
        }
      }
    }
  }
}

// A single position has no velocity: NaN, not a value read past the fit.
TEST(SmoothTrack, OnePositionHasNoVelocity) {
  const std::vector<Eigen::Vector3d> p = {{0.0, 0.004, 0.5}};
  const std::vector<std::uint8_t> flag = {kMeasured};
  const SmoothedTrack sm = smooth_track(p, flag, kFps, 7, 2);
  ASSERT_EQ(sm.velocity.size(), 1u);
  EXPECT_TRUE(std::isnan(sm.velocity[0].z()));
  EXPECT_EQ(sm.position[0], p[0]);
}

// White noise of σ on a straight path: at a point with its whole window, the smoothed position
// is Σ hₖ·xₖ, with h the first row of (AᵀWA)⁻¹AᵀW for the 11 frames t = −5 … 5, A's columns
// 1, t, t² and W the tricube weights (1 − |t/6|³)³. Its error is σ·√(Σ hₖ²) = 0.487σ (worked
// out from those weights; an unweighted fit would give 0.455σ); 16 000 such points estimate it
// to about 1 %, so 0.487 ± 0.015 tells the two apart.
TEST(SmoothTrack, NoiseFallsAsTheEstimatorsVariance) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0.0, 1e-4);
  double sq = 0.0;
  std::size_t n = 0;
  for (int track = 0; track < 400; ++track) {
    std::vector<Eigen::Vector3d> truth, p;
    for (int k = 0; k < 50; ++k) {
      truth.push_back(quadratic_path(k));
      p.push_back(truth.back() + Eigen::Vector3d(noise(rng), noise(rng), noise(rng)));
    }
    const std::vector<std::uint8_t> flag(p.size(), kMeasured);
    const SmoothedTrack sm = smooth_track(p, flag, kFps, 11, 2);
    for (int k = 5; k < 45; ++k) {
      sq += (sm.position[k] - truth[k]).squaredNorm();
      n += 3;
    }
  }
  const double rms = std::sqrt(sq / n);
  EXPECT_NEAR(rms / 1e-4, 0.487, 0.015);
}

}  // namespace
}  // namespace chutelab::ptv
