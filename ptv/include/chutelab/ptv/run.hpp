#pragma once
// `chutelab ptv --calib CALIB.h5 --cam NAME=IMAGES … --fps F --out TRACKS.h5` and
// `chutelab ptv fields TRACKS.h5 --out FIELDS.h5`: the program parses flags into these options
// and calls these functions; the tests do the same (docs/ptv.md).

#include <optional>
#include <string>
#include <vector>

#include "chutelab/core/field_error.hpp"
#include "chutelab/ptv/fields.hpp"
#include "chutelab/ptv/options.hpp"
#include "chutelab/ptv/pipeline.hpp"
#include "chutelab/ptv/tracks_file.hpp"

namespace chutelab::ptv {

struct CameraImages {
  std::string name;    // a camera of the calibration
  std::string images;  // a glob, a directory or a multi-page TIFF
};

struct PtvRunOptions {
  std::string calibration;  // CALIB.h5 of `chutelab calib`
  std::vector<CameraImages> cameras;
  std::string out_h5;         // TRACKS.h5
  std::string out_csv;        // track,frame,x,y,z (optional)
  std::string particles_csv;  // camera,frame,x,y (optional)
  PtvOptions ptv;

  std::optional<FieldError> validate() const;
};

struct PtvSummary {
  TrackSet tracks;
  PipelineStats stats;
  double seconds = 0.0;
};

// The sampled frames the background holds in memory (cameras × frames × image × 4 bytes).
inline constexpr double kMaxBackgroundBytes = 4e9;

PtvSummary run_ptv(const PtvRunOptions& options);

struct FieldsRunOptions {
  std::string tracks;  // TRACKS.h5
  std::string out_h5;  // FIELDS.h5
  FieldOptions fields;

  std::optional<FieldError> validate() const;
};

SurfaceFields run_ptv_fields(const FieldsRunOptions& options);

}  // namespace chutelab::ptv
