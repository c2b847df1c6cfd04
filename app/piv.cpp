// chutelab piv: PIV of one image pair or a sequence (issue #3; docs in README "chutelab piv").
#include <iostream>
#include <memory>
#include <numbers>
#include <optional>

#include "chutelab/core/enum_names.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/field_error.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/piv/run.hpp"
#include "commands.hpp"

namespace chutelab::app {
namespace {

struct PivFlags {
  std::vector<std::string> images;
  std::vector<int> windows{32, 16};
  std::vector<double> overlaps{0.5};
  std::string pairing = "ab";
  std::string interpolation = "bspline5";
  std::string correlation = "circular";
  std::string replacement = "fit";
  std::string dry_mask = "off";
  std::string background = "off";
  std::string uncertainty = "statistics";
  std::string downstream = "right";
  std::int64_t first_pair = 0;
  std::int64_t max_pairs = 0;
  std::vector<double> limits;
  std::vector<double> origin;
  std::optional<double> inclination_deg, rotation_rpm;
  bool no_deform = false;
  bool no_median = false;
  bool no_local_fit = false;
  piv::PivRunOptions run;
};

// Which flag sets which field of PivRunOptions / PivOptions (the library names only fields).
constexpr FieldInput kPivFlags[] = {
    {"input", "input"},
    {"frame_a", "A"},
    {"frame_b", "B"},
    {"sequence", "--sequence"},
    {"mask", "--mask"},
    {"output", "--out/--csv"},
    {"out_h5", "--out"},
    {"out_csv", "--csv"},
    {"csv_uncertainty", "--csv-uncertainty"},
    {"uncertainty.method", "--uncertainty"},
    {"passes", "--window"},
    {"passes.window", "--window"},
    {"passes.overlap", "--overlap"},
    {"final_repeats", "--repeats"},
    {"repeat_tolerance_px", "--tolerance"},
    {"validation.median.epsilon_px", "--median-epsilon"},
    {"validation.median.threshold", "--median-threshold"},
    {"validation.median.keep_correlation", "--keep-correlation"},
    {"validation.min_peak_ratio", "--min-peak-ratio"},
    {"validation.min_correlation", "--min-correlation"},
    {"validation.limits", "--limits"},
    {"dry_mask.min_std_fraction", "--dry-threshold"},
    {"preprocess.background", "--background"},
    {"preprocess.highpass_sigma_px", "--highpass"},
    {"preprocess.cap_k", "--cap"},
    {"preprocess.clahe_clip", "--clahe"},
    {"sequence_options.ensemble", "--ensemble"},
    {"sequence_options.first_pair", "--first-pair"},
    {"units.dt_s", "--dt"},
    {"units.m_per_px", "--scale"},
    {"units.origin", "--origin"},
};

std::size_t count_flag(std::int64_t value, const char* flag) {
  if (value < 0) throw UserError(std::to_string(value) + " is negative: give 0 or more", flag);
  return static_cast<std::size_t>(value);
}

piv::PivRunOptions to_run_options(PivFlags f) {
  piv::PivRunOptions o = std::move(f.run);
  if (!f.images.empty()) {
    if (f.images.size() != 2) throw UserError("give exactly two images, A and B", "input");
    o.frame_a = f.images[0];
    o.frame_b = f.images[1];
  }
  if (f.overlaps.size() != 1 && f.overlaps.size() != f.windows.size()) {
    throw UserError("give one overlap for all passes or one per window", "--overlap");
  }
  o.piv.passes.clear();
  for (std::size_t p = 0; p < f.windows.size(); ++p) {
    o.piv.passes.push_back({f.windows[p], f.overlaps.size() == 1 ? f.overlaps[0] : f.overlaps[p]});
  }
  const auto pairing = piv::pairing_from_string(f.pairing);
  if (!pairing)
    throw UserError("'" + f.pairing + "' is not ab, consecutive or skip:N", "--pairing");
  o.sequence_options.pairing = *pairing;
  o.sequence_options.first_pair = count_flag(f.first_pair, "--first-pair");
  o.sequence_options.max_pairs = count_flag(f.max_pairs, "--max-pairs");
  o.piv.interpolation = parse_enum<piv::Interpolation>(f.interpolation, "--interpolation");
  o.piv.correlation = parse_enum<piv::CorrelationMode>(f.correlation, "--correlation");
  o.piv.replacement.method = parse_enum<piv::Replacement>(f.replacement, "--replace");
  o.piv.dry_mask.mode = parse_enum<piv::DryMask>(f.dry_mask, "--dry-mask");
  o.piv.preprocess.background = parse_enum<piv::Background>(f.background, "--background");
  o.piv.uncertainty.method = parse_enum<piv::UncertaintyMethod>(f.uncertainty, "--uncertainty");
  o.units.downstream = parse_enum<piv::Downstream>(f.downstream, "--downstream");
  if (!f.limits.empty()) {
    if (f.limits.size() != 4) throw UserError("give four values umin,umax,vmin,vmax", "--limits");
    auto& v = o.piv.validation;
    v.u_min_px = f.limits[0];
    v.u_max_px = f.limits[1];
    v.v_min_px = f.limits[2];
    v.v_max_px = f.limits[3];
  }
  if (!f.origin.empty()) {
    if (f.origin.size() != 2) throw UserError("give two values X,Y in px", "--origin");
    o.units.origin_x_px = f.origin[0];
    o.units.origin_y_px = f.origin[1];
  }
  if (f.inclination_deg) o.units.inclination_rad = *f.inclination_deg * std::numbers::pi / 180.0;
  if (f.rotation_rpm) o.units.omega_rad_s = *f.rotation_rpm * std::numbers::pi / 30.0;
  o.piv.deform = !f.no_deform;
  o.piv.validation.median.enabled = !f.no_median;
  o.piv.validation.median.local_fit = !f.no_local_fit;
  return o;
}

}  // namespace

Action add_piv_command(CLI::App& sub) {
  auto f = std::make_shared<PivFlags>();
  auto& o = f->run;
  sub.add_option("images", f->images, "Frames A and B of one pair (PNG, TIFF, BMP, JPEG)");
  sub.add_option("--sequence", o.sequence,
                 "Image sequence: a directory, a quoted glob ('run/*.tif') or a multi-page TIFF");
  sub.add_option("--pairing", f->pairing,
                 "ab (1-2, 3-4), consecutive (1-2, 2-3) or skip:N (i with i+N)")
      ->capture_default_str();
  sub.add_option("--first-pair", f->first_pair, "First pair to process (0-based)");
  sub.add_option("--max-pairs", f->max_pairs, "Process at most N pairs (0: all)");
  sub.add_flag("--ensemble", o.sequence_options.ensemble,
               "Ensemble correlation: sum correlation planes over all pairs (steady mean field)");
  sub.add_option("--window", f->windows, "Window sizes of the passes, px, even (e.g. 64,32,16)")
      ->delimiter(',')
      ->capture_default_str();
  sub.add_option("--overlap", f->overlaps, "Overlap fraction, one for all passes or one per pass")
      ->delimiter(',')
      ->capture_default_str();
  sub.add_option("--repeats", o.piv.final_repeats, "Extra iterations of the last pass")
      ->capture_default_str();
  sub.add_option("--tolerance", o.piv.repeat_tolerance_px,
                 "Stop repeating when no vector changes by more than this, px")
      ->capture_default_str();
  sub.add_flag("--no-deform", f->no_deform, "Integer window shifting instead of image deformation");
  sub.add_option("--interpolation", f->interpolation,
                 "Deformation resampling: bspline5, bspline3, bicubic")
      ->capture_default_str();
  sub.add_option("--correlation", f->correlation, "circular (N x N FFT) or linear (zero-padded)")
      ->capture_default_str();
  sub.add_flag("--no-median", f->no_median, "Switch off the normalised median test");
  sub.add_flag("--no-local-fit", f->no_local_fit,
               "Median test alone: do not re-judge flagged vectors against a local quadratic fit");
  sub.add_option("--median-threshold", o.piv.validation.median.threshold, "Median test threshold")
      ->capture_default_str();
  sub.add_option("--median-epsilon", o.piv.validation.median.epsilon_px,
                 "Median test noise level, px")
      ->capture_default_str();
  sub.add_option("--keep-correlation", o.piv.validation.median.keep_correlation,
                 "Passes before the final one keep flagged vectors whose peak correlation "
                 "coefficient reaches this, for the predictor (0: off)")
      ->capture_default_str();
  sub.add_option("--min-peak-ratio", o.piv.validation.min_peak_ratio,
                 "Reject vectors whose first/second peak ratio is lower (1: off)")
      ->capture_default_str();
  sub.add_option("--min-correlation", o.piv.validation.min_correlation,
                 "Reject vectors whose peak correlation coefficient is lower (0: off)")
      ->capture_default_str();
  sub.add_option("--limits", f->limits, "Global displacement limits umin,umax,vmin,vmax, px")
      ->delimiter(',');
  sub.add_option("--replace", f->replacement,
                 "Replacement of rejected vectors: fit (an isolated one from a local quadratic "
                 "where smooth, else median), median or idw")
      ->capture_default_str();
  sub.add_option("--mask", o.mask, "Mask image of the frames' size; nonzero pixels are excluded");
  sub.add_option("--dry-mask", f->dry_mask, "Mask dry regions: off, pair or sequence")
      ->capture_default_str();
  sub.add_option("--dry-threshold", o.piv.dry_mask.min_std_fraction,
                 "Dry where the local intensity std is below this fraction of the bright level")
      ->capture_default_str();
  sub.add_option("--background", f->background,
                 "Subtract the sequence background: off, min or mean")
      ->capture_default_str();
  sub.add_option("--highpass", o.piv.preprocess.highpass_sigma_px,
                 "High-pass filter sigma, px (0: off)");
  sub.add_option("--cap", o.piv.preprocess.cap_k, "Cap intensities at mean + K std (0: off)");
  sub.add_option("--clahe", o.piv.preprocess.clahe_clip, "CLAHE clip limit (0: off)");
  sub.add_option("--dt", o.units.dt_s, "Time between frames A and B, s (with --scale: velocities)");
  sub.add_option("--scale", o.units.m_per_px, "Image scale, m per px");
  sub.add_option("--origin", f->origin, "Pixel X,Y of chute z = 0 on the centreline x = 0")
      ->delimiter(',');
  sub.add_option("--downstream", f->downstream, "Flow direction in the image: right or left")
      ->capture_default_str();
  sub.add_option("--inclination", f->inclination_deg,
                 "The chute's inclination (deg), recorded for chutelab validate");
  sub.add_option("--rotation", f->rotation_rpm,
                 "The chute's rotation (rpm, > 0 counter-clockwise from above), recorded for "
                 "chutelab validate");
  sub.add_option("--out", o.out_h5, "Result file (HDF5, layout in docs/formats.md)");
  sub.add_option("--csv", o.out_csv, "CSV x,y,u,v,flag of the pair, or of the sequence's mean");
  sub.add_option("--uncertainty", f->uncertainty,
                 "Uncertainty of each vector: statistics (correlation statistics), peak-ratio "
                 "(coarser, cheaper) or off")
      ->capture_default_str();
  sub.add_flag("--csv-uncertainty", o.csv_uncertainty,
               "Add sigma_u,sigma_v (px) to the CSV: of the pair, the ensemble field or the "
               "sequence's mean");
  return [f] {
    piv::PivRunSummary s;
    with_field_inputs(kPivFlags, [&] { s = piv::run_piv(to_run_options(*f)); });
    if (!run_context().quiet) {
      std::fprintf(stderr,
                   "piv: %zu pair%s, %zu vectors each, %.1f%% valid, %.2f s (%.1f pairs/s)\n",
                   s.pairs, s.pairs == 1 ? "" : "s", s.vectors_per_pair, 100.0 * s.valid_fraction,
                   s.seconds, s.seconds > 0 ? s.pairs / s.seconds : 0.0);
    }
  };
}

}  // namespace chutelab::app
