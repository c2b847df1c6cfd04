#include "chutelab/piv/run.hpp"

#include <chrono>
#include <cmath>

#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/case_file.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/image_io.hpp"
#include "chutelab/core/outputs.hpp"
#include "chutelab/core/progress.hpp"
#include "chutelab/piv/preprocess.hpp"
#include "chutelab/piv/status.hpp"

namespace chutelab::piv {

std::string describe_options(const PivRunOptions& o) {
  std::string s;
  const auto line = [&](const std::string& key, const std::string& value) {
    s += key + " = " + value + "\n";
  };
  const auto quote = [](const std::string& v) { return "\"" + v + "\""; };
  const auto num = [](double v) { return format_number(v); };
  std::string windows, overlaps;
  for (const auto& p : o.piv.passes) {
    windows += (windows.empty() ? "" : ", ") + std::to_string(p.window);
    overlaps += (overlaps.empty() ? "" : ", ") + num(p.overlap);
  }
  s += "[input]\n";
  if (o.sequence.empty()) {
    line("frame_a", quote(o.frame_a));
    line("frame_b", quote(o.frame_b));
  } else {
    line("sequence", quote(o.sequence));
    line("pairing", quote(to_string(o.sequence_options.pairing)));
    line("first_pair", std::to_string(o.sequence_options.first_pair));
    line("max_pairs", std::to_string(o.sequence_options.max_pairs));
    line("ensemble", o.sequence_options.ensemble ? "true" : "false");
  }
  line("mask", quote(o.mask));
  s += "\n[piv]\n";
  line("window", "[" + windows + "]");
  line("overlap", "[" + overlaps + "]");
  line("final_repeats", std::to_string(o.piv.final_repeats));
  line("repeat_tolerance_px", num(o.piv.repeat_tolerance_px));
  line("deform", o.piv.deform ? "true" : "false");
  line("smooth_predictor", o.piv.smooth_predictor ? "true" : "false");
  line("interpolation", quote(std::string(to_string(o.piv.interpolation))));
  line("correlation", quote(std::string(to_string(o.piv.correlation))));
  const auto& v = o.piv.validation;
  line("median_test", v.median.enabled ? "true" : "false");
  line("median_epsilon_px", num(v.median.epsilon_px));
  line("median_threshold", num(v.median.threshold));
  line("median_local_fit", v.median.local_fit ? "true" : "false");
  line("median_keep_correlation", num(v.median.keep_correlation));
  line("min_peak_ratio", num(v.min_peak_ratio));
  line("min_correlation", num(v.min_correlation));
  line("limits_px", "[" + num(v.u_min_px) + ", " + num(v.u_max_px) + ", " + num(v.v_min_px) + ", " +
                        num(v.v_max_px) + "]");
  line("replacement", quote(std::string(to_string(o.piv.replacement.method))));
  line("dry_mask", quote(std::string(to_string(o.piv.dry_mask.mode))));
  line("dry_threshold", num(o.piv.dry_mask.min_std_fraction));
  const auto& pre = o.piv.preprocess;
  line("background", quote(std::string(to_string(pre.background))));
  line("highpass_sigma_px", num(pre.highpass_sigma_px));
  line("cap_k", num(pre.cap_k));
  line("clahe_clip", num(pre.clahe_clip));
  line("uncertainty", quote(std::string(to_string(o.piv.uncertainty.method))));
  line("uncertainty_lag_per_width", num(o.piv.uncertainty.lag_per_width));
  line("uncertainty_self_aligned_gain", num(o.piv.uncertainty.self_aligned_gain));
  s += "\n[units]\n";
  line("dt_s", num(o.units.dt_s));
  line("m_per_px", num(o.units.m_per_px));
  line("origin_px", "[" + num(o.units.origin_x_px) + ", " + num(o.units.origin_y_px) + "]");
  line("downstream", quote(std::string(enum_to_string(o.units.downstream))));
  return s;
}

namespace {

std::optional<FieldError> validate_units(const PhysicalUnits& u) {
  for (const auto& [field, value] :
       {std::pair{"units.dt_s", u.dt_s}, {"units.m_per_px", u.m_per_px}}) {
    if (!(value >= 0.0 && std::isfinite(value))) {
      return field_error(field, value, "must be finite and ≥ 0 (0: no velocities)");
    }
  }
  if ((u.dt_s > 0.0) != (u.m_per_px > 0.0)) {
    return FieldError{u.dt_s > 0.0 ? "units.m_per_px" : "units.dt_s",
                      "velocities need both the time between frames and the scale"};
  }
  if (!std::isfinite(u.origin_x_px) || !std::isfinite(u.origin_y_px)) {
    return FieldError{"units.origin", "must be two finite pixel coordinates"};
  }
  return std::nullopt;
}

}  // namespace

std::optional<FieldError> validate(const PivRunOptions& o) {
  const bool pair_mode = !o.frame_a.empty() || !o.frame_b.empty();
  if (pair_mode == !o.sequence.empty()) {
    return FieldError{"input", "give either two images A B or a sequence, not both or neither"};
  }
  if (pair_mode && (o.frame_a.empty() || o.frame_b.empty())) {
    return FieldError{"input", "pair mode needs two images, A and B"};
  }
  if (o.out_h5.empty() && o.out_csv.empty()) {
    return FieldError{"output", "nothing to write: give an HDF5 and/or a CSV result file"};
  }
  if (auto error = o.piv.validate()) return error;
  if (pair_mode && o.piv.preprocess.background != Background::off) {
    return FieldError{"preprocess.background", "background subtraction needs a sequence"};
  }
  if (pair_mode && o.sequence_options.ensemble) {
    return FieldError{"sequence_options.ensemble", "ensemble correlation needs a sequence"};
  }
  if (auto error = validate_units(o.units)) return error;
  if (o.csv_uncertainty && o.out_csv.empty()) {
    return FieldError{"csv_uncertainty", "adds columns to the CSV: give a CSV file too"};
  }
  if (o.csv_uncertainty && o.piv.uncertainty.method == UncertaintyMethod::off) {
    return FieldError{"csv_uncertainty", "needs the uncertainty: it is switched off"};
  }
  if (o.sequence_options.ensemble && o.piv.uncertainty.method == UncertaintyMethod::peak_ratio) {
    return FieldError{"uncertainty.method",
                      "peak-ratio is fitted to single pairs: an ensemble needs statistics or off"};
  }
  return check_output_files(
      {{o.frame_a, "frame_a"}, {o.frame_b, "frame_b"}, {o.sequence, "sequence"}, {o.mask, "mask"}},
      {{o.out_h5, "out_h5"}, {o.out_csv, "out_csv"}});
}

namespace {

PixelMask load_mask(const std::string& path, int width, int height) {
  if (path.empty()) return {};
  const Image mask = read_image(path);
  if (mask.width() != width || mask.height() != height) {
    throw UserError("mask is " + std::to_string(mask.width()) + "x" +
                        std::to_string(mask.height()) + " px but the images are " +
                        std::to_string(width) + "x" + std::to_string(height),
                    path);
  }
  return pixel_mask_from_image(mask);
}

std::vector<float> as_floats(const Image& image) {
  const Image gray = to_gray_f32(image);
  const auto s = gray.samples<float>();
  return {s.begin(), s.end()};
}

SequenceResult run_pair(const PivRunOptions& o) {
  const Image a = read_image(o.frame_a);
  const Image b = read_image(o.frame_b);
  if (a.width() != b.width() || a.height() != b.height()) {
    throw UserError("image B is " + std::to_string(b.width()) + "x" + std::to_string(b.height()) +
                        " px but image A is " + std::to_string(a.width()) + "x" +
                        std::to_string(a.height()),
                    o.frame_b);
  }
  const int w = a.width(), h = a.height();
  PivProcessor piv(o.piv, w, h);
  piv.set_static_mask(load_mask(o.mask, w, h));
  std::vector<float> fa = as_floats(a), fb = as_floats(b);
  preprocess_frame(fa, w, h, o.piv.preprocess, {});
  preprocess_frame(fb, w, h, o.piv.preprocess, {});
  PixelMask dry;
  if (o.piv.dry_mask.mode != DryMask::off) {
    const int window = o.piv.passes.back().window;
    std::vector<float> t = local_texture(fa, w, h, window);
    const std::vector<float> tb = local_texture(fb, w, h, window);
    for (std::size_t k = 0; k < t.size(); ++k) t[k] = 0.5f * (t[k] + tb[k]);
    dry = dry_pixels(t, intensity_scale(fa), o.piv.dry_mask);
  }
  SequenceResult result;
  result.frames = {{0, 1}};
  result.pairs.push_back(piv.process_pair(fa, fb, dry));
  result.average = time_average(result.pairs);
  return result;
}

}  // namespace

PivRunSummary run_piv(const PivRunOptions& o) {
  if (const auto error = validate(o)) throw FieldUserError(*error);
  const auto start = std::chrono::steady_clock::now();
  SequenceResult result;
  if (o.sequence.empty()) {
    result = run_pair(o);
  } else {
    const ImageSequence seq = ImageSequence::open(o.sequence);
    const PixelMask mask = load_mask(o.mask, seq.width(), seq.height());
    const std::size_t pairs = make_pairs(seq.size(), o.sequence_options.pairing).size();
    const std::size_t todo =
        o.sequence_options.max_pairs == 0 ? pairs : std::min(pairs, o.sequence_options.max_pairs);
    const int passes = static_cast<int>(o.piv.passes.size()) + o.piv.final_repeats;
    Progress progress("piv", o.sequence_options.ensemble ? todo * passes : todo, "pairs");
    result = process_sequence(seq, o.piv, o.sequence_options, mask, &progress);
    progress.finish();
  }

  // Each file is written under a temporary name; they appear together, when both are complete.
  OutputSet outputs;
  std::optional<AtomicTextFile> csv;
  std::optional<H5Writer> h5;
  if (!o.out_csv.empty()) {
    // One pair: its field and σ; a sequence: the time average and the σ of its mean.
    const PivField* single = result.pairs.size() == 1 ? &result.pairs.front()
                             : result.ensemble        ? &*result.ensemble
                                                      : nullptr;
    const VectorField2D csv_field = single ? single->field : average_as_field(result.average);
    std::vector<double> su, sv;
    if (o.csv_uncertainty) {
      if (single) {
        su.assign(single->sigma_u.begin(), single->sigma_u.end());
        sv.assign(single->sigma_v.begin(), single->sigma_v.end());
      } else {
        su = result.average.sigma_mean_u;
        sv = result.average.sigma_mean_v;
      }
      if (su.size() != csv_field.size()) su.assign(csv_field.size(), std::nan(""));
      if (sv.size() != csv_field.size()) sv.assign(csv_field.size(), std::nan(""));
    }
    csv.emplace(o.out_csv);
    write_piv_csv(*csv, csv_field, su, sv);
    outputs.add([&] { csv->finish(); }, [&] { csv->publish(); });
  }
  if (!o.out_h5.empty()) {
    h5.emplace(o.out_h5);
    write_piv_h5(*h5, result, o.units, describe_options(o), o.piv.uncertainty.method);
    outputs.add([&] { h5->finish(); }, [&] { h5->publish(); });
  }
  outputs.commit();

  PivRunSummary summary;
  summary.pairs = result.frames.size();
  summary.vectors_per_pair = result.average.grid.size();
  std::size_t valid = 0, unmasked = 0;
  const auto count = [&](const PivField& f) {
    for (auto s : f.field.status) {
      unmasked += is_masked(s) ? 0 : 1;
      valid += is_valid(s) ? 1 : 0;
    }
  };
  for (const PivField& f : result.pairs) count(f);
  if (result.ensemble) count(*result.ensemble);
  summary.valid_fraction = unmasked ? static_cast<double>(valid) / unmasked : 0.0;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace chutelab::piv
