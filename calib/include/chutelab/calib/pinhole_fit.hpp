#pragma once
// The pinhole camera with Brown distortion (core/camera.hpp) fitted to dots of known world
// coordinates: a linear start by the normalised DLT (Hartley & Zisserman 2003, §7.1, §4.4.4)
// decomposed into K[R|t], then bundle adjustment with Ceres over all cameras at once, which can
// also refine the pose of each plate placement but a reference one (§4.3, recommendation 7: the
// placement errors are the main error source). The reference fixes the world frame: with every
// plate free, the dots would no longer say where the chute is.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "chutelab/core/camera.hpp"

namespace chutelab::calib {

// One dot seen by one camera.
struct Observation {
  std::size_t camera = 0;
  std::size_t placement = 0;  // which plate placement it lies on (index into the plates)
  Eigen::Vector3d nominal;    // world position with the plate where the manifest says, m
  Eigen::Vector2d pixel;      // measured centre, px
  bool used = true;           // false once rejected as an outlier
};

// A rigid correction of one placement: world = R(rotation) · (nominal − pivot) + pivot +
// translation, with the pivot the placement's origin dot.
struct PlacementPose {
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();     // angle-axis, rad
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // m
  bool fixed = false;                                     // the reference placement
  // Covariance of (rotation, translation) from the bundle adjustment's Jacobian, scaled by the
  // residuals' variance; zero for a fixed placement.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& nominal) const;
  // Standard uncertainty of the origin dot's refined height, m.
  double height_sigma_m() const;
};

// The DLT camera of correspondences on at least two heights (points not all coplanar), of an
// image of the given size; nothing if they are degenerate.
std::optional<PinholeCamera> dlt_camera(const std::vector<Eigen::Vector3d>& world,
                                        const std::vector<Eigen::Vector2d>& pixels, int width_px,
                                        int height_px);

struct BundleOptions {
  bool refine_placements = true;  // the plate poses; off: the manifest's positions are exact
  bool radial_k3 = false;         // k3 too: the rig's narrow images barely constrain it
  double outlier_sigmas = 5.0;    // drop residuals beyond this many robust σ, then re-solve
};

struct BundleResult {
  std::vector<PinholeCamera> cameras;
  std::vector<PlacementPose> placements;
  std::size_t outliers = 0;
  double seconds = 0.0;
};

// Minimises the reprojection error of every used observation over the cameras' poses and
// intrinsics (f, cx, cy, k1, k2, p1, p2, optionally k3) and, with refine_placements, the
// placements that are not fixed, whose covariances it then estimates. Outliers are marked unused
// in `observations`.
//
// Parallel plates leave one direction weakly determined: stretching the world along the plate
// normal while each camera's focal length follows changes the images only through the tilted
// cameras' skew and aspect, so the refined heights of plates far above the reference are the
// least certain part of the fit. Their covariance says by how much.
BundleResult bundle_adjust(std::vector<Observation>& observations,
                           const std::vector<PinholeCamera>& start,
                           std::vector<PlacementPose> placements, const BundleOptions& options);

// A calibrated camera's intrinsics hold its focal length in pixels: the fit sees only the ratio
// of focal length to pixel pitch, so the pitch is 1 and focal_length_m holds f in px.
PinholeCamera pinhole_from_parameters(const double* parameters, int width_px, int height_px);

// The bundle adjustment's own projection (templated for automatic differentiation) of a camera
// at its parameters, for the test that holds it to PinholeCamera::project.
Eigen::Vector2d project_with_parameters(const PinholeCamera& camera, const Eigen::Vector3d& world);

}  // namespace chutelab::calib
