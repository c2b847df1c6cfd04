#pragma once
// The multi-plane polynomial camera of §4.3 (Soloff, Adrian & Liu 1997, Meas. Sci. Technol. 8
// 1441): each image coordinate is a polynomial of the world point, cubic in the two in-plane
// coordinates (x across, z along the chute) and of order 2 or 3 in the height y above the base,
// every term of total degree ≤ 3. Order 2 in height gives Soloff's 19 terms; order 3 adds y³
// (20 terms), which with four plates interpolates each plate exactly and so also their
// placement errors: the default is 2.
//
// World coordinates are normalised before the powers are taken, x̃ = (x − centre) / scale per
// axis, so that the least-squares fit is well conditioned (a 1 m × 8 cm × 45 mm volume).

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

namespace chutelab {

// Powers of (x, y, z) in one term.
struct Monomial {
  int x = 0, y = 0, z = 0;
};

// The terms, in the order their coefficients are stored (docs/formats.md): by total degree,
// then by power of x, then of z.
std::vector<Monomial> soloff_terms(int height_order);

struct PolynomialCameraModel {
  int width_px = 0, height_px = 0;
  int height_order = 2;                              // 2 or 3
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // m, world
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();   // m, world; each > 0
  // Row 0: u (image x), row 1: v (image y); one column per term of soloff_terms(height_order).
  Eigen::Matrix<double, 2, Eigen::Dynamic> coefficients;
};

class PolynomialCamera {
 public:
  explicit PolynomialCamera(PolynomialCameraModel model);

  const PolynomialCameraModel& model() const { return model_; }
  const std::vector<Monomial>& terms() const { return terms_; }

  // The terms evaluated at a world point (the fit's design-matrix row).
  Eigen::VectorXd basis(const Eigen::Vector3d& world) const;
  Eigen::Vector2d project(const Eigen::Vector3d& world) const;
  // d(pixel)/d(world), 2×3.
  Eigen::Matrix<double, 2, 3> project_jacobian(const Eigen::Vector3d& world) const;
  // Both in one pass over the terms (they share the powers): triangulation needs both at once.
  Eigen::Vector2d project(const Eigen::Vector3d& world,
                          Eigen::Matrix<double, 2, 3>& jacobian) const;
  // The world point at height y whose image is `pixel`: Newton's method on (x, z), started at
  // the centre of the calibrated volume so the result does not depend on any earlier call.
  // Nothing if it does not converge (a pixel the model does not map, or outside its range).
  std::optional<Eigen::Vector3d> point_at_height(const Eigen::Vector2d& pixel, double y) const;
  // The same, Newton started at (x, z) = start_xz: from a point near the answer it takes two
  // iterations where the centre takes five.
  std::optional<Eigen::Vector3d> point_at_height(const Eigen::Vector2d& pixel, double y,
                                                 const Eigen::Vector2d& start_xz) const;

  // The 20 terms of height order 3, the order soloff_terms(3) stores them in.
  static constexpr int kMaxTerms = 20;

 private:
  PolynomialCameraModel model_;
  std::vector<Monomial> terms_;
  // The coefficients over the 20 terms of order 3 (y³'s zero at order 2), the numbers a
  // projection needs in one place: it is the inner step of triangulation and correspondence.
  std::array<double, kMaxTerms> u_coefficients_{}, v_coefficients_{};
  Eigen::Vector3d inverse_scale_;  // a product where a projection would divide
};

}  // namespace chutelab
