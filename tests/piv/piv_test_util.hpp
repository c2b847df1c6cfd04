#pragma once
// Shared by the PIV tests: error of a field against a known displacement.
#include <cmath>

#include "../support/particle_images.hpp"
#include "chutelab/piv/multipass.hpp"
#include "chutelab/piv/status.hpp"

namespace chutelab::piv {

struct ErrorStats {
  double rms = 0.0;  // per component
  double bias_u = 0.0;
  double bias_v = 0.0;
  std::size_t count = 0;
};

// Error of the valid vectors (status 0) against the truth at their nodes.
inline ErrorStats field_errors(const VectorField2D& field,
                               const chutelab::testing::DisplacementFn& truth) {
  ErrorStats s;
  const Grid2D& g = field.grid;
  double sq = 0.0;
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      const std::size_t k = g.index(i, j);
      if (!is_valid(field.status[k])) continue;
      const auto [tu, tv] = truth(g.x(i), g.y(j));
      const double eu = field.u[k] - tu, ev = field.v[k] - tv;
      sq += eu * eu + ev * ev;
      s.bias_u += eu;
      s.bias_v += ev;
      ++s.count;
    }
  }
  if (s.count == 0) return s;
  s.rms = std::sqrt(sq / (2.0 * static_cast<double>(s.count)));
  s.bias_u /= static_cast<double>(s.count);
  s.bias_v /= static_cast<double>(s.count);
  return s;
}

// The vortex of the accuracy tests: peak displacement about 3 px at r ≈ 1.12 rc.
inline chutelab::testing::DisplacementFn test_vortex(double cx, double cy) {
  constexpr double rc = 40.0, peak_px = 3.0;
  return chutelab::testing::oseen_vortex(cx, cy, 2.0 * M_PI * rc * peak_px / 0.64, rc);
}

}  // namespace chutelab::piv
