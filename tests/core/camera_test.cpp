#include "chutelab/core/camera.hpp"

#include <gtest/gtest.h>

#include <random>

namespace chutelab {
namespace {

// The rig's PIV camera: 1.6 m above the base centre, looking straight down (§2.2), image x
// along the chute (z), with a strongly distorting lens so every term is exercised.
PinholeCamera distorted_camera() {
  CameraIntrinsics in;
  in.k1 = -0.12;
  in.k2 = 0.03;
  in.k3 = -0.004;
  in.p1 = 0.0015;
  in.p2 = -0.0008;
  in.cx_px = 541.3;
  in.cy_px = 83.7;
  // Image "up" towards the left wall (+x): image x then runs downstream (+z), the orientation
  // `chutelab piv --downstream right` assumes.
  const Pose pose = look_at({0.0, 1.6, 0.0}, {0.0, 0.0, 0.0}, {1.0, 0.0, 0.0});
  return PinholeCamera(in, pose);
}

constexpr double kRoundTripPx = 1e-9;  // issue acceptance

TEST(PinholeCamera, PixelToRayToPixelRoundTrip) {
  const PinholeCamera cam = distorted_camera();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> x(0.0, 1079.0), y(0.0, 169.0), depth(0.5, 3.0);
  for (int k = 0; k < 1000; ++k) {
    const Eigen::Vector2d pixel(x(rng), y(rng));
    const auto ray = cam.line_of_sight(pixel);
    ASSERT_TRUE(ray.has_value());
    const Eigen::Vector3d point = ray->origin + depth(rng) * ray->direction;
    const auto back = cam.project(point);
    ASSERT_TRUE(back.has_value());
    EXPECT_LT((*back - pixel).norm(), kRoundTripPx) << pixel.transpose();
  }
}

TEST(PinholeCamera, LooksWhereItIsPosed) {
  const PinholeCamera cam = distorted_camera();
  // The point below the camera is on the optical axis: the principal point, undistorted.
  const auto centre = cam.project({0.0, 0.0, 0.0});
  ASSERT_TRUE(centre.has_value());
  EXPECT_NEAR(centre->x(), 541.3, 1e-9);
  EXPECT_NEAR(centre->y(), 83.7, 1e-9);
  // Downstream (+z) is image +x; the left wall (+x) is image −y (up).
  const auto downstream = cam.project({0.0, 0.0, 0.1});
  EXPECT_GT(downstream->x(), centre->x() + 80.0);  // 0.1 m at 1.6 m, f = 1400 px: 87.5 px
  EXPECT_NEAR(downstream->y(), centre->y(), 1.0);
  const auto left = cam.project({0.02, 0.0, 0.0});
  EXPECT_LT(left->y(), centre->y() - 10.0);
  EXPECT_FALSE(cam.project({0.0, 2.0, 0.0}).has_value());  // behind the camera
  EXPECT_NEAR((cam.pose().centre() - Eigen::Vector3d(0.0, 1.6, 0.0)).norm(), 0.0, 1e-12);
}

TEST(PinholeCamera, UndistortInvertsDistort) {
  const PinholeCamera cam = distorted_camera();
  for (double x = -0.3; x <= 0.3; x += 0.05) {
    for (double y = -0.1; y <= 0.1; y += 0.05) {
      const auto n = cam.undistort(cam.distort({x, y}));
      ASSERT_TRUE(n.has_value());
      EXPECT_NEAR(n->x(), x, 1e-13);
      EXPECT_NEAR(n->y(), y, 1e-13);
    }
  }
}

TEST(PinholeCamera, JacobiansMatchCentralDifferences) {
  const PinholeCamera cam = distorted_camera();
  const Eigen::Vector3d p(0.21, 0.03, -0.17);
  const Eigen::Matrix<double, 2, 3> j = cam.project_jacobian(p);
  constexpr double h = 1e-6;  // m: central differences are exact to O(h²) ≈ 1e-12 relative
  for (int a = 0; a < 3; ++a) {
    Eigen::Vector3d dp = Eigen::Vector3d::Zero();
    dp[a] = h;
    const Eigen::Vector2d fd = (*cam.project(p + dp) - *cam.project(p - dp)) / (2 * h);
    EXPECT_NEAR(j(0, a), fd.x(), 1e-6 * j.norm()) << a;
    EXPECT_NEAR(j(1, a), fd.y(), 1e-6 * j.norm()) << a;
  }
  const Eigen::Vector2d n(0.2, -0.07);
  const Eigen::Matrix2d jd = cam.distort_jacobian(n);
  for (int a = 0; a < 2; ++a) {
    Eigen::Vector2d dn = Eigen::Vector2d::Zero();
    dn[a] = 1e-7;
    const Eigen::Vector2d fd = (cam.distort(n + dn) - cam.distort(n - dn)) / 2e-7;
    EXPECT_NEAR(jd(0, a), fd.x(), 1e-8);
    EXPECT_NEAR(jd(1, a), fd.y(), 1e-8);
  }
}

}  // namespace
}  // namespace chutelab
