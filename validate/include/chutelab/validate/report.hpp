#pragma once
// `chutelab validate`: the measurements compared with the DEM and with each other (§3.5, §4.6,
// §4.7), written as a report a researcher reads. The numbers are made here; the figures and
// the page by a matplotlib script the program ships (validate/scripts/report.py), which reads
// them from REPORT_DIR/report_data.json. Figures mirror the thesis':
//   - surface velocity and bed height across the width at z = 0, 0.2, 0.4, 0.6 m
//     (Figs. 3.12–3.15, 4.13, 4.14);
//   - bed height along the chute at the three sensor positions (Figs. 3.10, 4.12);
//   - the cross-section averaged streamwise velocity along the chute, with the single
//     frictionless particle of eq. 2.5 (Fig. 2.8);
//   - the depthwise velocity from PTV (§4.6), and maps of both fields (Fig. 2.7, 4.11).

#include <optional>
#include <string>
#include <vector>

#include "chutelab/core/field_error.hpp"
#include "chutelab/validate/compare.hpp"

namespace chutelab::validate {

struct ValidateOptions {
  std::string dem;               // RUN.h5 of a chute run, or MEAS.h5 of `dem measure`; required
  std::string piv;               // PIV.h5 (with velocities in the chute frame), or empty
  std::string ptv;               // FIELDS.h5 of `ptv fields`, or empty
  std::string sensors;           // CSV t,z,x,height of the rig's sensors, or empty
  std::string out_dir;           // REPORT_DIR, written as REPORT_DIR.tmp/ and renamed when complete
  bool replace = false;          // replace an existing report folder
  double sensor_side_m = 0.028;  // §3.3: the sensor's footprint (28 mm)
  std::vector<double> profile_z_m = {0.0, 0.2, 0.4, 0.6};  // Figs. 3.12–3.15
  std::string python = "/usr/bin/python3";                 // Debian's, with python3-matplotlib

  // Names the field: no DEM input, no measurement at all, a bad footprint or profile position.
  std::optional<FieldError> validate() const;
};

// One comparison: `measured` against `reference`, both named as the report names them.
struct Comparison {
  std::string id;        // "surface_vz_piv_dem"
  std::string quantity;  // "streamwise surface velocity"
  std::string unit;      // "m/s"
  std::string measured, reference;
  std::string figure;  // the thesis figure it mirrors
  Metrics metrics;
  std::string note;  // a known systematic difference between the two, or empty
};

struct ValidateSummary {
  std::vector<Comparison> comparisons;
  std::string report;  // REPORT_DIR/index.html
  std::size_t figures = 0;
};

// The comparisons alone, from inputs already read (the tests call this on hand-made fields).
struct ValidateInputs {
  DemTruth dem;
  std::optional<PivSurface> piv;  // cropped to the DEM's chute
  std::size_t piv_outside = 0;    // PIV columns outside the chute, left out
  std::optional<PtvSurface> ptv;
  std::optional<SensorLog> sensors;
};
std::vector<Comparison> compare_inputs(const ValidateInputs& in, const ValidateOptions& options);

// The figures' interpreter runs and imports matplotlib, else a UserError naming it (checked
// before any work; chutelab demo checks it too).
void check_figure_tools(const std::string& python);

// Reads, checks (same chute, overlapping grids), compares and writes the report.
ValidateSummary run_validate(const ValidateOptions& options);

}  // namespace chutelab::validate
