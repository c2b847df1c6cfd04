#include "chutelab/ptv/options.hpp"

#include <cmath>

namespace chutelab::ptv {

namespace {

bool positive(double v) {
  return v > 0.0 && std::isfinite(v);
}

}  // namespace

std::optional<FieldError> PtvOptions::validate() const {
  if (!positive(fps)) return field_error("fps", fps, "must be a positive frame rate (frames/s)");
  if (!(std::abs(apparent_height_offset_m) <= 0.01))
    return field_error("apparent_height_offset_m", apparent_height_offset_m,
                       "must be within ±0.01 m");
  // A quadratic through 3 positions passes through them: 5 is the least that smooths.
  if (position_smoothing_points != 1 &&
      (position_smoothing_points < 5 || position_smoothing_points > 101 ||
       position_smoothing_points % 2 == 0))
    return field_error("position_smoothing_points", position_smoothing_points,
                       "must be 1 (the triangulated positions) or odd, in [5, 101]");
  const DetectionOptions& d = detection;
  if (d.background_frames < 1 || d.background_frames > 10000)
    return field_error("detection.background_frames", d.background_frames, "must be in [1, 10000]");
  if (d.highpass_block_px < 0 || d.highpass_block_px > 1024)
    return field_error("detection.highpass_block_px", d.highpass_block_px,
                       "must be in [0, 1024] px (0: no high-pass)");
  if (!positive(d.threshold_sigma))
    return field_error("detection.threshold_sigma", d.threshold_sigma, "must be > 0");
  if (!(d.min_peak_fraction >= 0.0 && d.min_peak_fraction < 1.0))
    return field_error("detection.min_peak_fraction", d.min_peak_fraction, "must be in [0, 1)");
  if (d.min_area_px < 1) return field_error("detection.min_area_px", d.min_area_px, "must be ≥ 1");
  if (d.max_area_px < d.min_area_px)
    return field_error("detection.max_area_px", d.max_area_px, "must be ≥ the minimum area");
  const CorrespondenceOptions& c = correspondence;
  if (!(std::isfinite(c.volume.low_m) && std::isfinite(c.volume.high_m) &&
        c.volume.low_m < c.volume.high_m))
    return field_error("correspondence.volume", c.volume.low_m,
                       "(lowest height) must be below the highest");
  if (!positive(c.epipolar_band_px) || c.epipolar_band_px > 20.0)
    return field_error("correspondence.epipolar_band_px", c.epipolar_band_px,
                       "must be in (0, 20] px");
  if (!positive(c.max_residual_px) || c.max_residual_px > 20.0)
    return field_error("correspondence.max_residual_px", c.max_residual_px,
                       "must be in (0, 20] px");
  if (!(c.min_seen_fraction >= 0.0 && c.min_seen_fraction <= 1.0))
    return field_error("correspondence.min_seen_fraction", c.min_seen_fraction,
                       "must be in [0, 1]");
  if (!(c.ambiguity_ratio >= 1.0 && std::isfinite(c.ambiguity_ratio)))
    return field_error("correspondence.ambiguity_ratio", c.ambiguity_ratio,
                       "must be ≥ 1 (1: only exact ties are ambiguous)");
  if (!(c.ambiguity_floor_px >= 0.0 && c.ambiguity_floor_px <= c.max_residual_px))
    return field_error("correspondence.ambiguity_floor_px", c.ambiguity_floor_px,
                       "must be in [0, max_residual_px]");
  const TrackingOptions& t = tracking;
  if (!positive(t.max_speed_m_s))
    return field_error("tracking.max_speed_m_s", t.max_speed_m_s, "must be > 0 m/s");
  if (!(t.max_acceleration_m_s2 >= 0.0 && std::isfinite(t.max_acceleration_m_s2)))
    return field_error("tracking.max_acceleration_m_s2", t.max_acceleration_m_s2,
                       "must be ≥ 0 m/s²");
  if (!positive(t.min_search_m))
    return field_error("tracking.min_search_m", t.min_search_m, "must be > 0 m");
  if (t.min_length < 2 || t.min_length > 100000)
    return field_error("tracking.min_length", t.min_length, "must be in [2, 100000] positions");
  if (t.max_gap < 0 || t.max_gap > 10)
    return field_error("tracking.max_gap", t.max_gap, "must be in [0, 10] frames");
  return std::nullopt;
}

}  // namespace chutelab::ptv
