#pragma once
// The calibration plate of §4.2: 1 m × 0.08 m, 5 × 62 circular voids of 4 mm at 16 mm pitch,
// three larger ones fixing the origin and orientation, imaged parallel to the base at several
// heights (9, 19, 34 and 54 mm on the rig) with a positioning error of up to 0.5 mm (§4.3).
//
// The thesis does not give the markers' size or places: here they are 6 mm, at the centre dot
// (row 2, column 30: the origin), two pitches downstream of it (+z) and one across (+x), an
// L that no rotation or mirror of the plate maps onto itself.

#include <Eigen/Core>
#include <vector>

#include "chutelab/data_synthetic/render.hpp"

namespace chutelab::synth {

struct CalibrationPlate {
  int rows = 5;      // across the chute (x)
  int columns = 62;  // along the chute (z)
  double pitch_m = 0.016;
  double dot_diameter_m = 0.004;
  double marker_diameter_m = 0.006;
  double length_m = 1.0;        // along z
  double width_m = 0.08;        // along x
  double z_centre_m = 0.45;     // chute z of the origin dot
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
