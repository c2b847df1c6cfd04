#include "chutelab/piv/preprocess.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "../support/particle_images.hpp"

namespace chutelab::piv {
namespace {

constexpr int kW = 128, kH = 96;

std::vector<float> particles(unsigned seed) {
  chutelab::testing::ParticleImageOptions io;
  io.width = kW;
  io.height = kH;
  io.noise_fraction = 0.0;
  io.seed = seed;
  return chutelab::testing::make_particle_pair(io,
                                               [](double, double) {
                                                 return std::array<double, 2>{0.0, 0.0};
                                               })
      .a;
}

TEST(Preprocess, MinimumBackgroundRemovesAStaticOffset) {
  // A static glare pattern under moving particles: the per-pixel minimum over frames is the
  // glare wherever some frame has no particle, so subtracting it leaves the particles.
  std::vector<float> glare(kW * kH);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) glare[y * kW + x] = 40.0f + 0.3f * x;
  }
  BackgroundAccumulator acc(kW, kH, false);
  std::vector<std::vector<float>> frames;
  for (unsigned s = 1; s <= 12; ++s) {
    auto f = particles(s);
    for (std::size_t k = 0; k < f.size(); ++k) f[k] += glare[k];
    acc.add(f);
    frames.push_back(f);
  }
  const auto background = acc.background();
  int matched = 0;
  for (std::size_t k = 0; k < glare.size(); ++k)
    matched += std::abs(background[k] - glare[k]) < 0.5f;
  EXPECT_GT(matched, static_cast<int>(0.99 * glare.size()));
  PreprocessOptions o;
  o.background = Background::min;
  auto f = frames[0];
  preprocess_frame(f, kW, kH, o, background);
  // Where a particle covers a pixel in every frame the minimum overestimates the glare there,
  // so the check is on the bulk of the pixels, not on all of them.
  const auto clean = particles(1);
  int close = 0;
  for (std::size_t k = 0; k < f.size(); ++k) close += std::abs(f[k] - clean[k]) < 0.5f;
  EXPECT_GT(close, static_cast<int>(0.99 * f.size()));
}

TEST(Preprocess, HighPassRemovesAnIlluminationGradient) {
  auto f = particles(3);
  const double particle_mean = std::accumulate(f.begin(), f.end(), 0.0) / f.size();
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) f[y * kW + x] += 100.0f + 1.5f * x;  // side light
  }
  PreprocessOptions o;
  o.highpass_sigma_px = 4.0;
  preprocess_frame(f, kW, kH, o, {});
  // The mean of the left and right thirds must agree: the 190-level ramp is gone.
  double left = 0, right = 0;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW / 3; ++x) {
      left += f[y * kW + x];
      right += f[y * kW + kW - 1 - x];
    }
  }
  const double n = kH * (kW / 3);
  EXPECT_NEAR(left / n, right / n, 0.2 * particle_mean);
}

TEST(Preprocess, CappingLimitsTheBrightestPixels) {
  auto f = particles(4);
  f[500] = 5000.0f;  // a specular highlight
  double mean = 0, sq = 0;
  for (float v : f) mean += v;
  mean /= f.size();
  for (float v : f) sq += (v - mean) * (v - mean);
  const double limit = mean + 2.0 * std::sqrt(sq / f.size());
  PreprocessOptions o;
  o.cap_k = 2.0;
  preprocess_frame(f, kW, kH, o, {});
  EXPECT_LE(*std::max_element(f.begin(), f.end()), limit * (1 + 1e-5));
}

TEST(Preprocess, ClaheKeepsTheIntensityRange) {
  auto f = particles(5);
  const auto [lo, hi] = std::minmax_element(f.begin(), f.end());
  const float min0 = *lo, max0 = *hi;
  PreprocessOptions o;
  o.clahe_clip = 2.0;
  o.clahe_tile_px = 32;
  preprocess_frame(f, kW, kH, o, {});
  const auto [lo2, hi2] = std::minmax_element(f.begin(), f.end());
  EXPECT_GE(*lo2, min0 - 1e-3f * (max0 - min0));
  EXPECT_LE(*hi2, max0 + 1e-3f * (max0 - min0));
  EXPECT_GT(*hi2 - *lo2, 0.5f * (max0 - min0));
}

TEST(Preprocess, IntensityScaleIsTheBrightLevel) {
  std::vector<float> f(10000, 10.0f);
  for (int k = 0; k < 100; ++k) f[k] = 200.0f;  // 1 % bright pixels
  EXPECT_EQ(intensity_scale(f), 200.0);
}

}  // namespace
}  // namespace chutelab::piv
