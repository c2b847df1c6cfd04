// Walls, fixed particles, periodic boundaries, adding and removing particles, case input.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "../core/test_dir.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/dem/case.hpp"
#include "chutelab/dem/contact.hpp"
#include "dem_test_util.hpp"

namespace chutelab::dem {
namespace {

TEST(HalfCylinder, FrictionlessElasticParticleSwingsBackToItsStartingHeight) {
  // A pendulum without string: released at rest on the inside of the semi-circular chute, an
  // elastic frictionless sphere must come back to the height it started from (energy).
  SystemConfig c = glass_config();
  c.frame.gravity_m_s2 = 9.81;  // φ = 0: gravity along −y
  const ContactParameters elastic{1000.0, 1.0, 1.0, 0.0, 0.0};
  c.cylinders.push_back({"chute", 0.04, -1.0, 1.0});
  c.pair_pw = {elastic};
  System s(c);
  const double R = 0.04, r = 0.0015, angle = 0.5;  // 0.5 rad from the lowest line
  const double start_y = R - (R - r) * std::cos(angle);
  s.add_particles({particle(1, {(R - r) * std::sin(angle), start_y, 0})});
  double lowest = 1.0, highest_later = 0.0, min_x = 1.0;
  for (int k = 0; k < 2000; ++k) {
    s.run(100);
    const Vec3 p = position(s, 1);
    lowest = std::min(lowest, p.y);
    min_x = std::min(min_x, p.x);
    if (k > 400) highest_later = std::max(highest_later, p.y);
  }
  EXPECT_NEAR(lowest, r, 1e-5);                        // it passes the lowest line, y = 0 there
  EXPECT_LT(min_x, -0.8 * (R - r) * std::sin(angle));  // and swings up the other side
  EXPECT_NEAR(highest_later, start_y, 0.01 * start_y);
}

TEST(PlaneWall, FiniteRectangleOnlyActsInsideItsExtent) {
  SystemConfig c = glass_config();
  PlaneWall w{"plate", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}, 0.01, 0.02};
  add_plane(c, w, ContactParameters{});
  System s(c);
  // axis1 = z with half length 0.01; the second axis is normal × axis1 = y × z = x, 0.02.
  s.add_particles({particle(1, {0.025, 0.002, 0.0}, {0, -1, 0}),      // beyond the x extent
                   particle(2, {0.0, 0.002, 0.015}, {0, -1, 0}),      // beyond the z extent
                   particle(3, {0.015, 0.002, 0.005}, {0, -1, 0})});  // on the plate
  s.run(4000);
  EXPECT_LT(velocity(s, 1).y, 0.0);  // fell through
  EXPECT_LT(velocity(s, 2).y, 0.0);  // fell through
  EXPECT_GT(velocity(s, 3).y, 0.9);  // bounced (en = 0.96)
}

TEST(WallEnergy, BoundedWallsStoreEnergyOnlyWhereTheyPush) {
  // Particles at rest pressed 0.1 mm into walls: inside a wall's extent the contact stores
  // ½·kn·δ² (the tangential spring is still zero); beyond a rectangle's edge or the half
  // cylinder's z range there is no contact, and no energy, as the force pass sees it.
  SystemConfig c = glass_config();
  add_plane(c, PlaneWall{"plate", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}, 0.01, 0.02},
            ContactParameters{});
  c.cylinders.push_back({"trough", 0.04, 0.1, 0.2});
  c.pair_pw.push_back(ContactParameters{});
  System s(c);
  const double r = 0.0015, depth = 1e-4;
  const double R = 0.04, rho = R - r + depth;  // centre distance from the cylinder's axis
  s.add_particles({particle(1, {0.015, r - depth, 0.005}),  // on the plate
                   particle(2, {0.025, r - depth, 0.005}),  // beyond its x extent
                   particle(3, {0.0, R - rho, 0.15}),       // in the trough
                   particle(4, {0.0, R - rho, 0.25})});     // beyond its z range
  s.run(1);  // the energy is that of the contacts of the last force pass
  // The overlaps where the particles are now (the contact pushed them 9 nm out in the step).
  const double d_plate = r - position(s, 1).y;
  const Vec3 p3 = position(s, 3);
  const double d_trough = std::hypot(p3.x, p3.y - R) + r - R;
  ASSERT_NEAR(d_plate, depth, 0.01 * depth);
  ASSERT_NEAR(d_trough, depth, 0.01 * depth);
  const double expected =
      0.5 * s.pw(0, 0).kn * d_plate * d_plate + 0.5 * s.pw(0, 1).kn * d_trough * d_trough;
  EXPECT_NEAR(s.elastic_energy(), expected, 1e-9 * expected);
}

TEST(FixedParticles, ActAsWallsOfInfiniteMass) {
  // Head-on impact on a fixed bead: the reduced mass is the mobile bead's, so its speed comes
  // back as en·v and the contact lasts tc(m) of eq. 3.8.
  SystemConfig c = glass_config(2);
  c.species[1].fixed = true;
  c.pair_pp.assign(4, ContactParameters{1000.0, 0.8, 0.5, 0.2, 0.0});
  c.dt_s = 1e-6;
  System s(c);
  s.add_particles(
      {particle(1, {0, 0, 0}, {}, {}, 1), particle(2, {0, 0.0031, 0}, {0, -1.0, 0}, {}, 0)});
  int touching = 0;
  for (int k = 0; k < 5000; ++k) {
    s.run(1);
    touching += position(s, 2).y < 0.003 ? 1 : 0;
  }
  const double tc = pair_coefficients(c.pair_pp[0], c.species[0].mass()).contact_time;
  EXPECT_NEAR(velocity(s, 2).y, 0.8, 0.01 * 0.8);
  EXPECT_NEAR(touching * c.dt_s, tc, 0.02 * tc);
  EXPECT_EQ(norm(position(s, 1)), 0.0);  // never moved
}

TEST(Periodic, ParticlesCollideAcrossTheBoundary) {
  SystemConfig c = glass_config();
  c.periodic[2] = {true, 0.0, 0.05};
  c.dt_s = 1e-6;
  System s(c);
  // Head-on across z = 0 ≡ 0.05: particle 1 near the top end moving up, 2 near z = 0 moving down.
  s.add_particles(
      {particle(1, {0, 0, 0.0483}, {0, 0, 0.5}), particle(2, {0, 0, 0.0016}, {0, 0, -0.5})});
  s.run(20000);
  EXPECT_NEAR(velocity(s, 1).z, -0.5 * 0.96, 0.01 * 0.5);
  EXPECT_NEAR(velocity(s, 2).z, 0.5 * 0.96, 0.01 * 0.5);
  EXPECT_GE(position(s, 1).z, 0.0);
  EXPECT_LT(position(s, 1).z, 0.05);
}

TEST(AddRemove, SpringsOfSurvivingContactsAreKept) {
  // Two sticking beads sliding together on a frictional base keep their springs when other,
  // unrelated particles are added or removed: the run equals one without those events.
  const auto make = [] {
    SystemConfig c = glass_config();
    c.frame.gravity_m_s2 = 9.81;
    c.frame.inclination_rad = 0.3;
    ContactParameters wall;
    wall.mu = 0.5;
    add_plane(c, PlaneWall{"base", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}}, wall);
    return c;
  };
  System a(make()), b(make());
  for (System* s : {&a, &b}) {
    s->add_particles(
        {particle(1, {0, 0.0015, 0}, {0, 0, 0.2}), particle(2, {0, 0.0015, 0.00299}, {0, 0, 0.1})});
  }
  b.add_particles({particle(9, {0.2, 0.1, 0.2})});  // far away, falls freely
  // The beads collide for about 170 steps (tc of eq. 3.8); the events come in the middle.
  a.run(40);
  b.run(40);
  ASSERT_EQ(a.pair_springs().size(), 1u);  // the beads' contact, with a tangential spring
  b.add_particles({particle(11, {0.2, 0.1, -0.2})});  // an addition alone
  EXPECT_EQ(b.pair_springs().size(), 1u);
  a.run(40);
  b.run(40);
  b.remove_particles({9});
  b.add_particles({particle(10, {-0.2, 0.1, 0.0})});
  EXPECT_EQ(b.pair_springs().size(), 1u);
  a.run(3000);
  b.run(3000);
  EXPECT_EQ(b.index_of(9), -1);
  EXPECT_GE(b.index_of(10), 0);
  EXPECT_EQ(position(a, 1).z, position(b, 1).z);
  EXPECT_EQ(velocity(a, 2).z, velocity(b, 2).z);
}

TEST(ParticleCsv, ReadsTheDocumentedColumnsAndRejectsBadLines) {
  chutelab::testing::TempDir dir;
  const std::vector<Species> species = {{"glass", 0.003, 2550.0}, {"steel", 0.003, 7800.0}};
  std::ofstream(dir / "ok.csv") << "id,species,x,y,z,vx,vy,vz,wx,wy,wz\n"
                                << "4,steel,0.1,0.2,0.3,1,2,3,4,5,6\n";
  const auto p = read_particle_csv(dir / "ok.csv", species);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].id, 4);
  EXPECT_EQ(p[0].species, 1);
  EXPECT_EQ(p[0].angular_velocity.z, 6.0);
  std::ofstream(dir / "bad.csv")
      << "id,species,x,y,z,vx,vy,vz,wx,wy,wz\n1,glass,0,0,x,0,0,0,0,0,0\n";
  try {
    read_particle_csv(dir / "bad.csv", species);
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(e.input(), (dir / "bad.csv").string() + ":2");
  }
  std::ofstream(dir / "header.csv") << "x,y,z\n";
  EXPECT_THROW(read_particle_csv(dir / "header.csv", species), UserError);
}

TEST(InitialOverlap, FindsOverlapsAboveOnePercentOfTheRadius) {
  const std::vector<Species> species = {{"glass", 0.003, 2550.0}};
  std::vector<ParticleInit> p = {particle(0, {0, 0, 0}), particle(1, {0, 0, 0.00299}),
                                 particle(2, {0.01, 0, 0}), particle(3, {0.01, 0, 0.0029})};
  const auto o = find_initial_overlap(p, species);
  ASSERT_TRUE(o.has_value());  // 0–1 overlap by 10 µm (< 15 µm): fine; 2–3 by 100 µm: not
  EXPECT_EQ(o->id_a, 2);
  EXPECT_EQ(o->id_b, 3);
  EXPECT_NEAR(o->overlap_m, 1e-4, 1e-12);
}

TEST(InitialOverlap, CountsPeriodicImagesAndCoarsensAFinePeriodicGrid) {
  // A box periodic on all three axes, 200 bead diameters wide: 8·10^6 cells of one diameter,
  // more than the check allows for three beads, so it must coarsen the periodic axes too.
  const std::vector<Species> species = {{"glass", 0.001, 2550.0}};
  std::array<PeriodicAxis, 3> box;
  for (auto& a : box) a = {true, 0.0, 0.2};
  std::vector<ParticleInit> p = {particle(0, {0.0002, 0.1, 0.1}), particle(1, {0.1, 0.1, 0.1}),
                                 particle(2, {0.1995, 0.1, 0.1})};
  const auto o = find_initial_overlap(p, species, box);
  ASSERT_TRUE(o.has_value());  // 0 and 2 are 0.7 mm apart through the boundary at x = 0.2
  EXPECT_EQ(o->id_a, 0);
  EXPECT_EQ(o->id_b, 2);
  EXPECT_NEAR(o->overlap_m, 0.001 - 0.0007, 1e-12);
  box[0].enabled = false;  // without the period they are 0.1993 m apart
  EXPECT_FALSE(find_initial_overlap(p, species, box).has_value());
}

}  // namespace
}  // namespace chutelab::dem

namespace chutelab::dem {
namespace {

TEST(Checkpoint, SpringsSurviveWhateverTheOrderOfIds) {
  // Ids that run against the engine's cell order: every contact's lower index holds the
  // higher id. The springs must all reach the checkpoint, with the orientation of the pair.
  SystemConfig c = glass_config();
  c.frame.gravity_m_s2 = 9.81;
  c.frame.inclination_rad = 0.4;
  ContactParameters wall;
  wall.mu = 0.5;
  add_plane(c, PlaneWall{"base", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}}, wall);
  System s(c);
  std::vector<ParticleInit> init;
  for (int k = 0; k < 6; ++k) {  // a touching row along z, ids descending downstream
    init.push_back(particle(100 - k, {0, 0.0015, 0.00299 * k}, {0, 0, 0.3 - 0.05 * k}));
  }
  s.add_particles(init);
  s.run(60);
  s.prepare_checkpoint();
  const auto springs = s.pair_springs();
  ASSERT_GE(springs.size(), 3u);
  for (const auto& p : springs) {
    EXPECT_LT(p.id_a, p.id_b);
    EXPECT_GT(norm(p.spring), 0.0);
  }
  // Restored from the checkpoint, the run goes on bit for bit.
  const ParticleData saved = s.particles();
  System restored(c);
  restored.restore(saved, 0.0, s.step_count(), springs);
  s.run(200);
  restored.run(200);
  for (std::int64_t id = 95; id <= 100; ++id) {
    EXPECT_EQ(velocity(s, id).z, velocity(restored, id).z) << id;
    EXPECT_EQ(spin(s, id).x, spin(restored, id).x) << id;
  }
}

}  // namespace
}  // namespace chutelab::dem
