#pragma once
// The options of the 3D-PTV chain (issue #12; §4.3, docs/ptv.md): what a tracer looks like and
// how it is found, how images of one particle are matched across the cameras, how particles are
// linked into tracks. Every field carries its unit; validate() names the field that is wrong.

#include <array>
#include <optional>
#include <string_view>

#include "chutelab/core/camera_model.hpp"
#include "chutelab/core/enum_names.hpp"
#include "chutelab/core/field_error.hpp"

namespace chutelab::ptv {

// What a tracer is in the images: bright on dark, dark on bright, or a blue bead among clear
// glass on a white base (§4.2), told apart by colour. `automatic` is blue for colour images and
// bright for gray ones.
enum class TracerKind { automatic, bright, dark, blue };

// The static background removed from every frame (§4.3): the temporal minimum or median of the
// tracer signal over frames sampled through the sequence, or nothing.
enum class BackgroundKind { off, minimum, median };

// Sub-pixel centre of an isolated particle image.
enum class CentreKind { gaussian3, centroid, fit, silhouette };

struct DetectionOptions {
  TracerKind tracers = TracerKind::automatic;
  BackgroundKind background = BackgroundKind::median;
  int background_frames = 64;      // frames sampled for the background (evenly spaced)
  int highpass_block_px = 16;      // local mean over blocks this size (px) subtracted; 0: none
  double threshold_sigma = 4.0;    // detection threshold, in robust noise σ of the filtered image
  double min_peak_fraction = 0.0;  // and at least this fraction of the brightest particle's peak
  int min_area_px = 2;             // smaller blobs are noise
  int max_area_px = 200;           // larger ones are no tracer image (a reflection, a smear)
  CentreKind centre = CentreKind::centroid;
  double silhouette_clip = 0.25;  // silhouette: weights clipped at this fraction of the peak
  bool split_overlaps = true;     // local maxima inside a blob, then a Gaussian mixture fit
};

struct CorrespondenceOptions {
  HeightRange volume;             // heights a tracer can be at (m above the base)
  double epipolar_band_px = 0.8;  // candidates within this distance of the epipolar curve
  double max_residual_px = 0.6;   // a triplet's RMS reprojection residual
  // A 2D particle with two candidate triplets whose residuals differ by less than this factor is
  // ambiguous: neither is taken (a ghost is worse than a miss).
  double ambiguity_ratio = 1.5;
  // Residuals below the centres' own noise tell nothing apart: the ratio applies to at least this.
  double ambiguity_floor_px = 0.05;
  bool pairs = false;  // also particles seen by only two cameras
  // A particle whose image in some camera has less than this fraction of a whole tracer
  // image's flux is dropped: its position is that of a visible patch of the tracer's surface
  // (visibility.hpp). One half, as the scorer counts a tracer seen (docs/ptv.md). 0: none.
  // Applied by track_sequence between matching and tracking, not by Correspondence::match.
  double min_seen_fraction = 0.5;
};

struct TrackingOptions {
  double max_speed_m_s = 5.0;            // search radius = max speed / fps for a new link
  double max_acceleration_m_s2 = 500.0;  // search radius around a prediction = a / fps²
  double min_search_m = 1.0e-3;          // floor of the search radius around a prediction
  int min_length = 10;                   // positions; shorter tracks are dropped (§4.3)
  int max_gap = 1;                       // missing frames a track may bridge
  bool recover_merged = true;            // re-detect particles a camera merged, from predictions
};

struct PtvOptions {
  DetectionOptions detection;
  CorrespondenceOptions correspondence;
  TrackingOptions tracking;
  double fps = 0.0;  // frames per second of the sequences (required)
  // A tracer lit from above is brightest near its top, so the centre of its image is the image
  // of a point above the bead's centre: this far (m) for the rig's lighting and the centre
  // estimator (docs/ptv.md "Apparent centre"). Subtracted from every particle's height.
  double apparent_height_offset_m = 0.0;
  // Positions of the local quadratic along a track (ptv/smooth.hpp) that gives each tracked
  // particle its position; odd, 5–101, or 1 to keep the triangulated positions (docs/ptv.md).
  int position_smoothing_points = 11;

  std::optional<FieldError> validate() const;
};

}  // namespace chutelab::ptv

namespace chutelab {

template <>
struct EnumNames<ptv::TracerKind> {
  using E = ptv::TracerKind;
  static constexpr std::array<std::pair<E, std::string_view>, 4> table{
      {{E::automatic, "auto"}, {E::bright, "bright"}, {E::dark, "dark"}, {E::blue, "blue"}}};
};
template <>
struct EnumNames<ptv::BackgroundKind> {
  using E = ptv::BackgroundKind;
  static constexpr std::array<std::pair<E, std::string_view>, 3> table{
      {{E::off, "off"}, {E::minimum, "min"}, {E::median, "median"}}};
};
template <>
struct EnumNames<ptv::CentreKind> {
  using E = ptv::CentreKind;
  static constexpr std::array<std::pair<E, std::string_view>, 4> table{
      {{E::gaussian3, "gaussian"},
       {E::centroid, "centroid"},
       {E::fit, "fit"},
       {E::silhouette, "silhouette"}}};
};

}  // namespace chutelab
