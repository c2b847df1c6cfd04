#pragma once
// Particles in one flattened frame (§4.3; Maas et al. 1993; Ouellette et al. 2006): a threshold
// at a multiple of the image's robust noise, connected components, then per blob its local
// maxima. A blob with one maximum is one particle, centred by the 3-point Gaussian estimator
// (Willert & Gharib 1991) or the intensity-weighted centroid. A blob with several maxima is
// overlapping images, split by fitting a sum of Gaussians (one per maximum, a shared width) to
// its pixels, which centres each image as if the others were not there. At the rig's density
// about one tracer image in six touches another in some camera (issue #12).

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "chutelab/core/image.hpp"
#include "chutelab/ptv/options.hpp"

namespace chutelab::ptv {

// The particle images of one frame of one camera, structure of arrays.
struct Particles2D {
  std::vector<float> x, y;  // px, image coordinates (DESIGN.md)
  std::vector<float> peak;  // signal at the peak
  // Positive signal summed over the image: over its blob and the ring around it, a split blob's
  // shared out by the fitted amplitudes. How much of a tracer a camera sees (visibility.hpp).
  std::vector<float> flux;
  std::vector<std::int32_t> blob;  // index of the blob it came from (shared: it was split)
  std::size_t size() const { return x.size(); }
  void clear();
  void push_back(double px, double py, float peak_value, float flux_value, std::int32_t blob_index);
  Eigen::Vector2d at(std::size_t i) const { return {x[i], y[i]}; }
};

struct DetectionStats {
  std::size_t blobs = 0;
  std::size_t split_blobs = 0;     // blobs with several maxima
  std::size_t rejected_small = 0;  // below min_area_px
  std::size_t rejected_large = 0;  // above max_area_px
  float noise_sigma = 0.0f;        // robust σ of the flattened signal
  float threshold = 0.0f;
};

// The robust noise σ of a flattened frame: 1.4826 × the median absolute value, over a sample
// of its pixels (tracer images cover a few per cent of them and do not move the median).
float robust_noise_sigma(const Image& signal);

// min_noise_sigma: a floor under the frame's own noise estimate. A frame unlike the rest (dark,
// overexposed) flattens to a smooth image whose tiny σ would let its structure through.
Particles2D detect_particles(const Image& signal, const DetectionOptions& options,
                             DetectionStats* stats = nullptr, float min_noise_sigma = 0.0f);

// Sub-pixel centre by the 3-point Gaussian fit through the peak pixel and its neighbours along
// x and y; falls back to the centroid of the 3 × 3 neighbourhood where a value is not positive.
Eigen::Vector2d gaussian3_centre(const Image& signal, int px, int py);

// Fits Σ_k a_k exp(−|p − c_k|² / 2s²) to the signal inside the box [x0, x1] × [y0, y1],
// starting from the centres, amplitudes and width given: Levenberg–Marquardt on (c_k, a_k) and
// the shared s. Returns false, leaving `fit` unchanged, if it fails or moves a centre off the box.
inline constexpr int kMaxMixture = 4;  // images in one fit; a blob with more keeps its maxima
struct MixtureFit {
  std::vector<Eigen::Vector2d> centres;
  std::vector<double> amplitudes;
  double sigma_px = 0.8;
};
bool fit_gaussian_mixture(const Image& signal, int x0, int y0, int x1, int y1, MixtureFit& fit);

}  // namespace chutelab::ptv
