#pragma once
// Dot detection on a calibration-plate image (§4.3): background flattening by a morphological
// top-hat (the plate's own level, with every dot and marker closed over, is subtracted), a
// threshold, connected components, and a sub-pixel centre: the contrast-weighted centroid over
// each component grown by one pixel (so partly covered edge pixels count in proportion), or an
// ellipse fitted to the component's outline (Fitzgibbon et al. 1999, through OpenCV). Blobs are
// rejected by area and roundness, each with its reason, as PIV vectors are.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

#include "chutelab/core/calibration_manifest.hpp"
#include "chutelab/core/enum_names.hpp"
#include "chutelab/core/field_error.hpp"
#include "chutelab/core/image.hpp"

namespace chutelab::calib {

enum class CentreMethod { centroid, ellipse };

struct DotDetectionOptions {
  DotPolarity polarity = DotPolarity::dark;
  CentreMethod centre = CentreMethod::centroid;
  // Top-hat window, px; 0: four times the median blob diameter of a first, global threshold,
  // so that it spans any marker and still follows the illumination.
  int background_window_px = 0;
  // Area limits relative to the median blob: a dot image smaller than a quarter of it is noise,
  // one over six times larger is dots run together or the plate's edge.
  double min_area_ratio = 0.25;
  double max_area_ratio = 6.0;
  // Minor over major axis of the weighted second moments; a 10° view foreshortens a dot only to
  // 0.98, so 0.6 rejects only merged or clipped blobs.
  double min_roundness = 0.6;

  std::optional<FieldError> validate() const;
};

enum class BlobRejection : std::uint8_t { none, too_small, too_large, not_round, border };

struct Blob {
  Eigen::Vector2d centre_px;
  double area_px = 0.0;    // pixels above threshold
  double roundness = 1.0;  // minor / major axis
  double contrast = 0.0;   // summed flattened signal (integrated darkness or brightness)
  BlobRejection rejection = BlobRejection::none;
};

struct DotDetection {
  std::vector<Blob> blobs;  // accepted and rejected, in image order
  int background_window_px = 0;
  double threshold = 0.0;  // on the flattened signal, image units
  std::size_t accepted() const;
};

DotDetection detect_dots(const Image& image, const DotDetectionOptions& options);

}  // namespace chutelab::calib

template <>
struct chutelab::EnumNames<chutelab::calib::CentreMethod> {
  using E = chutelab::calib::CentreMethod;
  static constexpr std::array<std::pair<E, std::string_view>, 2> table{
      {{E::centroid, "centroid"}, {E::ellipse, "ellipse"}}};
};
template <>
struct chutelab::EnumNames<chutelab::calib::BlobRejection> {
  using E = chutelab::calib::BlobRejection;
  static constexpr std::array<std::pair<E, std::string_view>, 5> table{
      {{E::none, "none"},
       {E::too_small, "too small"},
       {E::too_large, "too large"},
       {E::not_round, "not round"},
       {E::border, "on the border"}}};
};
