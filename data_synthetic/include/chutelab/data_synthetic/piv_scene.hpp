#pragma once
// Synthetic PIV sequences (issue #5): the rig's PIV camera (§2.2) looking at a monolayer of
// beads on the base that moves with an analytic surface flow, rendered as double frames with
// the truth beside them: bead positions, visibility and projected centres per frame, and the
// true displacement field on the PIV grid from the visible beads.

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "chutelab/core/camera.hpp"
#include "chutelab/core/case_file.hpp"
#include "chutelab/data_synthetic/frame_scene.hpp"
#include "chutelab/data_synthetic/render.hpp"

namespace chutelab::synth {

// Surface velocity (vz streamwise, vx spanwise) at chute (x, z), m/s.
struct AnalyticFlow {
  enum class Kind { uniform, shear, vortex, chute } kind = Kind::uniform;
  double speed_m_s = 2.0;          // uniform / chute inlet / vortex peak speed
  double shear_per_s = 20.0;       // shear: vz = speed + shear·x
  double acceleration_m_s2 = 4.9;  // chute: vz = √(speed² + 2·a·(z − z0)), g·sin 30°
  double z0_m = 0.0;               // chute: where vz = speed
  double vortex_core_m = 0.02;     // vortex (Lamb–Oseen) core radius, centred at (0, centre_z)
  double centre_z_m = 0.45;
  double spanwise_m_s = 0.0;  // a uniform spanwise drift added to every kind

  Eigen::Vector2d velocity(double x, double z) const;  // (vx, vz)
};

struct PivSceneOptions {
  CameraIntrinsics intrinsics;   // [camera]: examples/synth_piv_chute.toml has the rig's
  double camera_height_m = 1.6;  // above the base, looking straight down (§2.2)
  double camera_z_m = 0.45;      // chute z under the camera (half way down a 0.9 m chute)
  double bead_diameter_m = 0.003;
  double coverage = 0.6;                // fraction of the base covered by beads (projected area)
  double tracer_fraction = 1.0 / 30.0;  // 1 kg of blue tracers in 30 kg (§4.2)
  double chute_width_m = 0.08;          // beads only between the side walls
  AnalyticFlow flow;
  int pairs = 4;
  double dt_s = 1.2e-3;           // between the frames of a pair (§2.2)
  double pair_interval_s = 0.01;  // 100 Hz
  int piv_window = 16;            // truth grid: this window, 50 % overlap
  RenderOptions render;           // defaults set by default_piv_render()
  std::uint64_t seed = 1;
};

// Black base, gray images, supersampling 3, the 0.3 ms exposure of §2.2.
RenderOptions default_piv_render();

// Reads [camera], [beads], [flow], [sequence] and [render] of a synth case (docs/synthetic.md).
PivSceneOptions read_piv_scene(const CaseSection& root);

PinholeCamera piv_camera(const PivSceneOptions& o);

// Beads scattered on the base and moved along the analytic flow: 2·pairs frames.
std::vector<FrameScene> analytic_frames(const PivSceneOptions& options);
// The double frames of a DEM run written with output.double_frame_dt (the rig's timing): pairs
// of snapshots that far apart, found by their times; a run without them is a UserError naming
// `name`. An unpaired snapshot may open the run (a restart starts with one), nowhere else.
std::vector<std::pair<std::size_t, std::size_t>> double_frame_pairs(const dem::RunReader& run,
                                                                    const std::string& name);
// Their frames, A and B of each pair. Tracers are chosen by a hash of the id.
std::vector<FrameScene> dem_frames(const dem::RunReader& run, const PivSceneOptions& options,
                                   const std::string& name);

// Renders the frames as DIR/frame_000000.png … (pairing `ab`) and writes DIR/truth.h5.
struct SynthSummary {
  std::size_t images = 0;
  std::size_t objects = 0;  // beads of a frame, or dots of the plate
  std::string object_name = "beads";
  double visible_fraction = 0.0;  // of objects × images: seen (beads), in the image (dots)
};
SynthSummary render_piv_frames(const std::vector<FrameScene>& frames,
                               const PivSceneOptions& options, const std::filesystem::path& dir,
                               const std::string& parameters);

}  // namespace chutelab::synth
