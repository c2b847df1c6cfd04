#pragma once
// Symmetric image deformation (Scarano 2002): each frame is resampled half-way along the
// predictor, a'(p) = A(p − d(p)/2) and b'(p) = B(p + d(p)/2), so the correlation measures only
// the residual displacement and is centred in time. Resampling by quintic or cubic B-spline
// (Unser's recursive prefilter) or Keys bicubic convolution. Low-order kernels pull resampled
// particles towards the nearest pixel, and with both frames resampled at fractions t and 1 − t
// the pair ends up over-shifted: a bias that grows as particles shrink (Astarita & Cardone
// 2005), which is why quintic B-splines are the default.

#include <cstdint>
#include <span>
#include <vector>

#include "chutelab/core/grid.hpp"
#include "chutelab/piv/options.hpp"

namespace chutelab::piv {

// An image ready for resampling: B-spline coefficients, or the samples themselves for
// bicubic, stored with a mirrored border of kPad pixels so the stencil never branches.
struct ResamplingImage {
  static constexpr int kPad = 4;
  int width = 0;
  int height = 0;
  Interpolation method = Interpolation::bspline5;
  std::vector<float> data;  // (width + 2·kPad) × (height + 2·kPad)
  float mean = 0.0f;        // of the input frame: the value of pixels deformed from outside it

  int stride() const { return width + 2 * kPad; }
  // Value at sub-pixel position (x, y); positions are clamped to [−1, width] × [−1, height].
  float sample(double x, double y) const;
};

// Prepares image (row-major width×height) for resampling with method; out is reused.
void prepare_resampling(std::span<const float> image, int width, int height, Interpolation method,
                        ResamplingImage& out);

// B-spline prefilter of one line in place (mirror boundaries), degree 3 or 5: the samples
// become coefficients c with Σ c[k]·βⁿ(x − k) = s(x) at every sample.
void bspline_prefilter_line(std::span<double> line, int degree);

// The predictor displacement at any pixel: bilinear between the nodes of a field whose every
// node has a value, constant beyond the outermost nodes.
class PredictorField {
 public:
  explicit PredictorField(const VectorField2D& field) : field_(&field) {}
  void at(double x, double y, double& u, double& v) const;

 private:
  const VectorField2D* field_;
};

// The pixels of a deformation whose sample in either frame lay outside that frame (more than
// half a pixel beyond its outermost pixel centres: [−½, width − ½] × [−½, height − ½]), and the
// border bands that hold them, so that a window far from the border need not look.
struct OutsidePixels {
  std::vector<std::uint8_t> mask;                // width × height, 1: sampled outside a frame
  int left = 0, right = 0, top = 0, bottom = 0;  // widths of the bands along each side, px

  bool any() const { return left + right + top + bottom > 0; }
  // Whether the n×n window with top-left (x0, y0) may hold such pixels.
  bool touches(int x0, int y0, int n, int width, int height) const {
    return x0 < left || y0 < top || x0 + n > width - right || y0 + n > height - bottom;
  }
};

// Writes a' and b' (row-major, a.width × a.height) deformed by the dense predictor field
// (bilinear between its nodes). A pixel whose sample in either frame lies outside that frame
// gets each frame's mean in both and is marked in `outside` (if given): the mirrored border
// would show particle images without a partner there, and the correlation leaves the marked
// pixels out. Rows are resampled in vectorised runs; OpenMP over rows outside a parallel region.
void deform_symmetric(const ResamplingImage& a, const ResamplingImage& b,
                      const VectorField2D& predictor, std::span<float> out_a,
                      std::span<float> out_b, OutsidePixels* outside = nullptr);

// The same, pixel by pixel through PredictorField and sample(): the reference the fast path
// is tested against.
void deform_symmetric_reference(const ResamplingImage& a, const ResamplingImage& b,
                                const VectorField2D& predictor, std::span<float> out_a,
                                std::span<float> out_b);

}  // namespace chutelab::piv
