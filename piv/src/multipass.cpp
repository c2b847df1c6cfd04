#include "chutelab/piv/multipass.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include "chutelab/core/error.hpp"
#include "chutelab/core/field_error.hpp"
#include "chutelab/core/parallel.hpp"
#include "chutelab/core/progress.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/piv/correlation.hpp"
#include "chutelab/piv/deform.hpp"
#include "chutelab/piv/piv_grid.hpp"
#include "chutelab/piv/status.hpp"
#include "chutelab/piv/uncertainty.hpp"
#include "chutelab/piv/validation.hpp"

namespace chutelab::piv {

struct PivProcessor::Pass {
  Grid2D grid;
  int window = 0;
  std::shared_ptr<CorrelationPlan> plan;  // shared by passes of equal window size
};

struct PivWorkspace::Impl {
  std::vector<std::vector<std::unique_ptr<Correlator>>> correlators;  // [thread][pass]
  std::vector<std::vector<std::uint8_t>> window_masks;                // [thread], 2 × N×N
  ResamplingImage resample_a, resample_b;
  std::vector<float> warped_a, warped_b;
  OutsidePixels outside;
};

PivWorkspace::PivWorkspace() : impl_(std::make_unique<Impl>()) {}
PivWorkspace::~PivWorkspace() = default;
PivWorkspace::PivWorkspace(PivWorkspace&&) noexcept = default;
PivWorkspace& PivWorkspace::operator=(PivWorkspace&&) noexcept = default;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Copies an n×n window with top-left (x0, y0), replicating edge pixels outside the frame
// (only window shifting reaches outside).
void fill_window(std::span<const float> image, int width, int height, int x0, int y0, int n,
                 float* out) {
  const bool inside = x0 >= 0 && y0 >= 0 && x0 + n <= width && y0 + n <= height;
  // The usual sides as fixed-size copies, which the compiler inlines: a library memmove call
  // per 16-float row cost 3 % of a pair.
  const auto copy_rows = [&]<int N>(std::integral_constant<int, N>) {
    for (int y = 0; y < N; ++y) {
      std::memcpy(out + static_cast<std::size_t>(y) * N,
                  image.data() + static_cast<std::size_t>(y0 + y) * width + x0, N * sizeof(float));
    }
  };
  if (inside && n == 16) return copy_rows(std::integral_constant<int, 16>{});
  if (inside && n == 32) return copy_rows(std::integral_constant<int, 32>{});
  for (int y = 0; y < n; ++y) {
    const int sy = inside ? y0 + y : std::clamp(y0 + y, 0, height - 1);
    const float* row = image.data() + static_cast<std::size_t>(sy) * width;
    if (inside) {
      std::copy(row + x0, row + x0 + n, out + static_cast<std::size_t>(y) * n);
    } else {
      for (int x = 0; x < n; ++x) out[y * n + x] = row[std::clamp(x0 + x, 0, width - 1)];
    }
  }
}

// Whether any pixel of the window is left out of its correlation, and the window's pixel mask
// if so: masked pixels, and those a deformation sampled from outside a frame (deform.hpp).
bool fill_window_mask(const PixelMask& pixels, const OutsidePixels* outside, int width, int height,
                      int x0, int y0, int n, std::uint8_t* out) {
  const bool near_border = outside && outside->touches(x0, y0, n, width, height);
  if (pixels.empty() && !near_border) return false;
  bool any = false;
  for (int y = 0; y < n; ++y) {
    const std::size_t sy = static_cast<std::size_t>(std::clamp(y0 + y, 0, height - 1));
    for (int x = 0; x < n; ++x) {
      const std::size_t k = sy * width + std::clamp(x0 + x, 0, width - 1);
      const std::uint8_t m =
          (pixels.empty() ? 0 : pixels[k]) | (near_border ? outside->mask[k] : 0);
      out[y * n + x] = m;
      any = any || m != 0;
    }
  }
  return any;
}

// Where the two windows of a node sit and what displacement they already account for.
struct WindowPlacement {
  int ax = 0, ay = 0, bx = 0, by = 0;  // top-left corners in frames A and B
  double base_u = 0.0, base_v = 0.0;   // displacement added to the correlation's residual
};

WindowPlacement place_windows(int x0, int y0, double pu, double pv, bool deformed) {
  WindowPlacement p{x0, y0, x0, y0, pu, pv};
  if (deformed) return p;  // the frames themselves were moved by the predictor
  // Integer window shifting, split between the frames: A back by ⌊D/2⌋, B forward by ⌈D/2⌉.
  const int du = static_cast<int>(std::lround(pu)), dv = static_cast<int>(std::lround(pv));
  const int au = -static_cast<int>(std::floor(du / 2.0)),
            av = -static_cast<int>(std::floor(dv / 2.0));
  p.ax = x0 + au;
  p.ay = y0 + av;
  p.bx = x0 + du + au;
  p.by = y0 + dv + av;
  p.base_u = du;
  p.base_v = dv;
  return p;
}

// One pass's field and peak values before validation.
struct PassOutput {
  VectorField2D field;
  std::vector<float> ratio;
  std::vector<float> coefficient;
  std::vector<float> sigma_u, sigma_v;

  explicit PassOutput(const Grid2D& g)
      : field(VectorField2D::zeros(g)),
        ratio(g.size(), kNaN),
        coefficient(g.size(), kNaN),
        sigma_u(g.size(), kNaN),
        sigma_v(g.size(), kNaN) {}

  void set_uncertainty(std::size_t k, const VectorUncertainty& sigma) {
    sigma_u[k] = static_cast<float>(sigma.u);
    sigma_v[k] = static_cast<float>(sigma.v);
  }

  void mark_masked(std::size_t k) {
    field.u[k] = field.v[k] = std::numeric_limits<double>::quiet_NaN();
    field.status[k] = kMasked;
  }

  // Node k measured base + the plane's peak; kNoPeak where the plane has none. Returns the peak.
  CorrelationPeak record(std::size_t k, const WindowPlacement& w, std::span<const float> plane,
                         int size, int window, CorrelationMode mode, double energy_a,
                         double energy_b, bool second) {
    field.u[k] = w.base_u;
    field.v[k] = w.base_v;
    if (!(energy_a > 0.0 && energy_b > 0.0)) {
      field.status[k] = kNoPeak;
      return {};
    }
    const CorrelationPeak peak = find_correlation_peak(
        plane, size, window, mode, 1.0 / std::sqrt(energy_a * energy_b), second);
    if (!peak.found) {
      field.status[k] = kNoPeak;
      return peak;
    }
    field.u[k] = w.base_u + peak.dx;
    field.v[k] = w.base_v + peak.dy;
    ratio[k] = static_cast<float>(peak.peak_ratio());
    coefficient[k] = static_cast<float>(peak.height);
    return peak;
  }
};

// The uncertainty of one window's vector by the chosen method. A self-aligned run's correlation
// statistics get the fitted-displacement correction and the gain (PivProcessor::self_aligned).
VectorUncertainty window_uncertainty(const UncertaintyOptions& options, const CorrelationPeak& peak,
                                     const Correlator& corr, int slot, bool self_aligned) {
  if (options.method == UncertaintyMethod::peak_ratio) {
    const double sigma = peak_ratio_uncertainty(peak.peak_ratio());
    return {sigma, sigma};
  }
  const VectorUncertainty raw =
      correlation_statistics(corr.mean_free_a(slot), corr.mean_free_b(slot), corr.size(), peak,
                             options.lag_per_width, self_aligned);
  const double gain = self_aligned ? options.self_aligned_gain : 1.0;
  return {gain * raw.u, gain * raw.v};
}

double max_change(const VectorField2D& before, const VectorField2D& after) {
  double change = 0.0;
  for (std::size_t k = 0; k < after.size(); ++k) {
    if (!is_valid(after.status[k]) || !has_value(before.status[k])) continue;
    change =
        std::max({change, std::abs(after.u[k] - before.u[k]), std::abs(after.v[k] - before.v[k])});
  }
  return change;
}

// The validation of run `run`: the median test's ε grows with the pass's window over the final
// one. ε stands for what a vector may be off without being wrong, and a coarse window also
// averages away structure finer than itself: on a 1.5 px, 64 px sinusoid the 32 px pass's
// extrema failed the 0.1 px test, and their replacements steered the final vectors there
// (docs/piv_validation.md has the figures).
ValidationOptions pass_validation(const PivOptions& options, int run) {
  ValidationOptions validation = options.validation;
  const std::size_t p =
      std::min<std::size_t>(static_cast<std::size_t>(run), options.passes.size() - 1);
  validation.median.epsilon_px *=
      static_cast<double>(options.passes[p].window) / options.passes.back().window;
  return validation;
}

// What passes share after their correlations: validation, replacement, the convergence check
// of repeats, and the predictor of the next pass. Returns true when no further pass is needed.
bool finish_pass(const PivOptions& options, int run, int passes, bool may_be_final,
                 PassOutput&& out, PivField& result, VectorField2D& dense) {
  const ValidationOptions validation = pass_validation(options, run);
  validate_vectors(out.field, out.ratio, out.coefficient, validation);
  if (!may_be_final) keep_correlated_vectors(out.field, out.coefficient, validation.median);
  replace_outliers(out.field, options.replacement, validation.median.epsilon_px);
  for (std::size_t k = 0; k < out.field.size(); ++k) {  // an uncertainty only for measurements
    if (!is_valid(out.field.status[k])) out.sigma_u[k] = out.sigma_v[k] = kNaN;
  }
  const bool repeating = run >= passes;
  const double change = repeating ? max_change(result.field, out.field) : 0.0;
  result.field = std::move(out.field);
  result.peak_ratio = std::move(out.ratio);
  result.correlation = std::move(out.coefficient);
  result.sigma_u = std::move(out.sigma_u);
  result.sigma_v = std::move(out.sigma_v);
  result.passes_run = run + 1;
  if (repeating && change < options.repeat_tolerance_px) return true;
  dense = dense_predictor(result.field);
  if (options.smooth_predictor) dense = smooth_predictor(dense);
  return false;
}

}  // namespace

PivProcessor::PivProcessor(PivOptions options, int width, int height)
    : options_(std::move(options)), width_(width), height_(height) {
  if (auto error = options_.validate()) throw FieldUserError(*error);
  for (std::size_t p = 0; p < options_.passes.size(); ++p) {
    const PassOptions& po = options_.passes[p];
    if (po.window > width || po.window > height) {
      throw FieldUserError({"passes[" + std::to_string(p) + "].window",
                            std::to_string(po.window) + " px is larger than the " +
                                std::to_string(width) + "x" + std::to_string(height) +
                                " px image"});
    }
    Pass pass;
    pass.window = po.window;
    pass.grid = make_piv_grid(width, height, po.window, window_step(po.window, po.overlap));
    for (const Pass& earlier : passes_) {
      if (earlier.window == po.window) pass.plan = earlier.plan;
    }
    if (!pass.plan) pass.plan = std::make_shared<CorrelationPlan>(po.window, options_.correlation);
    passes_.push_back(std::move(pass));
  }
  // The first of the trailing passes that share the final grid.
  const PassOptions& last = options_.passes.back();
  first_final_grid_run_ = static_cast<int>(options_.passes.size()) - 1;
  while (first_final_grid_run_ > 0 &&
         options_.passes[first_final_grid_run_ - 1].window == last.window &&
         options_.passes[first_final_grid_run_ - 1].overlap == last.overlap) {
    --first_final_grid_run_;
  }
}

PivProcessor::~PivProcessor() = default;

const Grid2D& PivProcessor::grid() const {
  return passes_.back().grid;
}

int PivProcessor::total_runs() const {
  return static_cast<int>(passes_.size()) + options_.final_repeats;
}

std::size_t PivProcessor::pass_index(int run) const {
  return std::min(static_cast<std::size_t>(run), passes_.size() - 1);  // repeats use the last
}

// Any repeat can be final (it stops once converged); the last pass itself is final only when
// there are no repeats.
bool PivProcessor::may_be_final(int run) const {
  const int passes = static_cast<int>(passes_.size());
  return options_.final_repeats == 0 ? run + 1 >= passes : run >= passes;
}

// Peak ratios are reported for the final run and computed in earlier ones only where the
// peak-ratio test is on: the second peak costs as much as the first.
bool PivProcessor::wants_second_peak(int run) const {
  return options_.validation.min_peak_ratio > 1.0 || may_be_final(run);
}

// Either method: the runs that may be final.
bool PivProcessor::wants_uncertainty(int run) const {
  return options_.uncertainty.method != UncertaintyMethod::off && may_be_final(run);
}

// A run after the first on the final grid is deformed by a predictor measured with its own
// windows (docs/piv_uncertainty.md); window shifting moves whole pixels and aligns nothing.
bool PivProcessor::self_aligned(int run) const {
  return options_.deform && run > first_final_grid_run_;
}

void PivProcessor::set_static_mask(PixelMask mask) {
  CHUTELAB_ASSERT(mask.empty() || mask.size() == static_cast<std::size_t>(width_) * height_);
  static_mask_ = std::move(mask);
}

PivWorkspace PivProcessor::make_workspace() const {
  PivWorkspace ws;
  const int threads = omp_in_parallel() ? 1 : thread_count();
  ws.impl_->correlators.resize(static_cast<std::size_t>(threads));
  ws.impl_->window_masks.resize(static_cast<std::size_t>(threads));
  int largest = 0;
  for (const Pass& pass : passes_) largest = std::max(largest, pass.window);
  for (int t = 0; t < threads; ++t) {
    for (const Pass& pass : passes_) {
      ws.impl_->correlators[t].push_back(std::make_unique<Correlator>(*pass.plan));
    }
    ws.impl_->window_masks[t].resize(2 * static_cast<std::size_t>(largest) * largest);
  }
  const std::size_t pixels = static_cast<std::size_t>(width_) * height_;
  ws.impl_->warped_a.resize(pixels);
  ws.impl_->warped_b.resize(pixels);
  return ws;
}

PivField PivProcessor::process_pair(std::span<const float> a, std::span<const float> b,
                                    const PixelMask& dry) const {
  PivWorkspace ws = make_workspace();
  return process_pair(a, b, dry, ws);
}

namespace {

// The per-node correlation of one pass, shared by instantaneous and ensemble processing.
struct PassInput {
  std::span<const float> a, b;  // frames (deformed if `deformed`)
  bool deformed = false;
  const VectorField2D* predictor = nullptr;  // dense, or null in the first pass
  const PixelMask* pixels = nullptr;         // combined static + dry mask
  const std::vector<std::uint8_t>* masked_nodes = nullptr;
};

}  // namespace

PivField PivProcessor::process_pair(std::span<const float> a, std::span<const float> b,
                                    const PixelMask& dry, PivWorkspace& workspace) const {
  const std::size_t pixels = static_cast<std::size_t>(width_) * height_;
  CHUTELAB_ASSERT(a.size() == pixels && b.size() == pixels);
  PivWorkspace::Impl& ws = *workspace.impl_;
  const PixelMask mask = combine_masks(static_mask_, dry);
  const bool parallel = !omp_in_parallel() && ws.correlators.size() > 1;
  const int threads = static_cast<int>(ws.correlators.size());

  PivField result;
  VectorField2D dense;  // predictor of the coming pass
  bool have_predictor = false;
  bool resampling_ready = false;
  for (int run = 0; run < total_runs(); ++run) {
    const std::size_t p = pass_index(run);
    const Pass& pass = passes_[p];
    const Grid2D& g = pass.grid;
    const int n = pass.window;
    const bool want_second = wants_second_peak(run);

    std::span<const float> fa = a, fb = b;
    const bool deformed = options_.deform && have_predictor;
    if (deformed) {
      if (!resampling_ready) {  // prefilter once per pair, reuse for every later pass
        // The two frames side by side: each prefilter is a serial recursion.
#pragma omp parallel sections num_threads(2) if (parallel)
        {
#pragma omp section
          prepare_resampling(a, width_, height_, options_.interpolation, ws.resample_a);
#pragma omp section
          prepare_resampling(b, width_, height_, options_.interpolation, ws.resample_b);
        }
        resampling_ready = true;
      }
      deform_symmetric(ws.resample_a, ws.resample_b, dense, ws.warped_a, ws.warped_b, &ws.outside);
      fa = ws.warped_a;
      fb = ws.warped_b;
    }
    const OutsidePixels* outside = deformed && ws.outside.any() ? &ws.outside : nullptr;

    const std::vector<std::uint8_t> masked_nodes = node_mask(mask, width_, g, n);
    PassOutput out(g);
    const bool want_sigma = wants_uncertainty(run);
    const PredictorField predictor(dense);

    // Neighbours along a row two at a time, (2i, j) and (2i + 1, j), so that their planes share
    // one inverse transform (correlation.hpp); a lone node (masked partner, odd row) is
    // correlated alone. Pairs follow the grid, not threads or masks far away, so a vector
    // depends on neither the thread count nor a mask more than one node off.
    const int row_pairs = (g.nx + 1) / 2;
    const std::size_t node_pairs = static_cast<std::size_t>(row_pairs) * g.ny;
#pragma omp parallel for schedule(dynamic, 8) if (parallel) num_threads(threads)
    for (std::size_t pair = 0; pair < node_pairs; ++pair) {
      const int t = parallel ? omp_get_thread_num() : 0;
      Correlator& corr = *ws.correlators[t][p];
      const int j = static_cast<int>(pair / row_pairs);
      const int i0 = 2 * static_cast<int>(pair % row_pairs);
      std::size_t nodes[2];
      WindowPlacement placed[2];
      std::span<const std::uint8_t> masks[2];
      int count = 0;
      for (int i = i0; i < std::min(i0 + 2, g.nx); ++i) {
        const std::size_t k = g.index(i, j);
        if (masked_nodes[k]) {
          out.mark_masked(k);
          continue;
        }
        double pu = 0.0, pv = 0.0;
        if (have_predictor) predictor.at(g.x(i), g.y(j), pu, pv);
        const WindowPlacement w =
            place_windows(window_origin(g.x(i), n), window_origin(g.y(j), n), pu, pv, deformed);
        fill_window(fa, width_, height_, w.ax, w.ay, n, corr.window_a(count).data());
        fill_window(fb, width_, height_, w.bx, w.by, n, corr.window_b(count).data());
        std::uint8_t* wm = ws.window_masks[t].data() +
                           static_cast<std::size_t>(count) * static_cast<std::size_t>(n) * n;
        const bool partial = fill_window_mask(mask, outside, width_, height_, w.ax, w.ay, n, wm);
        masks[count] = partial ? std::span<const std::uint8_t>(wm, static_cast<std::size_t>(n) * n)
                               : std::span<const std::uint8_t>();
        nodes[count] = k;
        placed[count] = w;
        ++count;
      }
      if (count == 0) continue;
      std::array<RawCorrelation, 2> raw;
      if (count == 2) {
        raw = corr.correlate_two(masks[0], masks[1]);
      } else {
        raw[0] = corr.correlate(masks[0]);
      }
      for (int s = 0; s < count; ++s) {
        const CorrelationPeak peak =
            out.record(nodes[s], placed[s], raw[s].plane, corr.size(), n, options_.correlation,
                       raw[s].energy_a, raw[s].energy_b, want_second);
        if (peak.found && want_sigma) {
          out.set_uncertainty(
              nodes[s], window_uncertainty(options_.uncertainty, peak, corr, s, self_aligned(run)));
        }
      }
    }
    if (finish_pass(options_, run, static_cast<int>(passes_.size()), may_be_final(run),
                    std::move(out), result, dense)) {
      break;
    }
    have_predictor = true;
  }
  return result;
}

PivField PivProcessor::process_ensemble(std::size_t pairs, const PairLoader& load,
                                        const PixelMask& dry, Progress* progress) const {
  CHUTELAB_ASSERT(pairs > 0);
  const PixelMask mask = combine_masks(static_mask_, dry);
  const int threads = thread_count();
  PivField result;
  VectorField2D dense;
  bool have_predictor = false;
  for (int run = 0; run < total_runs(); ++run) {
    const std::size_t p = pass_index(run);
    const Pass& pass = passes_[p];
    const Grid2D& g = pass.grid;
    const int n = pass.window;
    const bool want_second = wants_second_peak(run);
    // The ensemble's asymmetry is the sum of the pairs' (independent) asymmetries about the
    // summed plane's peak, at (0, 0) once a predictor has been applied.
    // The peak-ratio model is fitted to single pairs: an ensemble has no σ from it.
    const bool want_sigma =
        options_.uncertainty.method == UncertaintyMethod::statistics && wants_uncertainty(run);
    const std::size_t plane_size = static_cast<std::size_t>(pass.plan->size()) * pass.plan->size();
    const std::vector<std::uint8_t> masked_nodes = node_mask(mask, width_, g, n);
    const bool deformed = options_.deform && have_predictor;
    const PredictorField predictor(dense);

    // Per-thread sums of planes and energies, reduced in thread order afterwards.
    std::vector<std::vector<float>> plane_sums(static_cast<std::size_t>(threads));
    std::vector<std::vector<double>> energy_sums(static_cast<std::size_t>(threads));
    std::vector<std::vector<double>> variance_sums(static_cast<std::size_t>(threads));
    FirstError errors;
#pragma omp parallel num_threads(threads)
    {
      const int t = omp_get_thread_num();
      std::vector<float>& sums = plane_sums[t];
      std::vector<double>& energies = energy_sums[t];
      sums.assign(g.size() * plane_size, 0.0f);
      energies.assign(2 * g.size(), 0.0);
      std::vector<double>& variances = variance_sums[t];
      variances.assign(want_sigma ? 2 * g.size() : 0, 0.0);
      Correlator corr(*pass.plan);
      std::vector<std::uint8_t> wm(static_cast<std::size_t>(n) * n);
      std::vector<float> a, b, warped_a, warped_b;
      ResamplingImage ra, rb;
      OutsidePixels outside;
#pragma omp for schedule(static)
      for (std::size_t pair = 0; pair < pairs; ++pair) {
        errors.run(pair, [&] {
          load(pair, a, b);
          std::span<const float> fa = a, fb = b;
          if (deformed) {
            prepare_resampling(a, width_, height_, options_.interpolation, ra);
            prepare_resampling(b, width_, height_, options_.interpolation, rb);
            warped_a.resize(a.size());
            warped_b.resize(b.size());
            deform_symmetric(ra, rb, dense, warped_a, warped_b, &outside);
            fa = warped_a;
            fb = warped_b;
          }
          const OutsidePixels* out_pixels = deformed && outside.any() ? &outside : nullptr;
          for (std::size_t k = 0; k < g.size(); ++k) {
            if (masked_nodes[k]) continue;
            const int i = static_cast<int>(k % g.nx), j = static_cast<int>(k / g.nx);
            double pu = 0.0, pv = 0.0;
            if (have_predictor) predictor.at(g.x(i), g.y(j), pu, pv);
            const WindowPlacement w =
                place_windows(window_origin(g.x(i), n), window_origin(g.y(j), n), pu, pv, deformed);
            fill_window(fa, width_, height_, w.ax, w.ay, n, corr.window_a().data());
            fill_window(fb, width_, height_, w.bx, w.by, n, corr.window_b().data());
            const bool partial =
                fill_window_mask(mask, out_pixels, width_, height_, w.ax, w.ay, n, wm.data());
            const RawCorrelation raw = corr.correlate(partial ? std::span<const std::uint8_t>(wm)
                                                              : std::span<const std::uint8_t>());
            float* sum = sums.data() + k * plane_size;
            for (std::size_t s = 0; s < plane_size; ++s) sum[s] += raw.plane[s];
            energies[2 * k] += raw.energy_a;
            energies[2 * k + 1] += raw.energy_b;
            if (want_sigma) {
              const CorrelationPeak zero = samples_at_zero(raw.plane, corr.size());
              const double lag_per_width = options_.uncertainty.lag_per_width;
              const AsymmetryVariance var =
                  asymmetry_variance(corr.mean_free_a(), corr.mean_free_b(), corr.size(), 0, 0,
                                     fit_sensitivity(zero.x_samples, lag_per_width).lag,
                                     fit_sensitivity(zero.y_samples, lag_per_width).lag);
              variances[2 * k] += var.x;
              variances[2 * k + 1] += var.y;
            }
          }
          if (progress) progress->advance();
        });
      }
    }
    errors.rethrow();

    PassOutput out(g);
    std::vector<float> plane(plane_size);
    for (std::size_t k = 0; k < g.size(); ++k) {
      if (masked_nodes[k]) {
        out.mark_masked(k);
        continue;
      }
      std::fill(plane.begin(), plane.end(), 0.0f);
      double ea = 0.0, eb = 0.0;
      for (int t = 0; t < threads; ++t) {
        if (plane_sums[t].empty()) continue;  // OpenMP may give a smaller team than asked
        const float* sum = plane_sums[t].data() + k * plane_size;
        for (std::size_t s = 0; s < plane_size; ++s) plane[s] += sum[s];
        ea += energy_sums[t][2 * k];
        eb += energy_sums[t][2 * k + 1];
      }
      const int i = static_cast<int>(k % g.nx), j = static_cast<int>(k / g.nx);
      double pu = 0.0, pv = 0.0;
      if (have_predictor) predictor.at(g.x(i), g.y(j), pu, pv);
      const CorrelationPeak peak =
          out.record(k, place_windows(0, 0, pu, pv, deformed), plane, pass.plan->size(), n,
                     options_.correlation, ea, eb, want_second);
      if (want_sigma && peak.found && peak.sx == 0 && peak.sy == 0) {
        double var_x = 0.0, var_y = 0.0;
        for (int t = 0; t < threads; ++t) {
          if (variance_sums[t].empty()) continue;
          var_x += variance_sums[t][2 * k];
          var_y += variance_sums[t][2 * k + 1];
        }
        const double lag_per_width = options_.uncertainty.lag_per_width;
        out.set_uncertainty(
            k, {fit_sensitivity(peak.x_samples, lag_per_width).per_asymmetry * std::sqrt(var_x),
                fit_sensitivity(peak.y_samples, lag_per_width).per_asymmetry * std::sqrt(var_y)});
      }
    }
    if (finish_pass(options_, run, static_cast<int>(passes_.size()), may_be_final(run),
                    std::move(out), result, dense)) {
      break;
    }
    have_predictor = true;
  }
  return result;
}

}  // namespace chutelab::piv
