// Single particles on planes and in the rotating frame, against closed-form motion.
#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <numbers>
#include <random>

#include "dem_test_util.hpp"

namespace chutelab::dem {
namespace {

constexpr double kG = 9.81;
constexpr double kAccelerationTol = 0.005;  // issue acceptance: 0.5 %

// A sphere on a plane base inclined at φ (chute frame: gravity along +z and −y), resting at
// its equilibrium overlap; returns the mean streamwise acceleration from t1 to t2.
double incline_acceleration(double phi_deg, double mu, bool start_rolling, double t1, double t2) {
  SystemConfig c = glass_config();
  c.frame.inclination_rad = phi_deg * std::numbers::pi / 180.0;
  c.frame.gravity_m_s2 = kG;
  ContactParameters wall;
  wall.mu = mu;
  add_plane(c, PlaneWall{"base", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}}, wall);
  System s(c);
  const double m = c.species[0].mass(), r = c.species[0].radius();
  const double overlap = m * kG * std::cos(c.frame.inclination_rad) / wall.kn;
  (void)start_rolling;
  s.add_particles({particle(1, {0, r - overlap, 0})});
  const auto steps = [&](double t) { return static_cast<std::uint64_t>(std::llround(t / c.dt_s)); };
  s.run(steps(t1));
  const double v1 = velocity(s, 1).z;
  s.run(steps(t2) - steps(t1));
  const double v2 = velocity(s, 1).z;
  return (v2 - v1) / (t2 - t1);
}

TEST(Incline, SlidingSphereAcceleratesAtGSinMinusMuCos) {
  // tan 30° = 0.577 > 3.5·μ = 0.35: the contact slips throughout, and the friction force is
  // μN whatever the sphere's spin, so its centre moves like a sliding block.
  const double phi = std::numbers::pi / 6.0, mu = 0.1;
  const double expected = kG * (std::sin(phi) - mu * std::cos(phi));
  EXPECT_NEAR(incline_acceleration(30.0, mu, false, 0.02, 0.2), expected,
              kAccelerationTol * expected);
}

TEST(Incline, SphereRollsWithoutSlippingAtFiveSeventhsGSin) {
  // tan 30° = 0.577 ≤ 3.5·μ = 1.75: static friction makes it roll, a = (5/7)·g·sin φ.
  const double phi = std::numbers::pi / 6.0;
  const double expected = 5.0 / 7.0 * kG * std::sin(phi);
  EXPECT_NEAR(incline_acceleration(30.0, 0.5, true, 0.02, 0.2), expected,
              kAccelerationTol * expected);
}

TEST(Incline, JustBeyondTheRollingLimitItSlips) {
  // tan φ = 3.5·μ is the limit; at φ = 30° take μ a little below 0.577/3.5 = 0.165.
  const double phi = std::numbers::pi / 6.0, mu = 0.15;
  const double slipping = kG * (std::sin(phi) - mu * std::cos(phi));
  EXPECT_NEAR(incline_acceleration(30.0, mu, false, 0.02, 0.2), slipping,
              kAccelerationTol * slipping);
}

TEST(RollingFriction, DeceleratesARollingSphereAtFiveSeventhsMuRG) {
  SystemConfig c = glass_config();
  c.frame.gravity_m_s2 = kG;  // φ = 0: gravity along −y onto the base
  ContactParameters wall;
  wall.mu = 0.5;
  wall.mu_r = 0.05;
  add_plane(c, PlaneWall{"base", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}}, wall);
  System s(c);
  const double m = c.species[0].mass(), r = c.species[0].radius();
  const double v0 = 0.5;
  // Rolling along +z: ω = v/R about +x (y × z = x; a point at the bottom, −R·e_y, moves at
  // ω × (−R e_y) = −v e_z relative to the centre).
  s.add_particles({particle(1, {0, r - m * kG / wall.kn, 0}, {0, 0, v0}, {v0 / r, 0, 0})});
  s.run(4000);  // 10 ms for the contact to settle
  const double t1 = s.time(), v1 = velocity(s, 1).z;
  s.run(40000);
  const double a = (velocity(s, 1).z - v1) / (s.time() - t1);
  const double expected = -5.0 / 7.0 * wall.mu_r * kG;
  EXPECT_NEAR(a, expected, 0.02 * std::abs(expected));  // issue acceptance: 2 %
}

// The rotating frame. The chute at φ = 30° turns at 16 rpm; its axis crosses the base
// centreline at z = 0.
FrameOptions rotating(double phi_deg, double rpm, double g) {
  FrameOptions f;
  f.inclination_rad = phi_deg * std::numbers::pi / 180.0;
  f.omega_rad_s = rpm * 2.0 * std::numbers::pi / 60.0;
  f.gravity_m_s2 = g;
  return f;
}

Vec3 rotate_about(Vec3 v, Vec3 k, double angle) {
  return std::cos(angle) * v + std::sin(angle) * cross(k, v) +
         ((1 - std::cos(angle)) * dot(k, v)) * k;
}

TEST(RotatingFrame, ForceFreeParticleFollowsTheImageOfTheInertialLine) {
  SystemConfig c = glass_config();
  c.frame = rotating(30, 16, 0.0);
  System s(c);
  const Vec3 r0{0.01, 0.02, 0.05}, v0{0.2, 0.05, 1.0};
  s.add_particles({particle(1, r0, v0)});
  const Vec3 e = c.frame.e_up();
  const Vec3 omega = c.frame.omega_rad_s * e;
  // Inertial velocity of the particle, which then moves on a straight line.
  const Vec3 inertial_v = v0 + cross(omega, r0);
  for (int k = 0; k < 4; ++k) {
    s.run(50000);  // 0.125 s each
    const double t = s.time();
    const Vec3 inertial = r0 + t * inertial_v;
    const Vec3 expected = rotate_about(inertial, e, -c.frame.omega_rad_s * t);  // axis through 0
    const Vec3 got = position(s, 1);
    EXPECT_LT(norm(got - expected), 1e-7 * norm(inertial - r0)) << "t = " << t;
  }
}

TEST(RotatingFrame, ForPositiveOmegaADownstreamParticleDriftsToTheRightWall) {
  SystemConfig c = glass_config();
  c.frame = rotating(30, 16, 0.0);
  System s(c);
  s.add_particles({particle(1, {0, 0.0015, 0}, {0, 0, 1.0})});
  s.run(40000);
  EXPECT_LT(position(s, 1).x, -1e-3);  // −x is the right wall looking downstream
}

TEST(RotatingFrame, SpinningSphereKeepsItsInertialAngularMomentum) {
  SystemConfig c = glass_config();
  c.frame = rotating(40, 24, 0.0);
  System s(c);
  const Vec3 w0{30.0, -12.0, 55.0};
  s.add_particles({particle(1, {0, 0.1, 0}, {}, w0)});
  const Vec3 e = c.frame.e_up();
  const Vec3 omega = c.frame.omega_rad_s * e;
  s.run(100000);
  // I(ω + Ω) is fixed in the inertial frame, so seen from the chute it turns by −Ω·t.
  const Vec3 expected = rotate_about(w0 + omega, e, -c.frame.omega_rad_s * s.time());
  const Vec3 got = spin(s, 1) + omega;
  EXPECT_LT(norm(got - expected), 1e-6 * norm(expected));
}

TEST(RotatingFrame, FrictionlessParticleOnTheRotatingInclineFollowsEquation25) {
  // eq. 2.5: dv/dt = g − 2Ω×v − Ω×(Ω×r) + F_N/m with the particle held on the plane y = R.
  // Solved here independently: in-plane components, RK4 with a small step.
  const FrameOptions f = rotating(30, 16, kG);
  SystemConfig c = glass_config();
  c.frame = f;
  ContactParameters wall;
  wall.mu = 0.0;
  add_plane(c, PlaneWall{"base", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}}, wall);
  System s(c);
  const double m = c.species[0].mass(), r = c.species[0].radius();
  const double v0 = 0.4;  // starting on the axis, downstream
  s.add_particles(
      {particle(1, {0, r - m * kG * std::cos(f.inclination_rad) / wall.kn, 0}, {0, 0, v0})});

  const double W = f.omega_rad_s, sp = std::sin(f.inclination_rad),
               cp = std::cos(f.inclination_rad);
  // State (x, z, vx, vz) on y = R. With Ω = W(0, cos φ, −sin φ) and vy = 0:
  //   −2Ω×v = 2W(−cos φ·vz, sin φ·vx, cos φ·vx);  −Ω×(Ω×r) = W²(r − (r·e)e).
  const auto deriv = [&](const std::array<double, 4>& q) {
    const double x = q[0], z = q[1], vx = q[2], vz = q[3];
    const double re = r * cp - z * sp;  // r·e with r = (x, R, z)
    const double ax = -2 * W * cp * vz + W * W * x;
    const double az = kG * sp + 2 * W * cp * vx + W * W * (z + re * sp);
    return std::array<double, 4>{vx, vz, ax, az};
  };
  std::array<double, 4> q{0, 0, 0, v0};
  const double h = 1e-5;
  for (int step = 0; step < 50000; ++step) {  // 0.5 s
    const auto k1 = deriv(q);
    std::array<double, 4> t{};
    for (int i = 0; i < 4; ++i) t[i] = q[i] + 0.5 * h * k1[i];
    const auto k2 = deriv(t);
    for (int i = 0; i < 4; ++i) t[i] = q[i] + 0.5 * h * k2[i];
    const auto k3 = deriv(t);
    for (int i = 0; i < 4; ++i) t[i] = q[i] + h * k3[i];
    const auto k4 = deriv(t);
    for (int i = 0; i < 4; ++i) q[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  }
  s.run(200000);  // 0.5 s at 2.5 µs
  const Vec3 got = position(s, 1);
  const double travelled = std::hypot(q[0], q[1]);
  EXPECT_LT(std::hypot(got.x - q[0], got.z - q[1]), 1e-4 * travelled)  // issue acceptance
      << "DEM (" << got.x << ", " << got.z << ") vs eq. 2.5 (" << q[0] << ", " << q[1] << ")";
  EXPECT_LT(q[0], -0.01);  // it did drift to the right wall
}

TEST(Box, ElasticFrictionlessGasConservesEnergy) {
  SystemConfig c = glass_config();
  ContactParameters elastic{1000.0, 1.0, 1.0, 0.0, 0.0};
  c.pair_pp[0] = elastic;
  const double L = 0.03;
  add_plane(c, PlaneWall{"bottom", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}}, elastic);
  add_plane(c, PlaneWall{"top", {0, L, 0}, {0, -1, 0}, {0, 0, 1}}, elastic);
  add_plane(c, PlaneWall{"left", {0, 0, 0}, {1, 0, 0}, {0, 0, 1}}, elastic);
  add_plane(c, PlaneWall{"right", {L, 0, 0}, {-1, 0, 0}, {0, 0, 1}}, elastic);
  add_plane(c, PlaneWall{"front", {0, 0, 0}, {0, 0, 1}, {1, 0, 0}}, elastic);
  add_plane(c, PlaneWall{"back", {0, 0, L}, {0, 0, -1}, {1, 0, 0}}, elastic);
  System s(c);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<ParticleInit> init;
  int id = 0;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      for (int k = 0; k < 5; ++k) {
        init.push_back(particle(id++, {0.003 + 0.006 * i, 0.003 + 0.006 * j, 0.003 + 0.006 * k},
                                {u(rng), u(rng), u(rng)}));
      }
    }
  }
  s.add_particles(init);
  s.run(1);
  const double e0 = s.kinetic_energy() + s.elastic_energy();
  double worst = 0.0;
  for (int block = 0; block < 100; ++block) {
    s.run(1000);  // 1e5 steps in all
    worst = std::max(worst, std::abs(s.kinetic_energy() + s.elastic_energy() - e0) / e0);
  }
  EXPECT_LT(worst, 1e-4);  // issue acceptance
  EXPECT_GT(s.counters().rebuilds, 1u);
}

// A bed on the frictional base of a chute at 30° turning at 16 rpm, periodic across x in
// [−half_width, half_width) and along z in [0, length): the determinism tests' setting.
SystemConfig rotating_periodic_bed(double half_width, double length) {
  SystemConfig c = glass_config();
  c.frame = rotating(30, 16, kG);
  ContactParameters wall;
  wall.mu = 0.22;
  add_plane(c, PlaneWall{"base", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}}, wall);
  c.periodic[0] = {true, -half_width, half_width};
  c.periodic[2] = {true, 0.0, length};
  return c;
}

// Forces are summed by fixed chunks of particles, whatever the threads and however the work
// is shared between them: one and two threads give the same bits.
TEST(Determinism, SameResultWithOneAndTwoThreads) {
  const SystemConfig c = rotating_periodic_bed(0.033, 0.2);
  // 8200 beads (four force chunks) on a lattice slightly tighter than a diameter: every bead
  // starts pressed against its neighbours, and the bed expands and falls.
  std::vector<ParticleInit> init;
  for (int id = 0; id < 8200; ++id) {
    const int i = id % 22, k = (id / 22) % 66, j = id / (22 * 66);
    init.push_back(
        particle(id, {-0.0315 + 0.00299 * i, 0.0016 + 0.00299 * j, 0.0016 + 0.00299 * k}));
  }
  const auto final_state = [&](int threads) {
    omp_set_num_threads(threads);
    System s(c);
    s.add_particles(init);
    s.run(400);
    std::vector<double> out;
    const auto& p = s.particles();
    for (std::size_t n = 0; n < p.size(); ++n) {
      for (double v : {p.x[n], p.y[n], p.z[n], p.vx[n], p.wx[n], p.fx[n], p.tz[n]}) {
        out.push_back(v);
      }
    }
    EXPECT_GT(s.counters().contacts, 1000u);
    return out;
  };
  const int threads = omp_get_max_threads();
  const std::vector<double> one = final_state(1), two = final_state(2);
  omp_set_num_threads(threads);
  EXPECT_EQ(one, two);  // bit for bit
}

TEST(Determinism, SameResultForTheSameThreadCountAndAfterRestart) {
  const SystemConfig c = rotating_periodic_bed(0.012, 0.036);
  const auto fill = [&](System& s) {
    std::vector<ParticleInit> init;
    int id = 0;
    for (int i = 0; i < 7; ++i) {
      for (int j = 0; j < 4; ++j) {
        for (int k = 0; k < 11; ++k) {
          init.push_back(particle(id++, {-0.0105 + 0.0033 * i + 0.0002 * (k % 2),
                                         0.0016 + 0.0033 * j, 0.0016 + 0.0033 * k}));
        }
      }
    }
    s.add_particles(init);
  };
  const auto snapshot = [](const System& s) {
    std::vector<double> out;
    const auto& p = s.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      for (double v :
           {p.x[i], p.y[i], p.z[i], p.vx[i], p.vy[i], p.vz[i], p.wx[i], p.wy[i], p.wz[i]})
        out.push_back(v);
    }
    return out;
  };
  const int threads = omp_get_max_threads();
  for (int t : {1, 2}) {
    omp_set_num_threads(t);
    System one(c);
    fill(one);
    one.run(1000);
    one.prepare_checkpoint();
    // The checkpointed state, as a restart would read it back.
    const ParticleData saved = one.particles();
    const auto springs = one.pair_springs();
    one.run(1000);
    System two(c);
    fill(two);
    two.run(1000);
    two.prepare_checkpoint();
    two.run(1000);
    System restarted(c);
    restarted.restore(saved, 0.0, 1000, springs);
    restarted.run(1000);
    EXPECT_GT(one.counters().contacts, 0u);
    EXPECT_EQ(snapshot(one), snapshot(two)) << t << " threads";        // bit for bit
    EXPECT_EQ(snapshot(one), snapshot(restarted)) << t << " threads";  // 1000 + restart + 1000
  }
  omp_set_num_threads(threads);
}

}  // namespace
}  // namespace chutelab::dem
