#include "chutelab/piv/options.hpp"

#include <cmath>

namespace chutelab::piv {

std::optional<FieldError> PivOptions::validate() const {
  if (passes.empty()) return FieldError{"passes", "is empty: at least one pass is needed"};
  for (std::size_t p = 0; p < passes.size(); ++p) {
    const std::string at = "passes[" + std::to_string(p) + "]";
    const int w = passes[p].window;
    if (w < 8) return field_error(at + ".window", w, "is too small: windows are at least 8 px");
    if (w % 2 != 0) return field_error(at + ".window", w, "is odd: windows must be even");
    if (w > 1024) return field_error(at + ".window", w, "is too large: at most 1024 px");
    const double o = passes[p].overlap;
    if (!(o >= 0.0 && o < 1.0)) return field_error(at + ".overlap", o, "must be in [0, 1)");
  }
  if (final_repeats < 0 || final_repeats > 20) {
    return field_error("final_repeats", final_repeats, "must be in [0, 20]");
  }
  if (!(repeat_tolerance_px >= 0.0 && std::isfinite(repeat_tolerance_px))) {
    return field_error("repeat_tolerance_px", repeat_tolerance_px, "must be finite and ≥ 0");
  }
  const auto& m = validation.median;
  if (!(m.epsilon_px > 0.0 && std::isfinite(m.epsilon_px))) {
    return field_error("validation.median.epsilon_px", m.epsilon_px, "must be finite and > 0");
  }
  if (!(m.threshold > 0.0 && std::isfinite(m.threshold))) {
    return field_error("validation.median.threshold", m.threshold, "must be finite and > 0");
  }
  if (!(m.keep_correlation >= 0.0 && m.keep_correlation <= 1.0)) {
    return field_error("validation.median.keep_correlation", m.keep_correlation,
                       "must be in [0, 1] (0 disables)");
  }
  if (!(validation.min_peak_ratio >= 1.0 && std::isfinite(validation.min_peak_ratio))) {
    return field_error("validation.min_peak_ratio", validation.min_peak_ratio,
                       "must be finite and ≥ 1 (1 disables)");
  }
  if (!(validation.min_correlation >= 0.0 && validation.min_correlation < 1.0)) {
    return field_error("validation.min_correlation", validation.min_correlation,
                       "must be in [0, 1)");
  }
  // Limits may be infinite (that disables them) but not NaN.
  for (double limit :
       {validation.u_min_px, validation.u_max_px, validation.v_min_px, validation.v_max_px}) {
    if (std::isnan(limit)) return field_error("validation.limits", limit, "is not a number");
  }
  if (!(validation.u_min_px < validation.u_max_px)) {
    return field_error("validation.limits", validation.u_min_px, "(u_min) must be below u_max");
  }
  if (!(validation.v_min_px < validation.v_max_px)) {
    return field_error("validation.limits", validation.v_min_px, "(v_min) must be below v_max");
  }
  if (replacement.max_iterations < 0) {
    return field_error("replacement.max_iterations", replacement.max_iterations, "must be ≥ 0");
  }
  if (!(dry_mask.min_std_fraction > 0.0 && dry_mask.min_std_fraction < 1.0)) {
    return field_error("dry_mask.min_std_fraction", dry_mask.min_std_fraction, "must be in (0, 1)");
  }
  const auto& pre = preprocess;
  // A blur wider than any frame the rig records only costs memory and time: the kernel spans
  // 6σ, and σ = 1000 px already flattens a whole 1080 px frame.
  if (!(pre.highpass_sigma_px >= 0.0 && pre.highpass_sigma_px <= kMaxHighpassSigmaPx)) {
    return field_error("preprocess.highpass_sigma_px", pre.highpass_sigma_px,
                       "must be in [0, 1000] px (0 disables)");
  }
  if (!(pre.cap_k >= 0.0 && std::isfinite(pre.cap_k))) {
    return field_error("preprocess.cap_k", pre.cap_k, "must be finite and ≥ 0 (0 disables)");
  }
  if (!(pre.clahe_clip >= 0.0 && pre.clahe_clip <= 1000.0)) {
    return field_error("preprocess.clahe_clip", pre.clahe_clip,
                       "must be in [0, 1000] (0 disables)");
  }
  if (pre.clahe_tile_px < 8) {
    return field_error("preprocess.clahe_tile_px", pre.clahe_tile_px, "must be ≥ 8");
  }
  if (!(uncertainty.lag_per_width > 0.0 && uncertainty.lag_per_width <= 8.0)) {
    return field_error("uncertainty.lag_per_width", uncertainty.lag_per_width, "must be in (0, 8]");
  }
  if (!(uncertainty.self_aligned_gain > 0.0 && uncertainty.self_aligned_gain <= 4.0)) {
    return field_error("uncertainty.self_aligned_gain", uncertainty.self_aligned_gain,
                       "must be in (0, 4]");
  }
  return std::nullopt;
}

}  // namespace chutelab::piv
