#pragma once
// Comparing two fields of the chute (§3.5, §4.6, §4.7): put them on one grid of columns, then
// the difference's bias, RMS and maximum over the columns where both have a value, with the
// columns where only one has a value counted (dry or masked regions, §4.5), never dropped.

#include <string>
#include <vector>

#include "chutelab/validate/inputs.hpp"

namespace chutelab::validate {

// The field on the target grid, axis by axis: along an axis where the target's columns are at
// least as wide as the source's, a target column averages the source columns whose centres lie
// inside it (the coarser grid's cell averages the finer's, as the thesis bins particles); along
// an axis where they are narrower, it interpolates linearly between the two source columns
// around its centre. Masked (NaN) source columns are left out; a target column is masked when
// less than half of what it averages has a value, and outside the source grid. sigma goes the
// same way (a weighted mean of the columns' σ: they are correlated, so averaging does not
// shrink it).
ColumnField resample(const ColumnField& source, const ColumnGrid& target);

// The edges of the columns around ascending centres: midway between, and half a spacing
// beyond the first and last (a single centre gets the given width).
std::vector<double> column_edges(const std::vector<double>& centres, double single_width);

// The columns whose centres lie on the chute (z in [0, length], |x| ≤ width/2): a camera's view
// beyond its end or walls is not part of the flow. Returns how many columns were left out.
std::size_t crop_to_chute(ColumnField& field, double length_m, double width_m);

// The mean of a field's values over a square footprint (the height sensor's 28 mm, §3.3);
// NaN where no column inside has a value.
double footprint_mean(const ColumnField& field, double z, double x, double side_m);
// The mean of its σ over the same columns (NaN: no σ).
double footprint_sigma(const ColumnField& field, double z, double x, double side_m);

// Per z column, the mean over x of the finite values (the thesis' cross-section average, with
// the depleted area masked, §2.3, Fig. 2.8); NaN where all are masked.
std::vector<double> cross_section_mean(const ColumnField& field);

struct Metrics {
  std::size_t compared = 0;                     // columns where both have a value
  std::size_t measured_only = 0;                // the reference is NaN (no model particles there)
  std::size_t reference_only = 0;               // the measurement is NaN (masked, dry)
  double bias = 0.0, rms = 0.0, max_abs = 0.0;  // of measured − reference
  double max_z = 0.0, max_x = 0.0;              // where the largest difference is
  double reference_mean = 0.0;                  // mean of the reference over the compared columns
  double mean_sigma = 0.0;     // mean combined σ over the compared columns (NaN: none)
  double within_2sigma = 0.0;  // fraction with |difference| ≤ 2σ (NaN: no σ)
};

// One compared point: values, their σ (NaN: none) and where it is.
struct PointPair {
  double measured, reference, sigma_measured, sigma_reference, z, x;
};
Metrics compare_points(const std::vector<PointPair>& points);

// measured and reference on the same grid (CHUTELAB_ASSERT); σ from either or both.
Metrics compare(const ColumnField& measured, const ColumnField& reference);

// The grids' extents intersect in z and in x (else a UserError naming the measured input).
void require_overlap(const ColumnGrid& measured, const std::string& measured_name,
                     const std::string& measured_path, const ColumnGrid& reference,
                     const std::string& reference_name);

// Two inputs describe the same chute where both say: length and width to 1 mm, inclination
// to 0.1°, rotation to 0.01 rad/s; else a UserError naming the second input and the mismatch.
void require_same_chute(const ChuteDescription& a, const std::string& a_name,
                        const ChuteDescription& b, const std::string& b_name,
                        const std::string& b_path);

}  // namespace chutelab::validate
