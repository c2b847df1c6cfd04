#pragma once
// Standard uncertainty of each vector from its own correlation (the comparison of PIV with the
// DEM in the validation stage, §3.5 and §4.6, needs error bars, not bare numbers).
//
// Correlation statistics (Wieneke 2015, Meas. Sci. Technol. 26 074002), derived here for our
// estimator. The sub-pixel offset along x comes from the three samples L = R(s − e), C = R(s),
// R = R(s + e) of the plane about the integer peak s (subpixel_offset). The windows a, b are
// mean-free, and the plane is circular (or zero-padded), so re-indexing the sum gives exactly
//   R(s + e) − R(s − e) = Σᵢ Xᵢ,   Xᵢ = a(i)·b(i + s + e) − a(i + e)·b(i + s).
// For two images that match after deformation every Xᵢ is 0; noise, particles lost out of plane
// and unresolved motion make them scatter, and their sum is the asymmetry that moves the fitted
// peak. Its variance is estimated from the one realisation at hand: the Xᵢ are correlated over
// about a particle image, so the estimator is the lag-window sum Σᵢ Σⱼ w(i − j) Xᵢ Xⱼ with flat
// weights out to lag L (unbiased where the products are correlated over less than L: 0.99–1.03
// in single windows with noise or lost particles, where Bartlett weights read 1.43 low). L
// scales with the width σc of the correlation peak, √2 times the particle image's σ:
// L = ⌈lag_per_width · σc⌉ in [1, 8], and at most (m − 1)/2 so that no lag counts twice around
// the window. The asymmetry's σ then moves the fit as (R − L) does, R by +δ/2 and L by −δ/2:
// σx = |∂offset/∂δ|·σ (fit_sensitivity). The same holds along y with e = (0, 1).
//
// A repeat's frames were deformed by a predictor measured with the same windows, which aligns
// part of each window's error away: its products scatter like residuals about a fitted mean,
// (N − 1)/N of the variance for N independent contributions (fitted_dof_correction; the gain of
// UncertaintyOptions on top, multipass.cpp). docs/piv_uncertainty.md has the measurements.
//
// The peak-ratio option (Charonko & Vlachos 2013, Meas. Sci. Technol. 24 065301) reads σ off
// the ratio PR of the highest to the second correlation peak: σ = √[(A·PR^(−B))² + C²], the
// paper's form without its Gaussian term for PR near 1 (validation leaves none there), with
// coefficients fitted to chutelab's own errors by bench/piv_uncertainty_fit.

#include <array>
#include <span>

#include "chutelab/piv/correlation.hpp"

namespace chutelab::piv {

struct VectorUncertainty {
  double u = 0.0;  // px
  double v = 0.0;
};

// Xᵢ = a(i)·b(i + s + e) − a(i + e)·b(i + s) over an m×m torus (indices wrap), into out (m×m).
void asymmetry_products(std::span<const float> a, std::span<const float> b, int m, int sx, int sy,
                        int ex, int ey, std::span<float> out);

// Lag-window estimates Σᵢ Σⱼ w(i − j) xᵢ xⱼ of the variance of Σᵢ xᵢ on an m×m torus, the lag
// L at most (m − 1)/2 per axis. flat_top_variance: w = 1 out to L along both axes (unbiased
// where the products are correlated over less than L, but a single estimate can be ≤ 0). From
// the same (2L + 1)² box sums Cₖ: the number of independent contributions (blobs of equal
// weight) it is made of, and the tapered estimate Σₖ Cₖ² / (2L + 1)², positive as a sum of
// squares (Bartlett weights out to lag 2L where that does not wrap around the window).
// lag_window_variance: the flat estimate, or where that is below a quarter of the tapered one
// (products of both signs cancelling by chance), the tapered one. scratch holds
// lag_window_scratch(m) floats.
struct LagWindowEstimate {
  double variance = 0.0;
  double contributions = 0.0;  // participation ratio of the box sums
  double tapered = 0.0;
};
std::size_t lag_window_scratch(int m);
LagWindowEstimate flat_top_variance(std::span<const float> x, int m, int lag,
                                    std::span<float> scratch);
LagWindowEstimate lag_window_variance(std::span<const float> x, int m, int lag,
                                      std::span<float> scratch);

// The variance of N contributions about a displacement fitted to them reads (N − 1)/N of it:
// N/(N − 1), at most 1/0.3.
double fitted_dof_correction(double contributions);

// How the sub-pixel fit of samples (L, C, R) responds to the asymmetry: σ_offset =
// per_asymmetry · σ(R − L), the derivative of subpixel_offset with R moved by +δ/2 and L by
// −δ/2 (Gaussian fit; parabolic where a sample is ≤ 0). lag = ⌈lag_per_width · σc⌉ in [1, 8],
// σc the Gaussian width 1/√(2 ln C − ln L − ln R).
struct FitSensitivity {
  double per_asymmetry = 0.0;
  int lag = 1;
};
FitSensitivity fit_sensitivity(const std::array<double, 3>& samples, double lag_per_width);

// Variances of the asymmetries R(s + e) − R(s − e) along x and y about the integer peak s, with
// the lags of fit_sensitivity. self_aligned: the frames were deformed by a predictor measured
// with these windows, and each variance gets fitted_dof_correction. Uses thread-local scratch.
struct AsymmetryVariance {
  double x = 0.0;
  double y = 0.0;
};
AsymmetryVariance asymmetry_variance(std::span<const float> a, std::span<const float> b, int m,
                                     int sx, int sy, int lag_x, int lag_y,
                                     bool self_aligned = false);

// The samples of a plane about shift (0, 0), as find_correlation_peak records them about its
// peak: where an ensemble's summed peak will be once the predictor has converged.
CorrelationPeak samples_at_zero(std::span<const float> plane, int m);

// Correlation statistics for one window pair: a, b the mean-free m×m windows the plane came
// from (Correlator::mean_free_a/b), peak the plane's peak.
VectorUncertainty correlation_statistics(std::span<const float> a, std::span<const float> b, int m,
                                         const CorrelationPeak& peak, double lag_per_width,
                                         bool self_aligned = false);

// σ of both components from the peak ratio of the final run, px. The coefficients come from
// bench/piv_uncertainty_fit (the conditions of the uncertainty tests, other seeds, the defaults):
// rerun it after changing the PIV chain.
inline constexpr double kPeakRatioA = 0.3679;  // px
inline constexpr double kPeakRatioB = 1.757;
inline constexpr double kPeakRatioC = 0.02325;  // px
double peak_ratio_uncertainty(double peak_ratio);

}  // namespace chutelab::piv
