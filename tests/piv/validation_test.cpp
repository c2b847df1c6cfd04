#include "chutelab/piv/validation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "chutelab/piv/status.hpp"
#include "piv_test_util.hpp"

namespace chutelab::piv {
namespace {

// A measured field, 32 → 16 px, of the given flow: realistic noise for the median test.
VectorField2D measured(const chutelab::testing::DisplacementFn& truth) {
  chutelab::testing::ParticleImageOptions io;
  io.seed = 21;
  const auto pair = chutelab::testing::make_particle_pair(io, truth);
  PivOptions o;
  o.validation.median.enabled = false;  // the field under test must not be pre-filtered
  return PivProcessor(o, 256, 256).process_pair(pair.a, pair.b).field;
}

// Issue acceptance (#3, kept by #15 with the local fit): on uniform, shear and vortex flows with
// 5 % spurious vectors (random, 1–8 px from the truth), ≥ 95 % of them flagged and < 1 % of the
// good ones.
TEST(MedianTest, FlagsSpuriousVectorsAndSparesGoodOnes) {
  const std::pair<const char*, chutelab::testing::DisplacementFn> flows[] = {
      {"uniform",
       [](double, double) {
         return std::array<double, 2>{2.3, -1.6};
       }},
      {"shear",
       [](double, double y) {
         return std::array<double, 2>{0.03 * (y - 128.0), 0.0};
       }},
      {"vortex", test_vortex(128, 128)},
  };
  for (const auto& [name, truth] : flows) {
    VectorField2D field = measured(truth);
    for (auto& s : field.status) s = 0;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> magnitude(1.0, 8.0), angle(0.0, 2.0 * M_PI);
    std::vector<std::uint8_t> corrupted(field.size(), 0);
    std::size_t n_bad = 0;
    std::vector<std::size_t> order(field.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    for (std::size_t k = 0; k < field.size() / 20; ++k) {  // 5 %
      const std::size_t node = order[k];
      const double r = magnitude(rng), a = angle(rng);
      field.u[node] += r * std::cos(a);
      field.v[node] += r * std::sin(a);
      corrupted[node] = 1;
      ++n_bad;
    }
    normalized_median_test(field, MedianTestOptions{});
    std::size_t caught = 0, false_alarms = 0;
    for (std::size_t k = 0; k < field.size(); ++k) {
      const bool flagged = (field.status[k] & kFailedMedian) != 0;
      if (corrupted[k]) {
        caught += flagged ? 1 : 0;
      } else {
        false_alarms += flagged ? 1 : 0;
      }
    }
    const double good = static_cast<double>(field.size() - n_bad);
    std::printf("%s: caught %zu/%zu, false alarms %zu/%.0f\n", name, caught, n_bad, false_alarms,
                good);
    EXPECT_GE(static_cast<double>(caught), 0.95 * n_bad) << name;
    EXPECT_LT(static_cast<double>(false_alarms), 0.01 * good) << name;
  }
}

TEST(MedianTest, ResidualFollowsWesterweelScarano) {
  // Neighbours 1,1,1,1,2,2,2,2 (median 1.5, residuals all 0.5 → rm = 0.5); centre 2.7:
  // r = |2.7 − 1.5| / (0.5 + 0.1) = 2.0, on the threshold (kept); 2.8 gives 2.17 (rejected).
  for (const auto& [centre, rejected] : {std::pair{2.7 - 1e-9, false}, std::pair{2.8, true}}) {
    VectorField2D f = VectorField2D::zeros(Grid2D{3, 3, 0, 0, 1, 1});
    const double values[9] = {1, 1, 1, 1, centre, 2, 2, 2, 2};
    for (int k = 0; k < 9; ++k) f.u[k] = values[k];
    normalized_median_test(f, MedianTestOptions{});
    EXPECT_EQ((f.status[4] & kFailedMedian) != 0, rejected) << centre;
  }
}

// A node whose valid neighbours lie on two rows (its own row and those below it lost) leaves the
// local quadratic undetermined. The fit falls back to a plane: in a field u = 1 − y it explains
// the node exactly, so it stands although its ring's median is a whole pixel off. (Solving the
// singular quadratic gave an arbitrary value instead.)
TEST(MedianTest, LocalFitFallsBackToAPlaneWhereTheQuadraticIsUndetermined) {
  const Grid2D g{9, 9, 0, 0, 8, 8};
  VectorField2D f = VectorField2D::zeros(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      f.u[g.index(i, j)] = 1.0 - 1.0 * j;
      if (j >= 4 && j <= 6 && !(i == 4 && j == 4)) f.status[g.index(i, j)] = kNoPeak;
    }
  }
  MedianTestOptions local;
  MedianTestOptions alone;
  alone.local_fit = false;
  VectorField2D judged = f, by_median = f;
  normalized_median_test(by_median, alone);
  normalized_median_test(judged, local);
  EXPECT_TRUE(by_median.status[g.index(4, 4)] & kFailedMedian);  // the ring is row 3 alone
  EXPECT_EQ(judged.status[g.index(4, 4)], 0u);
}

TEST(Replacement, IsolatedHolesInALinearFieldAreFilledExactly) {
  const Grid2D g{9, 7, 0, 0, 8, 8};
  VectorField2D f = VectorField2D::zeros(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      f.u[g.index(i, j)] = 0.1 * i - 0.3 * j;
      f.v[g.index(i, j)] = 2.0 + 0.05 * j;
    }
  }
  const VectorField2D truth = f;
  for (auto [i, j] : {std::pair{2, 2}, std::pair{5, 3}, std::pair{6, 5}}) {
    f.u[g.index(i, j)] = 99.0;
    f.status[g.index(i, j)] = kFailedMedian;
  }
  EXPECT_EQ(replace_outliers(f, ReplacementOptions{}, 0.1), 0);
  for (std::size_t k = 0; k < g.size(); ++k) {
    EXPECT_NEAR(f.u[k], truth.u[k], 1e-12);  // the local fit of a plane is the plane
    EXPECT_NEAR(f.v[k], truth.v[k], 1e-12);
  }
  EXPECT_EQ(f.status[g.index(2, 2)], kFailedMedian | kReplaced);
  EXPECT_EQ(csv_flag(f.status[g.index(2, 2)]), 1);
}

// On the grid's border and in its corners the 3×3 ring lies on one side of the node, so its
// median lags a gradient by most of a node's change. Along an edge the local quadratic of a
// quadratic field is exact; a corner's 8 neighbours give a plane, which misses only the
// curvature. Where the neighbours lie on two rows only the quadratic is undetermined and the
// fit falls back to the plane.
TEST(Replacement, TheLocalFitFollowsGradientsOnTheBorder) {
  const Grid2D g{10, 10, 0, 0, 8, 8};
  const auto truth = [](int i, int j) { return 0.3 * i + 0.02 * i * i - 0.1 * j; };
  VectorField2D f = VectorField2D::zeros(g);
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) f.u[g.index(i, j)] = truth(i, j);
  }
  const std::pair<int, int> edges[] = {{0, 5}, {4, 9}}, corners[] = {{0, 0}, {9, 9}};
  for (auto [i, j] : edges) f.status[g.index(i, j)] = kFailedMedian;
  for (auto [i, j] : corners) f.status[g.index(i, j)] = kFailedMedian;
  VectorField2D by_fit = f, by_median = f;
  EXPECT_EQ(replace_outliers(by_fit, ReplacementOptions{}, 0.1), 0);
  EXPECT_EQ(replace_outliers(by_median, ReplacementOptions{Replacement::median, 20}, 0.1), 0);
  const auto error = [&](const VectorField2D& r, int i, int j) {
    return std::abs(r.u[g.index(i, j)] - truth(i, j));
  };
  for (auto [i, j] : edges) {
    EXPECT_NEAR(error(by_fit, i, j), 0.0, 1e-9) << i << "," << j;
    EXPECT_GT(error(by_median, i, j), 0.05) << i << "," << j;  // what the fit is for
  }
  for (auto [i, j] : corners) {
    // The plane's error is the curvature's, about 0.012; the median's is 0.22 and 0.54.
    EXPECT_LT(error(by_fit, i, j), 0.02) << i << "," << j;
    EXPECT_GT(error(by_median, i, j), 3.0 * error(by_fit, i, j)) << i << "," << j;
  }

  // A grid two rows high: every neighbour lies on two rows, the quadratic is undetermined and
  // the plane stands in, exact for a linear field.
  const Grid2D flat{10, 2, 0, 0, 8, 8};
  VectorField2D strip = VectorField2D::zeros(flat);
  for (int j = 0; j < flat.ny; ++j) {
    for (int i = 0; i < flat.nx; ++i) strip.u[flat.index(i, j)] = 0.3 * i - 0.1 * j;
  }
  strip.status[flat.index(4, 0)] = kFailedMedian;
  EXPECT_EQ(replace_outliers(strip, ReplacementOptions{}, 0.1), 0);
  EXPECT_NEAR(strip.u[flat.index(4, 0)], 1.2, 1e-9);
}

TEST(Replacement, HolesFillInwardsAndMaskedNodesStayEmpty) {
  const Grid2D g{12, 12, 0, 0, 1, 1};
  VectorField2D f = VectorField2D::zeros(g);
  for (std::size_t k = 0; k < g.size(); ++k) f.u[k] = 1.0;
  for (int j = 3; j < 8; ++j) {
    for (int i = 3; i < 8; ++i) f.status[g.index(i, j)] = kNoPeak;  // a 5×5 hole
  }
  for (int j = 0; j < 12; ++j) f.status[g.index(11, j)] = kMasked;
  for (auto method : {Replacement::local_fit, Replacement::median, Replacement::inverse_distance}) {
    VectorField2D r = f;
    EXPECT_EQ(replace_outliers(r, ReplacementOptions{method, 20}, 0.1), 0);
    for (int j = 3; j < 8; ++j) {
      for (int i = 3; i < 8; ++i) {
        EXPECT_NEAR(r.u[g.index(i, j)], 1.0, 1e-12);
        EXPECT_TRUE(r.status[g.index(i, j)] & kReplaced);
      }
    }
    for (int j = 0; j < 12; ++j) EXPECT_EQ(r.status[g.index(11, j)], kMasked);
  }
}

TEST(Validation, PeakAndLimitTestsAddTheirReasons) {
  VectorField2D f = VectorField2D::zeros(Grid2D{4, 1, 0, 0, 1, 1});
  f.u = {0.5, 9.0, 0.5, 0.5};
  const std::vector<float> ratio = {3.0f, 3.0f, 1.1f, std::nanf("")};
  const std::vector<float> corr = {0.8f, 0.8f, 0.8f, 0.8f};
  ValidationOptions o;
  o.median.enabled = false;
  o.min_peak_ratio = 1.3;
  o.u_max_px = 5.0;
  EXPECT_EQ(validate_vectors(f, ratio, corr, o), 3);
  EXPECT_EQ(f.status[0], 0u);
  EXPECT_EQ(f.status[1], kOutOfLimits);
  EXPECT_EQ(f.status[2], kFailedPeakRatio);
  EXPECT_EQ(f.status[3], kFailedPeakRatio);  // no peak ratio at all never passes
  EXPECT_EQ(describe_status(kFailedMedian | kReplaced), "failed median, replaced");
}

// Only the median's verdict is reconsidered, and only for a well-correlated window.
TEST(Validation, CorrelatedVectorsKeptForThePredictor) {
  VectorField2D f = VectorField2D::zeros(Grid2D{5, 1, 0, 0, 1, 1});
  f.status = {kFailedMedian, kFailedMedian, kFailedMedian | kFailedPeakRatio, 0u, kFailedMedian};
  const std::vector<float> corr = {0.9f, 0.5f, 0.9f, 0.9f, std::nanf("")};
  MedianTestOptions o;
  o.keep_correlation = 0.8;
  EXPECT_EQ(keep_correlated_vectors(f, corr, o), 1);
  const std::vector<std::uint32_t> expected = {0u, kFailedMedian, kFailedMedian | kFailedPeakRatio,
                                               0u, kFailedMedian};
  EXPECT_EQ(f.status, expected);
  o.keep_correlation = 0.0;  // off
  f.status[0] = kFailedMedian;
  EXPECT_EQ(keep_correlated_vectors(f, corr, o), 0);
  EXPECT_EQ(f.status[0], kFailedMedian);
}

TEST(DensePredictor, GivesEveryNodeAValue) {
  VectorField2D f = VectorField2D::zeros(Grid2D{5, 5, 0, 0, 1, 1});
  for (std::size_t k = 0; k < f.size(); ++k) {
    f.u[k] = 2.0;
    f.status[k] = k % 5 < 3 ? kMasked : 0u;
  }
  for (std::size_t k = 0; k < f.size(); ++k) {
    if (f.status[k]) f.u[k] = std::nan("");
  }
  const VectorField2D d = dense_predictor(f);
  for (std::size_t k = 0; k < f.size(); ++k) EXPECT_NEAR(d.u[k], 2.0, 1e-12);
  const VectorField2D s = smooth_predictor(d);
  for (std::size_t k = 0; k < f.size(); ++k) EXPECT_NEAR(s.u[k], 2.0, 1e-12);
}

}  // namespace
}  // namespace chutelab::piv
