#pragma once
// The calibration plate of §4.2: 1 m × 0.08 m, 5 × 62 circular voids of 4 mm at 16 mm pitch,
// three larger ones fixing the origin and orientation, imaged parallel to the base at several
// heights (9, 19, 34 and 54 mm on the rig) with a positioning error of up to 0.5 mm (§4.3).
//
// The thesis does not give the markers' size or places: by default they are 6 mm, at the centre
// dot (row 2, column 30: the origin), two pitches downstream of it (+z) and one towards the left
// wall (+x, row 1), an L that no rotation or mirror of the plate maps onto itself. The layout
// (core/calibration_manifest.hpp) may hold any other markers.

#include <Eigen/Core>
#include <vector>

#include "chutelab/core/calibration_manifest.hpp"
#include "chutelab/data_synthetic/render.hpp"

namespace chutelab::synth {

// The L of markers around the origin dot of a rows × columns plate (see above).
PlateLayout default_plate_layout(int rows = 5, int columns = 62);

struct CalibrationPlate {
  PlateLayout layout = default_plate_layout();
  double length_m = 1.0;        // along z
  double width_m = 0.08;        // along x
  double plate_rgb = 0.9;       // white plate
  double dot_rgb = 0.05;        // dark voids
  double background_rgb = 0.3;  // beyond the plate
};

struct PlateDot {
  int row = 0, column = 0;
  bool marker = false;
  Eigen::Vector3d centre;  // chute frame, m
  double diameter_m = 0.0;
};

// Dots of the plate lying at `height` above the base, shifted by `offset` (positioning error).
std::vector<PlateDot> plate_dots(const CalibrationPlate& plate, double height_m,
                                 const Eigen::Vector3d& offset);

// The plate seen by a camera: each sub-pixel ray meets the plate's plane; inside a dot it sees
// a void, elsewhere the plate, beyond it the background. Noise, bit depth and seed from options.
Image render_plate(const RayTable& rays, const CalibrationPlate& plate, double height_m,
                   const Eigen::Vector3d& offset, const RenderOptions& options);

}  // namespace chutelab::synth
