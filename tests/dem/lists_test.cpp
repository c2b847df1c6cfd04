// The neighbour lists (system.hpp: the Verlet list and the near list scanned each step) never
// miss a contact: after every stretch of a shaken, settling bed, the contacts the force pass
// counted equal those found by testing every pair.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "dem_test_util.hpp"

namespace chutelab::dem {
namespace {

// Pairs closer than the sum of their radii, by testing all of them (minimum image).
std::uint64_t touching_pairs_brute_force(const System& s) {
  const ParticleData& p = s.particles();
  const auto& per = s.config().periodic;
  const auto image = [&](int axis, double d) {
    const PeriodicAxis& a = per[axis];
    return a.enabled ? d - a.length() * std::round(d / a.length()) : d;
  };
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double dx = image(0, p.x[j] - p.x[i]), dy = image(1, p.y[j] - p.y[i]),
                   dz = image(2, p.z[j] - p.z[i]);
      const double rsum =
          s.config().species[p.species[i]].radius() + s.config().species[p.species[j]].radius();
      n += dx * dx + dy * dy + dz * dz < rsum * rsum;
    }
  }
  return n;
}

TEST(NeighbourLists, NoContactIsMissedAcrossRebuilds) {
  // 600 beads of two sizes (3 and 2 mm) dropped with random velocities onto a floor, in a box
  // periodic in x and z: a dense, moving bed that rebuilds both lists many times.
  SystemConfig c = glass_config(2);
  c.species[1].diameter_m = 0.002;
  c.frame.gravity_m_s2 = 9.81;
  c.frame.inclination_rad = 0.4;
  c.periodic[0] = {true, 0.0, 0.03};
  c.periodic[2] = {true, 0.0, 0.04};
  ContactParameters damped;  // a bed settles and shears instead of bouncing
  damped.en = 0.3;
  damped.mu = 0.3;
  c.pair_pp.assign(4, damped);
  ContactParameters wall = damped;
  wall.mu = 0.2;
  add_plane(c, PlaneWall{"floor", {0, 0, 0}, {0, 1, 0}, {0, 0, 1}}, wall);
  System s(c);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<ParticleInit> beads;
  for (int k = 0; k < 600; ++k) {  // a loose lattice of 3.2 mm, 10 × 10 × 6 layers
    const int ix = k % 10, iz = (k / 10) % 10, iy = k / 100;
    beads.push_back(particle(k, {0.0016 + 0.003 * ix, 0.002 + 0.0032 * iy, 0.002 + 0.004 * iz},
                             {0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)}, {}, k % 3 == 0));
  }
  s.add_particles(beads);
  std::uint64_t seen = 0;
  for (int stretch = 0; stretch < 12; ++stretch) {
    s.run(5000);
    // After run() the positions are those of the last force pass.
    const std::uint64_t expected = touching_pairs_brute_force(s);
    EXPECT_EQ(s.counters().contacts, expected) << "after " << s.step_count() << " steps";
    seen += expected;
  }
  EXPECT_GT(seen, 12u * 300u);  // a settling bed, about 1000 contacts at the end
  EXPECT_GT(s.counters().rebuilds, 5u);
  EXPECT_GT(s.counters().near_rebuilds, 5u);
}

}  // namespace
}  // namespace chutelab::dem
