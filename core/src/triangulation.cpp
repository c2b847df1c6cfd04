#include "chutelab/core/triangulation.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

#include "chutelab/core/error.hpp"

namespace chutelab {

namespace {

// The Gauss–Newton system at x: JᵀJ, Jᵀr and the sum of squared pixel residuals; false if a
// camera cannot image x.
struct NormalEquations {
  Eigen::Matrix3d jtj;
  Eigen::Vector3d jtr;
  double squared = 0.0;
};

bool normal_equations(std::span<const CameraModel* const> cameras,
                      std::span<const Eigen::Vector2d> pixels, const Eigen::Vector3d& x,
                      NormalEquations& n) {
  n.jtj.setZero();
  n.jtr.setZero();
  n.squared = 0.0;
  Eigen::Matrix<double, 2, 3> j;
  for (std::size_t k = 0; k < cameras.size(); ++k) {
    const auto p = cameras[k]->project(x, j);
    if (!p) return false;
    const Eigen::Vector2d r = *p - pixels[k];
    n.jtj += j.transpose() * j;
    n.jtr += j.transpose() * r;
    n.squared += r.squaredNorm();
  }
  return true;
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
  NormalEquations at_x, at_trial;
  if (!normal_equations(cameras, pixels, x, at_x)) return std::nullopt;
  const auto rms_of = [&](const NormalEquations& n) {
    return std::sqrt(n.squared / static_cast<double>(cameras.size()));
  };
  double rms = rms_of(at_x);
  if (!std::isfinite(rms)) return std::nullopt;
  // Gauss–Newton on the pixel residuals, kept only while it lowers them. A trial's system is
  // built with its residuals, so an accepted trial costs no second pass over the cameras.
  for (int iteration = 0; iteration < 10; ++iteration) {
    const Eigen::Vector3d step = at_x.jtj.ldlt().solve(at_x.jtr);
    // A step that moves the images (|J·step|² over the cameras) by less than 10⁻³ px is in the
    // linear regime: taken without checking its residuals, which would cost a projection per
    // camera, and the last. The RMS kept is the one before it, larger by ~10⁻⁶ px at most.
    if (step.dot(at_x.jtj * step) < 1e-6 * static_cast<double>(cameras.size())) {
      x -= step;
      break;
    }
    const Eigen::Vector3d trial = x - step;
    if (!normal_equations(cameras, pixels, trial, at_trial)) break;
    const double trial_rms = rms_of(at_trial);
    if (!(trial_rms < rms)) break;
    // |J·step|² summed over the cameras: how far the step moved the images. Below 10⁻⁴ px the
    // next step is far smaller still (the residuals are small and the cameras nearly linear
    // over such a step): done, in pixels rather than metres, at any scale of the scene.
    const double moved_px2 = step.dot(at_x.jtj * step);
    x = trial;
    std::swap(at_x, at_trial);
    const bool converged =
        rms - trial_rms < 1e-12 || moved_px2 < 1e-8 * static_cast<double>(cameras.size());
    rms = trial_rms;
    if (converged) break;
  }
  return Triangulated{x, rms};
}

}  // namespace chutelab
