// Fits the calibrated constants of chutelab's per-vector uncertainty (the repeat gain and the
// peak-ratio model's three coefficients) to its own errors, on
// the conditions of tests/support/piv_uncertainty_conditions.hpp at the defaults (32 → 16 px,
// one repeat) with seeds the tests do not use (docs/piv_uncertainty.md). Not a test; run it
// after changing the PIV chain and copy what it prints into piv/:
//   build/bench/piv_uncertainty_fit
//
// 1. The gain of correlation statistics in a repeat (UncertaintyOptions::self_aligned_gain):
//    per condition the ratio r of the mean σ without the gain (N/(N − 1) applied) to the RMS
//    error, and the gain that centres the extremes, 1/√(r_min·r_max), so that the worst over-
//    and underestimate are equal.
// 2. The peak-ratio model of Charonko & Vlachos (2013, Meas. Sci. Technol. 24 065301). The
//    paper's form is σ(PR) = √[(M·exp(−½((PR − N)/s)²))² + (A·PR^(−B))² + C²], PR the ratio of
//    the highest to the second correlation peak. Its Gaussian term describes peak ratios near
//    1, which validation leaves almost none of here: fitted with it, M·exp(…) collapsed to a
//    spike at PR = 1 (s → 2e-6). So the fit keeps σ = √[(A·PR^(−B))² + C²], fitted to the RMS
//    error in bins of PR (piv/include/chutelab/piv/uncertainty.hpp holds A, B, C).
#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "../tests/support/piv_uncertainty_conditions.hpp"
#include "chutelab/piv/multipass.hpp"
#include "chutelab/piv/status.hpp"
#include "chutelab/piv/uncertainty.hpp"

namespace {

using namespace chutelab;

struct Bin {
  double ratio = 0.0;  // geometric centre
  double sum_sq = 0.0;
  std::size_t count = 0;
};

constexpr int kBins = 24;
constexpr double kLowest = 1.0, kHighest = 60.0;
constexpr double kOutlierPx = 1.0;  // as in the tests: gross outliers are not an uncertainty

int bin_of(double ratio) {
  const double f = std::log(ratio / kLowest) / std::log(kHighest / kLowest);
  return std::clamp(static_cast<int>(f * kBins), 0, kBins - 1);
}

struct BinResidual {
  double ratio, log_rms, weight;
  template <class T>
  bool operator()(const T* const c, T* residual) const {
    // c: log A, B, log C
    const T power = exp(c[0]) * pow(T(ratio), -c[1]);
    const T floor = exp(c[2]);
    const T sigma = sqrt(power * power + floor * floor);
    residual[0] = T(weight) * (log(sigma) - T(log_rms));
    return true;
  }
};

// Calls f(condition, result, k, errors, sigmas) for every valid vector of every condition.
template <class F>
void for_each_vector(const piv::PivOptions& options, F&& f) {
  for (const testing::Condition& c : testing::uncertainty_conditions()) {
    piv::PivProcessor processor(options, c.images.width, c.images.height);
    for (unsigned p = 0; p < 8; ++p) {
      testing::ParticleImageOptions io = c.images;
      io.seed = c.images.seed + 50000u + 1000u * p;  // the tests use + 1000 p, p < 4
      const auto pair = testing::make_particle_pair(io, c.truth);
      const piv::PivField r = processor.process_pair(pair.a, pair.b);
      const Grid2D& g = r.field.grid;
      for (int j = 0; j < g.ny; ++j) {
        for (int i = 0; i < g.nx; ++i) {
          const std::size_t k = g.index(i, j);
          if (!piv::is_valid(r.field.status[k])) continue;
          const auto [tu, tv] = c.truth(g.x(i), g.y(j));
          const std::array<double, 2> errors = {r.field.u[k] - tu, r.field.v[k] - tv};
          if (std::abs(errors[0]) > kOutlierPx || std::abs(errors[1]) > kOutlierPx) continue;
          f(c, r, k, errors);
        }
      }
    }
  }
}

void fit_self_aligned_gain() {
  piv::PivOptions options;  // the defaults, with the raw statistics
  options.uncertainty.self_aligned_gain = 1.0;
  struct Sums {
    std::string name;
    double sq = 0.0, sigma = 0.0;
    std::size_t n = 0;
  };
  std::vector<Sums> sums;
  for_each_vector(options, [&](const testing::Condition& c, const piv::PivField& r, std::size_t k,
                               const std::array<double, 2>& errors) {
    if (sums.empty() || sums.back().name != c.name) sums.push_back({c.name});
    Sums& s = sums.back();
    s.sq += errors[0] * errors[0] + errors[1] * errors[1];
    s.sigma += r.sigma_u[k] + r.sigma_v[k];
    s.n += 2;
  });
  double lowest = 1e9, highest = 0.0;
  std::vector<double> ratios;
  for (const Sums& s : sums) {
    const double n = static_cast<double>(s.n);
    ratios.push_back((s.sigma / n) / std::sqrt(s.sq / n));
    lowest = std::min(lowest, ratios.back());
    highest = std::max(highest, ratios.back());
  }
  const double gain = 1.0 / std::sqrt(lowest * highest);
  std::printf("%-38s %10s %12s\n", "condition", "raw ratio", "with gain");
  for (std::size_t i = 0; i < sums.size(); ++i) {
    std::printf("%-38s %10.3f %12.3f\n", sums[i].name.c_str(), ratios[i], gain * ratios[i]);
  }
  std::printf("self_aligned_gain = %.3f (extremes %.3f and %.3f)\n\n", gain, gain * lowest,
              gain * highest);
}

void fit_peak_ratio_model() {
  std::vector<Bin> bins(kBins);
  for (int b = 0; b < kBins; ++b) {
    bins[b].ratio = kLowest * std::pow(kHighest / kLowest, (b + 0.5) / kBins);
  }
  piv::PivOptions options;  // the defaults
  options.uncertainty.method = piv::UncertaintyMethod::off;
  for_each_vector(options, [&](const testing::Condition&, const piv::PivField& r, std::size_t k,
                               const std::array<double, 2>& errors) {
    if (!std::isfinite(r.peak_ratio[k])) return;
    Bin& bin = bins[bin_of(r.peak_ratio[k])];
    for (double e : errors) bin.sum_sq += e * e;
    bin.count += 2;
  });
  double c[3] = {std::log(0.1), 1.0, std::log(0.01)};
  ceres::Problem problem;
  std::printf("%8s %8s %10s\n", "PR", "count", "rms, px");
  for (const Bin& b : bins) {
    if (b.count < 50) continue;
    const double rms = std::sqrt(b.sum_sq / static_cast<double>(b.count));
    std::printf("%8.2f %8zu %10.4f\n", b.ratio, b.count, rms);
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<BinResidual, 1, 3>(new BinResidual{
                                 b.ratio, std::log(rms), std::sqrt(static_cast<double>(b.count))}),
                             nullptr, c);
  }
  ceres::Solver::Options solver;
  solver.max_num_iterations = 500;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  std::printf("%s\n", summary.BriefReport().c_str());
  std::printf("A = %.4g px, B = %.4g, C = %.4g px\n", std::exp(c[0]), c[1], std::exp(c[2]));
  for (const Bin& b : bins) {
    if (b.count < 50) continue;
    const double model = std::hypot(std::exp(c[0]) * std::pow(b.ratio, -c[1]), std::exp(c[2]));
    std::printf("PR %6.2f: rms %.4f, model %.4f px\n", b.ratio,
                std::sqrt(b.sum_sq / static_cast<double>(b.count)), model);
  }
}

}  // namespace

int main() {
  fit_self_aligned_gain();
  fit_peak_ratio_model();
  return 0;
}
