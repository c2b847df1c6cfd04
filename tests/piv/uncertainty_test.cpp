// Per-vector uncertainty (issue acceptance): across particle image diameter, density, noise,
// out-of-plane loss and gradients, the predicted σ must match the measured error. In every
// condition the mean σ is within a factor 1.25 of the RMS error, and 60–76 % of the errors are
// within ±σ (68 % for a Gaussian error). Errors are per component, over the valid vectors, with
// gross outliers (|error| > 1 px, which no uncertainty of a valid peak describes) counted apart.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "../support/particle_images.hpp"
#include "../support/piv_uncertainty_conditions.hpp"
#include "chutelab/piv/multipass.hpp"
#include "chutelab/piv/sequence.hpp"
#include "chutelab/piv/status.hpp"
#include "chutelab/piv/uncertainty.hpp"
#include "piv_test_util.hpp"

namespace chutelab::piv {
namespace {

using chutelab::testing::Condition;
using chutelab::testing::DisplacementFn;
using chutelab::testing::make_particle_pair;
using chutelab::testing::ParticleImageOptions;
using chutelab::testing::uncertainty_conditions;

struct Calibration {
  std::size_t samples = 0;   // vector components compared
  std::size_t outliers = 0;  // |error| > 1 px, left out
  double rms_error = 0.0;
  double mean_sigma = 0.0;
  double within_sigma = 0.0;  // fraction with |error| ≤ σ
};

constexpr double kOutlierPx = 1.0;

Calibration calibrate(const Condition& c, const PivOptions& options, int pairs) {
  PivProcessor piv(options, c.images.width, c.images.height);
  double sq = 0.0, sigma_sum = 0.0;
  std::size_t within = 0;
  Calibration out;
  for (int p = 0; p < pairs; ++p) {
    ParticleImageOptions io = c.images;
    io.seed = c.images.seed + 1000u * static_cast<unsigned>(p);
    const auto pair = make_particle_pair(io, c.truth);
    const PivField r = piv.process_pair(pair.a, pair.b);
    const Grid2D& g = r.field.grid;
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t k = g.index(i, j);
        if (!is_valid(r.field.status[k])) continue;
        const auto [tu, tv] = c.truth(g.x(i), g.y(j));
        const double errors[2] = {r.field.u[k] - tu, r.field.v[k] - tv};
        const double sigmas[2] = {r.sigma_u[k], r.sigma_v[k]};
        for (int d = 0; d < 2; ++d) {
          if (std::abs(errors[d]) > kOutlierPx) {
            ++out.outliers;
            continue;
          }
          EXPECT_TRUE(std::isfinite(sigmas[d]) && sigmas[d] > 0.0) << c.name;
          sq += errors[d] * errors[d];
          sigma_sum += sigmas[d];
          within += std::abs(errors[d]) <= sigmas[d] ? 1 : 0;
          ++out.samples;
        }
      }
    }
  }
  if (out.samples == 0) return out;
  const double n = static_cast<double>(out.samples);
  out.rms_error = std::sqrt(sq / n);
  out.mean_sigma = sigma_sum / n;
  out.within_sigma = static_cast<double>(within) / n;
  return out;
}

// The acceptance, in every condition: mean σ within a factor 1.25 of the RMS error, and
// 60–76 % of the errors within ±σ.
TEST(PivUncertainty, CorrelationStatisticsMatchTheError) {
  PivOptions options;  // the defaults: 32 → 16 px, 50 %, one repeat, correlation statistics
  std::printf("%-38s %8s %8s %8s %7s %8s\n", "condition", "rms err", "mean σ", "ratio", "≤ σ",
              "outliers");
  for (const Condition& c : uncertainty_conditions()) {
    const Calibration r = calibrate(c, options, 4);
    const double ratio = r.mean_sigma / r.rms_error;
    std::printf("%-38s %8.4f %8.4f %8.3f %6.1f%% %8zu\n", c.name.c_str(), r.rms_error, r.mean_sigma,
                ratio, 100.0 * r.within_sigma, r.outliers);
    ASSERT_GT(r.samples, 1000u) << c.name;
    EXPECT_LE(r.outliers, r.samples / 100) << c.name;
    EXPECT_GE(ratio, 1.0 / 1.25) << c.name;
    EXPECT_LE(ratio, 1.25) << c.name;
    EXPECT_GE(r.within_sigma, 0.60) << c.name;
    EXPECT_LE(r.within_sigma, 0.76) << c.name;
  }
}

// σ does not depend on the images' scale: 16-bit frames with particle images peaking at 60000
// (box sums of products near 1e10, whose fourth powers overflow a float) give the same σ as
// 8-bit ones, relative to the same error, and every valid vector has one.
TEST(PivUncertainty, IndependentOfTheIntensityScale) {
  // Out-of-plane loss 10 %, where the repeat's N/(N − 1) is large.
  const Condition c = uncertainty_conditions()[10];
  PivOptions options;
  Condition bright = c;
  bright.images.peak_intensity = c.images.peak_intensity * 300.0;
  const Calibration dim_r = calibrate(c, options, 2), bright_r = calibrate(bright, options, 2);
  ASSERT_EQ(dim_r.samples, bright_r.samples);
  EXPECT_NEAR(bright_r.rms_error, dim_r.rms_error, 1e-3 * dim_r.rms_error);
  EXPECT_NEAR(bright_r.mean_sigma, dim_r.mean_sigma, 1e-3 * dim_r.mean_sigma);
}

// Ensemble correlation sums the pairs' raw statistics (no pair's error is aligned away by a
// predictor fitted to all of them): it covers the random error, 0.81 of the RMS error for 4
// pairs at 5 % noise, and less as the systematic part dominates with more pairs.
TEST(PivUncertainty, EnsembleOfFourPairs) {
  const auto truth = [](double, double) { return std::array<double, 2>{2.3, -1.6}; };
  PivProcessor piv(PivOptions{}, 256, 256);
  const PairLoader load = [&](std::size_t p, std::vector<float>& a, std::vector<float>& b) {
    ParticleImageOptions io;
    io.noise_fraction = 0.05;
    io.seed = 9000 + static_cast<unsigned>(p);
    auto pair = make_particle_pair(io, truth);
    a = std::move(pair.a);
    b = std::move(pair.b);
  };
  const PivField r = piv.process_ensemble(4, load, {}, nullptr);
  double sq = 0.0, sigma = 0.0;
  std::size_t n = 0;
  for (std::size_t k = 0; k < r.field.size(); ++k) {
    if (!is_valid(r.field.status[k])) continue;
    ASSERT_TRUE(std::isfinite(r.sigma_u[k]) && r.sigma_u[k] > 0.0f);
    sq += std::pow(r.field.u[k] - 2.3, 2) + std::pow(r.field.v[k] + 1.6, 2);
    sigma += r.sigma_u[k] + r.sigma_v[k];
    n += 2;
  }
  ASSERT_GT(n, 1000u);
  const double ratio = (sigma / n) / std::sqrt(sq / n);
  std::printf("ensemble of 4 pairs, noise 5 %%: rms %.4f, mean σ %.4f, ratio %.3f\n",
              std::sqrt(sq / n), sigma / n, ratio);
  EXPECT_GE(ratio, 0.6);
  EXPECT_LE(ratio, 1.25);
}

// The peak-ratio option, fitted by bench/piv_uncertainty_fit on other seeds of the same
// conditions: over all of them together the mean σ is within 1.25 of the RMS error. It is the
// coarse option: it sees noise and lost particles only through the peak ratio, so per
// condition it is 0.67–4.9× the error (printed for docs/piv_uncertainty.md, held to 1/3–6×:
// clean pairs have errors below its floor C), and pooled its ±σ holds 82 % of the errors
// rather than 68 %.
TEST(PivUncertainty, PeakRatioModelMatchesTheErrorOverAllConditions) {
  PivOptions options;
  options.uncertainty.method = UncertaintyMethod::peak_ratio;
  double sq = 0.0, sigma = 0.0, within = 0.0, n = 0.0;
  for (const Condition& c : uncertainty_conditions()) {
    const Calibration r = calibrate(c, options, 4);
    const double ratio = r.mean_sigma / r.rms_error;
    std::printf("peak ratio, %-38s rms %.4f  mean σ %.4f  ratio %.3f  ≤ σ %.1f%%\n", c.name.c_str(),
                r.rms_error, r.mean_sigma, ratio, 100.0 * r.within_sigma);
    EXPECT_GE(ratio, 1.0 / 3.0) << c.name;
    EXPECT_LE(ratio, 6.0) << c.name;
    const double m = static_cast<double>(r.samples);
    sq += m * r.rms_error * r.rms_error;
    sigma += m * r.mean_sigma;
    within += m * r.within_sigma;
    n += m;
  }
  const double ratio = (sigma / n) / std::sqrt(sq / n);
  std::printf("peak ratio, all conditions: ratio %.3f, ≤ σ %.1f%%\n", ratio, 100.0 * within / n);
  EXPECT_GE(ratio, 1.0 / 1.25);
  EXPECT_LE(ratio, 1.25);
}

// The model itself: the floor C where there is no second peak, and A·PR^(−B) dominating at low
// ratios (the fit's form, not its numbers).
TEST(PivUncertainty, PeakRatioModelShape) {
  EXPECT_DOUBLE_EQ(peak_ratio_uncertainty(std::numeric_limits<double>::infinity()), kPeakRatioC);
  EXPECT_GT(peak_ratio_uncertainty(1.5), peak_ratio_uncertainty(3.0));
  EXPECT_NEAR(peak_ratio_uncertainty(1.5), kPeakRatioA * std::pow(1.5, -kPeakRatioB), kPeakRatioC);
}

// The identity the method rests on: Σ Xᵢ = R(s + e) − R(s − e) for the correlator's own plane.
TEST(PivUncertainty, AsymmetryProductsSumToThePeakAsymmetry) {
  ParticleImageOptions io;
  io.width = io.height = 32;
  io.seed = 5;
  const auto pair = make_particle_pair(io, [](double, double) {
    return std::array<double, 2>{1.3, -0.7};
  });
  for (CorrelationMode mode : {CorrelationMode::circular, CorrelationMode::linear}) {
    const int n = 16;
    CorrelationPlan plan(n, mode);
    Correlator corr(plan);
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        corr.window_a()[y * n + x] = pair.a[(y + 8) * 32 + x + 8];
        corr.window_b()[y * n + x] = pair.b[(y + 8) * 32 + x + 8];
      }
    }
    const RawCorrelation raw = corr.correlate();
    const int m = plan.size();
    const auto at = [&](int sx, int sy) {
      return static_cast<double>(raw.plane[((sy + m) % m) * m + (sx + m) % m]);
    };
    std::vector<float> x(static_cast<std::size_t>(m) * m);
    for (const auto& [sx, sy] : {std::pair{1, -1}, std::pair{0, 0}, std::pair{-2, 3}}) {
      asymmetry_products(corr.mean_free_a(), corr.mean_free_b(), m, sx, sy, 1, 0, x);
      double sum = 0.0;
      for (float v : x) sum += v;
      const double scale = std::abs(at(sx, sy)) + 1.0;
      EXPECT_NEAR(sum, at(sx + 1, sy) - at(sx - 1, sy), 1e-4 * scale) << sx << "," << sy;
      asymmetry_products(corr.mean_free_a(), corr.mean_free_b(), m, sx, sy, 0, 1, x);
      sum = 0.0;
      for (float v : x) sum += v;
      EXPECT_NEAR(sum, at(sx, sy + 1) - at(sx, sy - 1), 1e-4 * scale) << sx << "," << sy;
    }
  }
}

// The separable lag-window sums against the double sums they stand for, and the choice between
// them: the flat window unless it is below a quarter of the tapered one (Bartlett out to twice
// the lag, never negative).
TEST(PivUncertainty, LagWindowVariancesAreTheirWeightedDoubleSums) {
  const auto lag_of = [](int a, int b, int m) {
    const int d = std::abs(a - b);
    return std::min(d, m - d);
  };
  // Σᵢⱼ w(i − j) xᵢ xⱼ with separable weights w(d) per axis, d the distance around the torus.
  const auto double_sum = [&](const std::vector<float>& x, int m, auto w) {
    double sum = 0.0;
    for (int i = 0; i < m * m; ++i) {
      for (int j = 0; j < m * m; ++j) {
        sum += w(lag_of(i % m, j % m, m)) * w(lag_of(i / m, j / m, m)) * x[i] * x[j];
      }
    }
    return sum;
  };
  for (const int m : {12, 16, 32}) {  // 16 and 32 take the compile-time paths
    std::vector<float> x(m * m), scratch(lag_window_scratch(m));
    std::mt19937 rng(3);
    std::normal_distribution<float> normal;
    for (float& v : x) v = normal(rng);
    for (int lag : {0, 1, 3, 20}) {  // 20: capped at (m − 1)/2
      const int l = std::min(lag, (m - 1) / 2);
      const double flat = double_sum(x, m, [&](int d) { return d > l ? 0.0 : 1.0; });
      const LagWindowEstimate e = lag_window_variance(x, m, lag, scratch);
      EXPECT_NEAR(flat_top_variance(x, m, lag, scratch).variance, flat,
                  1e-4 * std::abs(flat) + 1e-3)
          << m << " px, lag " << lag;
      if (2 * l <= (m - 1) / 2) {  // the tapered estimate is Bartlett's out to 2L
        const double tapered =
            double_sum(x, m, [&](int d) { return d > 2 * l ? 0.0 : 1.0 - d / (2.0 * l + 1.0); });
        EXPECT_NEAR(e.tapered, tapered, 1e-4 * std::abs(tapered)) << m << " px, lag " << lag;
      }
      const double chosen = flat >= 0.25 * e.tapered ? flat : e.tapered;
      EXPECT_NEAR(e.variance, chosen, 1e-4 * std::abs(chosen) + 1e-3) << m << " px, lag " << lag;
    }
  }
  // A dipole of products cancels within every flat window that holds both: the flat estimate
  // is 0, and the tapered one (boxes that hold one pole) stands in.
  const int m = 16;
  std::vector<float> x(m * m, 0.0f), scratch(lag_window_scratch(m));
  x[5 * m + 5] = 1.0f;
  x[5 * m + 6] = -1.0f;
  const LagWindowEstimate e = lag_window_variance(x, m, 1, scratch);
  EXPECT_LE(flat_top_variance(x, m, 1, scratch).variance, 0.0);
  EXPECT_GT(e.variance, 0.0);
  EXPECT_DOUBLE_EQ(e.variance, e.tapered);
}

// The participation ratio of the flat window's box sums counts compact blobs of products: k
// equal blobs farther apart than a box are k contributions, and unequal ones fewer. The
// fitted-displacement correction is Bessel's N/(N − 1), held at 1/0.3 below 1.43 contributions.
TEST(PivUncertainty, ContributionsCountBlobsOfProducts) {
  const int m = 32, lag = 2;
  std::vector<float> scratch(lag_window_scratch(m));
  const auto with_blobs = [&](std::vector<std::array<int, 3>> blobs) {  // x, y, weight
    std::vector<float> x(m * m, 0.0f);
    for (const auto& [bx, by, w] : blobs) x[by * m + bx] = static_cast<float>(w);
    return lag_window_variance(x, m, lag, scratch).contributions;
  };
  EXPECT_NEAR(with_blobs({{4, 4, 1}}), 1.0, 1e-6);
  EXPECT_NEAR(with_blobs({{4, 4, 1}, {20, 4, -1}, {4, 20, 1}, {20, 20, 1}}), 4.0, 1e-6);
  // Weights 2 and 1: (4 + 1)² / (16 + 1) = 1.47.
  EXPECT_NEAR(with_blobs({{4, 4, 2}, {20, 20, 1}}), 25.0 / 17.0, 1e-6);
  EXPECT_DOUBLE_EQ(fitted_dof_correction(10.0), 10.0 / 9.0);
  EXPECT_DOUBLE_EQ(fitted_dof_correction(2.0), 2.0);
  EXPECT_DOUBLE_EQ(fitted_dof_correction(1.0), 1.0 / 0.3);
}

// N_eff of an AR(1) series with coefficient φ is N (1 − φ)/(1 + φ) for long series.
TEST(PivUncertainty, EffectiveSamplesOfAnAutoregressiveSeries) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  for (double phi : {0.0, 0.5, 0.8}) {
    const std::size_t n = 20000;
    std::vector<double> x(n);
    double prev = 0.0;
    for (double& v : x) prev = v = phi * prev + normal(rng);
    const double expected = n * (1.0 - phi) / (1.0 + phi);
    EXPECT_NEAR(effective_sample_count(x) / expected, 1.0, 0.1) << phi;
  }
}

// The uncertainty of a time average of independent pairs is s/√N, and never below the pairs'
// own σ/√N.
TEST(PivUncertainty, MeanOfIndependentPairs) {
  Grid2D g{1, 1, 0.0, 0.0, 1.0, 1.0};
  std::vector<PivField> fields(400);
  std::mt19937_64 rng(2);
  std::normal_distribution<double> normal(1.0, 0.1);
  for (PivField& f : fields) {
    f.field = VectorField2D::zeros(g);
    f.field.u[0] = normal(rng);
    f.field.v[0] = 2.0;  // no scatter at all: the pairs' σ sets the uncertainty
    f.sigma_u = {0.01f};
    f.sigma_v = {0.05f};
  }
  const TimeAverage avg = time_average(fields);
  // Independent pairs: N_eff near N (the initial positive sequence sums a few noisy ρₖ).
  const double neff = avg.effective_samples[0];
  EXPECT_GE(neff, 0.7 * 400);
  EXPECT_LE(neff, 400);
  // σ/√N of the scatter (0.1 px) and of the pairs' own σ (0.05 px, no scatter), to within the
  // sampling of s and of N_eff (≤ 20 %).
  EXPECT_NEAR(avg.sigma_mean_u[0], 0.1 / 20.0, 0.2 * 0.1 / 20.0);
  EXPECT_NEAR(avg.sigma_mean_v[0], 0.05 / 20.0, 0.2 * 0.05 / 20.0);
  const TimeAverage one = time_average({fields.front()});
  EXPECT_NEAR(one.sigma_mean_u[0], 0.01, 1e-7);
}

}  // namespace
}  // namespace chutelab::piv
