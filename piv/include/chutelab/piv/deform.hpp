#pragma once
// Symmetric image deformation (Scarano 2002): each frame is resampled half-way along the
// predictor, a'(p) = A(p − d(p)/2) and b'(p) = B(p + d(p)/2), so the correlation measures only
// the residual displacement and is centred in time. Resampling by quintic or cubic B-spline
// (Unser's recursive prefilter) or Keys bicubic convolution. Low-order kernels pull resampled
// particles towards the nearest pixel, and with both frames resampled at fractions t and 1 − t
// the pair ends up over-shifted: a bias that grows as particles shrink (Astarita & Cardone
// 2005), which is why quintic B-splines are the default.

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

// Writes a' and b' (row-major, a.width × a.height) deformed by the dense predictor field
// (bilinear between its nodes). Rows are resampled in vectorised runs; OpenMP over rows
// outside a parallel region.
void deform_symmetric(const ResamplingImage& a, const ResamplingImage& b,
                      const VectorField2D& predictor, std::span<float> out_a,
                      std::span<float> out_b);

// The same, pixel by pixel through PredictorField and sample(): the reference the fast path
// is tested against.
void deform_symmetric_reference(const ResamplingImage& a, const ResamplingImage& b,
                                const VectorField2D& predictor, std::span<float> out_a,
                                std::span<float> out_b);

}  // namespace chutelab::piv
