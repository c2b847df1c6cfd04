// How much of a tracer the cameras see (ptv/visibility.hpp): a whole tracer image's flux from
// the unsplit images, carried from block to block, and the particles some camera sees too
// little of dropped.
#include "chutelab/ptv/visibility.hpp"

#include <gtest/gtest.h>

#include <array>
#include <random>

namespace chutelab::ptv {
namespace {

// 64 frames of two cameras. Camera 0: in each frame 20 unsplit images of flux uniform in
// [900, 1100], and 15 split pairs of flux 100 that must not count (they would pull the
// quantiles below 900); camera 1: no images, so its value stays unknown.
TEST(Visibility, WholeFluxIsAQuantileOfTheUnsplitImages) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> whole(900.0f, 1100.0f);
  std::vector<Particles2D> detections(64 * 2);
  for (std::size_t f = 0; f < 64; ++f) {
    Particles2D& d = detections[f * 2];
    std::int32_t blob = 0;
    for (int i = 0; i < 20; ++i) d.push_back(i, 0, 100.0f, whole(rng), blob++);
    for (int i = 0; i < 15; ++i) {
      d.push_back(i, 5, 50.0f, 100.0f, blob);
      d.push_back(i, 6, 50.0f, 100.0f, blob++);
    }
  }
  for (const double q : {0.25, 0.5, 0.75}) {
    std::vector<double> w(2, 0.0);
    update_whole_tracer_flux(detections, 2, q, w);
    // 1280 samples: the sample quantile's standard error is at most 200·√(q(1 − q)/1280) ≈ 2.8.
    EXPECT_NEAR(w[0], 900.0 + 200.0 * q, 10.0) << q;
    EXPECT_EQ(w[1], 0.0);
  }
}

// A block with too few unsplit images in a camera (a sequence's last frame or two) keeps what
// the blocks before found; a camera that never had enough stays unknown.
TEST(Visibility, AThinBlockKeepsTheEarlierFlux) {
  std::vector<Particles2D> full(40), thin(1);
  for (Particles2D& d : full)
    for (int i = 0; i < 4; ++i) d.push_back(10.0 + i, 10.0, 100.0f, 1000.0f, i);
  thin[0].push_back(12.0, 10.0, 100.0f, 300.0f, 0);  // one dim image: no whole tracer's flux
  std::vector<double> w(1, 0.0);
  update_whole_tracer_flux(full, 1, 0.75, w);
  EXPECT_EQ(w[0], 1000.0);
  update_whole_tracer_flux(thin, 1, 0.75, w);
  EXPECT_EQ(w[0], 1000.0);
  std::vector<double> never(1, 0.0);
  update_whole_tracer_flux(thin, 1, 0.75, never);
  EXPECT_EQ(never[0], 0.0);
}

// Three cameras whose whole image has flux 1000 (the third's unknown). A particle goes when its
// least seen image has less than half of that; pairs (no image in a camera) and the camera
// without a whole flux are judged on what is known. The rest keep their order and images.
TEST(Visibility, DropsWhatSomeCameraSeesTooLittleOf) {
  std::vector<Particles2D> images(3);
  const float flux[3][5] = {
      {1000, 1000, 450, 1200, 990}, {950, 300, 1000, 1100, 520}, {10, 10, 10, 10, 10}};
  for (std::size_t c = 0; c < 3; ++c)
    for (int i = 0; i < 5; ++i) images[c].push_back(i, c, 100.0f, flux[c][i], i);
  Particles3D p;
  p.cameras = 3;
  const std::int32_t rows[5][3] = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, -1, 3}, {4, 4, 4}};
  for (int i = 0; i < 5; ++i) p.push_back(Eigen::Vector3d(i, 0, 0), 0.01 * i, rows[i]);
  const std::vector<double> whole = {1000.0, 1000.0, 0.0};
  EXPECT_DOUBLE_EQ(seen_fraction(p, 0, images, whole), 0.95);
  EXPECT_DOUBLE_EQ(seen_fraction(p, 3, images, whole), 1.0);  // 1.2 in camera 0, capped at 1
  EXPECT_EQ(drop_partly_seen(p, images, whole, 0.5), 2u);     // 0.3 and 0.45
  ASSERT_EQ(p.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    const int was = std::array{0, 3, 4}[k];
    EXPECT_EQ(p.position[k].x(), was);
    EXPECT_FLOAT_EQ(p.residual_px[k], 0.01f * was);
    for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(p.image[k * 3 + c], rows[was][c]);
  }
  EXPECT_EQ(drop_partly_seen(p, images, whole, 0.0), 0u);
}

}  // namespace
}  // namespace chutelab::ptv
