#include "chutelab/core/polynomial_camera.hpp"

#include <Eigen/LU>
#include <cmath>

#include "chutelab/core/error.hpp"

namespace chutelab {

std::vector<Monomial> soloff_terms(int height_order) {
  CHUTELAB_ASSERT(height_order == 2 || height_order == 3);
  std::vector<Monomial> terms;
  for (int degree = 0; degree <= 3; ++degree) {
    for (int px = degree; px >= 0; --px) {
      for (int pz = degree - px; pz >= 0; --pz) {
        const int py = degree - px - pz;
        if (py <= height_order) terms.push_back({px, py, pz});
      }
    }
  }
  return terms;
}

PolynomialCamera::PolynomialCamera(PolynomialCameraModel model)
    : model_(std::move(model)), terms_(soloff_terms(model_.height_order)) {
  CHUTELAB_ASSERT(model_.coefficients.cols() == static_cast<Eigen::Index>(terms_.size()));
  CHUTELAB_ASSERT((model_.scale.array() > 0.0).all());
}

namespace {

// Powers 0..3 of each normalised coordinate.
std::array<std::array<double, 4>, 3> powers(const Eigen::Vector3d& n) {
  std::array<std::array<double, 4>, 3> p{};
  for (int a = 0; a < 3; ++a) {
    p[a][0] = 1.0;
    for (int k = 1; k < 4; ++k) p[a][k] = p[a][k - 1] * n[a];
  }
  return p;
}

}  // namespace

Eigen::VectorXd PolynomialCamera::basis(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d n = (world - model_.centre).cwiseQuotient(model_.scale);
  const auto p = powers(n);
  Eigen::VectorXd b(static_cast<Eigen::Index>(terms_.size()));
  for (std::size_t t = 0; t < terms_.size(); ++t)
    b[static_cast<Eigen::Index>(t)] = p[0][terms_[t].x] * p[1][terms_[t].y] * p[2][terms_[t].z];
  return b;
}

Eigen::Vector2d PolynomialCamera::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d n = (world - model_.centre).cwiseQuotient(model_.scale);
  const auto p = powers(n);
  // Plain loops: at most 20 terms, and GCC 12 misreads Eigen's dynamic AVX-512 products.
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  for (std::size_t t = 0; t < terms_.size(); ++t) {
    const double b = p[0][terms_[t].x] * p[1][terms_[t].y] * p[2][terms_[t].z];
    uv.x() += model_.coefficients(0, static_cast<Eigen::Index>(t)) * b;
    uv.y() += model_.coefficients(1, static_cast<Eigen::Index>(t)) * b;
  }
  return uv;
}

Eigen::Matrix<double, 2, 3> PolynomialCamera::project_jacobian(const Eigen::Vector3d& world) const {
  Eigen::Matrix<double, 2, 3> j;
  project(world, j);
  return j;
}

Eigen::Vector2d PolynomialCamera::project(const Eigen::Vector3d& world,
                                          Eigen::Matrix<double, 2, 3>& jacobian) const {
  const Eigen::Vector3d n = (world - model_.centre).cwiseQuotient(model_.scale);
  const auto p = powers(n);
  // d(n^e)/dn = e·n^(e − 1), and 0 for e = 0: each term's gradient without a branch.
  std::array<std::array<double, 4>, 3> dp{};
  for (int a = 0; a < 3; ++a) {
    for (int e = 1; e < 4; ++e) dp[a][e] = e * p[a][e - 1];
  }
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 2, 3> j = Eigen::Matrix<double, 2, 3>::Zero();
  for (std::size_t t = 0; t < terms_.size(); ++t) {
    const Monomial& m = terms_[t];
    const double bx = p[0][m.x], by = p[1][m.y], bz = p[2][m.z];
    const double b = bx * by * bz;
    const double d[3] = {dp[0][m.x] * by * bz, bx * dp[1][m.y] * bz, bx * by * dp[2][m.z]};
    const double cu = model_.coefficients(0, static_cast<Eigen::Index>(t));
    const double cv = model_.coefficients(1, static_cast<Eigen::Index>(t));
    uv.x() += cu * b;
    uv.y() += cv * b;
    for (int a = 0; a < 3; ++a) {
      j(0, a) += cu * d[a];
      j(1, a) += cv * d[a];
    }
  }
  for (int a = 0; a < 3; ++a) j.col(a) /= model_.scale[a];
  jacobian = j;
  return uv;
}

std::optional<Eigen::Vector3d> PolynomialCamera::point_at_height(const Eigen::Vector2d& pixel,
                                                                 double y) const {
  return point_at_height(pixel, y, Eigen::Vector2d(model_.centre.x(), model_.centre.z()));
}

std::optional<Eigen::Vector3d> PolynomialCamera::point_at_height(
    const Eigen::Vector2d& pixel, double y, const Eigen::Vector2d& start_xz) const {
  Eigen::Vector3d w(start_xz.x(), y, start_xz.y());
  constexpr double kConvergedPx = 1e-10;  // far below any image measurement
  Eigen::Matrix<double, 2, 3> j;
  Eigen::Vector2d r = project(w, j) - pixel;
  double residual_norm = r.norm();
  for (int iteration = 0; iteration < 100; ++iteration) {
    if (residual_norm < kConvergedPx) return w;
    Eigen::Matrix2d jxz;
    jxz << j(0, 0), j(0, 2), j(1, 0), j(1, 2);
    const double det = jxz.determinant();
    if (!std::isfinite(det) || std::abs(det) < 1e-12 * jxz.squaredNorm()) return std::nullopt;
    const Eigen::Vector2d step = jxz.inverse() * r;
    // Backtracking keeps the iteration from leaving the volume where the cubic folds over. The
    // trial's Jacobian comes with its pixel: an accepted trial is the next iteration's point.
    double t = 1.0;
    for (; t > 1e-4; t *= 0.5) {
      const Eigen::Vector3d trial(w.x() - t * step.x(), y, w.z() - t * step.y());
      Eigen::Matrix<double, 2, 3> trial_j;
      const Eigen::Vector2d trial_r = project(trial, trial_j) - pixel;
      const double norm = trial_r.norm();
      if (norm < residual_norm) {
        w = trial;
        r = trial_r;
        j = trial_j;
        residual_norm = norm;
        break;
      }
    }
    if (t <= 1e-4) break;
  }
  if (residual_norm < 1e-8) return w;
  return std::nullopt;
}

}  // namespace chutelab
