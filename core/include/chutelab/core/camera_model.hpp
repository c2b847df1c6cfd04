#pragma once
// A calibrated camera of either model (DESIGN.md: the models and their lines of sight live in
// core, because calibration fits them and PTV matches and triangulates with them): the pinhole
// with Brown distortion (camera.hpp) or the multi-plane polynomial (polynomial_camera.hpp).
//
// Lines of sight are parametrised by height above the base, y, which both models share: the
// pinhole's is its exact ray; the polynomial has no optical centre, so its line of sight is the
// curve of points X(y) that image at the pixel, found by Newton inversion at each height, and
// its straight ray is the chord of that curve between two heights of the measured volume.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string_view>
#include <variant>
#include <vector>

#include "chutelab/core/camera.hpp"
#include "chutelab/core/enum_names.hpp"
#include "chutelab/core/polynomial_camera.hpp"

namespace chutelab {

enum class CameraModelKind { polynomial, pinhole };

template <>
struct EnumNames<CameraModelKind> {
  using E = CameraModelKind;
  static constexpr std::array<std::pair<E, std::string_view>, 2> table{
      {{E::polynomial, "polynomial"}, {E::pinhole, "pinhole"}}};
};

// Heights above the base (m) that bound a line of sight: the measured volume.
struct HeightRange {
  double low_m = 0.0;
  double high_m = 0.02;  // the PTV volume of §4.5: the flowing layer, 0–20 mm
};

class CameraModel {
 public:
  CameraModel(PinholeCamera camera) : model_(std::move(camera)) {}
  CameraModel(PolynomialCamera camera) : model_(std::move(camera)) {}

  CameraModelKind kind() const;
  int width_px() const;
  int height_px() const;
  bool in_image(const Eigen::Vector2d& pixel) const;
  const PinholeCamera* pinhole() const { return std::get_if<PinholeCamera>(&model_); }
  const PolynomialCamera* polynomial() const { return std::get_if<PolynomialCamera>(&model_); }

  // Pixel of a world point; nothing behind a pinhole camera.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world) const;
  Eigen::Matrix<double, 2, 3> project_jacobian(const Eigen::Vector3d& world) const;
  // The pixel and d(pixel)/d(world) together (one pass for the polynomial).
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& world,
                                         Eigen::Matrix<double, 2, 3>& jacobian) const;
  // The world point at height y on the pixel's line of sight.
  std::optional<Eigen::Vector3d> point_at_height(const Eigen::Vector2d& pixel, double y) const;
  // A straight line of sight: the pinhole's exact ray (from the camera centre), or the
  // polynomial's chord from `range.high_m` to `range.low_m`. Direction unit, away from the camera.
  std::optional<Ray> line_of_sight(const Eigen::Vector2d& pixel, const HeightRange& range) const;

 private:
  std::variant<PolynomialCamera, PinholeCamera> model_;
};

// The epipolar curve of a pixel of camera `from` in camera `to`: the image in `to` of the
// pixel's line of sight, sampled at heights over `range` (a straight line only for pinholes
// without distortion).
struct EpipolarCurve {
  std::vector<double> heights_m;
  std::vector<Eigen::Vector2d> pixels;  // in `to`, one per height
};
EpipolarCurve epipolar_curve(const CameraModel& from, const Eigen::Vector2d& pixel,
                             const CameraModel& to, const HeightRange& range, int samples = 33);

// How far a pixel of `to` lies from the curve: the closest point found on the sampled curve,
// then refined on the line of sight itself, so the distance is exact and not the chord's.
struct EpipolarDistance {
  double distance_px = 0.0;
  double height_m = 0.0;       // height of the closest point on the line of sight
  Eigen::Vector2d closest_px;  // in `to`
};
std::optional<EpipolarDistance> epipolar_distance(const CameraModel& from,
                                                  const Eigen::Vector2d& pixel,
                                                  const CameraModel& to,
                                                  const Eigen::Vector2d& candidate,
                                                  const EpipolarCurve& curve);

}  // namespace chutelab
