#pragma once
// A world point from its images in two or more calibrated cameras (§4.3, Maas et al. 1993): the
// least-squares intersection of the lines of sight (the point nearest all of them), refined by
// Gauss–Newton on the reprojection error, which weighs each camera in pixels as it measures.

#include <Eigen/Core>
#include <optional>
#include <span>

#include "chutelab/core/camera_model.hpp"

namespace chutelab {

struct Triangulated {
  Eigen::Vector3d world;
  double rms_px = 0.0;  // reprojection residual over the cameras
};

// cameras[k] saw the point at pixels[k]; nothing if fewer than two lines of sight exist or they
// are parallel.
std::optional<Triangulated> triangulate(std::span<const CameraModel* const> cameras,
                                        std::span<const Eigen::Vector2d> pixels,
                                        const HeightRange& range);

// The Gauss–Newton refinement alone, from a point already near the intersection (PTV's pair
// match gives one): nothing if a camera cannot image it.
std::optional<Triangulated> refine_triangulation(std::span<const CameraModel* const> cameras,
                                                 std::span<const Eigen::Vector2d> pixels,
                                                 const Eigen::Vector3d& start);

}  // namespace chutelab
