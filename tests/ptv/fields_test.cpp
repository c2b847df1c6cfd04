// The Eulerian fields of tracks (ptv/fields.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "chutelab/ptv/fields.hpp"

namespace chutelab::ptv {
namespace {

// Tracks at a known height h with 0.2 mm of noise, moving at a known velocity: per column the
// bed height within the quoted uncertainty (3σ) and the velocity within 4 standard errors.
TEST(Fields, BedHeightAndVelocityOfKnownTracks) {
  TrackSet set;
  set.fps = 2000.0;
  set.frames = 100;
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 2e-4);
  std::uniform_real_distribution<double> x(-0.039, 0.039), z(0.0, 0.95);
  const double h = 0.0052;
  const Eigen::Vector3d v(0.02, 0.0, 1.2);
  for (int k = 0; k < 3000; ++k) {
    Track t;
    t.first_frame = 0;
    const Eigen::Vector3d start(x(rng), h, z(rng));
    for (int f = 0; f < 20; ++f) {
      const Eigen::Vector3d p = start + v * (f / set.fps);
      t.position.push_back(p + Eigen::Vector3d(0.0, noise(rng), 0.0));
      t.flag.push_back(kMeasured);
    }
    set.tracks.push_back(std::move(t));
  }
  FieldOptions o;
  o.columns = {10, 3};
  o.cells = {10, 4, 200};
  const SurfaceFields f = surface_fields(set, o);
  for (std::size_t c = 0; c < f.masked.size(); ++c) {
    ASSERT_FALSE(f.masked[c]);
    EXPECT_NEAR(f.bed_height_raw[c], h, 3.0 * f.bed_height_sigma[c] + 0.5 * o.max_height_m / 200);
    EXPECT_NEAR(f.bed_height[c], h, 1e-4);
  }
  for (std::size_t c = 0; c < f.velocity_tracks.size(); ++c) {
    if (f.velocity_tracks[c] < 10) continue;
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(f.velocity[3 * c + a], v[a], 4.0 * f.velocity_sigma[3 * c + a] + 1e-9)
          << c << " " << a;
  }
}

}  // namespace
}  // namespace chutelab::ptv
