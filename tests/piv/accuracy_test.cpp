// Accuracy of multipass PIV on synthetic pairs with a known displacement (issue acceptance):
// RMS and bias against the truth, no peak locking across sub-pixel shifts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "../support/particle_images.hpp"
#include "chutelab/piv/multipass.hpp"
#include "chutelab/piv/status.hpp"
#include "piv_test_util.hpp"

namespace chutelab::piv {
namespace {

using chutelab::testing::make_particle_pair;
using chutelab::testing::ParticleImageOptions;

ErrorStats errors(const PivField& result, const chutelab::testing::DisplacementFn& truth) {
  return field_errors(result.field, truth);
}

PivOptions multipass_32_16() {
  PivOptions o;
  o.passes = {{32, 0.5}, {16, 0.5}};
  return o;
}

// Issue acceptance: RMS ≤ 0.03 px and |bias| ≤ 0.01 px at every 0.1 px step of the fraction.
constexpr double kUniformRmsPx = 0.03;
constexpr double kUniformBiasPx = 0.01;

TEST(PivAccuracy, UniformShiftsHaveNoPeakLocking) {
  const PivOptions options = multipass_32_16();
  PivProcessor piv(options, 256, 256);
  for (int step = 0; step <= 10; ++step) {
    const double frac = 0.1 * step;
    const double du = 3.0 + frac, dv = -(1.0 + frac);  // integer offsets plus the fraction
    ParticleImageOptions io;
    io.seed = 100 + step;
    const auto truth = [=](double, double) { return std::array<double, 2>{du, dv}; };
    const auto pair = make_particle_pair(io, truth);
    const PivField r = piv.process_pair(pair.a, pair.b);
    const ErrorStats e = errors(r, truth);
    EXPECT_GT(e.count, 0.95 * r.field.size()) << "shift " << du << "," << dv;
    EXPECT_LE(e.rms, kUniformRmsPx) << "shift " << du << "," << dv;
    EXPECT_LE(std::abs(e.bias_u), kUniformBiasPx) << "shift " << du;
    EXPECT_LE(std::abs(e.bias_v), kUniformBiasPx) << "shift " << dv;
    std::printf("shift %.1f,%.1f  rms %.4f  bias %.4f %.4f  valid %zu/%zu passes %d\n", du, dv,
                e.rms, e.bias_u, e.bias_v, e.count, r.field.size(), r.passes_run);
  }
}

constexpr double kFlowRmsPx = 0.05;  // issue acceptance for shear and vortex, 32 → 16 px

// Border windows lose no accuracy to the frame's edge: the deformation leaves out what it would
// sample beyond the frame (mirrored particle images without a partner), which made the
// outermost vectors 3.5× less accurate than the rest at this shift.
TEST(PivAccuracy, BorderVectorsAreAsAccurateAsTheRest) {
  const auto truth = [](double, double) { return std::array<double, 2>{2.3, -1.6}; };
  PivProcessor piv(multipass_32_16(), 256, 256);
  double sq[2] = {0.0, 0.0};
  std::size_t n[2] = {0, 0};
  for (unsigned seed = 0; seed < 4; ++seed) {
    ParticleImageOptions io;
    io.seed = 500 + seed;
    const auto pair = make_particle_pair(io, truth);
    const PivField r = piv.process_pair(pair.a, pair.b);
    const Grid2D& g = r.field.grid;
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        const std::size_t k = g.index(i, j);
        if (!is_valid(r.field.status[k])) continue;
        const int border = (i == 0 || j == 0 || i == g.nx - 1 || j == g.ny - 1) ? 1 : 0;
        sq[border] += std::pow(r.field.u[k] - 2.3, 2) + std::pow(r.field.v[k] + 1.6, 2);
        n[border] += 2;
      }
    }
  }
  const double interior = std::sqrt(sq[0] / n[0]), border = std::sqrt(sq[1] / n[1]);
  std::printf("uniform 2.3,-1.6: rms border %.4f, interior %.4f\n", border, interior);
  EXPECT_LE(border, 1.5 * interior);
}

TEST(PivAccuracy, LinearShear) {
  const auto truth = [](double, double y) {
    return std::array<double, 2>{0.03 * (y - 128.0), 0.0};  // ±3.8 px across the image
  };
  ParticleImageOptions io;
  io.seed = 7;
  const auto pair = make_particle_pair(io, truth);
  PivProcessor piv(multipass_32_16(), 256, 256);
  const ErrorStats e = errors(piv.process_pair(pair.a, pair.b), truth);
  std::printf("shear rms %.4f bias %.4f %.4f\n", e.rms, e.bias_u, e.bias_v);
  EXPECT_LE(e.rms, kFlowRmsPx);
}

TEST(PivAccuracy, OseenVortex) {
  // Peak displacement about 3 px at r ≈ 1.12 rc.
  const auto truth =
      chutelab::testing::oseen_vortex(128.0, 128.0, 2.0 * M_PI * 40.0 * 3.0 / 0.64, 40.0);
  ParticleImageOptions io;
  io.seed = 8;
  const auto pair = make_particle_pair(io, truth);
  PivProcessor piv(multipass_32_16(), 256, 256);
  const ErrorStats e = errors(piv.process_pair(pair.a, pair.b), truth);
  std::printf("vortex rms %.4f bias %.4f %.4f\n", e.rms, e.bias_u, e.bias_v);
  EXPECT_LE(e.rms, kFlowRmsPx);
}

}  // namespace
}  // namespace chutelab::piv

namespace chutelab::piv {
namespace {

// Issue #15: on resolved gradients the default validation must not replace good vectors. On
// sinusoids of 1–1.5 px amplitude and 64–128 px wavelength (32 → 16 px, defaults) fewer than
// 1 % are replaced, and the RMS error over every vector with a value is no worse than with the
// median test off, to 0.2 % (10⁻⁴ px at 64 px: what a single border vector can move). The
// passes before the final one keep their well-correlated extrema for the predictor
// (keep_correlated_vectors); without that, their replacements steered the final vectors and
// left +0.4 % and +0.7 % at 64 px (docs/piv_validation.md).
TEST(PivAccuracy, SinusoidsKeepTheirExtremes) {
  for (double amplitude : {1.0, 1.5}) {
    for (double wavelength : {64.0, 128.0}) {
      const auto truth = [=](double x, double) {
        return std::array<double, 2>{amplitude * std::sin(2.0 * M_PI * x / wavelength), 0.0};
      };
      double rms[2] = {0.0, 0.0};
      double replaced = 0.0;
      for (int median = 0; median < 2; ++median) {
        PivOptions options = multipass_32_16();
        options.validation.median.enabled = median == 1;
        PivProcessor piv(options, 256, 256);
        double sq = 0.0;
        std::size_t n = 0, failed = 0, total = 0;
        for (unsigned seed = 0; seed < 3; ++seed) {
          ParticleImageOptions io;
          io.seed = 300 + seed;
          const auto pair = make_particle_pair(io, truth);
          const PivField r = piv.process_pair(pair.a, pair.b);
          const Grid2D& g = r.field.grid;
          for (int j = 0; j < g.ny; ++j) {
            for (int i = 0; i < g.nx; ++i) {
              const std::size_t k = g.index(i, j);
              ++total;
              failed += (r.field.status[k] & kFailedMedian) ? 1 : 0;
              if (!has_value(r.field.status[k])) continue;
              const auto [tu, tv] = truth(g.x(i), g.y(j));
              sq += std::pow(r.field.u[k] - tu, 2) + std::pow(r.field.v[k] - tv, 2);
              ++n;
            }
          }
        }
        rms[median] = std::sqrt(sq / (2.0 * n));
        if (median == 1) replaced = static_cast<double>(failed) / total;
      }
      std::printf("sinusoid %.1f px, %.0f px: replaced %.2f %%, rms %.5f (median off %.5f)\n",
                  amplitude, wavelength, 100.0 * replaced, rms[1], rms[0]);
      EXPECT_LT(replaced, 0.01) << amplitude << " px, " << wavelength << " px";
      EXPECT_LE(rms[1], rms[0] * 1.002) << amplitude << " px, " << wavelength << " px";
    }
  }
}

}  // namespace
}  // namespace chutelab::piv
