// Eq. 2.5 in the chute plane (frictionless_particle.hpp derives the components).
#include "chutelab/validate/frictionless_particle.hpp"

#include <array>
#include <cmath>

namespace chutelab::validate {
namespace {

using State = std::array<double, 4>;  // x, ζ = z − z_axis, vx, vz

State rate(const State& s, const FrictionlessParticleOptions& o) {
  const double c = std::cos(o.inclination_rad), sn = std::sin(o.inclination_rad);
  const double w = o.omega_rad_s;
  const double ax = -2.0 * w * c * s[3] + w * w * s[0];
  const double az = o.gravity_m_s2 * sn + 2.0 * w * c * s[2] + w * w * c * c * s[1];
  return {s[2], s[3], ax, az};
}

State rk4_step(const State& s, double h, const FrictionlessParticleOptions& o) {
  const auto add = [](const State& a, const State& b, double f) {
    return State{a[0] + f * b[0], a[1] + f * b[1], a[2] + f * b[2], a[3] + f * b[3]};
  };
  const State k1 = rate(s, o);
  const State k2 = rate(add(s, k1, 0.5 * h), o);
  const State k3 = rate(add(s, k2, 0.5 * h), o);
  const State k4 = rate(add(s, k3, h), o);
  State n = s;
  for (int i = 0; i < 4; ++i) n[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  return n;
}

}  // namespace

ParticlePath frictionless_particle(const FrictionlessParticleOptions& o, double dt_s) {
  ParticlePath path;
  State s{0.0, o.start_z_m - o.z_axis_m, 0.0, o.start_speed_m_s};
  double next_out = o.start_z_m;
  // A particle that stops (uphill start) or takes ever longer ends the path after 100 s.
  for (double t = 0.0; t < 100.0; t += dt_s) {
    const double z = s[1] + o.z_axis_m;
    if (std::abs(s[0]) > o.half_width_m || z > o.length_m || s[3] < 0.0) break;
    if (z >= next_out) {
      path.z.push_back(z);
      path.x.push_back(s[0]);
      path.vz.push_back(s[3]);
      path.vx.push_back(s[2]);
      next_out += o.dz_out_m;
    }
    s = rk4_step(s, dt_s, o);
  }
  return path;
}

}  // namespace chutelab::validate
