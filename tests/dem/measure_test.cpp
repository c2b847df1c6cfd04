// Measurements (measure.hpp) of hand-built snapshots whose answers are known.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "chutelab/dem/measure.hpp"

namespace chutelab::dem {
namespace {

const std::vector<Species> kGlass = {{"glass", 0.003, 2550.0, false}};

ChuteExtent small_chute() {
  ChuteExtent c;
  c.length_m = 0.06;
  c.half_width_m = 0.012;
  c.top_m = 0.03;
  return c;
}

// 24 columns of 6 mm across 0.14 m, symmetric about x = 0 (measure.cpp's rule, restated).
Bins symmetric_test_bins(double half, double width) {
  Bins b;
  b.width = width;
  b.count = 2 * static_cast<int>(std::ceil(half / width - 1e-9));
  b.lo = -0.5 * b.count * width;
  return b;
}

void add_particle(Snapshot& s, Vec3 p, Vec3 v, int species = 0) {
  s.id.push_back(static_cast<std::int64_t>(s.id.size()));
  s.species.push_back(species);
  s.position.insert(s.position.end(), {p.x, p.y, p.z});
  s.velocity.insert(s.velocity.end(), {v.x, v.y, v.z});
  s.angular_velocity.insert(s.angular_velocity.end(), {0.0, 0.0, 0.0});
}

TEST(Measure, BedHeightAndSurfaceOfAHandBuiltPacking) {
  // Five simple cubic layers of 3 mm beads filling the chute's floor: the topmost centres are at
  // r + 4d, which 2·COM − d/2 gives exactly (§4.5); the top of the highest bead, which a sensor
  // sees, is 5d. The top layer moves at (0.1, 0, 2) m/s, the layers below slower.
  const double d = 0.003, r = 0.5 * d;
  Snapshot s;
  for (int k = 0; k < 5; ++k) {
    for (int i = 0; i < 8; ++i) {
      for (int j = 0; j < 20; ++j) {
        const Vec3 v = k == 4 ? Vec3{0.1, 0.0, 2.0} : Vec3{0.0, 0.0, 0.3 * k};
        add_particle(s, {-0.012 + r + i * d, r + k * d, r + j * d}, v);
      }
    }
  }
  MeasureOptions o;
  o.column_dz_m = 0.006;  // columns of 2 × 2 beads a layer
  o.column_dx_m = 0.006;
  o.top_count = 4;
  o.sensor_from_left = {0.5};  // on the centreline
  o.sensor_diameter_m = 0.02;  // inside the 24 mm chute
  MeasureAccumulator acc(o, small_chute(), kGlass);
  acc.add(s);
  acc.add(s);  // two snapshots of the same state average to it
  const Measurements m = acc.finish();
  ASSERT_EQ(m.column_z.count, 10);
  ASSERT_EQ(m.column_x.count, 4);
  for (std::size_t c = 0; c < m.bed_height.size(); ++c) {
    EXPECT_NEAR(m.bed_height[c], r + 4 * d, 1e-15) << c;
    EXPECT_NEAR(m.column_count[c], 20.0, 1e-12);
    EXPECT_NEAR(m.surface_vx[c], 0.1, 1e-15);
    EXPECT_NEAR(m.surface_vz[c], 2.0, 1e-15);
  }
  // The sensor's 5 × 5 cells lie on beads where its 20 mm span is inside the chute.
  for (int b = 0; b < m.column_z.count; ++b) {
    const double zc = m.column_z.centre(b);
    if (zc < 0.01 || zc > 0.06 - 0.01) continue;
    EXPECT_NEAR(m.sensor_height[static_cast<std::size_t>(b)], 5 * d, 1e-15) << zc;
  }
}

TEST(Measure, BedHeightAboveTheArcOfTheHalfCylinder) {
  // On the semi-cylinder a bed rests on the arc, b(x) = R − √(R² − x²): a stack of n beads at
  // the column's centre has its top centre at b + r + (n − 1)·d, which 2·COM − b − d/2 gives.
  ChuteExtent c;
  c.length_m = 0.03;
  c.half_width_m = c.radius_m = 0.07;
  c.top_m = 0.14;
  c.semi_cylindrical = true;
  MeasureOptions o;
  o.sensor_from_left = {};
  MeasureAccumulator acc(o, c, kGlass);
  Snapshot s;
  const double d = 0.003, r = 0.5 * d;
  const Bins columns = symmetric_test_bins(0.07, o.column_dx_m);
  for (int k = 0; k < columns.count; ++k) {
    const double x = columns.centre(k), b = c.floor_at(x);
    EXPECT_NEAR(b, 0.07 - std::sqrt(0.07 * 0.07 - x * x), 1e-15);
    for (int n = 0; n < 3; ++n) add_particle(s, {x, b + r + n * d, 0.0025}, {});
  }
  acc.add(s);
  const Measurements m = acc.finish();
  ASSERT_EQ(m.column_x.count, columns.count);
  for (int k = 0; k < columns.count; ++k) {
    const double x = m.column_x.centre(k);
    EXPECT_NEAR(m.bed_height[static_cast<std::size_t>(k)], c.floor_at(x) + r + 2 * d, 1e-12) << x;
  }
}

TEST(Measure, GranularTemperatureOfCellsWithKnownVelocities) {
  const double cell = 0.005;
  MeasureOptions o;
  o.cell_m = cell;
  const ChuteExtent chute = small_chute();
  // Cell A: velocities u ± a per axis in equal numbers, so θ_x = a_x² exactly (eq. 5.3 about
  // the cell's own mean, eq. 5.4). Cell B: Gaussian velocities of known σ, θ ≈ σ² within the
  // sampling error of a variance, √(2/N).
  Snapshot s;
  const Vec3 u{0.2, -0.1, 1.5}, a{0.01, 0.02, 0.04};
  const Vec3 in_a{-0.0125, 0.0025, 0.0025};  // the centre of cell (z 0, y 0, x 0)
  for (int k = 0; k < 8; ++k) {
    const Vec3 sign{(k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 1.0 : -1.0};
    add_particle(s, in_a, {u.x + sign.x * a.x, u.y + sign.y * a.y, u.z + sign.z * a.z});
  }
  std::mt19937_64 rng(11);
  std::normal_distribution<double> gx(0.0, 0.05), gy(0.0, 0.02), gz(1.0, 0.1);
  const Vec3 in_b{0.0025, 0.0125, 0.0325};
  const int N = 20000;
  for (int k = 0; k < N; ++k) add_particle(s, in_b, {gx(rng), gy(rng), gz(rng)});
  MeasureAccumulator acc(o, chute, kGlass);
  acc.add(s);
  const Measurements m = acc.finish();
  const auto index = [&](Vec3 p) {
    return (static_cast<std::size_t>(m.cell_z.index(p.z)) * m.cell_y.count + m.cell_y.index(p.y)) *
               m.cell_x.count +
           m.cell_x.index(p.x);
  };
  const std::size_t A = index(in_a), B = index(in_b);
  EXPECT_NEAR(m.theta_x[A], a.x * a.x, 1e-15);
  EXPECT_NEAR(m.theta_y[A], a.y * a.y, 1e-15);
  EXPECT_NEAR(m.theta_z[A], a.z * a.z, 1e-15);
  EXPECT_NEAR(m.theta[A], (a.x * a.x + a.y * a.y + a.z * a.z) / 3.0, 1e-15);  // eq. 5.5
  const double tol = 4.0 * std::sqrt(2.0 / N);
  EXPECT_NEAR(m.theta_x[B] / (0.05 * 0.05), 1.0, tol);
  EXPECT_NEAR(m.theta_y[B] / (0.02 * 0.02), 1.0, tol);
  EXPECT_NEAR(m.theta_z[B] / (0.1 * 0.1), 1.0, tol);
  // Along the chute, cell B's slab alone: θz/θy = 25.
  const auto zb = static_cast<std::size_t>(m.cell_z.index(in_b.z));
  EXPECT_NEAR(m.anisotropy[zb] / 25.0, 1.0, 2.0 * tol);
  EXPECT_TRUE(std::isnan(m.theta[index({0.0025, 0.0025, 0.0025})]));  // an empty cell
}

TEST(Measure, SegregationAndEquipartitionOfTwoSpecies) {
  // Light beads on top of heavy ones in one cell's slab: the COM difference is the height
  // difference of the layers, and α = m_l θ_l / (m_d θ_d) with θ from velocities ± a per axis.
  const std::vector<Species> two = {{"glass", 0.003, 2700.0, false},
                                    {"plastic", 0.003, 900.0, false}};
  MeasureOptions o;
  o.sensor_from_left = {};
  MeasureAccumulator acc(o, small_chute(), two);
  Snapshot s;
  const double a_heavy = 0.01, a_light = 0.03;
  for (int k = 0; k < 8; ++k) {
    const double sx = (k & 1) ? 1.0 : -1.0, sy = (k & 2) ? 1.0 : -1.0, sz = (k & 4) ? 1.0 : -1.0;
    add_particle(s, {0.0025, 0.0025, 0.0025}, {sx * a_heavy, sy * a_heavy, 1 + sz * a_heavy}, 0);
    add_particle(s, {0.0025, 0.0125, 0.0025}, {sx * a_light, sy * a_light, 1 + sz * a_light}, 1);
  }
  acc.add(s);
  const Measurements m = acc.finish();
  ASSERT_EQ(m.light, 1);
  ASSERT_EQ(m.heavy, 0);
  EXPECT_NEAR(m.com_difference[0], 0.01, 1e-15);
  const double alpha = two[1].mass() * a_light * a_light / (two[0].mass() * a_heavy * a_heavy);
  EXPECT_NEAR(m.alpha[0], alpha, 1e-12 * alpha);  // 3 here: equipartition would be 1
}

TEST(Measure, SteadyWindowStartsWhereTheDrainCarriesTheFeed) {
  // Fed at 1 kg/s from t = 0; the drain starts at 0.4 s and carries 1 kg/s from 0.6 s. Over a
  // span of 0.2 s the drained mass is within 5 % of the fed from 0.737 s on (below).
  FlowHistory h;
  for (int k = 0; k <= 200; ++k) {
    const double t = 0.01 * k;
    h.fed_t.push_back(t);
    h.fed_kg.push_back(t);
    h.drained_t.push_back(t);
    // Ramp from 0.4 to 0.6 s (rate rising linearly to 1 kg/s), then 1 kg/s.
    const double drained = t < 0.4   ? 0.0
                           : t < 0.6 ? 0.5 * (t - 0.4) * (t - 0.4) / 0.2
                                     : 0.1 + (t - 0.6);
    h.drained_kg.push_back(drained);
  }
  MeasureOptions o;
  o.steady_span_s = 0.2;
  bool steady = false;
  const auto [t0, t1] = steady_window(h, 0.0, 2.0, o, &steady);
  EXPECT_TRUE(steady);
  // Over [t − 0.2, t] with t in the ramp's wake: drained = fed − 0.5·(0.6 − (t − 0.2))²/0.2,
  // within 5 % of 0.2 kg once (0.8 − t)² ≤ 0.004, t ≥ 0.7368.
  EXPECT_NEAR(t0, 0.74, 0.005 + 1e-9);
  EXPECT_EQ(t1, 2.0);
  h.drained_kg.assign(h.drained_kg.size(), 0.0);  // never drains: the second half, not steady
  const auto [u0, u1] = steady_window(h, 0.0, 2.0, o, &steady);
  EXPECT_FALSE(steady);
  EXPECT_EQ(u0, 1.0);
  EXPECT_EQ(u1, 2.0);
}

}  // namespace
}  // namespace chutelab::dem
