#include "chutelab/calib/polynomial_fit.hpp"

#include <ceres/ceres.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <set>

#include "chutelab/calib/robust.hpp"

namespace chutelab::calib {

namespace {

// One point's image residual, linear in the coefficients: its Jacobian is the basis row.
class PolynomialResidual : public ceres::CostFunction {
 public:
  PolynomialResidual(Eigen::VectorXd basis, Eigen::Vector2d pixel)
      : basis_(std::move(basis)), pixel_(pixel) {
    set_num_residuals(2);
    mutable_parameter_block_sizes()->push_back(static_cast<std::int32_t>(basis_.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<std::int32_t>(basis_.size()));
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Index t = basis_.size();
    double u = 0, v = 0;
    for (Eigen::Index k = 0; k < t; ++k) u += parameters[0][k] * basis_[k];
    for (Eigen::Index k = 0; k < t; ++k) v += parameters[1][k] * basis_[k];
    residuals[0] = u - pixel_.x();
    residuals[1] = v - pixel_.y();
    if (jacobians) {
      for (int block = 0; block < 2; ++block) {
        if (!jacobians[block]) continue;
        // Row-major 2 × t: residual `block` depends on its own coefficients only.
        for (Eigen::Index k = 0; k < t; ++k) {
          jacobians[block][k] = block == 0 ? basis_[k] : 0.0;
          jacobians[block][t + k] = block == 1 ? basis_[k] : 0.0;
        }
      }
    }
    return true;
  }

 private:
  Eigen::VectorXd basis_;
  Eigen::Vector2d pixel_;
};

PolynomialCameraModel normalised_model(const std::vector<Eigen::Vector3d>& world, int width_px,
                                       int height_px, int height_order) {
  Eigen::Vector3d lo = world.front(), hi = world.front();
  for (const auto& w : world) lo = lo.cwiseMin(w), hi = hi.cwiseMax(w);
  PolynomialCameraModel m;
  m.width_px = width_px;
  m.height_px = height_px;
  m.height_order = height_order;
  m.centre = 0.5 * (lo + hi);
  m.scale = (0.5 * (hi - lo)).cwiseMax(Eigen::Vector3d::Constant(1e-6));
  m.coefficients.setZero(2, static_cast<Eigen::Index>(soloff_terms(height_order).size()));
  return m;
}

// Linear least squares of the used points, by column-pivoting QR; false if the points do not
// determine every term (two tilted plates give y² exactly in the in-plane terms).
bool linear_start(PolynomialCameraModel& m, const std::vector<Eigen::Vector3d>& world,
                  const std::vector<Eigen::Vector2d>& pixels, const std::vector<bool>& used) {
  const PolynomialCamera shape(m);
  const auto n = static_cast<Eigen::Index>(std::count(used.begin(), used.end(), true));
  Eigen::MatrixXd a(n, m.coefficients.cols());
  Eigen::MatrixXd b(n, 2);
  Eigen::Index row = 0;
  for (std::size_t k = 0; k < world.size(); ++k) {
    if (!used[k]) continue;
    a.row(row) = shape.basis(world[k]).transpose();
    b.row(row) = pixels[k].transpose();
    ++row;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  // Columns of normalised powers are O(1): a relative pivot of 1e-9 is a lost direction.
  qr.setThreshold(1e-9);
  if (qr.rank() < a.cols()) return false;
  m.coefficients = qr.solve(b).transpose();
  return true;
}

std::vector<Eigen::Vector2d> residuals_of(const PolynomialCamera& c,
                                          const std::vector<Eigen::Vector3d>& world,
                                          const std::vector<Eigen::Vector2d>& pixels) {
  std::vector<Eigen::Vector2d> r(world.size());
  for (std::size_t k = 0; k < world.size(); ++k) r[k] = c.project(world[k]) - pixels[k];
  return r;
}

double used_sigma(const std::vector<Eigen::Vector2d>& r, const std::vector<bool>& used) {
  std::vector<double> c;
  for (std::size_t k = 0; k < r.size(); ++k) {
    if (used[k]) c.push_back(r[k].x()), c.push_back(r[k].y());
  }
  return robust_sigma(c);
}

void huber_refinement(PolynomialCameraModel& m, const std::vector<Eigen::Vector3d>& world,
                      const std::vector<Eigen::Vector2d>& pixels, const std::vector<bool>& used,
                      double huber_px) {
  const PolynomialCamera shape(m);
  Eigen::VectorXd cu = m.coefficients.row(0).transpose(), cv = m.coefficients.row(1).transpose();
  ceres::Problem problem;
  for (std::size_t k = 0; k < world.size(); ++k) {
    if (!used[k]) continue;
    problem.AddResidualBlock(new PolynomialResidual(shape.basis(world[k]), pixels[k]),
                             new ceres::HuberLoss(huber_px), cu.data(), cv.data());
  }
  ceres::Solver::Options so;
  so.logging_type = ceres::SILENT;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  so.function_tolerance = 1e-14;
  so.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  m.coefficients.row(0) = cu.transpose();
  m.coefficients.row(1) = cv.transpose();
}

}  // namespace

PolynomialFit fit_polynomial(const std::vector<Eigen::Vector3d>& world,
                             const std::vector<Eigen::Vector2d>& pixels, int width_px,
                             int height_px, const PolynomialFitOptions& o) {
  PolynomialFit fit;
  const std::size_t terms = soloff_terms(o.height_order).size();
  std::set<double> heights;
  for (const auto& w : world) heights.insert(w.y());
  if (heights.size() < static_cast<std::size_t>(o.height_order + 1)) {
    fit.problem = "dots on " + std::to_string(heights.size()) +
                  " heights: a polynomial of height order " + std::to_string(o.height_order) +
                  " needs " + std::to_string(o.height_order + 1);
    return fit;
  }
  if (world.size() < 2 * terms) {
    fit.problem = std::to_string(world.size()) + " dots: the polynomial's " +
                  std::to_string(terms) + " terms need at least " + std::to_string(2 * terms);
    return fit;
  }
  PolynomialCameraModel m = normalised_model(world, width_px, height_px, o.height_order);
  fit.used.assign(world.size(), true);
  if (!linear_start(m, world, pixels, fit.used)) {
    fit.problem = "the dots do not determine the polynomial's " + std::to_string(terms) +
                  " terms: their heights span too few planes for height order " +
                  std::to_string(o.height_order);
    return fit;
  }
  for (int round = 0; round < 2; ++round) {
    const double sigma =
        std::max(used_sigma(residuals_of(PolynomialCamera(m), world, pixels), fit.used), 1e-6);
    huber_refinement(m, world, pixels, fit.used, 3.0 * sigma);
    if (round == 1) break;
    const auto r = residuals_of(PolynomialCamera(m), world, pixels);
    const double s = std::max(used_sigma(r, fit.used), 1e-6);
    for (std::size_t k = 0; k < world.size(); ++k) {
      if (fit.used[k] && r[k].norm() > std::max(o.outlier_sigmas * s, kOutlierFloorPx))
        fit.used[k] = false, ++fit.outliers;
    }
  }
  fit.camera.emplace(std::move(m));
  return fit;
}

}  // namespace chutelab::calib
