#include "chutelab/piv/options.hpp"

#include <array>
#include <cmath>
#include <utility>

#include "chutelab/core/case_file.hpp"

namespace chutelab::piv {
namespace {

template <class E, std::size_t N>
std::optional<E> lookup(const std::array<std::pair<E, std::string_view>, N>& table,
                        std::string_view s) {
  for (const auto& [value, name] : table) {
    if (name == s) return value;
  }
  return std::nullopt;
}
template <class E, std::size_t N>
std::string_view name_of(const std::array<std::pair<E, std::string_view>, N>& table, E v) {
  for (const auto& [value, name] : table) {
    if (value == v) return name;
  }
  return "?";
}

constexpr std::array<std::pair<CorrelationMode, std::string_view>, 2> kCorrelation{
    {{CorrelationMode::circular, "circular"}, {CorrelationMode::linear, "linear"}}};
constexpr std::array<std::pair<Interpolation, std::string_view>, 3> kInterpolation{
    {{Interpolation::bspline5, "bspline5"},
     {Interpolation::bspline3, "bspline3"},
     {Interpolation::bicubic, "bicubic"}}};
constexpr std::array<std::pair<Replacement, std::string_view>, 2> kReplacement{
    {{Replacement::median, "median"}, {Replacement::inverse_distance, "idw"}}};
constexpr std::array<std::pair<DryMask, std::string_view>, 3> kDryMask{
    {{DryMask::off, "off"}, {DryMask::pair, "pair"}, {DryMask::sequence, "sequence"}}};

std::string field_error(const std::string& field, double value, const std::string& rule) {
  return field + " = " + format_number(value) + " " + rule;
}

}  // namespace

std::string_view to_string(CorrelationMode v) {
  return name_of(kCorrelation, v);
}
std::string_view to_string(Interpolation v) {
  return name_of(kInterpolation, v);
}
std::string_view to_string(Replacement v) {
  return name_of(kReplacement, v);
}
std::string_view to_string(DryMask v) {
  return name_of(kDryMask, v);
}
std::optional<CorrelationMode> correlation_mode_from_string(std::string_view s) {
  return lookup(kCorrelation, s);
}
std::optional<Interpolation> interpolation_from_string(std::string_view s) {
  return lookup(kInterpolation, s);
}
std::optional<Replacement> replacement_from_string(std::string_view s) {
  return lookup(kReplacement, s);
}
std::optional<DryMask> dry_mask_from_string(std::string_view s) {
  return lookup(kDryMask, s);
}

std::optional<std::string> PivOptions::validate() const {
  if (passes.empty()) return "passes: at least one pass (window size) is needed";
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
  if (!(repeat_tolerance_px >= 0.0)) {
    return field_error("repeat_tolerance_px", repeat_tolerance_px, "must be ≥ 0");
  }
  const auto& m = validation.median;
  if (!(m.epsilon_px > 0.0)) return field_error("median.epsilon_px", m.epsilon_px, "must be > 0");
  if (!(m.threshold > 0.0)) return field_error("median.threshold", m.threshold, "must be > 0");
  if (!(validation.min_peak_ratio >= 1.0)) {
    return field_error("min_peak_ratio", validation.min_peak_ratio, "must be ≥ 1 (1 disables)");
  }
  if (!(validation.min_correlation >= 0.0 && validation.min_correlation < 1.0)) {
    return field_error("min_correlation", validation.min_correlation, "must be in [0, 1)");
  }
  if (!(validation.u_min_px < validation.u_max_px)) return "u limits: u_min must be below u_max";
  if (!(validation.v_min_px < validation.v_max_px)) return "v limits: v_min must be below v_max";
  if (replacement.max_iterations < 0) {
    return field_error("replacement.max_iterations", replacement.max_iterations, "must be ≥ 0");
  }
  if (!(dry_mask.min_std_fraction > 0.0 && dry_mask.min_std_fraction < 1.0)) {
    return field_error("dry_mask.min_std_fraction", dry_mask.min_std_fraction, "must be in (0, 1)");
  }
  const auto& pre = preprocess;
  if (!(pre.highpass_sigma_px >= 0.0)) {
    return field_error("highpass_sigma_px", pre.highpass_sigma_px, "must be ≥ 0 (0 disables)");
  }
  if (!(pre.cap_k >= 0.0)) return field_error("cap_k", pre.cap_k, "must be ≥ 0 (0 disables)");
  if (!(pre.clahe_clip >= 0.0)) return field_error("clahe_clip", pre.clahe_clip, "must be ≥ 0");
  if (pre.clahe_tile_px < 8) return field_error("clahe_tile_px", pre.clahe_tile_px, "must be ≥ 8");
  return std::nullopt;
}

}  // namespace chutelab::piv
