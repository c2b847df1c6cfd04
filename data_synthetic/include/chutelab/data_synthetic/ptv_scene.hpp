#pragma once
// Synthetic 3D-PTV sequences and calibration views (issue #5; §4.2, §4.3): the rig's three PTV
// cameras (Fig. 4.1) looking at a bed of glass beads with blue tracers on the white base, each
// bead on a known 3D track, or at the snapshots of a DEM run; and the calibration plate at its
// heights, seen by each camera. `synth ptv` and `synth calib` read the same case file, so one
// rig case describes the cameras for both (docs/synthetic.md).

#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "chutelab/core/case_file.hpp"
#include "chutelab/data_synthetic/calibration_plate.hpp"
#include "chutelab/data_synthetic/cameras.hpp"
#include "chutelab/data_synthetic/frame_scene.hpp"
#include "chutelab/data_synthetic/piv_scene.hpp"

namespace chutelab::synth {

// The bed of beads of the analytic scene: random, non-overlapping at t = 0.
struct BedOptions {
  double bead_diameter_m = 0.003;
  double depth_m = 0.006;               // the bed fills 0 ≤ y ≤ depth
  double volume_fraction = 0.3;         // of the bed (random addition jams near 0.38)
  double tracer_fraction = 1.0 / 30.0;  // 1 kg of blue tracers in 30 kg (§4.2)
  double chute_width_m = 0.08;          // §4.2
  double chute_length_m = 1.0;          // z from 0 to this; beads leaving at the end re-enter at 0
};

// Each bead's track, from its start (x0, y0, z0) and hop phase φ:
//   z = z0 + (speed + shear·(y0 − y_top))·t + ½·acceleration·t²,  wrapped into the chute,
//   y = y0 + hop_amplitude·sin(2π·hop_frequency·t + φ),
//   x = x0 + spanwise·t, reflected at the side walls,
// with y_top the centre height of the bed's top layer. A bead that leaves the chute's end
// re-enters at its start as a new bead: id = index + lap · bead count.
struct AnalyticTracks {
  double speed_m_s = 1.5;
  double shear_per_s = 40.0;  // dvz/dy: deeper beads are slower
  double acceleration_m_s2 = 2.0;
  double spanwise_m_s = 0.0;
  double hop_amplitude_m = 0.5e-3;
  double hop_frequency_hz = 25.0;
};

struct CalibrationViews {
  CalibrationPlate plate;
  std::vector<double> heights_m{0.009, 0.019, 0.034, 0.054};  // §4.3
  double max_offset_m = 0.0;  // positioning error: each axis uniform in [−max, max] (§4.3: 0.5 mm)
};

struct PtvCase {
  std::vector<NamedCamera> cameras;
  BedOptions bed;
  AnalyticTracks tracks;
  int frames = 100;
  double fps = 2000.0;   // §4.2
  RenderOptions render;  // defaults: default_ptv_render()
  CalibrationViews calibration;
  std::uint64_t seed = 1;
};

// White base, colour images, glass beads and blue tracers, a 0.2 ms exposure.
RenderOptions default_ptv_render();

// [[camera]], [bed], [tracks], [sequence], [render] and [plate] (docs/synthetic.md).
PtvCase read_ptv_case(const CaseSection& root);

// The analytic bed: beads placed once, their positions at any frame computed from the tracks.
class AnalyticBed {
 public:
  explicit AnalyticBed(const PtvCase& c);
  std::size_t size() const { return start_.size(); }
  // The beads at `time`: on their tracks, then pushed out of each other where a tracer is
  // involved (ptv_scene.cpp: real beads touch; these would pass through each other).
  FrameScene frame(double time) const;

 private:
  FrameScene free_frame(double time) const;
  void resolve_contacts(std::vector<Eigen::Vector3d>& centre) const;

  BedOptions bed_;
  AnalyticTracks tracks_;
  double y_top_ = 0.0;
  std::vector<Eigen::Vector3d> start_;
  std::vector<double> phase_;
  std::vector<std::uint8_t> tracer_;
};

// Frame f of a sequence; called in frame order from one thread.
using FrameSource = std::function<FrameScene(std::size_t frame)>;

// Renders `frames` frames with every camera as DIR/<camera>/frame_000000.png … and writes
// DIR/truth.h5: cameras, per frame ids, species, positions, velocities, and per camera which
// beads are visible and where their centres project (docs/formats.md).
SynthSummary render_ptv_sequence(const PtvCase& c, std::size_t frames, const FrameSource& source,
                                 const std::filesystem::path& dir, const std::string& parameters);

// The plate at every height seen by every camera: DIR/<camera>/plate_000.png … (one per
// height, in the order of plate.heights) and DIR/truth.h5 with the dots' positions and images.
SynthSummary render_calibration_views(const PtvCase& c, const std::filesystem::path& dir,
                                      const std::string& parameters);

}  // namespace chutelab::synth
