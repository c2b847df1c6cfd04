// TRACKS.h5 (ptv/tracks_file.hpp): what is written is read back, smoothed and triangulated
// positions apart, and a version 1 file (triangulated positions alone) still reads.
#include "chutelab/ptv/tracks_file.hpp"

#include <gtest/gtest.h>

#include "../core/test_dir.hpp"

namespace chutelab::ptv {
namespace {

// One track over frames 0–2 whose points are its two frames' particles and a bridged frame.
TrackSet small_set() {
  TrackSet s;
  s.fps = 2000.0;
  s.frames = 3;
  s.cameras = {"a", "b"};
  s.images_per_frame = {1, 1, 1, 1, 1, 1};
  s.particles_per_frame = {1, 0, 1};
  s.recovered_per_frame = {0, 0, 0};
  s.particle_offset = {0, 1, 1, 2};
  s.particle_position = {{0.01, 0.004, 0.30}, {0.01, 0.004, 0.3015}};
  s.particle_triangulated = {{0.01, 0.0041, 0.30}, {0.01, 0.0039, 0.3015}};
  s.particle_residual = {0.1f, 0.2f};
  s.particle_recovered = {0, 0};
  s.particle_track = {0, 0};
  Track t;
  t.first_frame = 0;
  t.position = {{0.01, 0.004, 0.30}, {0.01, 0.004, 0.30075}, {0.01, 0.004, 0.3015}};
  t.triangulated = {{0.01, 0.0041, 0.30}, {0.01, 0.0040, 0.30075}, {0.01, 0.0039, 0.3015}};
  t.residual_px = {0.1f, std::nanf(""), 0.2f};
  t.flag = {kMeasured, kBridged, kMeasured};
  t.particle = {0, -1, 0};
  s.tracks.push_back(t);
  return s;
}

TEST(TracksFile, SmoothedAndTriangulatedPositionsRoundTrip) {
  chutelab::testing::TempDir dir;
  const TrackSet s = small_set();
  {
    H5Writer out(dir / "t.h5");
    write_tracks(out, s);
    out.commit();
  }
  const TrackSet r = read_tracks(dir / "t.h5");
  ASSERT_EQ(r.tracks.size(), 1u);
  EXPECT_EQ(r.tracks[0].position, s.tracks[0].position);
  EXPECT_EQ(r.tracks[0].triangulated, s.tracks[0].triangulated);
  EXPECT_EQ(r.tracks[0].flag, s.tracks[0].flag);
  EXPECT_EQ(r.tracks[0].particle, s.tracks[0].particle);
  EXPECT_EQ(r.particle_position, s.particle_position);
  EXPECT_EQ(r.particle_triangulated, s.particle_triangulated);
}

// Version 1 wrote no triangulated datasets: its positions stand for both.
TEST(TracksFile, AVersionOneFileReadsItsPositionsAsTriangulated) {
  chutelab::testing::TempDir dir;
  const TrackSet s = small_set();
  {
    H5Writer out(dir / "v1.h5");
    out.set_attribute("/", "format", std::string(kTracksFormatV1));
    out.create_group("frames");
    out.set_attribute("frames", "fps", s.fps);
    out.set_attribute("frames", "count", s.frames);
    out.set_attribute("frames", "cameras", std::string("a,b"));
    out.write<std::int32_t>("frames/images", s.images_per_frame, {3, 2}, {"", ""});
    out.write<std::int32_t>("frames/particles", s.particles_per_frame, {3}, {"", ""});
    out.write<std::int32_t>("frames/recovered", s.recovered_per_frame, {3}, {"", ""});
    out.write<std::int64_t>("particles/frame_offset", s.particle_offset, {4}, {"", ""});
    const std::vector<double> q = {0.01, 0.004, 0.30, 0.01, 0.004, 0.3015};
    out.write<double>("particles/position", q, {2, 3}, {"m", ""});
    out.write<float>("particles/residual", s.particle_residual, {2}, {"px", ""});
    out.write<std::uint8_t>("particles/recovered", s.particle_recovered, {2}, {"", ""});
    out.write<std::int32_t>("particles/track", s.particle_track, {2}, {"", ""});
    out.write<std::int64_t>("tracks/first_frame", std::vector<std::int64_t>{0}, {1}, {"", ""});
    out.write<std::int32_t>("tracks/length", std::vector<std::int32_t>{3}, {1}, {"", ""});
    out.write<std::int64_t>("tracks/offset", std::vector<std::int64_t>{0}, {1}, {"", ""});
    const std::vector<double> p = {0.01, 0.004, 0.30, 0.01, 0.004, 0.30075, 0.01, 0.004, 0.3015};
    out.write<double>("points/position", p, {3, 3}, {"m", ""});
    out.write<float>("points/residual", s.tracks[0].residual_px, {3}, {"px", ""});
    out.write<std::uint8_t>("points/flag", s.tracks[0].flag, {3}, {"", ""});
    out.commit();
  }
  const TrackSet r = read_tracks(dir / "v1.h5");
  ASSERT_EQ(r.tracks.size(), 1u);
  EXPECT_EQ(r.tracks[0].position, s.tracks[0].position);
  EXPECT_EQ(r.tracks[0].triangulated, s.tracks[0].position);
  EXPECT_EQ(r.particle_triangulated, r.particle_position);
}

}  // namespace
}  // namespace chutelab::ptv
