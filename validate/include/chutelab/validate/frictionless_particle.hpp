#pragma once
// The single frictionless particle of §2.3 (eq. 2.5, Krcek et al. 1977), the reference curve
// of Fig. 2.8: in the co-rotating chute frame,
//   m dv/dt = m g − 2m Ω × v − m Ω × (Ω × r) + F_N,
// with F_N the base's reaction that keeps the particle in the chute plane y = 0. F_N removes
// the normal component of the other forces, so the motion is the in-plane (x, z) part of
//   a = g − 2 Ω × v − Ω × (Ω × r).
// Chute frame (DESIGN.md): g = g(0, −cos φ, sin φ), Ω = Ω(0, cos φ, −sin φ), and r = (x, 0, ζ)
// with ζ = z − z_axis, since the axis crosses the base centreline at z_axis. Then
//   −2 Ω × v       = 2Ω(−vz cos φ, vx sin φ, vx cos φ)   (to the right wall, −x, going down)
//   −Ω × (Ω × r)   = Ω² r⊥ = Ω²(x, ζ sin φ cos φ, ζ cos² φ)
// and in the plane:  ax = −2Ω cos φ vz + Ω² x,   az = g sin φ + 2Ω cos φ vx + Ω² cos² φ ζ.
// Neither Coriolis nor F_N does work, so ½|v|² − g sin φ ζ − ½Ω²(x² + cos² φ ζ²) is conserved
// (the test checks it).
// It starts on the axis (z = z_axis, x = 0) with the observed speed there (§2.3) and is
// followed until it reaches a side wall or the chute's end.

#include <vector>

namespace chutelab::validate {

struct ParticlePath {
  std::vector<double> z, x, vz, vx;  // m, m, m/s, m/s, every step of `dz_out` along z
};

struct FrictionlessParticleOptions {
  double inclination_rad = 0.0, omega_rad_s = 0.0, gravity_m_s2 = 9.81;
  double z_axis_m = 0.0;   // where the axis crosses the base centreline
  double start_z_m = 0.0;  // where it starts (the axis, or the first measured column)
  double start_speed_m_s = 0.0;
  double half_width_m = 0.04, length_m = 1.0;
  double dz_out_m = 0.005;
};

// Classical RK4 in time, steps of 1e-4 s (the path converges to 1e-9 m: a test halves it).
ParticlePath frictionless_particle(const FrictionlessParticleOptions& options, double dt_s = 1e-4);

}  // namespace chutelab::validate
