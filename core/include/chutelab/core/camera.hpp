#pragma once
// Camera models (DESIGN.md: core owns them because calibration fits them, PTV triangulates
// with them and the renderer draws with them). A pinhole camera with Brown–Conrady radial and
// tangential distortion, posed in the chute frame: project, Jacobian, line of sight.
//
// Conventions: camera coordinates x right, y down, z along the optical axis (so image x, y
// follow DESIGN.md's pixel axes); x_cam = R·x_world + t (`cam_from_world`). Normalised
// coordinates (x/z, y/z) are distorted, then pixels = f/pitch · distorted + principal point.

#include <Eigen/Core>
#include <optional>

namespace chutelab {

struct CameraIntrinsics {
  double focal_length_m = 0.028;  // the rig's 28 mm lens (§2.2)
  double pixel_pitch_m = 20e-6;   // sensor pixel size
  double cx_px = 539.5;           // principal point, pixel coordinates
  double cy_px = 84.5;
  int width_px = 1080;
  int height_px = 170;
  // Brown–Conrady: radial k1, k2, k3 and tangential (decentring) p1, p2 on normalised coordinates.
  double k1 = 0.0, k2 = 0.0, k3 = 0.0, p1 = 0.0, p2 = 0.0;

  double focal_px() const { return focal_length_m / pixel_pitch_m; }
};

struct Pose {
  Eigen::Matrix3d cam_from_world_rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d cam_from_world_translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d to_camera(const Eigen::Vector3d& world) const {
    return cam_from_world_rotation * world + cam_from_world_translation;
  }
  // The camera's centre in world coordinates.
  Eigen::Vector3d centre() const {
    return -cam_from_world_rotation.transpose() * cam_from_world_translation;
  }
};

// A pose looking from `eye` at `target`, with image "up" (−y) as close to `up` as possible.
Pose look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up);

struct Ray {
  Eigen::Vector3d origin;     // camera centre, world
  Eigen::Vector3d direction;  // unit, world
};

class PinholeCamera {
 public:
  PinholeCamera(CameraIntrinsics intrinsics, Pose pose);

  const CameraIntrinsics& intrinsics() const { return intrinsics_; }
  const Pose& pose() const { return pose_; }

  // Brown–Conrady distortion of normalised coordinates, and its 2×2 Jacobian.
  Eigen::Vector2d distort(const Eigen::Vector2d& normalised) const;
  Eigen::Matrix2d distort_jacobian(const Eigen::Vector2d& normalised) const;
  // The inverse by Newton's method; nothing if it does not converge (far outside the
  // distortion model's range).
  std::optional<Eigen::Vector2d> undistort(const Eigen::Vector2d& distorted) const;

  // Pixel of a world point; nothing for points behind the camera.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world) const;
  // d(pixel)/d(world), 2×3, at a point in front of the camera.
  Eigen::Matrix<double, 2, 3> project_jacobian(const Eigen::Vector3d& world) const;
  // The world ray through a pixel.
  std::optional<Ray> line_of_sight(const Eigen::Vector2d& pixel) const;
  bool in_image(const Eigen::Vector2d& pixel) const;

 private:
  CameraIntrinsics intrinsics_;
  Pose pose_;
};

}  // namespace chutelab
