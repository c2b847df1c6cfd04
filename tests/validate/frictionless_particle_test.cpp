// Eq. 2.5's frictionless particle (frictionless_particle.hpp) against what must hold for it.
#include "chutelab/validate/frictionless_particle.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace chutelab::validate {
namespace {

constexpr double kPi = 3.14159265358979323846;

FrictionlessParticleOptions rig(double rpm) {
  FrictionlessParticleOptions o;
  o.inclination_rad = 30.0 * kPi / 180.0;
  o.omega_rad_s = rpm * 2.0 * kPi / 60.0;
  o.z_axis_m = 0.035;
  o.start_z_m = 0.035;
  o.start_speed_m_s = 0.6;
  o.half_width_m = 0.04;
  o.length_m = 0.9;
  return o;
}

// Without rotation it slides straight down: v² = v0² + 2 g sin φ Δz.
TEST(FrictionlessParticle, WithoutRotationFallsDownTheIncline) {
  const auto o = rig(0.0);
  const ParticlePath p = frictionless_particle(o);
  ASSERT_GT(p.z.size(), 100u);
  for (std::size_t i = 0; i < p.z.size(); ++i) {
    const double v2 = 0.36 + 2.0 * 9.81 * 0.5 * (p.z[i] - o.start_z_m);
    EXPECT_NEAR(p.vz[i], std::sqrt(v2), 1e-9);
    EXPECT_EQ(p.x[i], 0.0);
  }
  EXPECT_NEAR(p.z.back(), 0.9, 0.006);  // followed to the end
}

// Coriolis and the base's reaction do no work in the rotating frame: the Jacobi integral
// ½|v|² − g sin φ ζ − ½Ω²(x² + cos² φ ζ²) stays constant; and it drifts to the right (−x).
TEST(FrictionlessParticle, ConservesTheJacobiIntegralAndDriftsRight) {
  const auto o = rig(16.0);
  const ParticlePath p = frictionless_particle(o);
  const double s = std::sin(o.inclination_rad), c = std::cos(o.inclination_rad);
  const double w = o.omega_rad_s;
  const auto jacobi = [&](std::size_t i) {
    const double zeta = p.z[i] - o.z_axis_m;
    return 0.5 * (p.vz[i] * p.vz[i] + p.vx[i] * p.vx[i]) - 9.81 * s * zeta -
           0.5 * w * w * (p.x[i] * p.x[i] + c * c * zeta * zeta);
  };
  ASSERT_GT(p.z.size(), 20u);
  for (std::size_t i = 0; i < p.z.size(); ++i) EXPECT_NEAR(jacobi(i), jacobi(0), 1e-9);
  EXPECT_LT(p.x.back(), -0.01);
  EXPECT_LT(p.vx.back(), 0.0);
}

}  // namespace
}  // namespace chutelab::validate
