#pragma once
// The multi-plane polynomial camera (core/polynomial_camera.hpp, §4.3) fitted to dots of known
// world coordinates: linear least squares on normalised coordinates for the start, then a
// robust refinement with Ceres (Huber loss at three robust σ), after which residuals beyond
// `outlier_sigmas` σ are reported, dropped and the fit repeated without them.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "chutelab/core/polynomial_camera.hpp"

namespace chutelab::calib {

struct PolynomialFitOptions {
  int height_order = 2;  // 2 (Soloff's 19 terms) or 3
  double outlier_sigmas = 5.0;
};

struct PolynomialFit {
  std::optional<PolynomialCamera> camera;  // nothing: too few points or heights
  std::string problem;                     // why not
  std::vector<bool> used;                  // per point: false if dropped as an outlier
  std::size_t outliers = 0;
};

// Points on fewer than height_order + 1 distinct heights, or fewer points than twice the terms,
// give no camera and say why.
PolynomialFit fit_polynomial(const std::vector<Eigen::Vector3d>& world,
                             const std::vector<Eigen::Vector2d>& pixels, int width_px,
                             int height_px, const PolynomialFitOptions& options);

}  // namespace chutelab::calib
