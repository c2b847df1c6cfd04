#pragma once
// Measurements of a chute run (§3.3, §3.6, §4.5, §5.5, §5.6, §6.4), time averages over the
// snapshots of a steady window, on grids in the chute frame (z from the inlet, x across, y up):
// - bed height per column as 2·COM − d/2 (§4.5: the height of the topmost centres, which PTV
//   sees), and sensor-like: the top of the highest particle in each of 5 × 5 cells spanning the
//   28 mm sensor, averaged (§3.3), at three positions across the chute;
// - surface velocity, three components: the mean of the topmost N particles (default 6) of each
//   5 mm × 6 mm column (§3.3): the DEM truth PIV and PTV are compared with;
// - depth profiles of streamwise velocity and solid volume fraction (§3.6), per 5 mm along the
//   chute and per cell height;
// - granular temperature per cell, eq. 5.3–5.5 (per snapshot about the cell's own mean, then
//   averaged in time weighted by the particle count), its components, the anisotropy θz/θy and
//   particle-weighted averages along the chute (§5.5);
// - per species: the COM height along the chute and the difference of the two (§5.6, §6.4), and
//   the equipartition ratio α = m_l θ_l / (m_d θ_d), eq. 5.6, light over heavy;
// - the radial distribution of the landings on the burden surface per species (§6.2);
// - mass fed and drained over time, and the steady window: the first snapshot from which the
//   drained rate over the last `steady_span_s` is within `steady_tolerance` of the fed rate
//   (the thesis' definition, §5.3), to the end; half the run if it never is (reported).
// Fixed beads (rough walls) are not measured. Empty columns and cells are NaN, with counts.

#include <optional>
#include <string>
#include <vector>

#include "chutelab/core/hdf5.hpp"
#include "chutelab/dem/run_file.hpp"

namespace chutelab::dem {

struct MeasureOptions {
  double column_dz_m = 0.005;        // §3.3: 5 mm along the chute
  double column_dx_m = 0.006;        // §3.3: 6 mm across
  int top_count = 6;                 // §3.3: the topmost particles per column
  double cell_m = 0.005;             // cubic cells for temperature and depth profiles (§5.5, 5 mm)
  double sensor_diameter_m = 0.028;  // §3.3, as 5 × 5 cells
  // Sensor positions across the chute, as fractions of its width from the left (+x) wall:
  // §3.3's 0.015, 0.045 and 0.065 m of the 0.08 m chute (x = 0.025, −0.005, −0.025 m there).
  std::vector<double> sensor_from_left = {0.015 / 0.08, 0.045 / 0.08, 0.065 / 0.08};
  std::optional<std::pair<double, double>> window;  // given, else found
  double steady_span_s = 0.5;
  double steady_tolerance = 0.05;
  double landing_bin_m = 0.01;  // the burden's radial distribution (§6.2)
};

std::optional<FieldError> validate(const MeasureOptions& options);

// The chute a run file describes (RUN.h5 /chute attributes).
struct ChuteExtent {
  double length_m = 0.0, half_width_m = 0.0, top_m = 0.0;
  bool semi_cylindrical = false;
  double radius_m = 0.0;
  double rough_diameter_m = 0.0;    // the rough beads', 0 if smooth
  double width_at(double y) const;  // inner width at height y
  // The floor a bed rests on at x: the base (the arc of the half cylinder), or the top of the
  // rough beads on it.
  double floor_at(double x) const;
};

// A grid of n bins of width d from lo.
struct Bins {
  double lo = 0.0, width = 1.0;
  int count = 0;
  int index(double v) const;  // −1 outside
  double centre(int k) const { return lo + (k + 0.5) * width; }
};

struct Measurements {
  double t0 = 0.0, t1 = 0.0;
  bool steady = false;        // the window was found steady
  bool window_given = false;  // the window was given (clipped to the run's snapshots)
  std::size_t snapshots = 0;
  Bins column_z, column_x, cell_z, cell_x, cell_y;
  // Columns [z][x]:
  std::vector<double> bed_height, column_count;            // m; mean mobile particles per snapshot
  std::vector<double> surface_vx, surface_vy, surface_vz;  // m/s
  // Sensors [s][z] on the column z grid:
  std::vector<double> sensor_height;
  std::vector<double> sensor_x;  // each sensor's x, m
  // Cells [z][y][x]:
  std::vector<double> theta_x, theta_y, theta_z, theta, cell_count;
  // Along the chute [z] (cell z grid), particle weighted:
  std::vector<double> theta_mean, anisotropy;
  // Depth profiles [z][y] (cell grids):
  std::vector<double> profile_vz, profile_solid_fraction;
  // Per species [s][z] (cell z grid): COM height and granular temperature; with two mobile
  // species, [z]: α and the COM difference light − heavy (§5.6, §6.4: segregation).
  std::vector<double> species_com, species_theta, alpha, com_difference;
  int light = -1, heavy = -1;  // the species α compares (two mobile species), else −1
  // Mass fed and drained: rates over the window, kg/s (NaN without a feed or drain).
  double fed_kg_s = 0.0, drained_kg_s = 0.0;
  // Where the particles that left past the end in the window land on the burden (§6.2): a
  // probability density per species [s][bin] over radial bins, and the counts per species.
  Bins landing;
  std::vector<double> landing_density, landing_count;
};

// Snapshot measurements accumulated over a window, then averaged.
class MeasureAccumulator {
 public:
  MeasureAccumulator(const MeasureOptions& options, const ChuteExtent& chute,
                     const std::vector<Species>& species);
  void add(const Snapshot& snapshot);
  Measurements finish() const;

 private:
  MeasureOptions o_;
  ChuteExtent chute_;
  std::vector<Species> species_;
  Measurements m_;  // grids, and sums in its fields until finish()
  // Scratch of one snapshot, kept (no allocation per snapshot): per column its particles; per
  // cell count, Σv, Σv², for the mixture and per species; the sensors' cell tops.
  std::vector<double> sensor_x_;  // the sensors' x, m
  std::vector<std::vector<std::size_t>> in_column_;
  std::vector<double> cn_, cs_, cq_, sn_, ss_, sq_, sensor_top_;
  std::vector<double> sum_com_, sum_top_vx_, sum_top_vy_, sum_top_vz_, top_snapshots_;
  std::vector<double> sensor_sum_, sensor_n_;
  std::vector<double> sum_theta_x_, sum_theta_y_, sum_theta_z_, sum_cells_;
  std::vector<double> sum_vz_zy_, n_zy_, volume_zy_;
  std::vector<double> species_y_, species_n_, species_theta_sum_, species_theta_n_;
};

// The chute's flow history in a run file and its steady window (see the header).
struct FlowHistory {
  std::vector<double> fed_t, fed_kg, drained_t, drained_kg;
};
FlowHistory read_flow_history(const H5Reader& in);
// The window [t0, t1] of snapshot times; steady says whether it was found so.
std::pair<double, double> steady_window(const FlowHistory& h, double t_first, double t_last,
                                        const MeasureOptions& o, bool* steady);

ChuteExtent read_chute_extent(const H5Reader& in);

// Everything from a run file (or its temporary, before publishing).
Measurements measure_run(const std::filesystem::path& run_file, const MeasureOptions& options);
// Group `group` of an HDF5 file (layout in docs/formats.md).
void write_measurements(H5Writer& out, const Measurements& m, const std::string& group);
// The summary lines a run prints.
std::string summarize(const Measurements& m);

// `chutelab dem measure`: RUN.h5 to MEAS.h5.
struct MeasureCommand {
  std::string run_file, out;
  MeasureOptions options;
};
void run_measure(const MeasureCommand& command);

}  // namespace chutelab::dem
