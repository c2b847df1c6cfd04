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

// JᵀJ·step = Jᵀr for 3 unknowns by Cholesky, written out: JᵀJ is positive definite wherever
// two cameras see the point from different directions. Eigen's pivoting LDLT took a tenth of
// the PTV correspondence's time; it is kept for a system Cholesky cannot factor (the lines of
// sight nearly parallel, or a NaN).
Eigen::Vector3d solve_normal_equations(const NormalEquations& n) {
  const Eigen::Matrix3d& a = n.jtj;
  // Every pivot must stand clear of rounding at the matrix's scale: one positive by rounding
  // alone would give a step along the near-null direction (the rig's height).
  const double floor = 1e-12 * a.diagonal().maxCoeff();
  const double l00 = a(0, 0);
  if (l00 > floor) {
    const double r0 = std::sqrt(l00), l10 = a(1, 0) / r0, l20 = a(2, 0) / r0;
    const double d1 = a(1, 1) - l10 * l10;
    if (d1 > floor) {
      const double r1 = std::sqrt(d1), l21 = (a(2, 1) - l20 * l10) / r1;
      const double d2 = a(2, 2) - l20 * l20 - l21 * l21;
      if (d2 > floor) {
        const double r2 = std::sqrt(d2);
        // L·y = b, then Lᵀ·x = y.
        const double y0 = n.jtr[0] / r0, y1 = (n.jtr[1] - l10 * y0) / r1,
                     y2 = (n.jtr[2] - l20 * y0 - l21 * y1) / r2;
        const double x2 = y2 / r2, x1 = (y1 - l21 * x2) / r1, x0 = (y0 - l10 * x1 - l20 * x2) / r0;
        return {x0, x1, x2};
      }
    }
  }
  return a.ldlt().solve(n.jtr);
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
    const Eigen::Vector3d step = solve_normal_equations(at_x);
    // A step that moves the images (|J·step|² over the cameras) by less than 10⁻³ px is in the
    // linear regime: taken without checking its residuals, which would cost a projection per
    // camera, and the last. The RMS kept is the one before it, larger by less than 10⁻³ px.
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
