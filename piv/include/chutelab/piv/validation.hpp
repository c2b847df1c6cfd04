#pragma once
// Vector validation and replacement. Each test only adds its reason bit to the status of the
// vectors it rejects, so the final status says why a vector is not a measurement.

#include <span>

#include "chutelab/core/grid.hpp"
#include "chutelab/piv/options.hpp"

namespace chutelab::piv {

// Normalised median test (Westerweel & Scarano 2005, Exp. Fluids 39): for each component,
// r = |u0 − um| / (rm + ε) with um the median of the valid 3×3 neighbours (centre excluded)
// and rm the median of their |ui − um|. A valid vector with r > threshold in either component
// gets kFailedMedian. Nodes with fewer than 3 valid neighbours are not tested. All residuals
// are computed from the input state, so the result does not depend on visiting order.
//
// With options.local_fit (the default) a vector the median flags is judged again: its
// deviation from a robust least-squares quadratic of the valid vectors in its 5×5
// neighbourhood (a plane with fewer than 10), normalised by the median of the fit's residuals
// + ε, must also exceed the threshold. The median's verdict stands where that median residual
// exceeds 3ε (a scattered neighbourhood) and, on the grid's border, where the fit explains less
// than half of the median's deviation. The median of a 3×3 ring cuts off
// every resolved extremum (a 1.5 px sinusoid of 64 px wavelength lost 13 % of its vectors at
// 32 → 16 px); the fit follows it, and a spurious neighbour is dropped from the fit before it
// can bend it (docs/piv_validation.md).
// Returns the number of vectors rejected.
int normalized_median_test(VectorField2D& field, const MedianTestOptions& options);

// For a run that is not final: the vectors the median test alone rejected whose peak
// correlation coefficient reaches options.keep_correlation (when > 0) are valid again, and the
// next run's predictor follows them. Such windows match well, and what the median test sees in
// them is structure the run's grid cannot describe: the 32 px pass, four nodes per 64 px
// wavelength, flags a sinusoid's extrema, and their replacements steered the final vectors
// (docs/piv_validation.md). Vectors near empty or particle-poor windows correlate weakly and
// stay rejected. The final run keeps every verdict. Returns the number of vectors kept.
int keep_correlated_vectors(VectorField2D& field, std::span<const float> correlation,
                            const MedianTestOptions& options);

// Peak ratio and correlation thresholds on per-node values (NaN where no peak was found).
int peak_tests(VectorField2D& field, std::span<const float> peak_ratio,
               std::span<const float> correlation, const ValidationOptions& options);

// Global displacement limits.
int displacement_limits_test(VectorField2D& field, const ValidationOptions& options);

// All tests of options in the order limits, peak, median (the median test must not see
// vectors the cheaper tests already rejected).
int validate_vectors(VectorField2D& field, std::span<const float> peak_ratio,
                     std::span<const float> correlation, const ValidationOptions& options);

// Fills rejected vectors from neighbours that have a value (valid or already replaced),
// sweeping into holes: a sweep first fills nodes with ≥ 3 such neighbours, and asks for fewer
// only when nothing else can be filled. Masked nodes are never filled nor used. Replaced nodes
// get kReplaced. Returns the number of rejected nodes left without a value. epsilon_px is the
// vectors' noise level ε (MedianTestOptions): Replacement::local_fit takes the fit where its
// residuals stay within 3ε.
int replace_outliers(VectorField2D& field, const ReplacementOptions& options, double epsilon_px);

// A copy in which every node has a value, for interpolating a predictor: nodes without one
// (masked or unfilled) take the mean of their neighbours, sweeping outwards; a field with no
// value at all becomes zero.
VectorField2D dense_predictor(const VectorField2D& field);

// 3×3 binomial (1-2-1)² smoothing of a dense field, renormalised at the borders. Applied to the
// predictor only: iterating deformation on an unsmoothed field feeds each pass's noise into
// the next (Scarano 2002), while the measured residual keeps the full resolution.
VectorField2D smooth_predictor(const VectorField2D& dense);

}  // namespace chutelab::piv
