#pragma once
// Cameras of a synthetic scene, read from case-file sections so that the rig's presets live in
// case files (examples/synth_ptv_rig.toml holds the three PTV cameras of Fig. 4.1), and written
// into the truth files in the one layout of core/camera_io.hpp.

#include <initializer_list>
#include <string>
#include <vector>

#include "chutelab/core/camera.hpp"
#include "chutelab/core/camera_io.hpp"
#include "chutelab/core/case_file.hpp"

namespace chutelab::synth {

struct NamedCamera {
  std::string name;  // also the image folder's name
  PinholeCamera camera;
};

// focal_length, pixel_pitch, width_px, height_px, cx, cy, k1, k2, k3, p1, p2 of a camera section,
// each falling back to `defaults` (cx, cy to the image centre when the size changes).
CameraIntrinsics read_intrinsics(const CaseSection& section, const CameraIntrinsics& defaults);

// A missing one of `keys` is a "missing key" error naming it: the keys of a camera preset
// have no defaults in code.
void require_keys(const CaseSection& section, std::initializer_list<const char*> keys);

// The [[camera]] sections: name, position and look_at (chute frame, m), up (default +x, so that
// image x runs downstream) and the intrinsics, of which the lens, pixel pitch and image size are
// required. Names must be unique and usable as folder names.
std::vector<NamedCamera> read_cameras(const CaseSection& root);

}  // namespace chutelab::synth
