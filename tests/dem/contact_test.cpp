// Collisions with analytic answers: restitution and contact time of the damped linear spring
// (eq. 3.8), energy and momentum in oblique impacts.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "chutelab/dem/contact.hpp"
#include "chutelab/dem/contact_batch.hpp"
#include "dem_test_util.hpp"

namespace chutelab::dem {
namespace {

constexpr double kRestitutionTol = 0.01;  // issue acceptance: en within 1 %
constexpr double kContactTimeTol = 0.02;  // and tc within 2 %

struct ImpactResult {
  double restitution;
  double contact_time;
};

// Two spheres approach head-on along z at relative speed v; no gravity, no friction needed.
ImpactResult particle_impact(double v, double density_ratio) {
  SystemConfig c = glass_config(2, density_ratio);
  c.dt_s = 1e-6;
  System s(c);
  const double gap = 0.0001;  // start just apart
  s.add_particles({particle(1, {0, 0, 0}, {0, 0, 0.5 * v}, {}, 0),
                   particle(2, {0, 0, 0.003 + gap}, {0, 0, -0.5 * v}, {}, 1)});
  int touching_steps = 0;
  bool touched = false;
  for (int step = 0; step < 200000; ++step) {
    s.run(1);
    const double d = position(s, 2).z - position(s, 1).z;
    if (d < 0.003) {
      ++touching_steps;
      touched = true;
    } else if (touched) {
      break;
    }
  }
  const double v_after = velocity(s, 2).z - velocity(s, 1).z;
  return {v_after / v, touching_steps * c.dt_s};
}

TEST(NormalImpact, ParticleParticleRestitutionAndContactTime) {
  for (double ratio : {1.0, 3.0}) {
    const Species a{"a", 0.003, 2550.0}, b{"b", 0.003, 2550.0 * ratio};
    const double m = a.mass() * b.mass() / (a.mass() + b.mass());
    const double tc = pair_coefficients(ContactParameters{}, m).contact_time;
    // eq. 3.8 by hand: √(m/kn)·√(π² + ln² en)
    EXPECT_NEAR(tc, std::sqrt(m / 1000.0) * std::sqrt(M_PI * M_PI + std::pow(std::log(0.96), 2)),
                1e-15);
    for (double v : {0.1, 1.0, 5.0}) {
      const ImpactResult r = particle_impact(v, ratio);
      EXPECT_NEAR(r.restitution, 0.96, kRestitutionTol * 0.96) << "v " << v << " ratio " << ratio;
      EXPECT_NEAR(r.contact_time, tc, kContactTimeTol * tc) << "v " << v << " ratio " << ratio;
    }
  }
}

TEST(NormalImpact, ParticleWallRestitutionAndContactTime) {
  for (double density : {2550.0, 3.0 * 2550.0}) {
    SystemConfig c = glass_config();
    c.species[0].density_kg_m3 = density;
    c.dt_s = 1e-6;
    ContactParameters wall;
    wall.en = 0.7;
    add_plane(c, PlaneWall{"base", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}}, wall);
    const double tc = pair_coefficients(wall, c.species[0].mass()).contact_time;
    for (double v : {0.1, 1.0, 5.0}) {
      System s(c);
      s.add_particles({particle(1, {0, 0.0015 + 0.0001, 0}, {0, -v, 0})});
      int touching = 0;
      bool touched = false;
      for (int step = 0; step < 200000; ++step) {
        s.run(1);
        if (position(s, 1).y < 0.0015) {
          ++touching;
          touched = true;
        } else if (touched) {
          break;
        }
      }
      EXPECT_NEAR(velocity(s, 1).y / v, 0.7, kRestitutionTol * 0.7) << v;
      EXPECT_NEAR(touching * c.dt_s, tc, kContactTimeTol * tc) << v;
    }
  }
}

TEST(ObliqueImpact, NeverGainsKineticEnergy) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    SystemConfig c = glass_config();
    c.pair_pp[0].mu = 0.5 * (u(rng) + 1.0);
    c.pair_pp[0].et = 0.1 + 0.45 * (u(rng) + 1.0);
    c.pair_pp[0].mu_r = trial % 2 ? 0.05 : 0.0;
    System s(c);
    const double b = 0.0028 * std::abs(u(rng));  // impact parameter
    const Vec3 v{u(rng), u(rng), 2.0 + u(rng)};
    s.add_particles({particle(1, {0, 0, 0}, {}, {300 * u(rng), 300 * u(rng), 300 * u(rng)}),
                     particle(2, {b, 0, -0.0035}, v, {300 * u(rng), 0, 0})});
    const double before = s.kinetic_energy();
    s.run(3000);
    EXPECT_EQ(s.counters().contacts, 0u) << trial;  // the impact is over
    EXPECT_LE(s.kinetic_energy(), before * (1.0 + 1e-12)) << trial;
  }
}

TEST(ObliqueImpact, ConservesLinearMomentumExactly) {
  SystemConfig c = glass_config(2, 3.0);
  c.pair_pp.assign(4, ContactParameters{1000.0, 0.8, 0.4, 0.3, 0.02});
  System s(c);
  s.add_particles({particle(1, {0, 0, 0}, {0.1, -0.2, 0.3}, {50, -20, 10}, 0),
                   particle(2, {0.001, 0.0005, -0.0032}, {-0.3, 0.4, 2.5}, {0, 80, 0}, 1)});
  const double m1 = c.species[0].mass(), m2 = c.species[1].mass();
  const auto momentum = [&] { return m1 * velocity(s, 1) + m2 * velocity(s, 2); };
  const Vec3 before = momentum();
  s.run(2000);
  const Vec3 after = momentum();
  EXPECT_GT(s.counters().steps, 0u);
  const double scale = norm(before);
  EXPECT_NEAR(after.x, before.x, 1e-12 * scale);
  EXPECT_NEAR(after.y, before.y, 1e-12 * scale);
  EXPECT_NEAR(after.z, before.z, 1e-12 * scale);
  EXPECT_GT(norm(velocity(s, 1) - Vec3{0.1, -0.2, 0.3}), 0.1);  // they did collide
}

TEST(PairCoefficients, FollowEquations38And39) {
  const ContactParameters p{1000.0, 0.96, 0.33, 0.1, 0.0};
  const double m = 1.8e-5;
  const PairCoefficients c = pair_coefficients(p, m);
  const double le = std::log(0.96), lt = std::log(0.33);
  EXPECT_NEAR(c.kt, 2.0 / 7.0 * 1000.0 * (M_PI * M_PI + lt * lt) / (M_PI * M_PI + le * le), 1e-12);
  // Same period in both directions: √(m/kn)·√(π²+ln²en) = √(2/7·m/kt)·√(π²+ln²et).
  EXPECT_NEAR(std::sqrt(2.0 / 7.0 * m / c.kt) * std::sqrt(M_PI * M_PI + lt * lt), c.contact_time,
              1e-15);
  // The damped oscillator with these η loses exactly en per bounce: exp(−η tc / 2m) = en.
  EXPECT_NEAR(std::exp(-c.eta_n * c.contact_time / (2 * m)), 0.96, 1e-12);
}

}  // namespace
}  // namespace chutelab::dem

namespace chutelab::dem {
namespace {

// A kernel's result against the scalar law's, to 1e-12 of the vector's scale.
bool close_to(double x, double y, double z, Vec3 expected, double scale) {
  const auto close = [&](double a, double b) { return std::abs(a - b) <= 1e-12 * scale; };
  return close(x, expected.x) && close(y, expected.y) && close(z, expected.z);
}

// Whether the tangential force of a contact with normal n is at the Coulomb limit μ|Fn|.
bool at_coulomb_limit(Vec3 force, Vec3 n, double mu) {
  const Vec3 ft = force - dot(force, n) * n;
  return norm(ft) >= mu * std::abs(dot(force, n)) * (1.0 - 1e-12);
}

// The vectorised batch kernel against the scalar contact law it mirrors, over random contacts
// (of two species and three pair types, or of one): sticking and sliding, fresh and loaded
// springs, with rolling friction, and candidates that turn out to be apart.
void expect_batch_matches_scalar_law(int S) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double radius[2] = {0.0015, 0.002};
  PairCoefficients same, mixed;
  ContactParameters p;
  p.kn = 1000;
  p.en = 0.9;
  p.et = 0.5;
  p.mu = 0.3;
  p.mu_r = 0.0;
  same = pair_coefficients(p, 1e-5);
  p.kn = 3000;
  p.mu = 0.05;
  p.mu_r = 0.01;
  mixed = pair_coefficients(p, 3e-5);
  // [a·S + b]; one species gets the mixed type, with rolling friction.
  const std::vector<PairCoefficients> types =
      S == 2 ? std::vector<PairCoefficients>{same, mixed, mixed, same}
             : std::vector<PairCoefficients>{mixed};
  CoefficientColumns columns;
  for (const auto& c : types) columns.push_back(c);
  const CoefficientTable table = columns.table(S, radius);
  const int n = ContactBatch::kCapacity;
  std::vector<std::int32_t> species(2 * n);
  std::vector<double> vx(2 * n), vy(2 * n), vz(2 * n), wx(2 * n), wy(2 * n), wz(2 * n);
  for (int k = 0; k < 2 * n; ++k) {
    species[k] = S == 1 ? 0 : k % 2 == 0 ? (k / 2) % 2 : (k / 2) % 3 == 0;
    vx[k] = 0.02 * u(rng);
    vy[k] = 0.02 * u(rng);
    vz[k] = 0.02 * u(rng);
    wx[k] = 10 * u(rng);
    wy[k] = 10 * u(rng);
    wz[k] = 10 * u(rng);
  }
  const ParticleMotion motion{species.data(), vx.data(), vy.data(), vz.data(),
                              wx.data(),      wy.data(), wz.data()};
  const double dt = 2.5e-6;
  auto batch = std::make_unique<ContactBatch>();
  batch->size = n;
  std::vector<Vec3> springs(n);
  int expected_touching = 0;
  for (int q = 0; q < n; ++q) {
    batch->i[q] = static_cast<std::uint32_t>(2 * q);
    batch->j[q] = static_cast<std::uint32_t>(2 * q + 1);
    batch->k[q] = static_cast<std::uint32_t>(q);
    const double rsum = radius[species[2 * q]] + radius[species[2 * q + 1]];
    Vec3 dir{u(rng), u(rng), u(rng)};
    dir = (1.0 / norm(dir)) * dir;
    // Every seventh candidate is up to 5 % apart, the rest overlap by up to 1 %.
    const bool apart = q % 7 == 3;
    const double dist =
        rsum * (apart ? 1.0 + 0.05 * (0.5 + 0.5 * u(rng)) : 1.0 - 0.01 * (0.5 + 0.5 * u(rng)));
    expected_touching += apart ? 0 : 1;
    batch->dx[q] = dist * dir.x;
    batch->dy[q] = dist * dir.y;
    batch->dz[q] = dist * dir.z;
    batch->d2[q] =
        batch->dx[q] * batch->dx[q] + batch->dy[q] * batch->dy[q] + batch->dz[q] * batch->dz[q];
    // A quarter fresh contacts, the rest with springs of up to 1e-5 m (some beyond Coulomb).
    springs[q] = q % 4 == 0 ? Vec3{} : Vec3{1e-5 * u(rng), 1e-5 * u(rng), 1e-5 * u(rng)};
    batch->sx[q] = springs[q].x;
    batch->sy[q] = springs[q].y;
    batch->sz[q] = springs[q].z;
  }
  EXPECT_EQ(evaluate_contact_batch(*batch, motion, table, dt), expected_touching);
  int sliding = 0;
  for (int q = 0; q < n; ++q) {
    const std::uint32_t i = batch->i[q], j = batch->j[q];
    const int si = species[i], sj = species[j];
    const double ri = radius[si], rj = radius[sj];
    const double dist = std::sqrt(batch->d2[q]);
    if (dist >= ri + rj) {  // apart: no force, and the spring is gone
      for (const double v : {batch->fx[q], batch->fy[q], batch->fz[q], batch->tax[q], batch->tay[q],
                             batch->taz[q], batch->tbx[q], batch->tby[q], batch->tbz[q],
                             batch->sx[q], batch->sy[q], batch->sz[q]}) {
        EXPECT_EQ(v, 0.0) << q;
      }
      continue;
    }
    ContactGeometry g;
    g.n = (1.0 / dist) * Vec3{batch->dx[q], batch->dy[q], batch->dz[q]};
    g.overlap = ri + rj - dist;
    const Vec3 wi{wx[i], wy[i], wz[i]}, wj{wx[j], wy[j], wz[j]};
    g.v_rel = Vec3{vx[i], vy[i], vz[i]} - Vec3{vx[j], vy[j], vz[j]} + cross(ri * wi + rj * wj, g.n);
    g.w_rel = wi - wj;
    const PairCoefficients& c = types[static_cast<std::size_t>(si * S + sj)];
    g.rolling_radius = c.mu_r > 0.0 ? ri * rj / (ri + rj) : 0.0;
    Vec3 spring = springs[q];
    const ContactForce f = LinearSpringDashpot::evaluate(c, g, ri, rj, dt, spring);
    const double fs = norm(f.force), ts = norm(f.torque_a) + norm(f.torque_b) + 1e-30,
                 ss = norm(spring) + 1e-30;
    EXPECT_TRUE(close_to(batch->fx[q], batch->fy[q], batch->fz[q], f.force, fs)) << q;
    EXPECT_TRUE(close_to(batch->tax[q], batch->tay[q], batch->taz[q], f.torque_a, ts) &&
                close_to(batch->tbx[q], batch->tby[q], batch->tbz[q], f.torque_b, ts))
        << q;
    EXPECT_TRUE(close_to(batch->sx[q], batch->sy[q], batch->sz[q], spring, ss)) << q;
    sliding += at_coulomb_limit(f.force, g.n, c.mu);
  }
  EXPECT_GT(sliding, n / 8);  // both regimes are covered
  EXPECT_LT(sliding, n - n / 8);
}

// The wall batch against the scalar law with a wall of infinite mass (Rb → ∞ for rolling).
TEST(WallBatch, MatchesTheScalarContactLaw) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ContactParameters p;
  p.kn = 2000;
  p.en = 0.8;
  p.et = 0.6;
  p.mu = 0.2;
  p.mu_r = 0.02;
  const double radius[2] = {0.0015, 0.001};
  const PairCoefficients by_species[2] = {pair_coefficients(p, 3.6e-5),
                                          pair_coefficients(p, 1.1e-5)};
  CoefficientColumns columns;
  for (const auto& c : by_species) columns.push_back(c);
  const CoefficientTable table = columns.table(2, radius);
  const int n = WallBatch::kCapacity;
  std::vector<std::int32_t> species(n);
  std::vector<double> vx(n), vy(n), vz(n), wx(n), wy(n), wz(n);
  auto batch = std::make_unique<WallBatch>();
  batch->size = n;
  std::vector<Vec3> springs(n);
  for (int q = 0; q < n; ++q) {
    species[q] = q % 3 == 0;
    vx[q] = 0.05 * u(rng);
    vy[q] = 0.05 * u(rng);
    vz[q] = 0.05 * u(rng);
    wx[q] = 20 * u(rng);
    wy[q] = 20 * u(rng);
    wz[q] = 20 * u(rng);
    Vec3 nrm{u(rng), u(rng), u(rng)};
    nrm = (1.0 / norm(nrm)) * nrm;
    batch->i[q] = static_cast<std::uint32_t>(q);
    batch->nx[q] = nrm.x;
    batch->ny[q] = nrm.y;
    batch->nz[q] = nrm.z;
    batch->overlap[q] = 1e-5 * (0.5 + 0.5 * u(rng));
    springs[q] = q % 4 == 0 ? Vec3{} : Vec3{2e-6 * u(rng), 2e-6 * u(rng), 2e-6 * u(rng)};
    batch->sx[q] = springs[q].x;
    batch->sy[q] = springs[q].y;
    batch->sz[q] = springs[q].z;
  }
  const ParticleMotion motion{species.data(), vx.data(), vy.data(), vz.data(),
                              wx.data(),      wy.data(), wz.data()};
  const double dt = 2.5e-6;
  evaluate_wall_batch(*batch, motion, table, dt);
  int sliding = 0;
  for (int q = 0; q < n; ++q) {
    const double r = radius[species[q]];
    ContactGeometry g;
    g.n = Vec3{batch->nx[q], batch->ny[q], batch->nz[q]};
    g.overlap = batch->overlap[q];
    const Vec3 w{wx[q], wy[q], wz[q]};
    g.v_rel = Vec3{vx[q], vy[q], vz[q]} + cross(r * w, g.n);
    g.w_rel = w;
    g.rolling_radius = r;
    Vec3 spring = springs[q];
    const ContactForce f =
        LinearSpringDashpot::evaluate(by_species[species[q]], g, r, r, dt, spring);
    const double fs = norm(f.force), ts = norm(f.torque_a) + 1e-30, ss = norm(spring) + 1e-30;
    EXPECT_TRUE(close_to(batch->fx[q], batch->fy[q], batch->fz[q], f.force, fs)) << q;
    EXPECT_TRUE(close_to(batch->tx[q], batch->ty[q], batch->tz[q], f.torque_a, ts)) << q;
    EXPECT_TRUE(close_to(batch->sx[q], batch->sy[q], batch->sz[q], spring, ss)) << q;
    sliding += at_coulomb_limit(f.force, g.n, p.mu);
  }
  EXPECT_GT(sliding, n / 8);  // both regimes are covered
  EXPECT_LT(sliding, n - n / 8);
}

TEST(ContactBatch, MatchesTheScalarContactLaw) {
  expect_batch_matches_scalar_law(2);
}
// One species takes the kernel's path without gathers of coefficients.
TEST(ContactBatch, MatchesTheScalarContactLawForOneSpecies) {
  expect_batch_matches_scalar_law(1);
}

}  // namespace
}  // namespace chutelab::dem
