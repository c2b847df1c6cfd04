#pragma once
// `chutelab calib MANIFEST.toml --out CALIB.h5`, `chutelab calib --points dots.csv --out CALIB.h5`
// and `chutelab calib project`: the program parses flags into these options and calls these
// functions; the tests do the same (docs/calibration.md).

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "chutelab/calib/calibration_file.hpp"
#include "chutelab/calib/dots.hpp"
#include "chutelab/calib/pinhole_fit.hpp"
#include "chutelab/core/camera_model.hpp"
#include "chutelab/core/field_error.hpp"

namespace chutelab::calib {

struct CalibRunOptions {
  std::string manifest;    // a manifest, or
  std::string points_csv;  // a table camera,u,v,x,y,z of dots with known world coordinates
  std::string out;         // CALIB.h5; residual figures beside it
  CameraModelKind model = CameraModelKind::polynomial;  // the thesis' model (§4.3)
  int height_order = 2;                                 // of the polynomial: 2 or 3
  // Refine each plate placement but the reference one (a joint pinhole bundle adjustment, also
  // under the polynomial model, which is then fitted to the refined dot positions). Off: the
  // manifest's heights and positions are taken as exact, as the thesis does.
  bool refine_placements = true;
  CentreMethod centre = CentreMethod::centroid;
  std::array<int, 2> image_size{0, 0};  // for a points table: width, height px (0: unknown)
  bool figures = true;                  // the residual PNGs

  std::optional<FieldError> validate() const;
};

// A view needs this many indexed dots: a cubic in the plate's plane has 10 coefficients, and a
// margin leaves residuals to judge it by.
inline constexpr std::size_t kMinDotsPerView = 12;

struct CalibSummary {
  Calibration calibration;
  std::vector<std::string> figures;  // paths written
};

CalibSummary run_calib(const CalibRunOptions& options);

// The table `chutelab calib` prints: camera, model, dots found/used/rejected per view, RMS and
// max residual in px.
std::string calibration_table(const Calibration& calibration);

struct CalibProjectOptions {
  std::string calibration;  // CALIB.h5
  std::string camera;
  std::string points_csv;  // x,y,z (m)
  std::string out_csv;     // u,v (px), rows in the same order; nan,nan where it cannot image
};

// Returns how many points were projected.
std::size_t run_calib_project(const CalibProjectOptions& options);

}  // namespace chutelab::calib
