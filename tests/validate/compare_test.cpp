// Resampling, metrics and checks of validate (compare.hpp), on fields whose answer is known.
#include "chutelab/validate/compare.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "chutelab/core/error.hpp"

namespace chutelab::validate {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<double> centres(double first, double step, int n) {
  std::vector<double> c;
  for (int i = 0; i < n; ++i) c.push_back(first + step * i);
  return c;
}

// A grid whose columns are as wide as their spacing (1 mm for a single column).
ColumnGrid grid(std::vector<double> z, std::vector<double> x) {
  ColumnGrid g{std::move(z), std::move(x)};
  g.dz = column_width(g.z, 0.001);
  g.dx = column_width(g.x, 0.001);
  return g;
}

// f on the grid's columns.
template <class F>
ColumnField sampled(const ColumnGrid& g, F f) {
  ColumnField out;
  out.grid = g;
  for (double z : g.z) {
    for (double x : g.x) out.value.push_back(f(z, x));
  }
  return out;
}

const auto kLinear = [](double z, double x) { return 0.3 + 2.0 * z - 5.0 * x; };

// Each 4 mm column holds four 1 mm columns placed symmetrically about its centre, so the box
// average of a linear field is its value at the centre.
TEST(Resample, BoxAverageOfALinearFieldIsItsCentreValue) {
  const ColumnGrid fine = grid(centres(0.0005, 0.001, 40), centres(-0.0195, 0.001, 40));
  const ColumnGrid coarse = grid(centres(0.002, 0.004, 10), centres(-0.018, 0.004, 10));
  const ColumnField r = resample(sampled(fine, kLinear), coarse);
  for (std::size_t iz = 0; iz < coarse.z.size(); ++iz) {
    for (std::size_t ix = 0; ix < coarse.x.size(); ++ix) {
      EXPECT_NEAR(r.at(iz, ix), kLinear(coarse.z[iz], coarse.x[ix]), 1e-12);
    }
  }
}

// A fine target between coarse columns: bilinear interpolation reproduces a bilinear field.
TEST(Resample, InterpolatesOntoAFinerGridExactly) {
  const ColumnGrid coarse = grid(centres(0.0, 0.01, 6), centres(-0.02, 0.01, 5));
  const ColumnGrid fine = grid(centres(0.0031, 0.0077, 6), centres(-0.0173, 0.0061, 6));
  const auto bilinear = [](double z, double x) { return 1.0 + z + 3.0 * x + 40.0 * z * x; };
  const ColumnField r = resample(sampled(coarse, bilinear), fine);
  for (std::size_t iz = 0; iz < fine.z.size(); ++iz) {
    for (std::size_t ix = 0; ix < fine.x.size(); ++ix) {
      EXPECT_NEAR(r.at(iz, ix), bilinear(fine.z[iz], fine.x[ix]), 1e-12);
    }
  }
}

TEST(Resample, MaskedColumnsAreLeftOutNotAveragedIn) {
  const ColumnGrid fine = grid(centres(0.0005, 0.001, 4), centres(0.0005, 0.001, 4));
  ColumnField f = sampled(fine, [](double, double) { return 2.0; });
  f.value[0] = kNaN;
  f.value[5] = 100.0;  // one column of the first coarse cell differs
  const ColumnGrid coarse = grid({0.001, 0.003}, {0.001, 0.003});
  const ColumnField r = resample(f, coarse);
  EXPECT_NEAR(r.at(0, 0), (2.0 + 2.0 + 100.0) / 3.0, 1e-12);  // three of four have values
  EXPECT_DOUBLE_EQ(r.at(1, 1), 2.0);
  ColumnField empty = f;
  for (double& v : empty.value) v = kNaN;
  EXPECT_TRUE(std::isnan(resample(empty, coarse).at(0, 0)));
  // Outside the source grid: no value, not an extrapolation.
  EXPECT_TRUE(std::isnan(resample(f, grid({0.5}, {0.5})).at(0, 0)));
}

// measured = reference + 0.1 ± 0.02 alternating: bias 0.1, RMS √(0.1² + 0.02²), max 0.12.
// One column across the whole width averages every source column of its row.
TEST(Resample, ASingleColumnAcrossTheChuteAveragesTheRow) {
  const ColumnGrid fine = grid(centres(0.0025, 0.005, 10), centres(-0.0375, 0.005, 16));
  ColumnGrid strip = grid(centres(0.005, 0.01, 5), {0.0});
  strip.dx = 0.08;
  const ColumnField r = resample(sampled(fine, kLinear), strip);
  for (std::size_t iz = 0; iz < strip.z.size(); ++iz) {
    EXPECT_NEAR(r.at(iz, 0), kLinear(strip.z[iz], 0.0), 1e-12);
  }
  EXPECT_TRUE(resample(sampled(fine, kLinear), ColumnGrid{}).value.empty());
}

TEST(Compare, BiasRmsAndMaximumOfAKnownDifference) {
  const ColumnGrid g = grid(centres(0.0, 0.01, 4), centres(-0.01, 0.01, 3));
  const ColumnField ref = sampled(g, kLinear);
  ColumnField m = ref;
  for (std::size_t i = 0; i < m.value.size(); ++i) m.value[i] += 0.1 + (i % 2 ? 0.02 : -0.02);
  m.value[4] = kNaN;  // masked in the measurement
  ColumnField r2 = ref;
  r2.value[7] = kNaN;  // no model value
  const Metrics s = compare(m, r2);
  EXPECT_EQ(s.compared, 10u);
  EXPECT_EQ(s.reference_only, 1u);
  EXPECT_EQ(s.measured_only, 1u);
  // Compared: i = 0..11 without 4 and 7: five even (−0.02) and five odd (+0.02).
  EXPECT_NEAR(s.bias, 0.1, 1e-12);
  EXPECT_NEAR(s.rms, std::sqrt(0.01 + 0.0004), 1e-12);
  EXPECT_NEAR(s.max_abs, 0.12, 1e-12);
  EXPECT_TRUE(std::isnan(s.mean_sigma));
  EXPECT_TRUE(std::isnan(s.within_2sigma));
}

// σ = 0.03 on the measurement and 0.04 on the reference combine to 0.05; differences 0.09 and
// 0.11 fall inside and outside 2σ = 0.1.
TEST(Compare, UncertaintiesCombineInQuadrature) {
  const ColumnGrid g = grid({0.0, 0.01}, {0.0});
  ColumnField m = sampled(g, [](double, double) { return 1.0; }), r = m;
  m.value = {1.09, 1.11};
  m.sigma = {0.03, 0.03};
  r.sigma = {0.04, 0.04};
  const Metrics s = compare(m, r);
  EXPECT_NEAR(s.mean_sigma, 0.05, 1e-12);
  EXPECT_DOUBLE_EQ(s.within_2sigma, 0.5);
  EXPECT_NEAR(s.max_z, 0.01, 1e-15);
}

TEST(Compare, FootprintCrossSectionAndCrop) {
  const ColumnGrid g = grid(centres(0.0025, 0.005, 20), centres(-0.0375, 0.005, 16));
  ColumnField f = sampled(g, [](double z, double x) { return z + x; });
  // The 28 mm footprint at (0.05, 0.01) holds the columns within 14 mm: z 0.0375..0.0625 and
  // x −0.0025..0.0225, symmetric about (0.05, 0.01), so the mean of a linear field is 0.06.
  EXPECT_NEAR(footprint_mean(f, 0.05, 0.01, 0.028), 0.06, 1e-12);
  f.value[3 * 16 + 5] = kNaN;
  const auto cs = cross_section_mean(f);
  EXPECT_NEAR(cs[0], 0.0025, 1e-12);  // the mean of x over a symmetric row is 0
  EXPECT_NEAR(cs[3], (16 * 0.0175 - (0.0175 + g.x[5])) / 15.0, 1e-12);
  ColumnField c = f;
  const std::size_t left_out = crop_to_chute(c, 0.05, 0.06);
  EXPECT_EQ(c.grid.z.size(), 10u);  // z ≤ 0.05
  EXPECT_EQ(c.grid.x.size(), 12u);  // |x| ≤ 0.03
  EXPECT_EQ(left_out, 20u * 16u - 10u * 12u);
}

TEST(Checks, DifferentChutesAndDisjointGridsAreRefused) {
  ChuteDescription dem{0.9, 0.08, 0.5236, 1.6755};
  ChuteDescription ptv{0.9, 0.08, std::nullopt, std::nullopt};
  EXPECT_NO_THROW(require_same_chute(dem, "DEM", ptv, "PTV", "f.h5"));
  ptv.width_m = 0.1;
  try {
    require_same_chute(dem, "DEM", ptv, "PTV", "f.h5");
    FAIL() << "a 0.1 m chute passed for a 0.08 m one";
  } catch (const UserError& e) {
    EXPECT_NE(e.problem().find("width 0.1 m against 0.08 m"), std::string::npos) << e.problem();
    EXPECT_EQ(e.input(), "f.h5");
  }
  ChuteDescription rotating = dem;
  rotating.omega_rad_s = 0.0;
  EXPECT_THROW(require_same_chute(dem, "DEM", rotating, "B", "b.h5"), UserError);
  const ColumnGrid a = grid({0.1, 0.2}, {0.0}), b = grid({0.3, 0.4}, {0.0});
  EXPECT_THROW(require_overlap(a, "PIV", "p.h5", b, "DEM"), UserError);
  EXPECT_NO_THROW(require_overlap(a, "PIV", "p.h5", grid({0.15}, {0.0}), "DEM"));
}

}  // namespace
}  // namespace chutelab::validate
