// The chute's parts (chute.hpp): rough bases, the inflow, the outflow and the burden landing.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "chutelab/dem/case.hpp"
#include "chutelab/dem/chute.hpp"
#include "dem_test_util.hpp"

namespace chutelab::dem {
namespace {

double min_pair_distance(const std::vector<ParticleInit>& beads) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < beads.size(); ++i) {
    for (std::size_t j = i + 1; j < beads.size(); ++j) {
      best = std::min(best, norm(beads[i].position - beads[j].position));
    }
  }
  return best;
}

TEST(RoughBase, RectangularRowsTouchTheBaseAndEachOtherAndStayInside) {
  ChuteOptions c;
  c.length_m = 0.09;
  c.width_m = 0.08;
  const double Db = 0.003;
  const auto beads = rough_wall_particles(c, 1, Db, 100);
  // Square close packing: floor(W/Db) = 26 across, floor(L/Db) = 30 along.
  ASSERT_EQ(beads.size(), 26u * 30u);
  EXPECT_NEAR(min_pair_distance(beads), Db, 1e-12);
  for (const ParticleInit& b : beads) {
    EXPECT_NEAR(b.position.y, 0.5 * Db, 1e-15);                  // resting on the base
    EXPECT_LE(std::abs(b.position.x) + 0.5 * Db, 0.04 + 1e-12);  // inside the side walls
    EXPECT_GE(b.position.z - 0.5 * Db, -1e-12);                  // behind the inlet wall
    EXPECT_LE(b.position.z + 0.5 * Db, c.length_m + 1e-12);
    EXPECT_EQ(b.species, 1);
  }
  EXPECT_EQ(beads.front().id, 100);
}

TEST(RoughBase, FollowsTheHalfCylinderForEachBeadSize) {
  for (const double Db : {0.0015, 0.003, 0.006}) {  // §5.3, Fig. 5.2
    ChuteOptions c;
    c.shape = ChuteShape::kSemiCylindrical;
    c.diameter_m = 0.14;
    c.length_m = 5 * Db;
    const double R = 0.07;
    const auto beads = rough_wall_particles(c, 0, Db, 0);
    ASSERT_EQ(beads.size() % 5, 0u);
    const std::size_t per_row = beads.size() / 5;
    // Neighbours on the arc are a chord of Db apart: the half circle holds n beads with
    // (n − 1)·Δθ ≤ π < n·Δθ, Δθ = 2·asin(Db / (2ρ)).
    const double rho = R - 0.5 * Db, step = 2.0 * std::asin(Db / (2.0 * rho));
    EXPECT_LE((per_row - 1) * step, std::numbers::pi + 1e-12) << Db;
    EXPECT_GT(per_row * step, std::numbers::pi) << Db;
    EXPECT_NEAR(min_pair_distance(beads), Db, 1e-12) << Db;
    for (const ParticleInit& b : beads) {
      // Against the wall: the centre Db/2 from it, in the lower half.
      EXPECT_NEAR(std::hypot(b.position.x, b.position.y - R), rho, 1e-12) << Db;
      EXPECT_LE(b.position.y, R + 1e-12) << Db;
    }
  }
}

TEST(RoughBase, SideWallAndDividerBeadsClearTheBase) {
  ChuteOptions c;
  c.length_m = 0.03;
  c.divider = true;
  c.rough_sides = true;
  c.rough_divider = true;
  const double Db = 0.003;
  const auto beads = rough_wall_particles(c, 0, Db, 0);
  EXPECT_GE(min_pair_distance(beads), Db * (1.0 - 1e-9));
  std::size_t on_divider = 0, on_sides = 0;
  for (const ParticleInit& b : beads) {
    if (b.position.y < Db) continue;  // the base's row
    if (std::abs(std::abs(b.position.x) - 0.5 * Db) < 1e-12) ++on_divider;
    if (std::abs(std::abs(b.position.x) - (0.04 - 0.5 * Db)) < 1e-12) ++on_sides;
    EXPECT_LE(b.position.y + 0.5 * Db, c.side_height_m + 1e-12);
  }
  // Above the base row, columns at 4.5, 7.5, …, 43.5 mm: 14 beads per face and row, 10 rows.
  EXPECT_EQ(on_divider, 2u * 14u * 10u);
  EXPECT_EQ(on_sides, 2u * 14u * 10u);
}

// A chute of 3 mm glass in a system, with the walls of add_chute_walls.
SystemConfig chute_config(const ChuteOptions& chute, int species = 1, double ratio = 1.0) {
  SystemConfig c = glass_config(species, ratio);
  c.frame.gravity_m_s2 = 9.81;
  c.frame.inclination_rad = 30.0 * std::numbers::pi / 180.0;
  for (auto& p : c.pair_pp) p = ContactParameters{1000.0, 0.96, 0.33, 0.10, 0.0};
  add_chute_walls(chute, c);
  c.pair_pw.assign(c.species.size() * c.wall_count(),
                   ContactParameters{1000.0, 0.96, 0.33, 0.22, 0.0});
  return c;
}

// Runs right after the inflow and records how far any fresh particle reaches into another.
class OverlapProbe : public Operation {
 public:
  explicit OverlapProbe(const Inflow& inflow) : inflow_(inflow) {}
  StepPoint point() const override { return StepPoint::kBeforeStep; }
  std::uint64_t next_step(std::uint64_t now) const override {
    return checked_ == inflow_.state().slabs ? inflow_.next_step(now) : now;
  }
  void apply(System& s) override {
    checked_ = inflow_.state().slabs;
    const ParticleData& p = s.particles();
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (p.id[i] < first_new_) continue;  // only pairs with a particle of this slab
      for (std::size_t j = 0; j < p.size(); ++j) {
        if (j == i || (p.id[j] >= first_new_ && p.id[j] < p.id[i])) continue;
        const double d = std::sqrt((p.x[i] - p.x[j]) * (p.x[i] - p.x[j]) +
                                   (p.y[i] - p.y[j]) * (p.y[i] - p.y[j]) +
                                   (p.z[i] - p.z[j]) * (p.z[i] - p.z[j]));
        const double reach = s.config().species[p.species[i]].radius() +
                             s.config().species[p.species[j]].radius() - d;
        worst = std::max(worst, reach / 0.003);
      }
    }
    first_new_ = inflow_.state().next_id;
  }
  double worst = 0.0;  // overlap / d

 private:
  const Inflow& inflow_;
  std::uint64_t checked_ = 0;
  std::int64_t first_new_ = 0;
};

TEST(Inflow, DeliversTheSetMassRateAndNeverOverlaps) {
  ChuteOptions chute;
  chute.length_m = 0.15;
  chute.width_m = 0.03;
  chute.side_height_m = 0.03;
  const SystemConfig config = chute_config(chute);
  InflowOptions o;
  o.mass_rate_kg_s = 0.3;
  o.sluice_height_m = 0.02;
  o.species = {0};
  o.fractions = {1.0};
  System s(config);
  auto inflow = std::make_shared<Inflow>(o, chute, config);
  auto probe = std::make_shared<OverlapProbe>(*inflow);
  auto outflow = std::make_shared<Outflow>(OutflowOptions{}, chute, config);
  s.add_operation(outflow);
  s.add_operation(inflow);
  s.add_operation(probe);
  const double T = inflow->slab().period_s;
  s.run(static_cast<std::uint64_t>(std::round(0.25 / config.dt_s)));  // about 60 slabs
  ASSERT_GT(inflow->state().slabs, 40u);
  EXPECT_EQ(inflow->state().skipped, 0u);
  EXPECT_LE(probe->worst, 0.01);
  // The rate between the first and the last slab: the mass fed over the time it took.
  const auto& h = inflow->history();
  const double rate = (h.back().second - h.front().second) / (h.back().first - h.front().first);
  EXPECT_NEAR(rate, o.mass_rate_kg_s, 0.02 * o.mass_rate_kg_s);
  // The speed the sluice gives carries that rate through its cross-section: a slab's mass over
  // the time it takes to move one cell on.
  const InflowSlab& slab = inflow->slab();
  const double slab_mass = static_cast<double>(slab.sites.size()) * config.species[0].mass();
  EXPECT_NEAR(slab_mass / (slab.spacing_m / slab.speed_m_s), o.mass_rate_kg_s, 1e-12);
  EXPECT_NEAR(T, slab.spacing_m / slab.speed_m_s, 1e-15);
  // Mass is conserved through the chute: what is in it plus what left is what was fed.
  double inside = 0.0;
  for (std::size_t i = 0; i < s.particles().size(); ++i) inside += config.species[0].mass();
  EXPECT_NEAR(inside + outflow->mass_kg(), inflow->state().mass_kg, 1e-12);
  EXPECT_GT(outflow->mass_kg(), 0.0);  // some of it has left at the end
  for (const ExitRecord& r : outflow->records()) EXPECT_FALSE(r.spilled) << r.id;
}

TEST(Inflow, BinaryMixtureByMassFractionIsDrawnFromTheSeed) {
  ChuteOptions chute;
  chute.length_m = 0.15;
  chute.width_m = 0.03;
  chute.side_height_m = 0.03;
  const SystemConfig config = chute_config(chute, 2, 1.0 / 3.0);  // glass and "plastic"
  InflowOptions o;
  o.mass_rate_kg_s = 0.3;
  o.sluice_height_m = 0.02;
  o.species = {0, 1};
  o.fractions = {0.5, 0.5};
  o.basis = FractionBasis::kMass;
  o.seed = 7;
  // The species of every particle fed: those in the chute and those that left it.
  const auto fed = [&](std::uint64_t seed) {
    InflowOptions with = o;
    with.seed = seed;
    System s(config);
    auto inflow = std::make_shared<Inflow>(with, chute, config);
    auto out = std::make_shared<Outflow>(OutflowOptions{}, chute, config);
    s.add_operation(out);
    s.add_operation(inflow);
    s.run(static_cast<std::uint64_t>(std::round(0.1 / config.dt_s)));
    std::vector<std::int32_t> species = s.particles().species;
    for (const ExitRecord& r : out->records()) species.push_back(r.species);
    return std::pair{inflow->state(), species};
  };
  const auto [state, species] = fed(7);
  const double m0 = config.species[0].mass(), m1 = config.species[1].mass();
  std::size_t n1 = 0, n = 0;
  for (auto sp : species) {
    n1 += sp == 1 ? 1 : 0;
    ++n;
  }
  ASSERT_GT(n, 1000u);
  ASSERT_EQ(n, state.inserted);
  // Equal masses: three times as many light particles; the count is binomial.
  const double p1 = (0.5 / m1) / (0.5 / m0 + 0.5 / m1);
  EXPECT_NEAR(static_cast<double>(n1) / n, p1, 4.0 * std::sqrt(p1 * (1 - p1) / n));
  const double mass = static_cast<double>(n - n1) * m0 + static_cast<double>(n1) * m1;
  EXPECT_NEAR(mass, state.mass_kg, 1e-12 * mass);
  EXPECT_EQ(fed(7).second, species);  // the same seed draws the same species
  EXPECT_NE(fed(8).second, species);
}

// The inertial-frame free fall, without eq. 6.1–6.7: the lab frame coincides with the chute
// frame at the exit; the particle moves with v + Ω×r and falls along −e_up; its distance from
// the axis is the length of its horizontal offset from the axis.
BurdenLanding inertial_landing(Vec3 r, Vec3 v, const FrameOptions& f, double H) {
  const Vec3 e = f.e_up();
  const Vec3 p0{r.x, r.y, r.z - f.z_axis_m};
  const Vec3 u = v + f.omega_rad_s * cross(e, p0);
  const double g = f.gravity_m_s2, h0 = H + dot(p0, e), ue = dot(u, e);
  const double t = (ue + std::sqrt(ue * ue + 2.0 * g * h0)) / g;
  const Vec3 p = p0 + t * u - (0.5 * g * t * t) * e;
  const Vec3 horizontal = p - dot(p, e) * e;
  return {t, norm(horizontal)};
}

TEST(BurdenLanding, EquationsSixOneToSevenAgreeWithTheInertialFreeFall) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    FrameOptions f;
    f.inclination_rad = (30.0 + 25.0 * u(rng)) * std::numbers::pi / 180.0;
    f.omega_rad_s = 32.0 * 2.0 * std::numbers::pi / 60.0 * u(rng);
    f.z_axis_m = 0.1 * (1.0 + u(rng));
    const Vec3 r{0.04 * u(rng), 0.02 * (1.0 + u(rng)), 0.9 + 0.01 * u(rng)};
    const Vec3 v{0.5 * u(rng), 0.3 * u(rng), 2.0 + u(rng)};
    const BurdenLanding a = burden_landing(r, v, f, 1.6), b = inertial_landing(r, v, f, 1.6);
    EXPECT_NEAR(a.fall_time_s, b.fall_time_s, 1e-12);
    EXPECT_NEAR(a.radius_m, b.radius_m, 1e-9) << k;
  }
}

TEST(BurdenLanding, MatchesAFreeFlightIntegratedInTheRotatingFrame) {
  // The engine's own integrator (Coriolis as rotations, centrifugal as a kick) flies a particle
  // without walls from its exit state; where it crosses the burden plane, its distance from the
  // axis is the same in both frames.
  SystemConfig c = glass_config();
  c.frame.gravity_m_s2 = 9.81;
  c.frame.inclination_rad = 30.0 * std::numbers::pi / 180.0;
  c.frame.omega_rad_s = 32.0 * 2.0 * std::numbers::pi / 60.0;
  c.frame.z_axis_m = 0.165;
  System s(c);
  const Vec3 r{0.01, 0.02, 0.9}, v{-0.2, 0.1, 2.5};
  s.add_particles({particle(1, r, v)});
  const double H = 1.6;
  const Vec3 e = c.frame.e_up();
  const auto height = [&] {
    const Vec3 p = position(s, 1);
    return H + dot(Vec3{p.x, p.y, p.z - c.frame.z_axis_m}, e);
  };
  double before = height();
  Vec3 p_before = position(s, 1);
  while (true) {
    s.run(1);
    const double now = height();
    if (now <= 0.0) {  // interpolate the crossing within the step
      const double w = before / (before - now);
      const Vec3 p = p_before + w * (position(s, 1) - p_before);
      const Vec3 rel{p.x, p.y, p.z - c.frame.z_axis_m};
      const double radius = norm(rel - dot(rel, e) * e);
      const BurdenLanding land = burden_landing(r, v, c.frame, H);
      EXPECT_NEAR(s.time() - (1.0 - w) * c.dt_s, land.fall_time_s, 1e-6);
      EXPECT_NEAR(radius, land.radius_m, 1e-6);  // 0.3 mm of a 2.5 m flight: O(dt²) drift
      break;
    }
    before = now;
    p_before = position(s, 1);
  }
}

TEST(Outflow, RemovesWhatPassedTheEndOrFellOutAndRecordsItsState) {
  ChuteOptions chute;
  chute.length_m = 0.1;
  chute.width_m = 0.03;
  SystemConfig config = chute_config(chute);
  System s(config);
  s.add_particles({particle(1, {0.0, 0.01, 0.0995}, {0, 0, 1.0}),    // leaves past the end
                   particle(2, {0.0, 0.01, 0.05}, {0, 0, 0.1}),      // stays
                   particle(3, {0.0, -0.06, 0.05}, {0, -1.0, 0})});  // below the base: spilled
  OutflowOptions o;
  o.interval_s = 10 * config.dt_s;
  auto outflow = std::make_shared<Outflow>(o, chute, config);
  s.add_operation(outflow);
  s.run(400);  // 1 ms: particle 1 moves 1 mm, past z = 0.1
  ASSERT_EQ(outflow->records().size(), 2u);
  EXPECT_EQ(s.particles().size(), 1u);
  EXPECT_GE(s.index_of(2), 0);
  for (const ExitRecord& r : outflow->records()) {
    if (r.id == 1) {
      EXPECT_FALSE(r.spilled);
      EXPECT_GT(r.position.z, chute.length_m);
      // Removed within one interval of crossing the end at 1 m/s.
      EXPECT_LT(r.position.z, chute.length_m + 1.0 * 10 * config.dt_s * 1.1);
      EXPECT_NEAR(r.velocity.z, 1.0, 0.01);
    } else {
      EXPECT_EQ(r.id, 3);
      EXPECT_TRUE(r.spilled);
    }
  }
  EXPECT_NEAR(outflow->mass_kg(), 2 * config.species[0].mass(), 1e-18);
}

}  // namespace
}  // namespace chutelab::dem
