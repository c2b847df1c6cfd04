#include "chutelab/data_synthetic/render.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace chutelab::synth {
namespace {

// A camera 0.5 m above the base looking down, beads 8 px across: large enough that a centroid
// measures the rendering, not the pixel grid.
PinholeCamera close_camera(double k1 = 0.0) {
  CameraIntrinsics in;
  in.width_px = 160;
  in.height_px = 96;
  in.cx_px = 79.5;
  in.cy_px = 47.5;
  in.k1 = k1;
  return PinholeCamera(in, look_at({0.0, 0.5, 0.0}, {0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}));
}

SphereScene one_bead(const Eigen::Vector3d& c) {
  SphereScene s;
  s.centre = {c};
  s.radius = {0.0015};
  return s;
}

constexpr double kCentroidPx = 0.05;  // issue acceptance

TEST(Render, IsolatedBeadCentroidIsItsProjectedCentre) {
  // The light at the camera keeps the shading symmetric about the line of sight; a light from
  // elsewhere moves the brightness centroid towards it, as in real images.
  for (double k1 : {0.0, -0.2}) {
    const RayTable rays(close_camera(k1), 6);
    RenderOptions o;
    o.headlight = true;
    o.type = PixelType::u16;
    o.supersampling = 6;
    for (const Eigen::Vector3d& c :
         {Eigen::Vector3d(0.0, 0.0015, 0.0), Eigen::Vector3d(0.011, 0.0015, -0.017),
          Eigen::Vector3d(-0.009, 0.0015, 0.02)}) {
      const RenderResult r = render_spheres(rays, one_bead(c), o);
      ASSERT_TRUE(r.visible[0]);
      const Eigen::Vector2d centroid = intensity_centroid(r.image, 0.05 * 65535);
      EXPECT_LT((centroid - r.projected[0]).norm(), kCentroidPx)
          << "k1 " << k1 << " bead at " << c.transpose() << ": centroid " << centroid.transpose()
          << " projected " << r.projected[0].transpose();
    }
  }
}

TEST(Render, HiddenBeadIsMarkedInvisibleAndNotDrawn) {
  const RayTable rays(close_camera(), 2);
  SphereScene s;
  s.centre = {{0.0, 0.0015, 0.0}, {0.0, 0.005, 0.0}};  // the second is above the first
  s.radius = {0.0015, 0.0025};
  s.tracer = {1, 0};  // the hidden one is a blue tracer: any blue in the image would show it
  RenderOptions o;
  o.colour = true;
  const RenderResult r = render_spheres(rays, s, o);
  EXPECT_FALSE(r.visible[0]);
  EXPECT_TRUE(r.visible[1]);
  int blue = 0;
  for (int y = 0; y < r.image.height(); ++y) {
    for (int x = 0; x < r.image.width(); ++x) {
      const int red = r.image.at<std::uint8_t>(x, y, 0), b = r.image.at<std::uint8_t>(x, y, 2);
      blue += b > red + 20 ? 1 : 0;
    }
  }
  EXPECT_EQ(blue, 0);
  // Move the big bead aside and the tracer shows, blue.
  s.centre[1] = {0.02, 0.005, 0.0};
  const RenderResult shown = render_spheres(rays, s, o);
  EXPECT_TRUE(shown.visible[0]);
  const Eigen::Vector2d p = shown.projected[0];
  const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
  EXPECT_GT(shown.image.at<std::uint8_t>(x, y, 2), shown.image.at<std::uint8_t>(x, y, 0) + 50);
}

TEST(Render, SameSeedSameBytesOtherSeedOtherNoise) {
  const RayTable rays(close_camera(), 2);
  RenderOptions o;
  o.read_noise = 0.02;
  o.photons_at_full_scale = 2000;
  const SphereScene s = one_bead({0.003, 0.0015, 0.004});
  const RenderResult a = render_spheres(rays, s, o), b = render_spheres(rays, s, o);
  EXPECT_EQ(a.image, b.image);
  o.seed = 2;
  EXPECT_FALSE(render_spheres(rays, s, o).image == a.image);
}

TEST(Render, MotionBlurSmearsAlongTheMotionAboutTheMidExposurePosition) {
  const RayTable rays(close_camera(), 4);
  SphereScene s = one_bead({0.0, 0.0015, 0.0});
  s.velocity = {{0.0, 0.0, 2.0}};  // 2 m/s downstream: 0.6 mm = 1.7 px in 0.3 ms (§2.2)
  RenderOptions o;
  o.headlight = true;
  o.type = PixelType::u16;
  o.exposure_s = 0.3e-3;
  o.blur_samples = 16;
  const RenderResult blurred = render_spheres(rays, s, o);
  const Eigen::Vector2d c = intensity_centroid(blurred.image, 0.02 * 65535);
  EXPECT_LT((c - blurred.projected[0]).norm(), kCentroidPx);
  // Second moments: wider along image x (downstream) than across.
  const Image g = to_gray_f32(blurred.image);
  double sxx = 0, syy = 0, sw = 0;
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      const double v = std::max(0.0, g.at<float>(x, y) - 0.02 * 65535);
      sxx += v * (x - c.x()) * (x - c.x());
      syy += v * (y - c.y()) * (y - c.y());
      sw += v;
    }
  }
  EXPECT_GT(sxx / sw, 1.2 * syy / sw);
}

}  // namespace
}  // namespace chutelab::synth
