#include "chutelab/piv/correlation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "../support/particle_images.hpp"

namespace chutelab::piv {
namespace {

using chutelab::testing::add_particle;

// A particle image of side `size`, to cut windows from.
std::vector<float> particles(int size, unsigned seed) {
  std::vector<float> img(static_cast<std::size_t>(size) * size, 0.0f);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(0.0, size);
  for (int k = 0; k < size * size / 20; ++k)
    add_particle(img, size, size, pos(rng), pos(rng), 0.7, 200);
  return img;
}

void cut(const std::vector<float>& img, int size, int x0, int y0, int n, std::span<float> out) {
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      out[y * n + x] = img[static_cast<std::size_t>((y0 + y) % size) * size + (x0 + x) % size];
    }
  }
}

TEST(Correlation, CircularIntegerShiftIsFoundExactly) {
  // B is A circularly shifted by (3, −2): R is A's autocorrelation moved to (3, −2), and an
  // autocorrelation is symmetric, so the sub-pixel fit must return the integer exactly.
  constexpr int n = 32;
  const auto img = particles(n, 1);
  const CorrelationPlan plan(n, CorrelationMode::circular);
  Correlator corr(plan);
  cut(img, n, 0, 0, n, corr.window_a());
  cut(img, n, n - 3, 2, n, corr.window_b());  // b(x) = a(x − s)
  const RawCorrelation raw = corr.correlate();
  const CorrelationPeak peak = find_correlation_peak(raw.plane, plan.size(), n, plan.mode(),
                                                     1.0 / std::sqrt(raw.energy_a * raw.energy_b));
  ASSERT_TRUE(peak.found);
  EXPECT_NEAR(peak.dx, 3.0, 1e-4);
  EXPECT_NEAR(peak.dy, -2.0, 1e-4);
  EXPECT_NEAR(peak.height, 1.0, 1e-5);  // identical content: correlation coefficient 1
  EXPECT_GT(peak.peak_ratio(), 2.0);
}

// The second peak excludes the 5×5 neighbourhood of the first around the plane's wrap: a peak
// at sx = −7 of a 16 px plane and its own flank at sx = +7 (two pixels away across the edge)
// are one peak, and the peak ratio is that of the next, separate maximum.
TEST(Correlation, SecondPeakExcludesTheFirstsNeighboursAcrossTheWrap) {
  constexpr int m = 16;
  std::vector<float> plane(m * m, 0.0f);
  const auto at = [&](int sx, int sy) -> float& {
    return plane[static_cast<std::size_t>((sy + m) % m) * m + (sx + m) % m];
  };
  at(-7, 0) = 1.0f;
  at(-8, 0) = 0.3f;  // the peak's flanks, a Gaussian fit's samples
  at(-6, 0) = 0.3f;
  at(7, 0) = 0.4f;  // a local maximum two pixels from the peak, across the wrap
  at(0, 5) = 0.2f;  // the true second peak
  const CorrelationPeak peak =
      find_correlation_peak(plane, m, m, CorrelationMode::circular, 1.0, true);
  ASSERT_TRUE(peak.found);
  EXPECT_EQ(peak.sx, -7);
  EXPECT_FLOAT_EQ(peak.second, 0.2f);
}

// Two nodes through one complex inverse: each plane is what a node correlated alone gives, to
// float rounding, and each slot keeps its own mean-free windows for the uncertainty.
TEST(Correlation, TwoNodesSharingAnInverseMatchEachAlone) {
  for (const int n : {16, 32}) {
    const auto img = particles(2 * n, 5);
    const CorrelationPlan plan(n, CorrelationMode::circular);
    Correlator two(plan), one(plan);
    cut(img, 2 * n, 0, 0, n, two.window_a(0));
    cut(img, 2 * n, 2 * n - 3, 1, n, two.window_b(0));  // shift (3, −1)
    cut(img, 2 * n, n, 3, n, two.window_a(1));
    cut(img, 2 * n, n + 2, 3 + 2 * n - 4, n, two.window_b(1));  // shift (−2, 4)
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(n) * n, 0);
    for (int x = 0; x < n / 4; ++x) mask[static_cast<std::size_t>(x)] = 1;  // slot 1 partly masked
    const auto both = two.correlate_two({}, mask);
    for (int s = 0; s < 2; ++s) {
      std::copy(two.window_a(s).begin(), two.window_a(s).end(), one.window_a().begin());
      std::copy(two.window_b(s).begin(), two.window_b(s).end(), one.window_b().begin());
      const RawCorrelation alone =
          one.correlate(s == 0 ? std::span<const std::uint8_t>() : std::span(mask));
      EXPECT_EQ(both[s].energy_a, alone.energy_a);
      EXPECT_EQ(both[s].energy_b, alone.energy_b);
      const float peak = *std::max_element(alone.plane.begin(), alone.plane.end());
      for (std::size_t k = 0; k < alone.plane.size(); ++k) {
        ASSERT_NEAR(both[s].plane[k], alone.plane[k], 1e-5 * peak) << "n " << n << " slot " << s;
      }
      for (std::size_t k = 0; k < alone.plane.size(); ++k) {
        ASSERT_EQ(two.mean_free_a(s)[k], one.mean_free_a()[k]);
        ASSERT_EQ(two.mean_free_b(s)[k], one.mean_free_b()[k]);
      }
    }
  }
}

TEST(Correlation, PeakOnThePlaneBorderIsInvalidNotClamped) {
  constexpr int n = 16;
  const auto img = particles(n, 2);
  const CorrelationPlan plan(n, CorrelationMode::circular);
  Correlator corr(plan);
  cut(img, n, 0, 0, n, corr.window_a());
  cut(img, n, n / 2, 0, n, corr.window_b());  // shift of N/2: on the border
  const RawCorrelation raw = corr.correlate();
  EXPECT_FALSE(find_correlation_peak(raw.plane, plan.size(), n, plan.mode(), 1.0).found);
}

TEST(Correlation, FlatWindowHasNoPeak) {
  const CorrelationPlan plan(16, CorrelationMode::circular);
  Correlator corr(plan);
  std::fill(corr.window_a().begin(), corr.window_a().end(), 7.0f);
  std::fill(corr.window_b().begin(), corr.window_b().end(), 7.0f);
  const RawCorrelation raw = corr.correlate();
  EXPECT_EQ(raw.energy_a, 0.0);  // mean-free: nothing left
  EXPECT_FALSE(find_correlation_peak(raw.plane, plan.size(), 16, plan.mode(), 1.0).found);
}

TEST(Correlation, LinearModeSeesShiftsBeyondHalfTheWindow) {
  // 20 px in a 32 px window: beyond N/2, where circular correlation aliases it to +12, but
  // inside the ±(N − 1) of zero-padded correlation.
  constexpr int n = 32, size = 128;
  const auto img = particles(size, 3);
  const CorrelationPlan linear(n, CorrelationMode::linear);
  ASSERT_EQ(linear.size(), 2 * n);
  Correlator corr(linear);
  cut(img, size, 40, 40, n, corr.window_a());
  cut(img, size, 40 + 20, 40, n, corr.window_b());  // content moved by −20 px
  const RawCorrelation raw = corr.correlate();
  const CorrelationPeak peak = find_correlation_peak(raw.plane, linear.size(), n, linear.mode(),
                                                     1.0 / std::sqrt(raw.energy_a * raw.energy_b));
  ASSERT_TRUE(peak.found);
  EXPECT_NEAR(peak.dx, -20.0, 0.2);
  EXPECT_NEAR(peak.dy, 0.0, 0.2);
}

TEST(Correlation, MaskedPixelsAreLeftOut) {
  // Whatever lies under the mask must not matter: two different fillings give the same plane,
  // and the shift is found from the unmasked half (particles cut by the mask edge allow a
  // fraction of a pixel).
  constexpr int n = 32;
  const auto img = particles(n, 4);
  const CorrelationPlan plan(n, CorrelationMode::circular);
  Correlator corr(plan);
  std::vector<std::uint8_t> mask(n * n, 0);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n / 2; ++x) mask[y * n + x] = 1;
  }
  std::vector<std::vector<float>> planes;
  for (unsigned seed : {5u, 6u}) {
    cut(img, n, 0, 0, n, corr.window_a());
    cut(img, n, n - 2, 0, n, corr.window_b());
    std::mt19937 rng(seed);
    for (std::size_t k = 0; k < mask.size(); ++k) {
      if (mask[k]) corr.window_b()[k] = static_cast<float>(rng() % 1000);
    }
    const RawCorrelation raw = corr.correlate(mask);
    planes.emplace_back(raw.plane.begin(), raw.plane.end());
    const CorrelationPeak peak = find_correlation_peak(raw.plane, plan.size(), n, plan.mode(), 1.0);
    ASSERT_TRUE(peak.found);
    EXPECT_NEAR(peak.dx, 2.0, 0.25);
    EXPECT_NEAR(peak.dy, 0.0, 0.25);
  }
  EXPECT_EQ(planes[0], planes[1]);
}

TEST(SubpixelOffset, GaussianFitIsExactOnAGaussian) {
  for (double x0 : {-0.45, -0.2, 0.0, 0.1, 0.37}) {
    const auto g = [x0](double x) { return std::exp(-(x - x0) * (x - x0) / (2 * 0.8 * 0.8)); };
    EXPECT_NEAR(subpixel_offset(g(-1), g(0), g(1)), x0, 1e-12);
  }
}

TEST(SubpixelOffset, ParabolicWhereAValueIsNotPositive) {
  // The parabola through (−1, 0), (0, 1), (1, 0.5) has its vertex at (l − r) / 2(l − 2c + r).
  const double expected = (0.0 - 0.5) / (2.0 * (0.0 - 2.0 + 0.5));
  EXPECT_NEAR(subpixel_offset(0.0, 1.0, 0.5), expected, 1e-12);
  EXPECT_EQ(subpixel_offset(1.0, 1.0, 1.0), 0.0);  // flat: no offset
}

}  // namespace
}  // namespace chutelab::piv
