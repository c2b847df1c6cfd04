#include "chutelab/piv/deform.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace chutelab::piv {
namespace {

class Resampling : public ::testing::TestWithParam<Interpolation> {};

std::vector<float> random_image(int w, int h, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> v(0.0f, 255.0f);
  std::vector<float> img(static_cast<std::size_t>(w) * h);
  for (float& x : img) x = v(rng);
  return img;
}

TEST_P(Resampling, InterpolatesEverySampleExactly) {
  constexpr int w = 23, h = 17;
  const auto img = random_image(w, h, 1);
  ResamplingImage r;
  prepare_resampling(img, w, h, GetParam(), r);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      // float coefficients: a few ulps of 255 per tap
      EXPECT_NEAR(r.sample(x, y), img[static_cast<std::size_t>(y) * w + x], 2e-3) << x << "," << y;
    }
  }
}

TEST_P(Resampling, ReproducesAQuadraticAwayFromTheBorder) {
  // All three kernels reproduce polynomials of degree 2; mirror boundaries disturb only a few
  // pixels next to the border (the prefilter's influence decays like |z|^k).
  constexpr int w = 64, h = 48;
  const auto f = [](double x, double y) { return 0.02 * x * x - 0.03 * x * y + 0.5 * y + 3.0; };
  std::vector<float> img(static_cast<std::size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x)
      img[static_cast<std::size_t>(y) * w + x] = static_cast<float>(f(x, y));
  }
  ResamplingImage r;
  prepare_resampling(img, w, h, GetParam(), r);
  for (double y = 20.0; y < 28.0; y += 0.37) {
    for (double x = 20.0; x < 44.0; x += 0.61) EXPECT_NEAR(r.sample(x, y), f(x, y), 2e-3);
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, Resampling,
                         ::testing::Values(Interpolation::bspline5, Interpolation::bspline3,
                                           Interpolation::bicubic),
                         [](const auto& info) { return std::string(to_string(info.param)); });

TEST(BsplinePrefilter, CoefficientsReconstructTheSamples) {
  // Σ c[k] β³(j − k) = c[j−1]/6 + 4c[j]/6 + c[j+1]/6 must give back s[j] (mirror ends).
  std::vector<double> s = {3, 1, 4, 1, 5, 9, 2, 6, 5, 3};
  std::vector<double> c = s;
  bspline_prefilter_line(c, 3);
  const int n = static_cast<int>(s.size());
  const auto at = [&](int k) { return c[k < 0 ? -k : (k >= n ? 2 * n - 2 - k : k)]; };
  for (int j = 0; j < n; ++j) {
    EXPECT_NEAR((at(j - 1) + 4 * at(j) + at(j + 1)) / 6.0, s[j], 1e-8) << j;
  }
}

TEST(PredictorField, BilinearIsExactForALinearFieldAndConstantOutside) {
  const Grid2D g{5, 4, 10.0, 20.0, 8.0, 8.0};
  VectorField2D f = VectorField2D::zeros(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      f.u[g.index(i, j)] = 0.1 * g.x(i) - 0.2 * g.y(j);
      f.v[g.index(i, j)] = 1.5;
    }
  }
  const PredictorField p(f);
  double u = 0, v = 0;
  p.at(23.3, 31.7, u, v);
  EXPECT_NEAR(u, 0.1 * 23.3 - 0.2 * 31.7, 1e-12);
  EXPECT_NEAR(v, 1.5, 1e-12);
  p.at(0.0, 0.0, u, v);  // beyond the first node: the first node's value
  EXPECT_NEAR(u, 0.1 * 10.0 - 0.2 * 20.0, 1e-12);
}

TEST(Deform, ZeroPredictorGivesBackTheFrames) {
  constexpr int w = 40, h = 30;
  const auto a = random_image(w, h, 2), b = random_image(w, h, 3);
  ResamplingImage ra, rb;
  prepare_resampling(a, w, h, Interpolation::bspline5, ra);
  prepare_resampling(b, w, h, Interpolation::bspline5, rb);
  const VectorField2D zero = VectorField2D::zeros(Grid2D{2, 2, 0.0, 0.0, 39.0, 29.0});
  std::vector<float> oa(a.size()), ob(b.size());
  deform_symmetric(ra, rb, zero, oa, ob);
  for (std::size_t k = 0; k < a.size(); ++k) {
    ASSERT_NEAR(oa[k], a[k], 2e-3);
    ASSERT_NEAR(ob[k], b[k], 2e-3);
  }
}

TEST_P(Resampling, FastDeformationMatchesThePixelByPixelReference) {
  // A smooth field crossing many integer offsets, beyond the border in places.
  constexpr int w = 97, h = 41;
  const auto a = random_image(w, h, 4), b = random_image(w, h, 5);
  ResamplingImage ra, rb;
  prepare_resampling(a, w, h, GetParam(), ra);
  prepare_resampling(b, w, h, GetParam(), rb);
  VectorField2D field = VectorField2D::zeros(Grid2D{7, 3, 8.0, 8.0, 13.0, 12.0});
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 7; ++i) {
      field.u[field.grid.index(i, j)] = 3.0 * std::sin(0.9 * i) + 0.7 * j;
      field.v[field.grid.index(i, j)] = -2.5 + 1.3 * std::cos(0.5 * i + j);
    }
  }
  std::vector<float> fa(a.size()), fb(a.size()), ref_a(a.size()), ref_b(a.size());
  deform_symmetric(ra, rb, field, fa, fb);
  deform_symmetric_reference(ra, rb, field, ref_a, ref_b);
  for (std::size_t k = 0; k < a.size(); ++k) {
    // Float predictor in the fast path versus double in the reference: a few ulps of position.
    ASSERT_NEAR(fa[k], ref_a[k], 0.05) << k;
    ASSERT_NEAR(fb[k], ref_b[k], 0.05) << k;
  }
}

// Pixels whose sample in either frame lies outside it (beyond half a pixel past the edge pixel's
// centre) are marked, hold each frame's mean in both deformed frames, and bound the border bands:
// a uniform d = (6, −4) px moves each frame by ±d/2 = (3, −2) px.
TEST(Deformation, PixelsSampledOutsideAFrameAreMarked) {
  constexpr int w = 64, h = 48;
  const auto a = random_image(w, h, 7), b = random_image(w, h, 8);
  ResamplingImage ra, rb;
  prepare_resampling(a, w, h, Interpolation::bspline5, ra);
  prepare_resampling(b, w, h, Interpolation::bspline5, rb);
  double mean_a = 0.0;
  for (float v : a) mean_a += v;
  EXPECT_NEAR(ra.mean, mean_a / a.size(), 1e-3);
  VectorField2D field = VectorField2D::zeros(Grid2D{5, 4, 8.0, 8.0, 12.0, 10.0});
  for (std::size_t k = 0; k < field.size(); ++k) {
    field.u[k] = 6.0;
    field.v[k] = -4.0;
  }
  std::vector<float> fa(a.size()), fb(a.size()), ref_a(a.size()), ref_b(a.size());
  OutsidePixels outside;
  deform_symmetric(ra, rb, field, fa, fb, &outside);
  deform_symmetric_reference(ra, rb, field, ref_a, ref_b);
  // x ± 3 outside [−0.5, w − 0.5]: x ≤ 2 or x ≥ w − 3; y ± 2 outside [−0.5, h − 0.5]: y ≤ 1 or
  // y ≥ h − 2.
  EXPECT_EQ(outside.left, 3);
  EXPECT_EQ(outside.right, 3);
  EXPECT_EQ(outside.top, 2);
  EXPECT_EQ(outside.bottom, 2);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * w + x;
      const bool expected = x <= 2 || x >= w - 3 || y <= 1 || y >= h - 2;
      ASSERT_EQ(outside.mask[k] != 0, expected) << x << "," << y;
      if (expected) {
        EXPECT_EQ(fa[k], ra.mean);
        EXPECT_EQ(fb[k], rb.mean);
        EXPECT_EQ(ref_a[k], ra.mean);
        EXPECT_EQ(ref_b[k], rb.mean);
      }
    }
  }
  EXPECT_FALSE(outside.touches(10, 10, 16, w, h));
  EXPECT_TRUE(outside.touches(2, 10, 16, w, h));
  EXPECT_TRUE(outside.touches(10, 40, 8, w, h));
}

}  // namespace
}  // namespace chutelab::piv
