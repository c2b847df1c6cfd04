#pragma once
// The rig's three PTV cameras of examples/synth_ptv_rig.toml, as exact camera models, for the
// PTV tests that need geometry but no calibration.
#include <vector>

#include "chutelab/core/camera_model.hpp"
#include "chutelab/core/case_file.hpp"
#include "chutelab/data_synthetic/cameras.hpp"

namespace chutelab::testing {

inline std::vector<CameraModel> rig_camera_models() {
  const CaseFile file = CaseFile::load(std::string(CHUTELAB_EXAMPLES_DIR) + "/synth_ptv_rig.toml");
  std::vector<CameraModel> out;
  for (const synth::NamedCamera& c : synth::read_cameras(file.root())) out.emplace_back(c.camera);
  return out;
}

}  // namespace chutelab::testing
