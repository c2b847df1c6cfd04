#pragma once
// The conditions of synthetic PIV pairs on which the per-vector uncertainty is judged (issue
// #15): particle image diameter, density, noise, out-of-plane loss and gradients, each changed
// from one base condition. Shared by tests/piv/uncertainty_test.cpp and the fit of the
// repeat gain and the peak-ratio model (bench/piv_uncertainty_fit.cpp), which use other seeds.

#include <cmath>
#include <string>
#include <vector>

#include "particle_images.hpp"

namespace chutelab::testing {

struct Condition {
  std::string name;
  ParticleImageOptions images;  // seed: the condition's first; pairs add multiples of 1000
  DisplacementFn truth;
};

inline std::vector<Condition> uncertainty_conditions() {
  const DisplacementFn uniform = [](double, double) { return std::array<double, 2>{2.3, -1.6}; };
  const DisplacementFn shear = [](double, double y) {
    return std::array<double, 2>{0.03 * (y - 128.0), 0.5};
  };
  // The accuracy tests' vortex: peak displacement about 3 px at r ≈ 1.12 rc.
  const DisplacementFn vortex = oseen_vortex(128.0, 128.0, 2.0 * M_PI * 40.0 * 3.0 / 0.64, 40.0);
  std::vector<Condition> list;
  const auto add = [&](std::string name, auto change, DisplacementFn truth) {
    Condition c{std::move(name), {}, std::move(truth)};
    c.images.seed = 40u + static_cast<unsigned>(list.size());
    change(c.images);
    list.push_back(std::move(c));
  };
  const auto none = [](ParticleImageOptions&) {};
  add("base: d 2.8 px, 0.04 ppp, noise 2 %", none, uniform);
  for (double d : {2.0, 3.0, 4.0}) {
    add(
        "diameter " + std::to_string(d).substr(0, 3) + " px",
        [d](ParticleImageOptions& o) { o.diameter_px = d; }, uniform);
  }
  for (double ppp : {0.01, 0.02, 0.08}) {
    add(
        "density " + std::to_string(ppp).substr(0, 4) + " ppp",
        [ppp](ParticleImageOptions& o) { o.density_ppp = ppp; }, uniform);
  }
  for (double noise : {0.01, 0.05, 0.10}) {
    add(
        "noise " + std::to_string(static_cast<int>(std::lround(100 * noise))) + " %",
        [noise](ParticleImageOptions& o) { o.noise_fraction = noise; }, uniform);
  }
  for (double loss : {0.1, 0.2, 0.3}) {
    add(
        "out-of-plane loss " + std::to_string(static_cast<int>(std::lround(100 * loss))) + " %",
        [loss](ParticleImageOptions& o) { o.out_of_plane_loss = loss; }, uniform);
  }
  add("shear 0.03 px/px", none, shear);
  add("Oseen vortex, 3 px peak", none, vortex);
  add(
      "vortex, noise 5 %, loss 20 %",
      [](ParticleImageOptions& o) {
        o.noise_fraction = 0.05;
        o.out_of_plane_loss = 0.2;
      },
      vortex);
  return list;
}

}  // namespace chutelab::testing
