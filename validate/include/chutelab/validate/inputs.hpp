#pragma once
// The inputs of `chutelab validate` (§3.5, §4.6, §4.7), read from the files of the other
// commands by their documented layouts (docs/formats.md): the DEM's measurements, the PIV
// time-averaged surface velocity, the PTV surface fields and the rig's height-sensor logs.
// Nothing here assumes synthetic data: each reader takes what any run of its command writes.

#include <optional>
#include <string>
#include <vector>

namespace chutelab::validate {

// Column centres in chute coordinates (m), both ascending: z along the chute, x across it, and
// the columns' widths (m), which a single column along an axis cannot tell from its centres.
struct ColumnGrid {
  std::vector<double> z, x;
  double dz = 0.0, dx = 0.0;
  std::size_t size() const { return z.size() * x.size(); }
};

// The spacing of ascending centres, or `single` for one centre.
double column_width(const std::vector<double>& centres, double single);

// One scalar per column, row-major (z, x); NaN where the input has no value (dry, masked, or
// too few samples). `sigma` is the input's own standard uncertainty, empty if it carries none.
struct ColumnField {
  ColumnGrid grid;
  std::vector<double> value;
  std::vector<double> sigma;
  double at(std::size_t iz, std::size_t ix) const { return value[iz * grid.x.size() + ix]; }
};

// What a file says about the chute it describes; each input knows only some of it.
struct ChuteDescription {
  std::optional<double> length_m, width_m, inclination_rad, omega_rad_s;
};

// Where an input came from, shown in the report: its root provenance attributes.
struct Provenance {
  std::string path, kind, version, command_line, created_utc, parameters;
};

// A DEM chute run (RUN.h5, its `measurements` group) or a `dem measure` file (MEAS.h5, with
// its run's `chute` group): the model's truth.
struct DemTruth {
  Provenance provenance;
  ChuteDescription chute;
  double z_axis_m = 0.0;
  double diameter_m = 0.0;  // of the first mobile species
  double t0_s = 0.0, t1_s = 0.0;
  bool steady = false;
  bool window_given = false;  // the window was given (dem measure --window), not found
  double fed_kg_s = 0.0, drained_kg_s = 0.0;       // over the window (NaN: not a fed chute)
  ColumnField bed_height;                          // 2·COM − d/2 (§4.5)
  ColumnField surface_vx, surface_vy, surface_vz;  // topmost particles per column (§3.3)
  std::vector<double> sensor_x_m;                  // the three sensor positions across the chute
  std::vector<ColumnField> sensor_height;          // per sensor: one column of x, along z
};

// `chutelab piv --out` with --dt and --scale: the mean surface velocity in the chute frame.
struct PivSurface {
  Provenance provenance;
  ChuteDescription chute;  // inclination and rotation, when piv was given them
  ColumnField vz, vx;      // sigma: the uncertainty of the mean (velocity/sigma_mean_*)
  std::size_t pairs = 0;
  bool ensemble = false;
};

// `chutelab ptv fields --out`: surface velocity (3 components) and bed height.
struct PtvSurface {
  Provenance provenance;
  ChuteDescription chute;
  double diameter_m = 0.0;
  ColumnField vx, vy, vz;  // sigma: standard error over the tracks
  ColumnField bed_height;  // the filtered height of maximum track density; sigma its spread
  std::size_t masked_bed_columns = 0;
};

// The rig's ultrasonic height sensors (§2.2, Fig. 4.8), CSV `t,z,x,height` (s, m, m, m):
// each sensor's time average.
struct SensorReading {
  double z_m = 0.0, x_m = 0.0;
  double mean_m = 0.0, sigma_m = 0.0;  // sigma: std over √n
  std::size_t samples = 0;
};
struct SensorLog {
  Provenance provenance;
  std::vector<SensorReading> sensors;
};

// Each reader refuses, as a UserError naming the file, a file of another kind, a missing
// dataset (named) and a file without what validation needs (PIV without --dt/--scale).
DemTruth read_dem_truth(const std::string& path);
PivSurface read_piv_surface(const std::string& path);
PtvSurface read_ptv_surface(const std::string& path);
SensorLog read_sensor_log(const std::string& path);

}  // namespace chutelab::validate
