#include "chutelab/core/camera.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "chutelab/core/error.hpp"

namespace chutelab {

Pose look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();  // optical axis
  Eigen::Vector3d x = z.cross(up);                        // image right: y down = −up
  CHUTELAB_ASSERT(x.norm() > 1e-12);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Pose pose;
  pose.cam_from_world_rotation.row(0) = x;
  pose.cam_from_world_rotation.row(1) = y;
  pose.cam_from_world_rotation.row(2) = z;
  pose.cam_from_world_translation = -pose.cam_from_world_rotation * eye;
  return pose;
}

PinholeCamera::PinholeCamera(CameraIntrinsics intrinsics, Pose pose)
    : intrinsics_(intrinsics), pose_(std::move(pose)) {}

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& n) const {
  const auto& c = intrinsics_;
  const double x = n.x(), y = n.y(), r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  return {x * radial + 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x),
          y * radial + c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y};
}

Eigen::Matrix2d PinholeCamera::distort_jacobian(const Eigen::Vector2d& n) const {
  const auto& c = intrinsics_;
  const double x = n.x(), y = n.y(), r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  const double dradial_dr2 = c.k1 + r2 * (2.0 * c.k2 + 3.0 * c.k3 * r2);  // d(radial)/d(r²)
  Eigen::Matrix2d j;
  // d(r²)/dx = 2x, d(r²)/dy = 2y.
  j(0, 0) = radial + x * dradial_dr2 * 2.0 * x + 2.0 * c.p1 * y + c.p2 * 6.0 * x;
  j(0, 1) = x * dradial_dr2 * 2.0 * y + 2.0 * c.p1 * x + c.p2 * 2.0 * y;
  j(1, 0) = y * dradial_dr2 * 2.0 * x + c.p1 * 2.0 * x + 2.0 * c.p2 * y;
  j(1, 1) = radial + y * dradial_dr2 * 2.0 * y + c.p1 * 6.0 * y + 2.0 * c.p2 * x;
  return j;
}

std::optional<Eigen::Vector2d> PinholeCamera::undistort(const Eigen::Vector2d& d) const {
  Eigen::Vector2d n = d;  // the distortion is small: start at the distorted point
  for (int iteration = 0; iteration < 50; ++iteration) {
    const Eigen::Vector2d residual = distort(n) - d;
    if (residual.norm() < 1e-15) return n;
    const Eigen::Matrix2d j = distort_jacobian(n);
    if (std::abs(j.determinant()) < 1e-12) return std::nullopt;
    n -= j.inverse() * residual;
  }
  if ((distort(n) - d).norm() < 1e-12) return n;
  return std::nullopt;
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d c = pose_.to_camera(world);
  if (!(c.z() > 0.0)) return std::nullopt;
  const Eigen::Vector2d n{c.x() / c.z(), c.y() / c.z()};
  // Beyond the radius where r·(1 + k1 r² + k2 r⁴ + k3 r⁶) turns back, the lens model folds far
  // points into the image: they are not imaged.
  const auto& k = intrinsics_;
  const double r2 = n.squaredNorm();
  if (1.0 + r2 * (3.0 * k.k1 + r2 * (5.0 * k.k2 + r2 * 7.0 * k.k3)) <= 0.0) return std::nullopt;
  const Eigen::Vector2d d = distort(n);
  return Eigen::Vector2d{intrinsics_.focal_px() * d.x() + intrinsics_.cx_px,
                         intrinsics_.focal_px() * d.y() + intrinsics_.cy_px};
}

Eigen::Matrix<double, 2, 3> PinholeCamera::project_jacobian(const Eigen::Vector3d& world) const {
  const Eigen::Vector3d c = pose_.to_camera(world);
  const double iz = 1.0 / c.z();
  // d(normalised)/d(camera) of (x/z, y/z).
  Eigen::Matrix<double, 2, 3> dn;
  dn << iz, 0.0, -c.x() * iz * iz, 0.0, iz, -c.y() * iz * iz;
  return intrinsics_.focal_px() * distort_jacobian({c.x() * iz, c.y() * iz}) * dn *
         pose_.cam_from_world_rotation;
}

std::optional<Ray> PinholeCamera::line_of_sight(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d d{(pixel.x() - intrinsics_.cx_px) / intrinsics_.focal_px(),
                          (pixel.y() - intrinsics_.cy_px) / intrinsics_.focal_px()};
  const auto n = undistort(d);
  if (!n) return std::nullopt;
  const Eigen::Vector3d dir_cam(n->x(), n->y(), 1.0);
  return Ray{pose_.centre(), (pose_.cam_from_world_rotation.transpose() * dir_cam).normalized()};
}

bool PinholeCamera::in_image(const Eigen::Vector2d& p) const {
  // Pixel centres at integers: the image spans [−½, W − ½] × [−½, H − ½].
  return p.x() >= -0.5 && p.y() >= -0.5 && p.x() <= intrinsics_.width_px - 0.5 &&
         p.y() <= intrinsics_.height_px - 0.5;
}

}  // namespace chutelab
