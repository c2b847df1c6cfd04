#include "chutelab/core/polynomial_camera.hpp"

#include <Eigen/LU>
#include <cmath>
#include <utility>

#include "chutelab/core/error.hpp"

namespace chutelab {

namespace {

// Every term of total degree ≤ 3 and height power ≤ height_order: by degree, then by power of x,
// then of z.
template <typename Add>
constexpr void for_each_soloff_term(int height_order, Add&& add) {
  for (int degree = 0; degree <= 3; ++degree) {
    for (int px = degree; px >= 0; --px) {
      for (int pz = degree - px; pz >= 0; --pz) {
        const int py = degree - px - pz;
        if (py <= height_order) add(Monomial{px, py, pz});
      }
    }
  }
}

constexpr std::array<Monomial, PolynomialCamera::kMaxTerms> kTerms = [] {
  std::array<Monomial, PolynomialCamera::kMaxTerms> t{};
  std::size_t k = 0;
  for_each_soloff_term(3, [&](Monomial m) { t[k++] = m; });
  return t;
}();

}  // namespace

std::vector<Monomial> soloff_terms(int height_order) {
  CHUTELAB_ASSERT(height_order == 2 || height_order == 3);
  std::vector<Monomial> terms;
  for_each_soloff_term(height_order, [&](Monomial m) { terms.push_back(m); });
  return terms;
}

PolynomialCamera::PolynomialCamera(PolynomialCameraModel model)
    : model_(std::move(model)),
      terms_(soloff_terms(model_.height_order)),
      inverse_scale_(model_.scale.cwiseInverse()) {
  CHUTELAB_ASSERT(model_.coefficients.cols() == static_cast<Eigen::Index>(terms_.size()));
  CHUTELAB_ASSERT((model_.scale.array() > 0.0).all());
  // Order 2's terms are order 3's without y³, in the same order.
  std::size_t slot = 0;
  for (std::size_t t = 0; t < terms_.size(); ++t, ++slot) {
    while (kTerms[slot].x != terms_[t].x || kTerms[slot].y != terms_[t].y ||
           kTerms[slot].z != terms_[t].z)
      ++slot;
    u_coefficients_[slot] = model_.coefficients(0, static_cast<Eigen::Index>(t));
    v_coefficients_[slot] = model_.coefficients(1, static_cast<Eigen::Index>(t));
  }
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
  const Eigen::Vector3d n = (world - model_.centre).cwiseProduct(inverse_scale_);
  const auto p = powers(n);
  Eigen::VectorXd b(static_cast<Eigen::Index>(terms_.size()));
  for (std::size_t t = 0; t < terms_.size(); ++t)
    b[static_cast<Eigen::Index>(t)] = p[0][terms_[t].x] * p[1][terms_[t].y] * p[2][terms_[t].z];
  return b;
}

namespace {

// The 20 terms at the powers p, and (with Jacobian) their derivatives d(term)/dñ_a, unrolled
// over the terms: the exponents are constants, so each term is two or three products of
// registers. The terms are then two dot products with the coefficients.
template <bool kJacobian, std::size_t... T>
void soloff_basis(const std::array<std::array<double, 4>, 3>& p,
                  const std::array<std::array<double, 4>, 3>& dp, double* b, double* dx, double* dy,
                  double* dz, std::index_sequence<T...>) {
  ((b[T] = p[0][kTerms[T].x] * p[1][kTerms[T].y] * p[2][kTerms[T].z]), ...);
  if constexpr (kJacobian) {
    ((dx[T] = dp[0][kTerms[T].x] * p[1][kTerms[T].y] * p[2][kTerms[T].z]), ...);
    ((dy[T] = p[0][kTerms[T].x] * dp[1][kTerms[T].y] * p[2][kTerms[T].z]), ...);
    ((dz[T] = p[0][kTerms[T].x] * p[1][kTerms[T].y] * dp[2][kTerms[T].z]), ...);
  }
}

// Four partial sums: one running sum would make each term wait for the last.
double dot20(const std::array<double, PolynomialCamera::kMaxTerms>& c, const double* b) {
  double s[4] = {0.0, 0.0, 0.0, 0.0};
  for (int t = 0; t < PolynomialCamera::kMaxTerms; t += 4) {
    for (int k = 0; k < 4; ++k) s[k] += c[t + k] * b[t + k];
  }
  return (s[0] + s[1]) + (s[2] + s[3]);
}

}  // namespace

Eigen::Vector2d PolynomialCamera::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d n = (world - model_.centre).cwiseProduct(inverse_scale_);
  const auto p = powers(n);
  double b[kMaxTerms];
  soloff_basis<false>(p, p, b, nullptr, nullptr, nullptr, std::make_index_sequence<kMaxTerms>());
  return {dot20(u_coefficients_, b), dot20(v_coefficients_, b)};
}

Eigen::Matrix<double, 2, 3> PolynomialCamera::project_jacobian(const Eigen::Vector3d& world) const {
  Eigen::Matrix<double, 2, 3> j;
  project(world, j);
  return j;
}

Eigen::Vector2d PolynomialCamera::project(const Eigen::Vector3d& world,
                                          Eigen::Matrix<double, 2, 3>& jacobian) const {
  const Eigen::Vector3d n = (world - model_.centre).cwiseProduct(inverse_scale_);
  const auto p = powers(n);
  // d(n^e)/dn = e·n^(e − 1), and 0 for e = 0.
  std::array<std::array<double, 4>, 3> dp{};
  for (int a = 0; a < 3; ++a) {
    for (int e = 1; e < 4; ++e) dp[a][e] = e * p[a][e - 1];
  }
  double b[kMaxTerms], d[3][kMaxTerms];
  soloff_basis<true>(p, dp, b, d[0], d[1], d[2], std::make_index_sequence<kMaxTerms>());
  for (int a = 0; a < 3; ++a) {
    jacobian(0, a) = dot20(u_coefficients_, d[a]) * inverse_scale_[a];
    jacobian(1, a) = dot20(v_coefficients_, d[a]) * inverse_scale_[a];
  }
  return {dot20(u_coefficients_, b), dot20(v_coefficients_, b)};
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
