#include "chutelab/piv/validation.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Dense>

#include "chutelab/core/error.hpp"
#include "chutelab/piv/status.hpp"

namespace chutelab::piv {
namespace {

// Median of the first n values (n ≤ 8), reordering them. Eight neighbours, the usual case, go
// through a branch-free sorting network of 19 comparators, the fewest for eight (Knuth, TAOCP
// 3, §5.3.4); it sorts all 2⁸ inputs of 0s and 1s, so by the 0-1 principle it sorts any input.
// std::sort's branches made the median test 5 % of a pair.
double median_of(double* values, int n) {
  if (n == 8) {
    double* v = values;
    const auto order = [v](int i, int j) {
      const double lo = std::min(v[i], v[j]), hi = std::max(v[i], v[j]);
      v[i] = lo;
      v[j] = hi;
    };
    order(0, 2), order(1, 3), order(4, 6), order(5, 7);
    order(0, 4), order(1, 5), order(2, 6), order(3, 7);
    order(0, 1), order(2, 3), order(4, 5), order(6, 7);
    order(2, 4), order(3, 5);
    order(1, 4), order(3, 6);
    order(1, 2), order(3, 4), order(5, 6);
    return 0.5 * (v[3] + v[4]);
  }
  std::sort(values, values + n);
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

template <class Take, class Visit>
void for_each_neighbour(const Grid2D& g, int i, int j, Take take, Visit visit) {
  for (int dj = -1; dj <= 1; ++dj) {
    for (int di = -1; di <= 1; ++di) {
      if (di == 0 && dj == 0) continue;
      const int ni = i + di, nj = j + dj;
      if (ni < 0 || nj < 0 || ni >= g.nx || nj >= g.ny) continue;
      const std::size_t k = g.index(ni, nj);
      if (take(k)) visit(k, di, dj);
    }
  }
}

// The median test of one component: |u0 − um| and the neighbours' median deviation rm.
struct MedianResidual {
  double deviation = 0.0;
  double scale = 0.0;
  double normalised(double epsilon) const { return deviation / (scale + epsilon); }
};

MedianResidual median_residual(double centre, double* values, int n) {
  const double um = median_of(values, n);
  double dev[8];
  for (int k = 0; k < n; ++k) dev[k] = std::abs(values[k] - um);
  return {std::abs(centre - um), median_of(dev, n)};
}

// A neighbourhood is smooth where the fit's median residual is within this many ε.
constexpr double kSmooth = 3.0;

struct LocalFit {
  double centre = std::numeric_limits<double>::quiet_NaN();
  double scale = std::numeric_limits<double>::quiet_NaN();
};

// A robust local polynomial of one component over the 5×5 neighbourhood (centre excluded) of
// the nodes `take` accepts: a quadratic with ≥ 10 of them, a plane with 5–9, and the plane too
// where the quadratic is undetermined. The fit runs twice, the second time without the
// neighbours whose residual exceeds 3·(median |r| + ε), so a spurious neighbour cannot bend it;
// a refit that is undetermined keeps the first, as one with too few neighbours left does.
// `centre` is its value at the node and `scale` the median of its residuals; both NaN with
// fewer than 5 neighbours or when even the first plane is undetermined.
template <class Take>
LocalFit robust_local_fit(const Grid2D& g, const std::vector<double>& values, Take take, int i,
                          int j, double epsilon) {
  constexpr int kRadius = 2, kMax = (2 * kRadius + 1) * (2 * kRadius + 1) - 1;
  double xs[kMax], ys[kMax], vs[kMax], rs[kMax];
  bool use[kMax];
  int n = 0;
  for (int dj = -kRadius; dj <= kRadius; ++dj) {
    for (int di = -kRadius; di <= kRadius; ++di) {
      const int ni = i + di, nj = j + dj;
      if ((di == 0 && dj == 0) || ni < 0 || nj < 0 || ni >= g.nx || nj >= g.ny) continue;
      const std::size_t k = g.index(ni, nj);
      if (!take(k)) continue;
      xs[n] = di;
      ys[n] = dj;
      vs[n] = values[k];
      use[n] = true;
      ++n;
    }
  }
  LocalFit fit;
  if (n < 5) return fit;
  for (int round = 0; round < 2; ++round) {
    int used = 0;
    for (int k = 0; k < n; ++k) used += use[k] ? 1 : 0;
    int p = used >= 10 ? 6 : 3;  // terms 1, x, y (, x², xy, y²)
    if (used < p + 2) break;     // too few left for the refit: keep the first
    Eigen::Matrix<double, 6, 1> c;
    for (;; p = 3) {
      Eigen::Matrix<double, 6, 6> normal = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
      for (int k = 0; k < n; ++k) {
        if (!use[k]) continue;
        const double row[6] = {1.0, xs[k], ys[k], xs[k] * xs[k], xs[k] * ys[k], ys[k] * ys[k]};
        for (int a = 0; a < p; ++a) {
          rhs(a) += row[a] * vs[k];
          for (int b = 0; b < p; ++b) normal(a, b) += row[a] * row[b];
        }
      }
      for (int a = p; a < 6; ++a) normal(a, a) = 1.0;  // unused terms: coefficient 0
      // Neighbours on one or two lines (a node whose rows beside it are a hole) leave the
      // quadratic, or even the plane, undetermined: its pivots vanish.
      const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(normal);
      const auto pivots = ldlt.vectorD().cwiseAbs();
      if (pivots.minCoeff() > 1e-9 * pivots.maxCoeff()) {
        c = ldlt.solve(rhs);
        break;
      }
      if (p == 3) return fit;  // NaN in the first round, else the first round's fit
    }
    int m = 0;
    double abs_r[kMax];
    for (int k = 0; k < n; ++k) {
      rs[k] = vs[k] - (c(0) + c(1) * xs[k] + c(2) * ys[k] + c(3) * xs[k] * xs[k] +
                       c(4) * xs[k] * ys[k] + c(5) * ys[k] * ys[k]);
      if (use[k]) abs_r[m++] = std::abs(rs[k]);
    }
    std::nth_element(abs_r, abs_r + m / 2, abs_r + m);
    fit.scale = abs_r[m / 2];
    fit.centre = c(0);
    bool dropped = false;
    for (int k = 0; k < n; ++k) {
      if (use[k] && std::abs(rs[k]) > 3.0 * (fit.scale + epsilon)) {
        use[k] = false;
        dropped = true;
      }
    }
    if (!dropped) break;
  }
  return fit;
}

// One component's deviation from the robust local fit of the valid neighbours, and the fit's
// residual scale (NaN with fewer than 5 valid neighbours).
MedianResidual local_fit_residual(const Grid2D& g, const std::vector<double>& values,
                                  const std::vector<std::uint32_t>& status, int i, int j,
                                  double epsilon) {
  const LocalFit fit = robust_local_fit(
      g, values, [&](std::size_t k) { return is_valid(status[k]); }, i, j, epsilon);
  return {std::abs(values[g.index(i, j)] - fit.centre), fit.scale};
}

}  // namespace

int normalized_median_test(VectorField2D& field, const MedianTestOptions& options) {
  if (!options.enabled) return 0;
  const Grid2D& g = field.grid;
  std::vector<std::uint8_t> reject(g.size(), 0);
  // Rows are independent (each node reads its neighbours' values, writes only its own flag).
#pragma omp parallel for schedule(static) if (!omp_in_parallel() && g.size() > 1000)
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t c = g.index(i, j);
      if (!is_valid(field.status[c])) continue;
      double us[8], vs[8];
      int n = 0;
      for_each_neighbour(
          g, i, j, [&](std::size_t k) { return is_valid(field.status[k]); },
          [&](std::size_t k, int, int) {
            us[n] = field.u[k];
            vs[n] = field.v[k];
            ++n;
          });
      if (n < 3) continue;
      const double eps = options.epsilon_px, threshold = options.threshold;
      const MedianResidual mu = median_residual(field.u[c], us, n);
      const MedianResidual mv = median_residual(field.v[c], vs, n);
      if (mu.normalised(eps) <= threshold && mv.normalised(eps) <= threshold) continue;
      // Flagged: judged again by its deviation from a robust local fit of the 5×5 neighbours,
      // which follows a resolved gradient or extremum where the median of the 3×3 ring cannot.
      // Only a smooth neighbourhood (the fit's residuals within 3ε) can excuse a vector: where
      // neighbours scatter, as along the edge of the seeded bed, a fit follows the scatter and
      // kept vectors 0.5 px off that the median rejects. On the grid's border the fit reaches
      // from one side only, and it must also explain at least half of the median's deviation:
      // border windows lose particles across the frame edge, and the looser fit would excuse
      // their errors of a few tenths of a pixel.
      if (options.local_fit) {
        constexpr double kExplained = 0.5;
        const bool interior = i > 0 && j > 0 && i + 1 < g.nx && j + 1 < g.ny;
        const auto passes = [&](const MedianResidual& fit, const MedianResidual& median) {
          if (median.normalised(eps) <= threshold) return true;  // this component was fine
          return fit.scale <= kSmooth * eps && fit.deviation / (fit.scale + eps) <= threshold &&
                 (interior || fit.deviation <= kExplained * median.deviation);
        };
        const MedianResidual fu = local_fit_residual(g, field.u, field.status, i, j, eps);
        const MedianResidual fv = local_fit_residual(g, field.v, field.status, i, j, eps);
        if (passes(fu, mu) && passes(fv, mv)) continue;  // NaN compares false: rejected
      }
      reject[c] = 1;
    }
  }
  int count = 0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    if (reject[k]) {
      field.status[k] |= kFailedMedian;
      ++count;
    }
  }
  return count;
}

int keep_correlated_vectors(VectorField2D& field, std::span<const float> correlation,
                            const MedianTestOptions& options) {
  CHUTELAB_ASSERT(correlation.size() == field.size());
  if (options.keep_correlation <= 0.0) return 0;
  int count = 0;
  for (std::size_t k = 0; k < field.size(); ++k) {
    // Only the median's verdict is reconsidered: a vector another test rejected stays so.
    if (field.status[k] != kFailedMedian || !(correlation[k] >= options.keep_correlation)) continue;
    field.status[k] = 0;
    ++count;
  }
  return count;
}

int peak_tests(VectorField2D& field, std::span<const float> peak_ratio,
               std::span<const float> correlation, const ValidationOptions& options) {
  int count = 0;
  for (std::size_t k = 0; k < field.size(); ++k) {
    if (!is_valid(field.status[k])) continue;
    std::uint32_t bits = 0;
    // NaN compares false: a missing value never passes a threshold that is switched on.
    if (options.min_peak_ratio > 1.0 && !(peak_ratio[k] >= options.min_peak_ratio)) {
      bits |= kFailedPeakRatio;
    }
    if (options.min_correlation > 0.0 && !(correlation[k] >= options.min_correlation)) {
      bits |= kFailedCorrelation;
    }
    if (bits) {
      field.status[k] |= bits;
      ++count;
    }
  }
  return count;
}

int displacement_limits_test(VectorField2D& field, const ValidationOptions& o) {
  int count = 0;
  for (std::size_t k = 0; k < field.size(); ++k) {
    if (!is_valid(field.status[k])) continue;
    const double u = field.u[k], v = field.v[k];
    if (!(u >= o.u_min_px && u <= o.u_max_px && v >= o.v_min_px && v <= o.v_max_px)) {
      field.status[k] |= kOutOfLimits;
      ++count;
    }
  }
  return count;
}

int validate_vectors(VectorField2D& field, std::span<const float> peak_ratio,
                     std::span<const float> correlation, const ValidationOptions& options) {
  return displacement_limits_test(field, options) +
         peak_tests(field, peak_ratio, correlation, options) +
         normalized_median_test(field, options.median);
}

int replace_outliers(VectorField2D& field, const ReplacementOptions& options, double epsilon_px) {
  const Grid2D& g = field.grid;
  const auto needs_value = [&](std::size_t k) {
    return !is_masked(field.status[k]) && !has_value(field.status[k]);
  };
  int min_neighbours = 3;
  for (int sweep = 0; sweep < options.max_iterations;) {
    // Decide every fill of a sweep from the state at its start: order-independent.
    const std::vector<std::uint32_t> before = field.status;
    std::vector<std::pair<std::size_t, std::array<double, 2>>> fills;
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = g.index(i, j);
        if (!needs_value(c)) continue;
        // One walk round the unmasked ring: its size, and the neighbours that have a value.
        double us[8], vs[8], ws[8];
        int n = 0, ring = 0;
        for_each_neighbour(
            g, i, j, [&](std::size_t k) { return !is_masked(before[k]); },
            [&](std::size_t k, int di, int dj) {
              ++ring;
              if (!has_value(before[k])) return;
              us[n] = field.u[k];
              vs[n] = field.v[k];
              ws[n] = (di != 0 && dj != 0) ? 1.0 / std::sqrt(2.0) : 1.0;
              ++n;
            });
        if (n < min_neighbours) continue;
        // An isolated outlier (every unmasked ring neighbour valid) gets the robust local fit
        // where it is smooth (residuals within kSmooth·ε, as the median test asks before it
        // excuses a vector), anything else the median: the median of a one-sided ring on the
        // grid's border, or of a ring about an extremum, lags a resolved gradient by most of a
        // node's change, but where rejected vectors cluster (the edge of a seeded bed, a hole)
        // the fit reaches across them from one side, and on the rig's synthetic run such fits
        // steered the next pass: 660 final vectors off by > 0.5 px against 243 with the median.
        const bool isolated = n == ring && sweep == 0;
        const auto fit_or_median = [&](const std::vector<double>& values, double* ring_values) {
          if (isolated) {
            const LocalFit fit = robust_local_fit(
                g, values, [&](std::size_t k) { return is_valid(before[k]); }, i, j, epsilon_px);
            if (fit.scale <= kSmooth * epsilon_px) return fit.centre;
          }
          return median_of(ring_values, n);
        };
        std::array<double, 2> value{};
        if (options.method == Replacement::local_fit) {
          value = {fit_or_median(field.u, us), fit_or_median(field.v, vs)};
        } else if (options.method == Replacement::median) {
          value = {median_of(us, n), median_of(vs, n)};
        } else {
          double su = 0, sv = 0, sw = 0;
          for (int k = 0; k < n; ++k) {
            su += ws[k] * us[k];
            sv += ws[k] * vs[k];
            sw += ws[k];
          }
          value = {su / sw, sv / sw};
        }
        fills.emplace_back(c, value);
      }
    }
    if (fills.empty()) {
      if (min_neighbours == 1) break;
      --min_neighbours;
      continue;
    }
    for (const auto& [k, value] : fills) {
      field.u[k] = value[0];
      field.v[k] = value[1];
      field.status[k] |= kReplaced;
    }
    ++sweep;
  }
  int left = 0;
  for (std::size_t k = 0; k < g.size(); ++k) left += needs_value(k) ? 1 : 0;
  return left;
}

VectorField2D dense_predictor(const VectorField2D& field) {
  VectorField2D dense = field;
  const Grid2D& g = field.grid;
  std::vector<std::uint8_t> known(g.size());
  std::size_t known_count = 0;
  for (std::size_t k = 0; k < g.size(); ++k) {
    known[k] = has_value(field.status[k]) ? 1 : 0;
    known_count += known[k];
  }
  if (known_count == 0) {
    std::fill(dense.u.begin(), dense.u.end(), 0.0);
    std::fill(dense.v.begin(), dense.v.end(), 0.0);
    return dense;
  }
  while (known_count < g.size()) {
    const std::vector<std::uint8_t> before = known;
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t c = g.index(i, j);
        if (before[c]) continue;
        double su = 0, sv = 0;
        int n = 0;
        for_each_neighbour(
            g, i, j, [&](std::size_t k) { return before[k] != 0; },
            [&](std::size_t k, int, int) {
              su += dense.u[k];
              sv += dense.v[k];
              ++n;
            });
        if (n == 0) continue;
        dense.u[c] = su / n;
        dense.v[c] = sv / n;
        known[c] = 1;
        ++known_count;
      }
    }
  }
  return dense;
}

VectorField2D smooth_predictor(const VectorField2D& dense) {
  VectorField2D out = dense;
  const Grid2D& g = dense.grid;
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      double su = 0.0, sv = 0.0, sw = 0.0;
      for (int dj = -1; dj <= 1; ++dj) {
        for (int di = -1; di <= 1; ++di) {
          const int ni = i + di, nj = j + dj;
          if (ni < 0 || nj < 0 || ni >= g.nx || nj >= g.ny) continue;
          const double w = (di == 0 ? 2.0 : 1.0) * (dj == 0 ? 2.0 : 1.0);
          const std::size_t k = g.index(ni, nj);
          su += w * dense.u[k];
          sv += w * dense.v[k];
          sw += w;
        }
      }
      out.u[g.index(i, j)] = su / sw;
      out.v[g.index(i, j)] = sv / sw;
    }
  }
  return out;
}

}  // namespace chutelab::piv
