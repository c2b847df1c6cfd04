#pragma once
// Correspondence and triangulation (§4.3; Maas, Gruen & Papantoniou 1993): which images in the
// cameras are one particle. For each image in the first camera, the candidates in the last
// camera lie within a band around its epipolar curve (the image of its line of sight over the
// measured heights); where a candidate sits along the curve gives the particle's height, so the
// pair fixes a point, whose image in every other camera must hold a particle too (the trifocal
// transfer: with the rig's cameras in one line along the chute, the epipolar curves of all
// pairs coincide, and only this position along them tells a ghost from a particle). Each
// consistent set is triangulated (least squares on the reprojection error) and the sets are
// taken in order of their residual, each image used once. A set is taken only if no other open
// set sharing one of its images has a residual within `ambiguity_ratio` of its own: then
// neither is taken (a missed particle costs one point of a track, a ghost invents one), and the
// refused sets stay open, so they also bar worse sets through their images. A grid of cells on each
// image keeps the search near-linear.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "chutelab/core/camera_model.hpp"
#include "chutelab/ptv/detect.hpp"
#include "chutelab/ptv/options.hpp"

namespace chutelab::ptv {

// The particles of one frame in the chute frame, structure of arrays.
struct Particles3D {
  int cameras = 0;
  std::vector<Eigen::Vector3d> position;  // m
  std::vector<float> residual_px;         // RMS reprojection residual
  std::vector<std::int32_t> image;        // [particle × cameras]: index in that camera, −1: none
  std::size_t size() const { return position.size(); }
  void clear();
  void push_back(const Eigen::Vector3d& p, double residual, std::span<const std::int32_t> images);
};

// Particle images binned into square cells: the candidates near a point or a segment.
class ImageGrid {
 public:
  ImageGrid() = default;
  ImageGrid(const Particles2D& particles, int width, int height, double cell_px);
  // Calls f(index) for every particle inside the box [x0, x1] × [y0, y1] (px).
  template <class F>
  void for_each_in(double x0, double y0, double x1, double y1, F&& f) const;

 private:
  double cell_ = 4.0;
  int nx_ = 0, ny_ = 0;
  const Particles2D* particles_ = nullptr;
  std::vector<std::int32_t> start_, index_;
};

struct CorrespondenceStats {
  std::size_t candidates = 0;  // consistent sets before selection
  std::size_t triplets = 0;    // particles seen by every camera
  std::size_t pairs = 0;       // particles seen by two (options.pairs)
  std::size_t ambiguous = 0;   // sets refused because another was as good
};

// Where the lines of sight of one camera cross one height, on a grid of pixels 8 px apart,
// interpolated bilinearly in between: the crossing's image is then within a few thousandths of
// a pixel of the pixel asked for (a tiny part of the epipolar band, and the triangulation that
// follows starts from it rather than ending there). point_at_height's Newton iteration per
// image was most of the matching time.
class HeightCrossings {
 public:
  HeightCrossings(const CameraModel& camera, double y);
  // Off the grid, or next to a node the model does not map, by Newton from the volume's centre.
  // Between four mapped nodes the interpolation is returned even where Newton might fail (a fold
  // of the cubic within 8 px): a candidate from there is still triangulated and must meet the
  // residual bound.
  std::optional<Eigen::Vector3d> at(const Eigen::Vector2d& pixel) const;

 private:
  static constexpr double kCellPx = 8.0;
  const CameraModel* camera_;
  double y_;
  int nx_ = 0, ny_ = 0;
  std::vector<Eigen::Vector2d> xz_;  // per node; NaN where the model has no crossing
};

class Correspondence {
 public:
  Correspondence(std::vector<const CameraModel*> cameras, CorrespondenceOptions options);
  // The particles of one frame from its images in every camera (one Particles2D per camera,
  // in the cameras' order).
  Particles3D match(std::span<const Particles2D> images,
                    CorrespondenceStats* stats = nullptr) const;
  std::span<const CameraModel* const> cameras() const { return cameras_; }
  const CorrespondenceOptions& options() const { return options_; }

 private:
  std::vector<const CameraModel*> cameras_;
  CorrespondenceOptions options_;
  std::vector<HeightCrossings> low_, high_;  // per camera: the volume's lowest, highest height
};

template <class F>
void ImageGrid::for_each_in(double x0, double y0, double x1, double y1, F&& f) const {
  if (nx_ == 0) return;
  // Cells clamped in floating point: a box far outside the image casts no huge double to int.
  const auto cell = [&](double v, int n) {
    return static_cast<int>(std::clamp(std::floor(v / cell_), 0.0, static_cast<double>(n - 1)));
  };
  if (!(x1 >= 0.0 && y1 >= 0.0 && x0 <= nx_ * cell_ && y0 <= ny_ * cell_)) return;
  const int cx0 = cell(x0, nx_), cx1 = cell(x1, nx_);
  const int cy0 = cell(y0, ny_), cy1 = cell(y1, ny_);
  for (int cy = cy0; cy <= cy1; ++cy) {
    for (int cx = cx0; cx <= cx1; ++cx) {
      const int c = cy * nx_ + cx;
      for (std::int32_t k = start_[c]; k < start_[c + 1]; ++k) {
        const std::int32_t i = index_[k];
        const double x = particles_->x[i], y = particles_->y[i];
        if (x >= x0 && x <= x1 && y >= y0 && y <= y1) f(i);
      }
    }
  }
}

}  // namespace chutelab::ptv

namespace chutelab::ptv {

// Particles the correspondence missed, looked for where tracks predict them (after
// Shake-The-Box, Schanz, Gesemann & Schröder 2016): a camera that saw two tracers as one image,
// or a set refused as ambiguous, leaves a track without its next position although every
// camera holds an image near the prediction. For each prediction with no particle within
// `radius_m`, the nearest image within `image_radius_px` of its projection is taken in each
// camera, shared or not; the point is triangulated from the cameras whose images no other
// particle uses if there are two or more (a shared image is a merged one, its centre off both
// tracers), else from all of them, and kept if it lies within radius_m of the prediction; the
// particle that held the shared image is then triangulated again without it. Added particles are
// marked in `recovered`.
void recover_at_predictions(const Correspondence& correspondence,
                            std::span<const Particles2D> images,
                            std::span<const Eigen::Vector3d> predicted, double radius_m,
                            double image_radius_px, Particles3D& frame,
                            std::vector<std::uint8_t>& recovered);

}  // namespace chutelab::ptv
