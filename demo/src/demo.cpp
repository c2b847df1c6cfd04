// chutelab demo (demo.hpp): the stages in pipeline order, each the library call of its command.
#include "chutelab/demo/demo.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <span>

#include "chutelab/calib/run.hpp"
#include "chutelab/core/atomic_file.hpp"
#include "chutelab/core/camera_io.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/outputs.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/data_synthetic/run.hpp"
#include "chutelab/dem/run.hpp"
#include "chutelab/piv/run.hpp"
#include "chutelab/ptv/run.hpp"

namespace chutelab::demo {
namespace {

namespace fs = std::filesystem;

// The case's inclination and rotation (30°, 16 rpm), which PIV and PTV record for validate.
constexpr double kInclination = 30.0 * std::numbers::pi / 180.0;
constexpr double kOmega = 16.0 * std::numbers::pi / 30.0;

// The chute of ch. 3 (Table 3.1: 0.08 m wide, 0.045 m walls, glass of 3 mm, kn = 1000 N/m,
// en = 0.96, et = 0.33, mu = 0.1 and 0.22 on the walls) at 30° and 16 rpm, the rotation whose
// Coriolis shift §3.5 shows best. Two beads collide for tc = π√(m/(2 kn)) = 4.2e-4 s (a bead
// and a wall for 6.0e-4 s), so dt = 1e-5 s resolves a contact in 42 steps, against the thesis'
// 2.5e-6 s (170 steps): four times fewer steps (the PTV self-test bed,
// examples/dem_ptv_bed.toml, runs at the same dt).
std::string dem_case(const DemoCase& c, double duration_s, const std::string& output) {
  char s[4096];
  std::snprintf(s, sizeof s, R"(# chutelab demo: %s
# The chute of ch. 3 (Table 3.1) at 30 deg and 16 rpm; dt = 1e-5 s (tc/42) instead of 2.5e-6 s.
[dem]
dt = 1.0e-5
duration = %.6g

[frame]
inclination_deg = 30
omega_rpm = 16
z_axis = 0.035

%s

[chute]
shape = "rectangular"
length = %.6g
width = 0.08
side_height = 0.045

[inflow]
mass_rate = %.6g
sluice_height = 0.03
direction = "base"

[outflow]
burden_depth = 1.6

[[species]]
name = "glass"
diameter = 0.003
density = 2550

[[contact]]
species_a = "*"
species_b = "*"
kn = 1000
en = 0.96
et = 0.33
mu = 0.1

[[wall_contact]]
species = "*"
wall = "*"
kn = 1000
en = 0.96
et = 0.33
mu = 0.22
)",
                c.description, duration_s, output.c_str(), c.chute_length_m, c.mass_rate_kg_s);
  return s;
}

// The rig's PIV camera (§2.2; examples/synth_piv_chute.toml), over the middle of the chute:
// 1080 x 170 px of 12.15 um behind a 28 mm lens, 1.6 m above the base.
std::string piv_camera_case(const DemoCase& c) {
  char s[1024];
  std::snprintf(s, sizeof s, R"(# chutelab demo: the PIV camera of sec. 2.2 over the chute's middle
[camera]
height = 1.6
z = %.6g
focal_length = 0.028
pixel_pitch = 12.152778e-6
width_px = 1080
height_px = 170

[beads]
diameter = 0.003

[sequence]
seed = 1

[render]
supersampling = 3
exposure = 0.3e-3
)",
                std::min(0.45, 0.5 * c.chute_length_m));
  return s;
}

// The three PTV cameras and the calibration plate of §4.2–§4.3 (examples/synth_ptv_rig.toml),
// one bead in ten a blue tracer.
std::string ptv_rig_case() {
  return R"(# chutelab demo: the 3D-PTV cameras of sec. 4.2 and the plate of sec. 4.3
[[camera]]
name = "upstream"
position = [0.0, 1.65, 0.2]
look_at = [0.0, 0.0, 0.48]
focal_length = 0.028
pixel_pitch = 17e-6
width_px = 1024
height_px = 128
k1 = -0.03

[[camera]]
name = "middle"
position = [0.0, 1.65, 0.5]
look_at = [0.0, 0.0, 0.5]
focal_length = 0.028
pixel_pitch = 17e-6
width_px = 1024
height_px = 128
k1 = -0.02

[[camera]]
name = "downstream"
position = [0.0, 1.65, 0.8]
look_at = [0.0, 0.0, 0.52]
focal_length = 0.028
pixel_pitch = 17e-6
width_px = 1024
height_px = 128
k1 = -0.03

[bed]
diameter = 0.003
tracer_fraction = 0.1

[sequence]
seed = 1

[render]
supersampling = 2
exposure = 0.2e-3
side_gradient = 4.0

[plate]
heights = [0.009, 0.019, 0.034, 0.054]
max_offset = 0.5e-3
)";
}

void write_text(const fs::path& path, const std::string& text) {
  write_bytes_atomically(path, std::span<const char>(text.data(), text.size()));
}

// The apparent centre of a lit tracer sits this far above its centre for the renderer's
// lighting (docs/ptv.md, --height-offset): r·(d/4)/(a + 2d/3) with ambient 0.15, diffuse 0.7.
double apparent_height_offset(double radius) {
  return radius * (0.7 / 4.0) / (0.15 + 1.4 / 3.0);
}

// Scale and origin of the PIV camera at the height of the bed's top particles: the pixel of
// (z, x) = (0, 0) and m per px along the image rows (image x downstream, chute x up the image).
piv::PhysicalUnits piv_units(const fs::path& truth, double surface_y_m, double dt_s) {
  const H5Reader in(truth);
  const PinholeCamera cam = read_pinhole_camera(in, "camera");
  const auto a = cam.project({0.0, surface_y_m, 0.0});
  const auto b = cam.project({0.0, surface_y_m, 0.1});
  if (!a || !b) throw InternalError("the demo's PIV camera does not see the chute");
  piv::PhysicalUnits u;
  u.dt_s = dt_s;
  u.m_per_px = 0.1 / (*b - *a).norm();
  u.origin_x_px = (*a)(0);
  u.origin_y_px = (*a)(1);
  u.downstream = (*b)(0) > (*a)(0) ? piv::Downstream::right : piv::Downstream::left;
  return u;
}

// The median of the model's bed height (top particles' centres) over the chute.
double median_bed_height(const fs::path& run) {
  const H5Reader in(run);
  auto h = in.read<double>("measurements/bed_height");
  std::erase_if(h, [](double v) { return !std::isfinite(v); });
  if (h.empty()) return 0.0;
  std::nth_element(h.begin(), h.begin() + static_cast<std::ptrdiff_t>(h.size() / 2), h.end());
  return h[h.size() / 2];
}

// The process's working folder for a scope (the demo is the whole process), restored on the
// way out, by an error too.
class WorkingDirectory {
 public:
  explicit WorkingDirectory(const fs::path& dir) : previous_(fs::current_path()) {
    fs::current_path(dir);
  }
  ~WorkingDirectory() {
    std::error_code ec;
    if (!restored_) fs::current_path(previous_, ec);
  }
  WorkingDirectory(const WorkingDirectory&) = delete;
  WorkingDirectory& operator=(const WorkingDirectory&) = delete;
  void restore() {
    fs::current_path(previous_);
    restored_ = true;
  }

 private:
  fs::path previous_;
  bool restored_ = false;
};

class Stages {
 public:
  explicit Stages(std::size_t total) : total_(total) {}
  template <class F>
  void run(const std::string& name, F&& body) {
    ++k_;
    if (!run_context().quiet)
      std::fprintf(stderr, "demo: [%zu/%zu] %s\n", k_, total_, name.c_str());
    const auto t0 = std::chrono::steady_clock::now();
    body();
    times.push_back(
        {name, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()});
  }
  std::vector<StageTime> times;

 private:
  std::size_t total_, k_ = 0;
};

}  // namespace

DemoCase demo_case(bool quick) {
  if (quick) {
    return {0.5,  1.0,    0.8,
            0.03, 0.0025, "quick: a 0.5 m chute fed 1.0 kg/s, 0.8 s to fill, 0.03 s recorded"};
  }
  return {0.9,  1.6,   1.4,
          0.06, 0.005, "the chute of ch. 3 (0.9 m) fed 1.6 kg/s, 1.4 s to fill, 0.06 s recorded"};
}

DemoSummary run_demo(const DemoOptions& o) {
  if (auto e = check_output_folder({o.out_dir, "out_dir"}, {o.replace, "replace"})) {
    throw FieldUserError(*e);
  }
  validate::check_figure_tools(o.python);  // the report comes last: know now that it can
  const auto start = std::chrono::steady_clock::now();
  const DemoCase c = demo_case(o.quick);
  StagedFolder folder(fs::absolute(o.out_dir), o.replace);
  const fs::path dir = folder.path();
  for (const char* sub : {"cases", "dem", "calib", "ptv", "piv"}) fs::create_directories(dir / sub);
  const double t_end = c.spinup_s + c.record_s;
  char out_ptv[128], out_piv[160];
  std::snprintf(out_ptv, sizeof out_ptv,
                "[output]\nsnapshot_interval = 0.0005   # 2000 fps, the PTV cameras (4.2)\n"
                "checkpoint_interval = 100");
  std::snprintf(out_piv, sizeof out_piv,
                "[output]\nsnapshot_interval = %.6g\ndouble_frame_dt = 1.2e-3   # the PIV "
                "camera's double frames (2.2)\ncheckpoint_interval = 100",
                c.piv_pair_interval_s);
  write_text(
      dir / "cases/dem_spinup.toml",
      dem_case(c, c.spinup_s, "[output]\nsnapshot_interval = 0.05\ncheckpoint_interval = 100"));
  write_text(dir / "cases/dem_record_ptv.toml", dem_case(c, t_end, out_ptv));
  write_text(dir / "cases/dem_record_piv.toml", dem_case(c, t_end, out_piv));
  write_text(dir / "cases/piv_camera.toml", piv_camera_case(c));
  write_text(dir / "cases/ptv_rig.toml", ptv_rig_case());

  Stages stages(9);
  // Every stage works in the folder, on relative paths: the files record where their inputs
  // are, and those names stay true after the folder is renamed into place.
  WorkingDirectory here(dir);
  const auto p = [](const char* rel) { return std::string(rel); };
  stages.run("DEM: fill the rotating chute", [&] {
    dem::DemRunOptions d;
    d.case_path = p("cases/dem_spinup.toml");
    d.out = p("dem/spinup.h5");
    d.checkpoint = p("dem/spinup.checkpoint.h5");
    dem::run_dem(d);
  });
  stages.run("DEM: record at the PTV cameras' 2000 fps, and measure it (the truth)", [&] {
    dem::DemRunOptions d;
    d.case_path = p("cases/dem_record_ptv.toml");
    d.restart = p("dem/spinup.checkpoint.h5");
    d.duration_s = t_end;
    d.out = p("dem/run.h5");
    d.checkpoint = p("dem/run.checkpoint.h5");
    d.measure.window = std::pair{c.spinup_s, t_end};
    dem::run_dem(d);
    dem::MeasureCommand m{"dem/run.h5", "dem/measurements.h5", {}};
    m.options.window = d.measure.window;
    dem::run_measure(m);
  });
  stages.run("DEM: the same interval as the PIV camera's double frames", [&] {
    dem::DemRunOptions d;
    d.case_path = p("cases/dem_record_piv.toml");
    d.restart = p("dem/spinup.checkpoint.h5");
    d.duration_s = t_end;
    d.out = p("dem/piv_frames.h5");
    d.checkpoint = p("dem/piv_frames.checkpoint.h5");
    dem::run_dem(d);
  });
  stages.run("synth calib and calib: the plate at four heights, three cameras", [&] {
    synth::SynthRunOptions s;
    s.case_path = p("cases/ptv_rig.toml");
    s.out_dir = p("calib/views");
    synth::run_synth_calib(s);
    calib::CalibRunOptions k;
    k.manifest = p("calib/views/manifest.toml");
    k.out = p("calib/calib.h5");
    calib::run_calib(k);
  });
  stages.run("synth ptv: the three cameras' sequences of the DEM", [&] {
    synth::SynthRunOptions s;
    s.case_path = p("cases/ptv_rig.toml");
    s.from_run = p("dem/run.h5");
    s.out_dir = p("ptv/images");
    synth::run_synth_ptv(s);
  });
  const double d = 0.003;
  stages.run("ptv and ptv fields: tracks, bed height, surface velocity", [&] {
    ptv::PtvRunOptions t;
    t.calibration = p("calib/calib.h5");
    for (const char* cam : {"upstream", "middle", "downstream"}) {
      t.cameras.push_back({cam, (fs::path("ptv/images") / cam / "*.png").string()});
    }
    t.out_h5 = p("ptv/tracks.h5");
    t.ptv.fps = 2000.0;
    t.ptv.apparent_height_offset_m = apparent_height_offset(0.5 * d);
    ptv::run_ptv(t);
    ptv::FieldsRunOptions f;
    f.tracks = t.out_h5;
    f.out_h5 = p("ptv/fields.h5");
    f.fields.chute_length_m = c.chute_length_m;
    // 10 mm columns: a few hundred frames leave the default 4 mm ones too sparse (docs/ptv.md).
    const int nz = static_cast<int>(std::lround(c.chute_length_m / 0.01));
    f.fields.columns = {nz, 5};
    f.fields.cells = {nz, 8, 200};
    f.fields.inclination_rad = kInclination;
    f.fields.omega_rad_s = kOmega;
    ptv::run_ptv_fields(f);
  });
  stages.run("synth piv: the PIV camera's double frames of the DEM", [&] {
    synth::SynthRunOptions s;
    s.case_path = p("cases/piv_camera.toml");
    s.from_run = p("dem/piv_frames.h5");
    s.out_dir = p("piv/images");
    synth::run_synth_piv(s);
  });
  piv::PhysicalUnits units;
  stages.run("piv: surface velocity, time averaged", [&] {
    piv::PivRunOptions v;
    v.sequence = p("piv/images");
    v.out_h5 = p("piv/piv.h5");
    units = piv_units("piv/images/truth.h5", median_bed_height("dem/run.h5"), 1.2e-3);
    v.units = units;
    v.units.inclination_rad = kInclination;
    v.units.omega_rad_s = kOmega;
    v.piv.dry_mask.mode = piv::DryMask::pair;
    piv::run_piv(v);
  });
  DemoSummary summary;
  stages.run("validate: the report", [&] {
    validate::ValidateOptions v;
    v.dem = p("dem/measurements.h5");
    v.piv = p("piv/piv.h5");
    v.ptv = p("ptv/fields.h5");
    v.out_dir = p("report");
    v.python = o.python;
    const auto s = validate::run_validate(v);
    summary.comparisons = s.comparisons;
    for (const auto& cmp : s.comparisons) {
      for (const char* id : {"surface_vz_piv_dem", "centreline_vz_piv_dem", "surface_vz_ptv_dem",
                             "centreline_vz_ptv_dem", "bed_height_ptv_dem", "surface_vz_piv_ptv"}) {
        if (cmp.id == id) summary.headline.push_back(cmp);
      }
    }
  });

  // The same chain as commands, for a researcher to re-run or change one step.
  char cmd[4096];
  std::snprintf(cmd, sizeof cmd,
                R"(#!/bin/sh
# The chain chutelab demo ran, as commands (run from this folder; chutelab on PATH).
set -e
chutelab dem cases/dem_spinup.toml --out dem/spinup.h5 --checkpoint dem/spinup.checkpoint.h5
chutelab dem cases/dem_record_ptv.toml --restart dem/spinup.checkpoint.h5 --duration %.6g --out dem/run.h5 --checkpoint dem/run.checkpoint.h5
chutelab dem measure dem/run.h5 --window %.6g,%.6g --out dem/measurements.h5
chutelab dem cases/dem_record_piv.toml --restart dem/spinup.checkpoint.h5 --duration %.6g --out dem/piv_frames.h5 --checkpoint dem/piv_frames.checkpoint.h5
chutelab synth calib cases/ptv_rig.toml --out calib/views
chutelab calib calib/views/manifest.toml --out calib/calib.h5
chutelab synth ptv cases/ptv_rig.toml --from dem/run.h5 --out ptv/images
chutelab ptv --calib calib/calib.h5 --cam upstream='ptv/images/upstream/*.png' --cam middle='ptv/images/middle/*.png' --cam downstream='ptv/images/downstream/*.png' --fps 2000 --height-offset %.6g --out ptv/tracks.h5
chutelab ptv fields ptv/tracks.h5 --out ptv/fields.h5 --chute-length %.6g --columns %dx5 --cells %dx8x200 --inclination 30 --rotation 16
chutelab synth piv cases/piv_camera.toml --from dem/piv_frames.h5 --out piv/images
chutelab piv --sequence piv/images --dt 1.2e-3 --scale %.8g --origin %.6f,%.6f --downstream %s --dry-mask pair --inclination 30 --rotation 16 --out piv/piv.h5
chutelab validate --dem dem/measurements.h5 --piv piv/piv.h5 --ptv ptv/fields.h5 --out report
)",
                t_end, c.spinup_s, t_end, t_end, apparent_height_offset(0.5 * d), c.chute_length_m,
                static_cast<int>(std::lround(c.chute_length_m / 0.01)),
                static_cast<int>(std::lround(c.chute_length_m / 0.01)), units.m_per_px,
                units.origin_x_px, units.origin_y_px,
                units.downstream == piv::Downstream::right ? "right" : "left");
  write_text("commands.sh", cmd);
  fs::permissions("commands.sh", fs::perms::owner_exec, fs::perm_options::add);
  here.restore();

  folder.publish();
  summary.report = (fs::path(o.out_dir) / "report" / "index.html").string();
  summary.stages = stages.times;
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace chutelab::demo
