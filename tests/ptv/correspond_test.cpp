// Correspondence and triangulation (ptv/correspond.hpp) with the rig's three cameras, whose
// centres lie on one line along the chute: exact images, ambiguous sets, recovery of a merged
// image at a prediction.
#include <gtest/gtest.h>

#include <random>

#include "chutelab/calib/polynomial_fit.hpp"
#include "chutelab/core/triangulation.hpp"
#include "chutelab/ptv/correspond.hpp"
#include "rig_cameras.hpp"

namespace chutelab::ptv {
namespace {

class RigMatch : public ::testing::Test {
 protected:
  RigMatch() : models_(testing::rig_camera_models()) {
    for (const CameraModel& m : models_) cams_.push_back(&m);
  }
  // The images of the points in every camera, in a shuffled order per camera.
  std::vector<Particles2D> images(const std::vector<Eigen::Vector3d>& points, unsigned seed) {
    std::vector<Particles2D> out(cams_.size());
    std::mt19937 rng(seed);
    for (std::size_t c = 0; c < cams_.size(); ++c) {
      std::vector<std::size_t> order(points.size());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::shuffle(order.begin(), order.end(), rng);
      for (std::size_t i : order) {
        const auto p = cams_[c]->project(points[i]);
        out[c].push_back(p->x(), p->y(), 100.0f, 500.0f, static_cast<std::int32_t>(i));
      }
    }
    return out;
  }
  std::vector<CameraModel> models_;
  std::vector<const CameraModel*> cams_;
};

// The table interpolates each camera's crossings of a height between nodes 8 px apart. For a
// polynomial fitted to a rig camera, the crossing it gives for any pixel images within
// 0.005 px of that pixel (the bilinear error, h²/8 × the map's curvature: about 0.002 px here,
// and 0.009 px with 16 px cells), a seventh of the centres' own noise; at a node, and off the
// grid where Newton's method takes over, it is the crossing found from the volume's centre.
TEST(HeightCrossings, InterpolatedCrossingsImageWithinAFewThousandthsOfAPixel) {
  const CameraModel pinhole = testing::rig_camera_models()[0];  // a copy: the vector is a temporary
  std::vector<Eigen::Vector3d> world;
  std::vector<Eigen::Vector2d> pixels;
  for (double y : {0.0, 0.003, 0.006, 0.009})
    for (double x = -0.035; x <= 0.035; x += 0.007)
      for (double z = 0.0; z <= 0.4; z += 0.01) {
        const auto p = pinhole.project({x, y, z});
        if (p && pinhole.in_image(*p)) {
          world.emplace_back(x, y, z);
          pixels.push_back(*p);
        }
      }
  calib::PolynomialFitOptions fo;
  fo.height_order = 2;
  const calib::PolynomialFit fit = calib::fit_polynomial(world, pixels, 1024, 128, fo);
  ASSERT_TRUE(fit.camera) << fit.problem;
  const CameraModel model(*fit.camera);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2.0, 1026.0), v(-2.0, 130.0);
  for (double y : {0.0, 0.009}) {
    const HeightCrossings table(model, y);
    int interpolated = 0;
    for (int k = 0; k < 1000; ++k) {
      const bool node = k < 4;
      const Eigen::Vector2d pixel =
          node ? Eigen::Vector2d(8.0 * k, 32.0) : Eigen::Vector2d(u(rng), v(rng));
      const auto fast = table.at(pixel), slow = model.point_at_height(pixel, y);
      ASSERT_EQ(fast.has_value(), slow.has_value()) << pixel.transpose();
      if (!fast) continue;
      EXPECT_DOUBLE_EQ(fast->y(), y);
      const bool off_grid =
          pixel.x() < 0.0 || pixel.y() < 0.0 || pixel.x() >= 1024.0 || pixel.y() >= 128.0;
      if (node || off_grid) {
        EXPECT_LT((*fast - *slow).norm(), 1e-9) << pixel.transpose();
      } else {
        ++interpolated;
        EXPECT_LT((*model.project(*fast) - pixel).norm(), 0.005) << pixel.transpose();
      }
    }
    EXPECT_GT(interpolated, 900);
  }
}

// 400 tracers over the chute at the bed's heights, images exact to float precision: every one
// found, at its position, none invented.
TEST_F(RigMatch, ExactImagesGiveEveryParticleAndNoGhost) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(-0.037, 0.037), y(0.0015, 0.008), z(0.02, 0.98);
  std::vector<Eigen::Vector3d> points;
  while (points.size() < 400) {
    const Eigen::Vector3d p(x(rng), y(rng), z(rng));
    bool apart = true;
    for (const auto& q : points) apart = apart && (p - q).norm() >= 0.003;
    if (apart) points.push_back(p);
  }
  const Correspondence corr(cams_, CorrespondenceOptions{});
  CorrespondenceStats st;
  const Particles3D found = corr.match(images(points, 1), &st);
  EXPECT_EQ(found.size(), points.size());
  EXPECT_EQ(st.triplets, points.size());
  std::size_t matched = 0;
  for (std::size_t i = 0; i < found.size(); ++i) {
    double best = INFINITY;
    for (const auto& p : points) best = std::min(best, (found.position[i] - p).norm());
    // Float pixels (1e-5 px) are a micrometre or less in the chute.
    EXPECT_LT(best, 2e-6);
    matched += best < 2e-6;
    EXPECT_LT(found.residual_px[i], 1e-3);
  }
  EXPECT_EQ(matched, points.size());
}

// Two tracers in the cameras' common epipolar plane (x = 0), and a third image in the middle
// camera exactly where the ghost of the crossed pair (first camera's image of one, last
// camera's of the other) would be seen: each tracer's images now belong to two exact sets.
// Neither is guessed; the ghost is not reconstructed.
TEST_F(RigMatch, AmbiguousSetsAreRefusedNotGuessed) {
  const Eigen::Vector3d p1(0.0, 0.004, 0.50), p2(0.0, 0.002, 0.4975);
  std::vector<Particles2D> im = images({p1, p2}, 2);
  // The ghost: where the lines of sight of p1 in camera 0 and p2 in camera 2 meet.
  const std::vector<const CameraModel*> pair{cams_[0], cams_[2]};
  const std::vector<Eigen::Vector2d> px{*cams_[0]->project(p1), *cams_[2]->project(p2)};
  const auto ghost = triangulate(pair, px, HeightRange{});
  ASSERT_TRUE(ghost);
  ASSERT_LT(ghost->rms_px, 1e-6);
  ASSERT_GT(ghost->world.y(), 0.0);
  ASSERT_LT(ghost->world.y(), 0.02);  // inside the measured volume: a real candidate
  const auto g = cams_[1]->project(ghost->world);
  im[1].push_back(g->x(), g->y(), 100.0f, 500.0f, 9);
  CorrespondenceStats st;
  const Particles3D found = Correspondence(cams_, CorrespondenceOptions{}).match(im, &st);
  EXPECT_GE(st.ambiguous, 2u);
  for (std::size_t i = 0; i < found.size(); ++i)
    EXPECT_GT((found.position[i] - ghost->world).norm(), 1e-4) << "the ghost was taken";
  // Without the third image the same two tracers are found.
  EXPECT_EQ(Correspondence(cams_, CorrespondenceOptions{}).match(images({p1, p2}, 2)).size(), 2u);
}

// Two tracers that one camera sees as a single image (the second's is missing there): the
// correspondence uses that image once, so one tracer is lost; at a track's prediction the
// merged image is shared and the tracer recovered from the other two cameras.
TEST_F(RigMatch, MergedImageIsRecoveredAtAPrediction) {
  const Eigen::Vector3d p1(0.01, 0.004, 0.30), p2(0.0103, 0.004, 0.3022);
  std::vector<Particles2D> im = images({p1, p2}, 3);
  // Camera 1 merges them: one image at their mean.
  Particles2D merged;
  const Eigen::Vector2d m = 0.5 * (*cams_[1]->project(p1) + *cams_[1]->project(p2));
  merged.push_back(m.x(), m.y(), 100.0f, 1000.0f, 0);
  im[1] = merged;
  CorrespondenceOptions o;
  o.max_residual_px = 0.6;
  const Correspondence corr(cams_, o);
  Particles3D found = corr.match(im);
  const std::size_t before = found.size();
  EXPECT_LE(before, 1u);
  std::vector<std::uint8_t> recovered;
  const std::vector<Eigen::Vector3d> predicted{p1 + Eigen::Vector3d(0, 0, 2e-4),
                                               p2 - Eigen::Vector3d(0, 0, 2e-4)};
  recover_at_predictions(corr, im, predicted, 1e-3, 2.0, found, recovered);
  ASSERT_EQ(found.size(), 2u);
  for (const Eigen::Vector3d& p : {p1, p2}) {
    double best = INFINITY;
    for (std::size_t i = 0; i < found.size(); ++i)
      best = std::min(best, (found.position[i] - p).norm());
    EXPECT_LT(best, 3e-4);
  }
  EXPECT_EQ(static_cast<std::size_t>(std::count(recovered.begin(), recovered.end(), 1)),
            2 - before);
}

}  // namespace
}  // namespace chutelab::ptv
