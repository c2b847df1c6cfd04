// Tracking (ptv/track.hpp): straight-line prediction, identities kept through a crossing, a
// missing frame bridged, short tracks dropped.
#include <gtest/gtest.h>

#include <random>

#include "chutelab/ptv/track.hpp"

namespace chutelab::ptv {
namespace {

constexpr double kFps = 2000.0;

Particles3D frame_of(const std::vector<Eigen::Vector3d>& points) {
  Particles3D f;
  f.cameras = 1;
  for (const auto& p : points) {
    const std::int32_t image = 0;
    f.push_back(p, 0.0, std::span<const std::int32_t>(&image, 1));
  }
  return f;
}

TEST(Track, PredictionIsExactOnAStraightLine) {
  std::vector<Eigen::Vector3d> pts;
  for (int k = 0; k < 7; ++k) pts.emplace_back(0.001 * k, 0.002, 0.3 + 7e-4 * k);
  const Eigen::Vector3d p = Tracker::predict(pts, 2);
  EXPECT_NEAR((p - Eigen::Vector3d(0.008, 0.002, 0.3 + 7e-4 * 8)).norm(), 0.0, 1e-12);
  EXPECT_EQ(Tracker::predict(std::span(pts).first(1), 3), pts.front());
}

// Two tracers at 1.5 m/s whose paths cross at 30° in the plane of the bed, 0.4 mm apart in
// height at the crossing (closer than one frame's step, 0.75 mm), with 50 µm of position noise:
// both tracks run through it with their own particle, none swaps.
TEST(Track, IdentitiesHoldThroughACrossing) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 5e-5);
  const double step = 1.5 / kFps;
  const Eigen::Vector3d d1(0.0, 0.0, 1.0), d2(std::sin(0.52), 0.0, std::cos(0.52));
  const Eigen::Vector3d meet(0.0, 0.004, 0.5);
  TrackingOptions o;
  Tracker tracker(o, kFps);
  const int frames = 40;
  std::vector<std::vector<Eigen::Vector3d>> truth(2);
  for (int f = 0; f < frames; ++f) {
    const double s = (f - frames / 2 + 0.3) * step;
    const Eigen::Vector3d a = meet + s * d1 + Eigen::Vector3d(0, 2e-4, 0);
    const Eigen::Vector3d b = meet + s * d2 - Eigen::Vector3d(0, 2e-4, 0);
    truth[0].push_back(a);
    truth[1].push_back(b);
    const Eigen::Vector3d na(noise(rng), noise(rng), noise(rng)),
        nb(noise(rng), noise(rng), noise(rng));
    // Order in the frame alternates: no help from the input order.
    tracker.add_frame(f % 2 ? frame_of({a + na, b + nb}) : frame_of({b + nb, a + na}));
  }
  tracker.finish();
  const std::vector<Track> tracks = tracker.take_finished();
  ASSERT_EQ(tracks.size(), 2u);
  for (const Track& t : tracks) {
    EXPECT_EQ(t.size(), static_cast<std::size_t>(frames));
    // One identity over the whole track: the nearer truth is the same at every frame.
    const int who =
        (t.position[0] - truth[0][0]).norm() < (t.position[0] - truth[1][0]).norm() ? 0 : 1;
    for (int f = 0; f < frames; ++f)
      EXPECT_LT((t.position[f] - truth[who][f]).norm(), 3e-4) << "frame " << f;
  }
}

// A particle missing from one frame: the track bridges it (the bridged point on the line) and
// carries on; a particle seen in fewer than min_length frames is dropped.
TEST(Track, OneMissingFrameIsBridgedAndShortTracksDropped) {
  TrackingOptions o;
  Tracker tracker(o, kFps);
  const double step = 1.0 / kFps;
  for (int f = 0; f < 20; ++f) {
    std::vector<Eigen::Vector3d> pts;
    if (f != 9) pts.emplace_back(0.0, 0.003, 0.2 + f * step);
    if (f < 5) pts.emplace_back(0.02, 0.003, 0.6 + f * step);  // 5 positions: too short
    tracker.add_frame(frame_of(pts));
  }
  tracker.finish();
  const std::vector<Track> tracks = tracker.take_finished();
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_EQ(tracker.dropped_short(), 1u);
  const Track& t = tracks[0];
  ASSERT_EQ(t.size(), 20u);
  EXPECT_EQ(t.flag[9], kBridged);
  EXPECT_EQ(t.particle[9], -1);
  EXPECT_NEAR(t.position[9].z(), 0.2 + 9 * step, 1e-12);
  EXPECT_EQ(t.flag[10], kMeasured);
}

// Two missing frames exceed max_gap = 1: the track ends and a new one starts.
TEST(Track, LongerGapsEndTheTrack) {
  TrackingOptions o;
  o.min_length = 5;
  Tracker tracker(o, kFps);
  for (int f = 0; f < 20; ++f) {
    std::vector<Eigen::Vector3d> pts;
    if (f != 9 && f != 10) pts.emplace_back(0.0, 0.003, 0.2 + f * 1e-3 / 2);
    tracker.add_frame(frame_of(pts));
  }
  tracker.finish();
  const std::vector<Track> tracks = tracker.take_finished();
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_EQ(tracks[0].size() + tracks[1].size(), 18u);
}

}  // namespace
}  // namespace chutelab::ptv
