// The camera models of core and the fits of calib on exact data: projections and Jacobians
// against finite differences, lines of sight through their points, epipolar curves through the
// true match, and fits that recover what made the data.
#include <gtest/gtest.h>

#include <random>

#include "chutelab/calib/pinhole_fit.hpp"
#include "chutelab/calib/polynomial_fit.hpp"
#include "chutelab/core/camera_model.hpp"

namespace chutelab::calib {
namespace {

constexpr double kLineOfSightM = 1e-6;  // issue acceptance
constexpr double kEpipolarPx = 0.01;    // issue acceptance

// The rig's upstream and downstream PTV cameras (examples/synth_ptv_rig.toml), with distortion.
PinholeCamera rig_camera(double z_eye, double z_look, double k1, double p1 = 0.0) {
  CameraIntrinsics in;
  in.pixel_pitch_m = 17e-6;
  in.width_px = 1024;
  in.height_px = 128;
  in.cx_px = 515.2;
  in.cy_px = 61.9;
  in.k1 = k1;
  in.k2 = 0.01;
  in.p1 = p1;
  in.p2 = -0.4 * p1;
  return PinholeCamera(in, look_at({0.0, 1.65, z_eye}, {0.0, 0.0, z_look}, {1.0, 0.0, 0.0}));
}

// Points of the calibrated volume: four plate heights over the plate's dots.
std::vector<Eigen::Vector3d> volume_points(const std::vector<double>& heights) {
  std::vector<Eigen::Vector3d> w;
  for (double y : heights) {
    for (int r = 0; r < 5; ++r) {
      for (int c = 0; c < 62; ++c) w.push_back({0.032 - 0.016 * r, y, 0.02 + 0.016 * c});
    }
  }
  return w;
}

PolynomialCamera fitted_polynomial(const PinholeCamera& truth, int order) {
  const auto world = volume_points({0.0, 0.009, 0.019, 0.034, 0.054});
  std::vector<Eigen::Vector2d> pixels;
  for (const auto& w : world) pixels.push_back(*truth.project(w));
  PolynomialFitOptions o;
  o.height_order = order;
  const PolynomialFit f = fit_polynomial(world, pixels, 1024, 128, o);
  EXPECT_TRUE(f.camera) << f.problem;
  return *f.camera;
}

TEST(PolynomialCamera, SoloffTermsAreTheCubicWithLimitedHeightOrder) {
  EXPECT_EQ(soloff_terms(2).size(), 19u);
  EXPECT_EQ(soloff_terms(3).size(), 20u);
  for (const Monomial& m : soloff_terms(2)) {
    EXPECT_LE(m.x + m.y + m.z, 3);
    EXPECT_LE(m.y, 2);
  }
}

TEST(PolynomialCamera, JacobianMatchesFiniteDifferences) {
  const PolynomialCamera cam = fitted_polynomial(rig_camera(0.2, 0.48, -0.03), 3);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> x(-0.03, 0.03), y(0.0, 0.05), z(0.05, 0.95);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3d w(x(rng), y(rng), z(rng));
    const Eigen::Matrix<double, 2, 3> j = cam.project_jacobian(w);
    for (int a = 0; a < 3; ++a) {
      const double h = 1e-6;
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[a] = h;
      const Eigen::Vector2d numeric = (cam.project(w + e) - cam.project(w - e)) / (2 * h);
      // Central differences of a cubic: truncation ~h², rounding ~1e-16·|u|/h.
      EXPECT_LT((j.col(a) - numeric).norm(), 1e-5 * (1.0 + j.col(a).norm())) << a;
    }
  }
}

// The projection evaluates the terms in a fixed, unrolled order; the fit's design-matrix row
// (basis) evaluates them from the term list. Both orders give the same pixel to rounding.
TEST(PolynomialCamera, ProjectionIsTheCoefficientsTimesTheBasis) {
  for (int order : {2, 3}) {
    const PolynomialCamera cam = fitted_polynomial(rig_camera(0.2, 0.48, -0.03), order);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> x(-0.04, 0.04), y(-0.005, 0.06), z(0.0, 1.0);
    for (int k = 0; k < 50; ++k) {
      const Eigen::Vector3d w(x(rng), y(rng), z(rng));
      const Eigen::Vector2d reference = cam.model().coefficients * cam.basis(w);
      EXPECT_LT((cam.project(w) - reference).norm(), 1e-9) << order;
      Eigen::Matrix<double, 2, 3> j;
      EXPECT_LT((cam.project(w, j) - reference).norm(), 1e-9) << order;
    }
  }
}

TEST(PolynomialCamera, FitsAPinholeCameraOverTheVolume) {
  // A 3rd-order polynomial represents the rig's lens and perspective well inside the volume it
  // was fitted on (the thesis' premise, §4.3).
  const PinholeCamera truth = rig_camera(0.5, 0.5, -0.02, 0.001);
  const PolynomialCamera cam = fitted_polynomial(truth, 2);
  double worst = 0.0;
  for (const auto& w : volume_points({0.004, 0.015, 0.045}))
    worst = std::max(worst, (cam.project(w) - *truth.project(w)).norm());
  // The model's own error, well below a dot centre's noise (0.05 px on the rig's images).
  EXPECT_LT(worst, 0.04);
}

TEST(LineOfSight, PassesThroughTheWorldPointForBothModels) {
  const PinholeCamera truth = rig_camera(0.8, 0.52, -0.03, 0.0015);
  const CameraModel models[] = {CameraModel(truth), CameraModel(fitted_polynomial(truth, 2))};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> x(-0.03, 0.03), y(0.0, 0.05), z(0.05, 0.95);
  for (const CameraModel& m : models) {
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector3d w(x(rng), y(rng), z(rng));
      const auto pixel = m.project(w);
      ASSERT_TRUE(pixel);
      // The point of the line of sight at the world point's height is the world point.
      const auto back = m.point_at_height(*pixel, w.y());
      ASSERT_TRUE(back) << enum_to_string(m.kind());
      EXPECT_LT((*back - w).norm(), kLineOfSightM) << enum_to_string(m.kind());
      // The polynomial's Newton iteration started near the answer (2 mm off): the same.
      if (const PolynomialCamera* poly = m.polynomial()) {
        const auto near = poly->point_at_height(*pixel, w.y(), {w.x() + 0.002, w.z() - 0.002});
        ASSERT_TRUE(near);
        EXPECT_LT((*near - w).norm(), kLineOfSightM);
      }
      if (m.kind() == CameraModelKind::pinhole) {
        const auto ray = m.line_of_sight(*pixel, {});
        ASSERT_TRUE(ray);
        const Eigen::Vector3d off =
            (w - ray->origin) - (w - ray->origin).dot(ray->direction) * ray->direction;
        EXPECT_LT(off.norm(), kLineOfSightM);
      }
    }
  }
}

TEST(EpipolarCurve, TheTrueMatchLiesOnTheCurve) {
  const PinholeCamera a = rig_camera(0.2, 0.48, -0.03, 0.001), b = rig_camera(0.8, 0.52, -0.03);
  const CameraModel pinholes[] = {CameraModel(a), CameraModel(b)};
  const CameraModel polynomials[] = {CameraModel(fitted_polynomial(a, 2)),
                                     CameraModel(fitted_polynomial(b, 2))};
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> x(-0.03, 0.03), y(0.0, 0.02), z(0.2, 0.8);
  const HeightRange range{0.0, 0.02};
  for (const CameraModel* pair : {pinholes, polynomials}) {
    for (int k = 0; k < 100; ++k) {
      const Eigen::Vector3d w(x(rng), y(rng), z(rng));
      const Eigen::Vector2d pa = *pair[0].project(w), pb = *pair[1].project(w);
      const EpipolarCurve curve = epipolar_curve(pair[0], pa, pair[1], range);
      ASSERT_EQ(curve.pixels.size(), 33u);
      const auto d = epipolar_distance(pair[0], pa, pair[1], pb, curve);
      ASSERT_TRUE(d);
      EXPECT_LT(d->distance_px, kEpipolarPx) << enum_to_string(pair[0].kind());
      EXPECT_NEAR(d->height_m, w.y(), 1e-4);
      // A point a pixel off the match is a pixel off the curve (the curve is near straight).
      const auto off = epipolar_distance(pair[0], pa, pair[1], pb + Eigen::Vector2d(0, 1), curve);
      EXPECT_GT(off->distance_px, 0.5);
    }
  }
}

TEST(PinholeFit, BundleProjectionIsTheCameraProjection) {
  const PinholeCamera cam = rig_camera(0.2, 0.48, -0.05, 0.002);
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> x(-0.04, 0.04), y(0.0, 0.06), z(0.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d w(x(rng), y(rng), z(rng));
    EXPECT_LT((project_with_parameters(cam, w) - *cam.project(w)).norm(), 1e-9);
  }
}

TEST(PinholeFit, DltRecoversAnUndistortedCamera) {
  const PinholeCamera truth = rig_camera(0.8, 0.52, 0.0);
  CameraIntrinsics in = truth.intrinsics();
  in.k2 = 0.0;
  const PinholeCamera exact(in, truth.pose());
  const auto world = volume_points({0.009, 0.019, 0.034, 0.054});
  std::vector<Eigen::Vector2d> pixels;
  for (const auto& w : world) pixels.push_back(*exact.project(w));
  const auto dlt = dlt_camera(world, pixels, 1024, 128);
  ASSERT_TRUE(dlt);
  for (const auto& w : world) EXPECT_LT((*dlt->project(w) - *exact.project(w)).norm(), 1e-5);
  EXPECT_NEAR(dlt->intrinsics().focal_px(), exact.intrinsics().focal_px(), 1e-3);
  EXPECT_LT((dlt->pose().centre() - exact.pose().centre()).norm(), 1e-6);
}

TEST(PinholeFit, BundleAdjustmentRecoversPlacementErrors) {
  // Three cameras see four placements, three of them off by up to 0.5 mm and 2 mrad; exact
  // observations, so the fit must return the errors themselves.
  const std::vector<PinholeCamera> truth = {
      rig_camera(0.2, 0.48, -0.03), rig_camera(0.5, 0.5, -0.02), rig_camera(0.8, 0.52, -0.03)};
  const std::vector<double> heights = {0.009, 0.019, 0.034, 0.054};
  std::vector<PlacementPose> true_poses(4), start_poses(4);
  const Eigen::Vector3d shifts[] = {
      {0, 0, 0}, {0.4e-3, -0.3e-3, 0.5e-3}, {-0.2e-3, 0.45e-3, -0.35e-3}, {0.3e-3, 0.2e-3, 0.1e-3}};
  const Eigen::Vector3d turns[] = {
      {0, 0, 0}, {1e-3, 0, -2e-3}, {0, 1.5e-3, 0}, {-1e-3, 1e-3, 1e-3}};
  for (std::size_t p = 0; p < 4; ++p) {
    true_poses[p].pivot = start_poses[p].pivot = {0.0, heights[p], 0.5};
    true_poses[p].translation = shifts[p];
    true_poses[p].rotation = turns[p];
    start_poses[p].fixed = true_poses[p].fixed = p == 0;
  }
  std::vector<Observation> obs;
  for (std::size_t c = 0; c < 3; ++c) {
    for (std::size_t p = 0; p < 4; ++p) {
      for (const auto& w : volume_points({heights[p]})) {
        const auto px = truth[c].project(true_poses[p].apply(w));
        if (px && truth[c].in_image(*px)) obs.push_back({c, p, w, *px, true});
      }
    }
  }
  std::vector<PinholeCamera> start;
  for (std::size_t c = 0; c < 3; ++c) {
    std::vector<Eigen::Vector3d> w;
    std::vector<Eigen::Vector2d> px;
    for (const auto& o : obs) {
      if (o.camera == c) w.push_back(o.nominal), px.push_back(o.pixel);
    }
    start.push_back(*dlt_camera(w, px, 1024, 128));
  }
  BundleOptions bo;
  const BundleResult r = bundle_adjust(obs, start, start_poses, bo);
  EXPECT_EQ(r.outliers, 0u);
  for (std::size_t p = 1; p < 4; ++p) {
    EXPECT_LT((r.placements[p].translation - shifts[p]).norm(), 1e-7) << p;
    EXPECT_LT((r.placements[p].rotation - turns[p]).norm(), 1e-6) << p;
  }
  for (const auto& o : obs)
    EXPECT_LT(
        (*r.cameras[o.camera].project(r.placements[o.placement].apply(o.nominal)) - o.pixel).norm(),
        1e-6);
}

TEST(PolynomialFit, ReportsAndDropsOutliers) {
  const PinholeCamera truth = rig_camera(0.5, 0.5, -0.02);
  const auto world = volume_points({0.009, 0.019, 0.034, 0.054});
  std::vector<Eigen::Vector2d> pixels;
  std::mt19937 rng(8);
  std::normal_distribution<double> noise(0.0, 0.05);
  for (const auto& w : world)
    pixels.push_back(*truth.project(w) + Eigen::Vector2d(noise(rng), noise(rng)));
  const std::size_t bad[] = {7, 300, 801, 1100, 1239};
  for (std::size_t k : bad) pixels[k] += Eigen::Vector2d(3.0, -2.0);  // misplaced dots
  const PolynomialFit f = fit_polynomial(world, pixels, 1024, 128, {});
  ASSERT_TRUE(f.camera);
  EXPECT_EQ(f.outliers, 5u);
  for (std::size_t k : bad) EXPECT_FALSE(f.used[k]) << k;
  double worst = 0.0;
  for (const auto& w : volume_points({0.012, 0.04}))
    worst = std::max(worst, (f.camera->project(w) - *truth.project(w)).norm());
  EXPECT_LT(worst, 0.1);  // the outliers did not pull the fit
}

TEST(PolynomialFit, TwoTiltedPlatesDoNotDetermineIt) {
  // Tilted plates give every dot a height of its own, yet y² is exactly a polynomial of the
  // in-plane coordinates on two planes: the fit must refuse, not return a wild polynomial.
  std::vector<Eigen::Vector3d> world = volume_points({0.009, 0.054});
  for (auto& w : world) w.y() += 1e-3 * (w.z() - 0.5);
  const PinholeCamera truth = rig_camera(0.5, 0.5, -0.02);
  std::vector<Eigen::Vector2d> pixels;
  for (const auto& w : world) pixels.push_back(*truth.project(w));
  const PolynomialFit f = fit_polynomial(world, pixels, 1024, 128, {});
  EXPECT_FALSE(f.camera);
  EXPECT_NE(f.problem.find("too few planes"), std::string::npos) << f.problem;
}

TEST(PolynomialFit, TooFewHeightsSayWhy) {
  const auto world = volume_points({0.009, 0.019});
  std::vector<Eigen::Vector2d> pixels(world.size(), Eigen::Vector2d::Zero());
  const PolynomialFit f = fit_polynomial(world, pixels, 1024, 128, {});
  EXPECT_FALSE(f.camera);
  EXPECT_NE(f.problem.find("2 heights"), std::string::npos) << f.problem;
}

}  // namespace
}  // namespace chutelab::calib
