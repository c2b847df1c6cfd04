// Triangulation (core/triangulation.hpp) on exact images of three cameras in a line along the
// chute, as the PTV rig stands: the refinement's written-out Cholesky against the truth, and a
// system it cannot factor left to the pivoting solver.
#include "chutelab/core/triangulation.hpp"

#include <gtest/gtest.h>

#include <random>

#include "chutelab/core/camera.hpp"

namespace chutelab {
namespace {

std::vector<CameraModel> line_of_cameras(std::span<const double> along_m) {
  std::vector<CameraModel> out;
  for (const double z : along_m) {
    CameraIntrinsics in;
    in.focal_length_m = 0.028;
    in.pixel_pitch_m = 1.7e-5;
    in.width_px = 1024;
    in.height_px = 128;
    in.cx_px = 511.5;
    in.cy_px = 63.5;
    in.k1 = -0.02;
    out.emplace_back(PinholeCamera(in, look_at({0.0, 1.65, z}, {0.0, 0.0, 0.5}, {1.0, 0.0, 0.0})));
  }
  return out;
}

// Points of the flowing layer, started 1 mm off: the intersection to 10⁻⁹ m. The residual is
// the one before the last step, which moves the images by less than 10⁻³ px.
// The outer cameras see 1 mm of height as 0.18 px of parallax, so the system is a hundred times
// stiffer across the chute than in height: what a careless 3 × 3 solve would get wrong.
TEST(Triangulation, RefinementFindsTheIntersection) {
  const double along[] = {0.2, 0.5, 0.8};
  const std::vector<CameraModel> models = line_of_cameras(along);
  const std::vector<const CameraModel*> cams = {&models[0], &models[1], &models[2]};
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> x(-0.035, 0.035), y(0.0, 0.02), z(0.05, 0.95),
      off(-1e-3, 1e-3);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d truth(x(rng), y(rng), z(rng));
    std::vector<Eigen::Vector2d> px;
    for (const CameraModel* c : cams) px.push_back(*c->project(truth));
    const auto t =
        refine_triangulation(cams, px, truth + Eigen::Vector3d(off(rng), off(rng), off(rng)));
    ASSERT_TRUE(t) << i;
    EXPECT_LT((t->world - truth).norm(), 1e-9) << i;
    EXPECT_LT(t->rms_px, 1e-3) << i;
  }
}

// Two cameras at one place see the point along one line: JᵀJ is singular in depth, Cholesky
// refuses it, and the pivoting solver still returns a finite point on the line of sight.
TEST(Triangulation, ParallelLinesOfSightStayFinite) {
  const double along[] = {0.5, 0.5};
  const std::vector<CameraModel> models = line_of_cameras(along);
  const std::vector<const CameraModel*> cams = {&models[0], &models[1]};
  const Eigen::Vector3d truth(0.01, 0.005, 0.52);
  const std::vector<Eigen::Vector2d> px = {*models[0].project(truth), *models[1].project(truth)};
  const auto t = refine_triangulation(cams, px, truth + Eigen::Vector3d(1e-3, 0.0, 0.0));
  ASSERT_TRUE(t);
  EXPECT_TRUE(t->world.allFinite());
  EXPECT_LT(t->rms_px, 1e-3);
}

}  // namespace
}  // namespace chutelab
