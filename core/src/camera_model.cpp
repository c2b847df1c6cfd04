#include "chutelab/core/camera_model.hpp"

#include <algorithm>
#include <cmath>

namespace chutelab {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};

CameraModelKind CameraModel::kind() const {
  return pinhole() ? CameraModelKind::pinhole : CameraModelKind::polynomial;
}

int CameraModel::width_px() const {
  return pinhole() ? pinhole()->intrinsics().width_px : polynomial()->model().width_px;
}

int CameraModel::height_px() const {
  return pinhole() ? pinhole()->intrinsics().height_px : polynomial()->model().height_px;
}

bool CameraModel::in_image(const Eigen::Vector2d& p) const {
  // Pixel centres at integers: the image spans [−½, W − ½] × [−½, H − ½].
  return p.x() >= -0.5 && p.y() >= -0.5 && p.x() <= width_px() - 0.5 && p.y() <= height_px() - 0.5;
}

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& world) const {
  return std::visit(Overloaded{[&](const PinholeCamera& c) { return c.project(world); },
                               [&](const PolynomialCamera& c) {
                                 return std::optional<Eigen::Vector2d>(c.project(world));
                               }},
                    model_);
}

Eigen::Matrix<double, 2, 3> CameraModel::project_jacobian(const Eigen::Vector3d& world) const {
  return std::visit([&](const auto& c) { return c.project_jacobian(world); }, model_);
}

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& world,
                                                    Eigen::Matrix<double, 2, 3>& jacobian) const {
  if (const PolynomialCamera* c = polynomial())
    return std::optional<Eigen::Vector2d>(c->project(world, jacobian));
  const auto p = pinhole()->project(world);
  if (p) jacobian = pinhole()->project_jacobian(world);
  return p;
}

std::optional<Eigen::Vector3d> CameraModel::point_at_height(const Eigen::Vector2d& pixel,
                                                            double y) const {
  if (const PolynomialCamera* c = polynomial()) return c->point_at_height(pixel, y);
  const auto ray = pinhole()->line_of_sight(pixel);
  if (!ray || std::abs(ray->direction.y()) < 1e-12) return std::nullopt;
  const double t = (y - ray->origin.y()) / ray->direction.y();
  if (!(t > 0.0)) return std::nullopt;  // the plane lies behind the camera
  Eigen::Vector3d p = ray->origin + t * ray->direction;
  p.y() = y;  // exactly on the plane, not one rounding away
  return p;
}

std::optional<Ray> CameraModel::line_of_sight(const Eigen::Vector2d& pixel,
                                              const HeightRange& range) const {
  if (const PinholeCamera* c = pinhole()) return c->line_of_sight(pixel);
  const auto high = point_at_height(pixel, range.high_m);
  const auto low = point_at_height(pixel, range.low_m);
  if (!high || !low || (*low - *high).norm() == 0.0) return std::nullopt;
  return Ray{*high, (*low - *high).normalized()};
}

EpipolarCurve epipolar_curve(const CameraModel& from, const Eigen::Vector2d& pixel,
                             const CameraModel& to, const HeightRange& range, int samples) {
  CHUTELAB_ASSERT(samples >= 2);
  EpipolarCurve curve;
  for (int k = 0; k < samples; ++k) {
    const double y = range.low_m + (range.high_m - range.low_m) * k / (samples - 1);
    const auto world = from.point_at_height(pixel, y);
    if (!world) continue;
    const auto image = to.project(*world);
    if (!image) continue;
    curve.heights_m.push_back(y);
    curve.pixels.push_back(*image);
  }
  return curve;
}

namespace {

// Distance from q to the image in `to` of the point at height y on the line of sight.
std::optional<Eigen::Vector2d> image_at_height(const CameraModel& from,
                                               const Eigen::Vector2d& pixel, const CameraModel& to,
                                               double y) {
  const auto world = from.point_at_height(pixel, y);
  if (!world) return std::nullopt;
  return to.project(*world);
}

}  // namespace

std::optional<EpipolarDistance> epipolar_distance(const CameraModel& from,
                                                  const Eigen::Vector2d& pixel,
                                                  const CameraModel& to,
                                                  const Eigen::Vector2d& candidate,
                                                  const EpipolarCurve& curve) {
  const std::size_t n = curve.pixels.size();
  if (n < 2) return std::nullopt;
  // The nearest chord of the sampled curve brackets the closest point.
  std::size_t best = 0;
  double best_d = INFINITY;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const Eigen::Vector2d a = curve.pixels[k], ab = curve.pixels[k + 1] - a;
    const double t =
        std::clamp((candidate - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    const double d = (a + t * ab - candidate).norm();
    if (d < best_d) best_d = d, best = k;
  }
  // Golden-section search on the height over the two chords around it: the image of the line
  // of sight is smooth, and its distance to the candidate unimodal over so short a bracket.
  double lo = curve.heights_m[best > 0 ? best - 1 : 0];
  double hi = curve.heights_m[std::min(best + 2, n - 1)];
  const auto distance_at = [&](double y) {
    const auto image = image_at_height(from, pixel, to, y);
    return image ? (*image - candidate).norm() : INFINITY;
  };
  constexpr double kGolden = 0.6180339887498949;
  double a = hi - kGolden * (hi - lo), b = lo + kGolden * (hi - lo);
  double fa = distance_at(a), fb = distance_at(b);
  for (int iteration = 0; iteration < 80 && std::abs(hi - lo) > 1e-13; ++iteration) {
    if (fa < fb) {
      hi = b, b = a, fb = fa;
      a = hi - kGolden * (hi - lo), fa = distance_at(a);
    } else {
      lo = a, a = b, fa = fb;
      b = lo + kGolden * (hi - lo), fb = distance_at(b);
    }
  }
  const double y = 0.5 * (lo + hi);
  const auto image = image_at_height(from, pixel, to, y);
  if (!image) return std::nullopt;
  return EpipolarDistance{(*image - candidate).norm(), y, *image};
}

}  // namespace chutelab
