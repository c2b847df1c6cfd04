#pragma once
// Multipass PIV (§2.2, §4.5): passes of decreasing window size, each after the first using the
// previous, validated and replaced field as predictor, with symmetric image deformation (or
// integer window shifting), then optional repeats of the last pass until the field settles.
// OpenMP over windows within a pair; over pairs when called inside a parallel region.

#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "chutelab/core/grid.hpp"
#include "chutelab/piv/mask.hpp"
#include "chutelab/piv/options.hpp"

namespace chutelab {
class Progress;
}

namespace chutelab::piv {

// A field on the final grid: displacement (u, v) in px from frame A to frame B, status bits
// per node, the correlation peak of the last pass (NaN where none was found) and the standard
// uncertainty of each valid vector (uncertainty.hpp; NaN for every other vector, or all when
// the uncertainty is off).
struct PivField {
  VectorField2D field;
  std::vector<float> peak_ratio;
  std::vector<float> correlation;
  std::vector<float> sigma_u;  // px
  std::vector<float> sigma_v;
  int passes_run = 0;  // passes including repeats of the last one
};

// Buffers one thread (or one pair's window-parallel loop) needs; reused across pairs so nothing
// is allocated per window or per pair in a sequence.
class PivWorkspace {
 public:
  PivWorkspace();
  ~PivWorkspace();
  PivWorkspace(PivWorkspace&&) noexcept;
  PivWorkspace& operator=(PivWorkspace&&) noexcept;

 private:
  friend class PivProcessor;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Loads pair k as two gray float frames (preprocessed) of the processor's size.
using PairLoader = std::function<void(std::size_t k, std::vector<float>& a, std::vector<float>& b)>;

class PivProcessor {
 public:
  // Throws UserError if the options are invalid or a window does not fit the frame.
  PivProcessor(PivOptions options, int width, int height);
  ~PivProcessor();
  PivProcessor(const PivProcessor&) = delete;
  PivProcessor& operator=(const PivProcessor&) = delete;

  const PivOptions& options() const { return options_; }
  int width() const { return width_; }
  int height() const { return height_; }
  const Grid2D& grid() const;  // nodes of the final pass

  // Pixels excluded everywhere (nonzero = excluded), width×height; empty: none.
  void set_static_mask(PixelMask mask);

  // A workspace sized for the calling context: all threads outside a parallel region, one inside.
  PivWorkspace make_workspace() const;

  // One pair of gray float frames, row-major width×height. dry: pixels of dry regions for this
  // pair (or empty).
  PivField process_pair(std::span<const float> a, std::span<const float> b,
                        const PixelMask& dry = {}) const;
  PivField process_pair(std::span<const float> a, std::span<const float> b, const PixelMask& dry,
                        PivWorkspace& workspace) const;

  // Ensemble correlation: each pass sums the correlation planes of all pairs per window before
  // the peak fit (the best estimator of a steady mean field). Pairs are spread over threads,
  // their planes reduced in thread order, so the result depends only on the thread count.
  PivField process_ensemble(std::size_t pairs, const PairLoader& load, const PixelMask& dry,
                            Progress* progress) const;

 private:
  struct Pass;
  // The schedule of passes: every window size once, then the repeats of the last.
  int total_runs() const;
  std::size_t pass_index(int run) const;
  bool may_be_final(int run) const;
  bool wants_second_peak(int run) const;
  bool wants_uncertainty(int run) const;
  bool self_aligned(int run) const;

  PivOptions options_;
  int width_;
  int height_;
  std::vector<Pass> passes_;
  int first_final_grid_run_ = 0;  // the first run on the final grid (self_aligned)
  PixelMask static_mask_;
};

}  // namespace chutelab::piv
