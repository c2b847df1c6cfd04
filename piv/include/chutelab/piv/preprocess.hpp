#pragma once
// Image preprocessing before correlation (all off by default, §4.5): background subtraction,
// high-pass filter, intensity capping and CLAHE. Frames are gray float on their original scale.

#include <span>
#include <vector>

#include "chutelab/piv/options.hpp"

namespace chutelab::piv {

// Accumulates the background of a sequence frame by frame: per-pixel minimum or mean.
class BackgroundAccumulator {
 public:
  BackgroundAccumulator(int width, int height, bool mean);
  void add(std::span<const float> frame);
  // Combines another accumulator (per-thread partial results, merged in a fixed order).
  void merge(const BackgroundAccumulator& other);
  std::vector<float> background() const;

 private:
  bool mean_;
  std::size_t frames_ = 0;
  std::vector<double> acc_;
};

// Applies the enabled steps of options in place, in the order background, high-pass, cap,
// CLAHE. background may be empty when subtract_background is off.
void preprocess_frame(std::span<float> frame, int width, int height,
                      const PreprocessOptions& options, std::span<const float> background);

// Intensity the dry-region threshold is a fraction of: the 99.9th percentile of a frame, so
// the number means the same for 8-bit, 12-bit-in-16 and float images.
double intensity_scale(std::span<const float> frame);

}  // namespace chutelab::piv
