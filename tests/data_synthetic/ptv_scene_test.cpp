// The PTV scene: the shipped rig cameras, the analytic 3D tracks and per-camera visibility.
#include "chutelab/data_synthetic/ptv_scene.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "../core/test_dir.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/image_io.hpp"

namespace chutelab::synth {
namespace {

using chutelab::testing::TempDir;

PtvCase rig_case() {
  const CaseFile file = CaseFile::load(std::string(CHUTELAB_EXAMPLES_DIR) + "/synth_ptv_rig.toml");
  PtvCase c = read_ptv_case(file.root());
  file.reject_unknown_keys();
  return c;
}

TEST(RigCameras, ThreeCamerasEachSeeTheWholeChuteWithTheLongSideDownstream) {
  const PtvCase c = rig_case();
  ASSERT_EQ(c.cameras.size(), 3u);
  for (const NamedCamera& nc : c.cameras) {
    const PinholeCamera& cam = nc.camera;
    EXPECT_EQ(cam.intrinsics().width_px, 1024) << nc.name;  // §4.2
    EXPECT_EQ(cam.intrinsics().height_px, 128) << nc.name;
    // The base between the side walls, from the chute's top to its end, is in the image.
    for (double x : {-0.04, 0.04}) {
      for (double z : {0.0, 0.25, 0.5, 0.75, 1.0}) {
        const auto p = cam.project({x, 0.0, z});
        ASSERT_TRUE(p) << nc.name;
        EXPECT_TRUE(cam.in_image(*p)) << nc.name << " misses (" << x << ", 0, " << z << ")";
      }
    }
    // Image x runs downstream.
    const auto a = cam.project({0.0, 0.0, 0.4}), b = cam.project({0.0, 0.0, 0.6});
    EXPECT_GT(b->x(), a->x() + 100.0) << nc.name;
  }
  // The middle camera looks straight down; the others are up- and downstream, tilted towards
  // the middle (Fig. 4.1): their optical axes (camera z in the chute frame) lean that way.
  const auto axis = [&](std::size_t k) {
    return Eigen::Vector3d(c.cameras[k].camera.pose().cam_from_world_rotation.row(2));
  };
  const auto centre = [&](std::size_t k) { return c.cameras[k].camera.pose().centre(); };
  EXPECT_NEAR(axis(1).y(), -1.0, 1e-12);
  EXPECT_LT(centre(0).z(), centre(1).z() - 0.1);
  EXPECT_GT(centre(2).z(), centre(1).z() + 0.1);
  EXPECT_GT(axis(0).z(), 0.1);   // the upstream camera looks downstream
  EXPECT_LT(axis(2).z(), -0.1);  // and the downstream one upstream
  for (std::size_t k : {0u, 2u}) EXPECT_LT(std::acos(-axis(k).y()), 0.3);  // "slightly tilted"
}

// Beads of `scene` within a diameter (and a nanometre) of a tracer: where the pushes act.
std::vector<std::uint8_t> touching_a_tracer(const FrameScene& scene, double diameter) {
  const auto& c = scene.spheres.centre;
  std::vector<std::uint8_t> touching(c.size(), 0);
  for (std::size_t t = 0; t < c.size(); ++t) {
    if (!scene.spheres.tracer[t]) continue;
    for (std::size_t b = 0; b < c.size(); ++b) {
      if (b != t && (c[b] - c[t]).norm() < diameter + 1e-9) touching[b] = touching[t] = 1;
    }
  }
  return touching;
}

// Real beads touch where these tracks would pass through each other: after the pushes no bead
// reaches into a tracer, but for a few pushed into one tracer by another, or back by a wall.
TEST(AnalyticBed, NoBeadReachesIntoATracer) {
  const PtvCase c = rig_case();
  const AnalyticBed bed(c);
  const double d = c.bed.bead_diameter_m;
  std::size_t tracers = 0, inside = 0, touching = 0;
  for (double t : {0.0, 0.02, 0.05}) {
    const FrameScene s = bed.frame(t);
    const auto& p = s.spheres.centre;
    for (std::size_t a = 0; a < p.size(); ++a) {
      if (!s.spheres.tracer[a]) continue;
      ++tracers;
      for (std::size_t b = 0; b < p.size(); ++b) {
        const double distance = (p[b] - p[a]).norm();
        if (b == a || distance >= d + 1e-9) continue;
        ++(distance < d - 1e-9 ? inside : touching);
      }
    }
  }
  EXPECT_GT(tracers, 500u);
  EXPECT_GT(touching, tracers / 10);  // the pushes were needed
  EXPECT_LE(inside, tracers / 200);
}

TEST(AnalyticBed, TracksAreContinuousWithTheirVelocitiesAndStayInTheChute) {
  PtvCase c = rig_case();
  c.tracks.spanwise_m_s = 0.3;  // reflections at the walls within the test's times
  const AnalyticBed bed(c);
  ASSERT_GT(bed.size(), 1000u);
  const double r = 0.5 * c.bed.bead_diameter_m, h = 1e-6;
  std::size_t checked = 0, wrapped = 0;
  for (double t : {0.0, 0.01, 0.137, 0.4}) {
    const FrameScene before = bed.frame(t - h), at = bed.frame(t), after = bed.frame(t + h);
    // A pushed bead keeps its track's velocity: its position follows the push.
    const auto pushed = touching_a_tracer(at, c.bed.bead_diameter_m);
    for (std::size_t b = 0; b < bed.size(); ++b) {
      const Eigen::Vector3d p = at.spheres.centre[b];
      EXPECT_GE(p.y() - r, -1e-12);                                       // above the base
      EXPECT_LE(std::abs(p.x()), 0.5 * c.bed.chute_width_m - r + 1e-12);  // between the walls
      EXPECT_GE(p.z(), 0.0);
      EXPECT_LT(p.z(), c.bed.chute_length_m);
      if (before.id[b] != after.id[b]) {  // left at the end, re-entered at the top: a new id
        EXPECT_NEAR(after.spheres.centre[b].z() - before.spheres.centre[b].z(),
                    -c.bed.chute_length_m, 1e-3);
        ++wrapped;
        continue;
      }
      if (pushed[b]) continue;
      const Eigen::Vector3d v = at.spheres.velocity[b];
      const Eigen::Vector3d fd = (after.spheres.centre[b] - before.spheres.centre[b]) / (2 * h);
      // A reflection inside the ±h interval breaks the difference in x only.
      if (std::abs(std::abs(p.x()) - (0.5 * c.bed.chute_width_m - r)) < 2 * h * 0.3) continue;
      EXPECT_NEAR(fd.x(), v.x(), 1e-6);
      EXPECT_NEAR(fd.y(), v.y(), 1e-6);
      EXPECT_NEAR(fd.z(), v.z(), 1e-6 * std::abs(v.z()) + 1e-6);
      ++checked;
    }
  }
  EXPECT_GT(checked, 4000u);
  EXPECT_LT(wrapped, 10u);  // a wrap inside ±1 µs is rare
  // The mean streamwise speed is the track law's: speed + shear·(y0 − y_top) + a·t.
  const FrameScene late = bed.frame(0.2);
  double vz = 0.0;
  for (const auto& v : late.spheres.velocity) vz += v.z();
  vz /= static_cast<double>(bed.size());
  EXPECT_GT(vz, c.tracks.speed_m_s + c.tracks.acceleration_m_s2 * 0.2 - 0.1);
  EXPECT_LT(vz, c.tracks.speed_m_s + c.tracks.acceleration_m_s2 * 0.2 + 1e-9);
}

TEST(PtvSequence, ABeadBelowAnotherIsHiddenFromAboveButSeenFromTheSide) {
  PtvCase c = rig_case();
  c.render.supersampling = 1;
  c.render.exposure_s = 0.0;
  // One bead straight below another under the middle camera, and a third far off alone.
  FrameScene scene;
  const double r = 0.0015;
  scene.id = {0, 1, 2};
  scene.species = {0, 0, 0};
  scene.spheres.centre = {{0.0, r, 0.5}, {0.0, 3.0 * r, 0.5}, {0.02, r, 0.3}};
  scene.spheres.radius = {r, r, r};
  scene.spheres.tracer = {1, 0, 0};
  // Seen from the side: a camera level with the beads, looking along −x.
  Pose side = look_at({0.3, 0.003, 0.5}, {0.0, 0.003, 0.5}, {0.0, 1.0, 0.0});
  c.cameras.push_back({"side", PinholeCamera(c.cameras[1].camera.intrinsics(), side)});
  TempDir dir;
  render_ptv_sequence(
      c, 1, [&](std::size_t) { return scene; }, dir.path(), "test");
  const H5Reader truth(dir / "truth.h5");
  const auto visible = truth.read<std::uint8_t>("frames/000000/visible", {4, 3});
  const std::size_t middle = 1, side_cam = 3;
  EXPECT_EQ(visible[middle * 3 + 0], 0);  // hidden below bead 1
  EXPECT_EQ(visible[middle * 3 + 1], 1);
  EXPECT_EQ(visible[middle * 3 + 2], 1);
  EXPECT_EQ(visible[side_cam * 3 + 0], 1);  // from the side both of the stack show
  EXPECT_EQ(visible[side_cam * 3 + 1], 1);
  // The hidden tracer leaves no blue in the middle camera's image.
  const Image img = read_image((dir / "middle" / "frame_000000.png").string());
  ASSERT_EQ(img.channels(), 3);
  int blue = 0;
  for (int y = 0; y < img.height(); ++y) {
    for (int x = 0; x < img.width(); ++x) {
      const int red = img.at<std::uint8_t>(x, y, 0), b = img.at<std::uint8_t>(x, y, 2);
      blue += b - red > 60;
    }
  }
  EXPECT_EQ(blue, 0);
  EXPECT_TRUE(std::filesystem::exists(dir / "side" / "frame_000000.png"));
}

}  // namespace
}  // namespace chutelab::synth
