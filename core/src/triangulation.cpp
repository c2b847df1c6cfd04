#include "chutelab/core/triangulation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

#include "chutelab/core/error.hpp"

namespace chutelab {

namespace {

double reprojection_rms(std::span<const CameraModel* const> cameras,
                        std::span<const Eigen::Vector2d> pixels, const Eigen::Vector3d& x) {
  double sum = 0.0;
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    const auto p = cameras[k]->project(x);
    if (!p) return INFINITY;
    sum += (*p - pixels[k]).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(cameras.size()));
}

}  // namespace

std::optional<Triangulated> triangulate(std::span<const CameraModel* const> cameras,
                                        std::span<const Eigen::Vector2d> pixels,
                                        const HeightRange& range) {
  CHUTELAB_ASSERT(cameras.size() == pixels.size());
  // Σ (I − d dᵀ)(X − o) = 0: the point nearest every line in the least-squares sense.
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  int rays = 0;
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    const auto ray = cameras[k]->line_of_sight(pixels[k], range);
    if (!ray) continue;
    const Eigen::Matrix3d p =
        Eigen::Matrix3d::Identity() - ray->direction * ray->direction.transpose();
    a += p;
    b += p * ray->origin;
    ++rays;
  }
  if (rays < 2) return std::nullopt;
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(a);
  if (lu.rank() < 3) return std::nullopt;
  return refine_triangulation(cameras, pixels, lu.solve(b));
}

std::optional<Triangulated> refine_triangulation(std::span<const CameraModel* const> cameras,
                                                 std::span<const Eigen::Vector2d> pixels,
                                                 const Eigen::Vector3d& start) {
  CHUTELAB_ASSERT(cameras.size() == pixels.size());
  Eigen::Vector3d x = start;
  double rms = reprojection_rms(cameras, pixels, x);
  if (!std::isfinite(rms)) return std::nullopt;
  // Gauss–Newton on the pixel residuals, kept only while it lowers them.
  for (int iteration = 0; iteration < 10; ++iteration) {
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < cameras.size(); ++k) {
      const auto p = cameras[k]->project(x);
      if (!p) return std::nullopt;
      const Eigen::Matrix<double, 2, 3> j = cameras[k]->project_jacobian(x);
      jtj += j.transpose() * j;
      jtr += j.transpose() * (*p - pixels[k]);
    }
    const Eigen::Vector3d step = jtj.ldlt().solve(jtr);
    const Eigen::Vector3d trial = x - step;
    const double trial_rms = reprojection_rms(cameras, pixels, trial);
    if (!(trial_rms < rms)) break;
    x = trial;
    // A nanometre step, or no gain left: the rest is rounding.
    const bool converged = rms - trial_rms < 1e-12 || step.norm() < 1e-9;
    rms = trial_rms;
    if (converged) break;
  }
  return Triangulated{x, rms};
}

}  // namespace chutelab
