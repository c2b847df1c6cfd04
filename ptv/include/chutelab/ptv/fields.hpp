#pragma once
// From tracks to fields (§4.5): each track smoothed by a local polynomial (a loess-like
// filter: a least-squares polynomial through the positions in a window, weighted by the tricube
// kernel, evaluated and differentiated at the window's centre), which gives its velocity; then
// Eulerian fields on columns of the chute. The surface velocity, three components, is the mean
// over the track points of each column (the cameras see the tracers of the top layer). The bed
// height comes from track density: the track points of each column binned by height, the
// height of the fullest bin (the histogram smoothed over a sixth of a diameter), then a
// Gaussian filter along the chute; columns with too few tracks are masked, and each column's
// uncertainty is the spread of the track heights about that peak over √(tracks).

#include <array>
#include <optional>
#include <vector>

#include "chutelab/core/field_error.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/ptv/smooth.hpp"
#include "chutelab/ptv/tracks_file.hpp"

namespace chutelab::ptv {

struct FieldOptions {
  double chute_length_m = 1.0;  // the grids span z ∈ [0, length] (§4.2)
  double chute_width_m = 0.08;  // and x ∈ [−width/2, width/2]
  // The chute's inclination and rotation, when given: recorded for chutelab validate.
  std::optional<double> inclination_rad, omega_rad_s;
  std::array<int, 2> columns{250, 9};      // velocity columns along z, across x
  std::array<int, 3> cells{250, 16, 200};  // bed-height cells along z, across x, in height
  double max_height_m = 0.02;              // the cells span heights [0, this]
  double filter_width_m = 0.07;            // FWHM of the Gaussian along the chute; 0: none
  double bead_diameter_m = 0.003;
  int smoothing_points = 7;  // positions in the local polynomial's window (odd)
  int smoothing_order = 2;   // of the local polynomial
  int min_tracks = 3;        // a column with fewer tracks is masked

  std::optional<FieldError> validate() const;
};

struct SurfaceFields {
  // Velocity columns: centres, and per column [z × x] the mean velocity (3 components), its
  // standard error, the points and tracks it averages.
  std::vector<double> velocity_z_m, velocity_x_m;
  std::vector<double> velocity, velocity_sigma;  // [z × x × 3], m/s
  std::vector<std::int32_t> velocity_points, velocity_tracks;
  // Bed-height columns [z × x]: raw peak height, after the filter along the chute, uncertainty,
  // tracks, and 1 where masked (too few tracks).
  std::vector<double> height_z_m, height_x_m;
  std::vector<double> bed_height_raw, bed_height, bed_height_sigma;  // m
  std::vector<std::int32_t> height_tracks;
  std::vector<std::uint8_t> masked;
};

SurfaceFields surface_fields(const TrackSet& tracks, const FieldOptions& options);

inline constexpr const char* kFieldsFormat = "chutelab-ptv-fields 1";
void write_fields(H5Writer& out, const SurfaceFields& fields, const FieldOptions& options);

}  // namespace chutelab::ptv
