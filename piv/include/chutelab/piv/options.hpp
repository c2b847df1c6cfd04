#pragma once
// Options of the PIV method (§2.2, §4.5). Every field has a default and a comment with its unit
// and trade-off; validate() names the field and the rule a bad value breaks.

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "chutelab/core/enum_names.hpp"
#include "chutelab/core/field_error.hpp"

namespace chutelab::piv {

enum class CorrelationMode {
  circular,  // N×N FFT: fastest; displacements must stay below N/2 (window shifting helps)
  linear,    // zero-padded 2N×2N FFT: no wrap-around aliasing, about 4× the cost
};
enum class Interpolation {
  bspline5,  // quintic B-spline with prefilter (6×6 stencil): least bias for 2–3 px particles
  bspline3,  // cubic B-spline with prefilter (4×4): about half the cost, ~3× the bias of bspline5
  bicubic,   // Keys cubic convolution (a = −0.5, 4×4): no prefilter, visibly biased for small
             // particles
};
enum class Replacement {
  local_fit,         // an isolated vector from the robust local quadratic of its 5×5
                     // neighbours where they are smooth, else the median: follows gradients
                     // along the border
  median,            // median of the valid 3×3 neighbours
  inverse_distance,  // inverse-distance weighted mean of the valid 3×3 neighbours
};
enum class DryMask {
  off,
  pair,      // decided for every pair from its own frames
  sequence,  // decided once from the whole sequence (time-averaged texture)
};

enum class UncertaintyMethod {
  off,
  statistics,  // correlation statistics (Wieneke 2015): from the windows' pixel products
  peak_ratio,  // from the peak ratio alone (Charonko & Vlachos 2013): cheaper, blind to noise
               // that does not lower the ratio
};

enum class Background {
  off,
  min,   // per-pixel minimum over the sequence: the base without particles
  mean,  // per-pixel mean
};

inline std::string_view to_string(CorrelationMode v) {
  return enum_to_string(v);
}
inline std::string_view to_string(Interpolation v) {
  return enum_to_string(v);
}
inline std::string_view to_string(Replacement v) {
  return enum_to_string(v);
}
inline std::string_view to_string(DryMask v) {
  return enum_to_string(v);
}
inline std::string_view to_string(UncertaintyMethod v) {
  return enum_to_string(v);
}
inline std::string_view to_string(Background v) {
  return enum_to_string(v);
}

struct PassOptions {
  int window = 32;       // interrogation window side, px; even, ≥ 8
  double overlap = 0.5;  // fraction of the window shared with the next one, [0, 1)
};

struct MedianTestOptions {
  bool enabled = true;
  double epsilon_px = 0.1;  // noise level ε of Westerweel & Scarano (2005), px
  double threshold = 2.0;   // residual above which a vector is rejected
  // Re-judge each flagged vector against a robust local quadratic of its 5×5 neighbourhood
  // (validation.hpp): keeps resolved gradients and extrema that the 3×3 median cuts off.
  bool local_fit = true;
  // In a run that is not final, a flagged vector whose peak correlation coefficient reaches
  // this is kept for the next run's predictor (validation.hpp); 0 disables.
  double keep_correlation = 0.8;
};

struct ValidationOptions {
  MedianTestOptions median;
  double min_peak_ratio = 1.0;   // highest / second peak; 1 disables (every ratio is ≥ 1)
  double min_correlation = 0.0;  // correlation coefficient of the highest peak; 0 disables
  // Global limits on the displacement, px; infinite disables.
  double u_min_px = -std::numeric_limits<double>::infinity();
  double u_max_px = std::numeric_limits<double>::infinity();
  double v_min_px = -std::numeric_limits<double>::infinity();
  double v_max_px = std::numeric_limits<double>::infinity();
};

struct ReplacementOptions {
  Replacement method = Replacement::local_fit;
  int max_iterations = 20;  // sweeps into holes; each fills nodes next to a valid one
};

struct DryMaskOptions {
  DryMask mode = DryMask::off;
  // A window is dry when the standard deviation of its intensity is below this fraction of
  // the full scale (255 or 65535): bare black base with stray particles has little texture.
  double min_std_fraction = 0.05;
};

struct UncertaintyOptions {
  UncertaintyMethod method = UncertaintyMethod::statistics;
  // Lag of the correlation-statistics variance estimate per σ of the correlation peak
  // (docs/piv_uncertainty.md); larger counts more of the products' spatial correlation.
  double lag_per_width = 2.0;
  // Correlation statistics of a run deformed by a predictor from its own grid (a repeat, or a
  // pass repeating the one before) read low: the predictor was measured with the same
  // windows. Each variance gets N/(N − 1) for its N contributions, and σ this gain on top,
  // fitted at the defaults by bench/piv_uncertainty_fit (docs/piv_uncertainty.md).
  double self_aligned_gain = 0.901;
};

inline constexpr double kMaxHighpassSigmaPx = 1000.0;

struct PreprocessOptions {
  Background background = Background::off;  // subtract this background image of the sequence
  double highpass_sigma_px = 0.0;           // subtract a Gaussian blur of this σ; 0 disables
  double cap_k = 0.0;       // cap intensities at mean + k·std (Shavit et al.); 0 disables
  double clahe_clip = 0.0;  // OpenCV CLAHE clip limit; 0 disables
  int clahe_tile_px = 64;   // CLAHE tile size, px
};

struct PivOptions {
  std::vector<PassOptions> passes = {{32, 0.5}, {16, 0.5}};
  // Repeats of the last pass with the updated predictor, until the largest change of a valid
  // vector is below repeat_tolerance_px. Removes the residual bias of the last pass.
  int final_repeats = 1;
  double repeat_tolerance_px = 0.02;
  bool deform = true;  // symmetric image deformation; false: integer window shifting
  // Smooth the predictor (3×3 binomial) before each pass: keeps repeated deformation stable.
  // Costs a little resolution of the predictor only, recovered by the next residual.
  bool smooth_predictor = true;
  Interpolation interpolation = Interpolation::bspline5;
  CorrelationMode correlation = CorrelationMode::circular;
  ValidationOptions validation;
  ReplacementOptions replacement;
  DryMaskOptions dry_mask;
  PreprocessOptions preprocess;
  UncertaintyOptions uncertainty;

  // An empty result means valid; otherwise the field ("passes[1].window"), its value and rule.
  std::optional<FieldError> validate() const;
};

}  // namespace chutelab::piv

// The one name table of each choice (CLI flags, file attributes).
template <>
struct chutelab::EnumNames<chutelab::piv::CorrelationMode> {
  using E = chutelab::piv::CorrelationMode;
  static constexpr std::array<std::pair<E, std::string_view>, 2> table{
      {{E::circular, "circular"}, {E::linear, "linear"}}};
};
template <>
struct chutelab::EnumNames<chutelab::piv::Interpolation> {
  using E = chutelab::piv::Interpolation;
  static constexpr std::array<std::pair<E, std::string_view>, 3> table{
      {{E::bspline5, "bspline5"}, {E::bspline3, "bspline3"}, {E::bicubic, "bicubic"}}};
};
template <>
struct chutelab::EnumNames<chutelab::piv::Replacement> {
  using E = chutelab::piv::Replacement;
  static constexpr std::array<std::pair<E, std::string_view>, 3> table{
      {{E::local_fit, "fit"}, {E::median, "median"}, {E::inverse_distance, "idw"}}};
};
template <>
struct chutelab::EnumNames<chutelab::piv::DryMask> {
  using E = chutelab::piv::DryMask;
  static constexpr std::array<std::pair<E, std::string_view>, 3> table{
      {{E::off, "off"}, {E::pair, "pair"}, {E::sequence, "sequence"}}};
};
template <>
struct chutelab::EnumNames<chutelab::piv::UncertaintyMethod> {
  using E = chutelab::piv::UncertaintyMethod;
  static constexpr std::array<std::pair<E, std::string_view>, 3> table{
      {{E::off, "off"}, {E::statistics, "statistics"}, {E::peak_ratio, "peak-ratio"}}};
};
template <>
struct chutelab::EnumNames<chutelab::piv::Background> {
  using E = chutelab::piv::Background;
  static constexpr std::array<std::pair<E, std::string_view>, 3> table{
      {{E::off, "off"}, {E::min, "min"}, {E::mean, "mean"}}};
};
