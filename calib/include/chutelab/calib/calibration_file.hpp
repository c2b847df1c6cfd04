#pragma once
// CALIB.h5 (docs/formats.md "Calibration"): per camera the fitted model and its parameters, the
// image size, the dots with their residuals; the views with their counts and residuals; and the
// refined plate placements. calib writes it; PTV and `calib project` read the models back.

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "chutelab/calib/pinhole_fit.hpp"
#include "chutelab/core/camera_model.hpp"
#include "chutelab/core/hdf5.hpp"

namespace chutelab::calib {

struct CalibratedDot {
  std::size_t view = 0;
  int row = -1, column = -1;  // -1 for points given as a table
  Eigen::Vector2d pixel;      // measured, px
  Eigen::Vector3d nominal;    // where the manifest puts it, m
  Eigen::Vector3d world;      // with its placement refined, m
  bool used = true;
  Eigen::Vector2d residual_px = Eigen::Vector2d::Zero();  // model − measured
};

struct CalibratedCamera {
  std::string name;
  CameraModel model;
  std::optional<PinholeCamera> pinhole;  // the pinhole fit, also when the model is polynomial
  std::vector<CalibratedDot> dots;
};

struct CalibratedView {
  std::string camera;
  double height_m = 0.0;
  std::string image;                  // as the manifest gives it; empty for a points table
  std::size_t found = 0;              // dots detected
  std::size_t used = 0;               // in the final fit
  std::size_t rejected = 0;           // found but not used: off the plate, unindexed or outliers
  std::size_t extra = 0;              // blobs kept by detection that are no dot of the plate
  std::size_t missing = 0;            // plate dots inside the indexed extent with no blob
  double rms_px = 0.0, max_px = 0.0;  // reprojection residual of the used dots
};

struct Calibration {
  std::vector<CalibratedCamera> cameras;
  std::vector<CalibratedView> views;
  std::vector<double> placement_heights_m;  // nominal, ascending
  std::vector<PlacementPose> placements;    // one per height
  double seconds = 0.0;
};

void write_calibration(H5Writer& out, const Calibration& calibration);

struct NamedCameraModel {
  std::string name;
  CameraModel model;
};

// The cameras' models, in the file's order; a file that is not a calibration is a UserError.
std::vector<NamedCameraModel> read_calibration_models(const std::filesystem::path& path);

}  // namespace chutelab::calib
