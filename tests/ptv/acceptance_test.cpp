// Issue #12's acceptance on synthetic sequences: the rig's three cameras calibrated by
// `calib` from `synth calib` views, then (1) 400 tracers on known tracks over 100 frames,
// scored against the truth, and (2) a DEM-based sequence of a flowing bed, whose bed height and
// surface velocity from `ptv fields` are compared with the DEM's own.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "chutelab/calib/run.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/data_synthetic/run.hpp"
#include "chutelab/dem/run.hpp"
#include "chutelab/ptv/run.hpp"
#include "chutelab/ptv/score.hpp"

namespace chutelab::ptv {
namespace {

// The apparent centre of a tracer lit from above, for the renderer's shading: ambient a plus
// Lambert d·(n·l), l vertical, weighed over the bead's disc seen from (nearly) above. The
// image centroid is the image of c + b·ŷ with b = r·(d/4) / (a + 2d/3) (docs/ptv.md): the
// weights' first moment over the hemisphere, ∫ n (a + d n·l)(n·v) dΩ, over their sum.
double apparent_offset(double radius) {
  const double a = 0.15, d = 0.7;  // RenderOptions' ambient and diffuse
  return radius * (d / 4.0) / (a + 2.0 * d / 3.0);
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
}

std::string replace_line(std::string text, const std::string& key, const std::string& line) {
  const auto at = text.find("\n" + key);
  EXPECT_NE(at, std::string::npos) << key;
  const auto end = text.find('\n', at + 1);
  return text.replace(at + 1, end - at - 1, line);
}

struct Dir {
  std::filesystem::path path = std::filesystem::temp_directory_path() /
                               ("chutelab_ptv_acceptance_" + std::to_string(::getpid()));
  Dir() { std::filesystem::create_directories(path); }
  ~Dir() { std::filesystem::remove_all(path); }
};

class RigPtv : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new Dir;
    const std::string rig = std::string(CHUTELAB_EXAMPLES_DIR) + "/synth_ptv_rig.toml";
    synth::SynthRunOptions so;
    so.case_path = rig;
    so.out_dir = (dir_->path / "views").string();
    synth::run_synth_calib(so);
    calib::CalibRunOptions co;
    co.manifest = (dir_->path / "views" / "manifest.toml").string();
    co.out = (dir_->path / "calib.h5").string();
    co.figures = false;
    calib::run_calib(co);
  }
  static void TearDownTestSuite() { delete dir_; }

  static PtvRunOptions ptv_options(const std::filesystem::path& seq, const std::string& out) {
    PtvRunOptions o;
    o.calibration = (dir_->path / "calib.h5").string();
    for (const char* cam : {"upstream", "middle", "downstream"})
      o.cameras.push_back({cam, (seq / cam / "*.png").string()});
    o.out_h5 = (dir_->path / out).string();
    o.ptv.fps = 2000.0;
    o.ptv.apparent_height_offset_m = apparent_offset(0.0015);
    return o;
  }
  static Dir* dir_;
};
Dir* RigPtv::dir_ = nullptr;

// 400 tracers per frame (the rig's density, §4.2: 1 kg in 30 kg of a bed twice as rich in
// tracers as the shipped case), 100 frames.
TEST_F(RigPtv, FourHundredTracersOverAHundredFrames) {
  std::string text = read_text(std::string(CHUTELAB_EXAMPLES_DIR) + "/synth_ptv_rig.toml");
  text = replace_line(text, "tracer_fraction", "tracer_fraction = 0.0667");
  text = replace_line(text, "frames", "frames = 100");
  write_text(dir_->path / "rig400.toml", text);
  synth::SynthRunOptions so;
  so.case_path = (dir_->path / "rig400.toml").string();
  so.out_dir = (dir_->path / "seq400").string();
  synth::run_synth_ptv(so);
  run_ptv(ptv_options(dir_->path / "seq400", "tracks400.h5"));
  const TrackSet tracks = read_tracks(dir_->path / "tracks400.h5");
  const PtvScore s = score_tracks(dir_->path / "seq400" / "truth.h5", tracks);
  std::printf("%s", score_text(s).c_str());
  EXPECT_GE(s.true_particles / s.frames, 380u);  // the density the issue asks for
  // Nearly all found, none invented (issue #12: ≥ 98 %, ghosts ≤ 2 %). "Found" is within a third
  // of a diameter here: see the position bounds below for the accuracy.
  ScoreOptions coarse;
  coarse.tolerance_m = 1.0e-3;
  const PtvScore c = score_tracks(dir_->path / "seq400" / "truth.h5", tracks, coarse);
  EXPECT_GE(c.found_fraction(), 0.98);
  EXPECT_LE(s.ghost_fraction(), 0.02);
  // Tracks of ≥ 10 frames: ≥ 95 % recovered, no identity swaps.
  EXPECT_GE(s.track_fraction(), 0.95);
  EXPECT_EQ(s.swapped_tracks, 0u);
  // Accuracy. Across the chute (x) and along it (z) an image centre error of σ px is σ mm here
  // (1 px ≈ 1 mm); in height the cameras 0.3 m apart at 1.65 m see a millimetre of height as
  // 0.18 px of parallax, so σ_y ≈ σ / (0.18 √2) ≈ 4σ. With the centroid's 0.035 px on lit,
  // blurred 3 px beads (detect_test gives 0.035 px on clean Gaussians) a triangulation is
  // 0.14 mm off in height. Those errors hardly correlate from frame to frame, so the local
  // quadratic over 11 positions of a track (0.49σ for white noise, smooth_test) takes the
  // particles in tracks to about 0.11 mm; what is left comes from tracers partly hidden by a
  // neighbour, whose image centre is off for as long as they stay hidden (docs/ptv.md).
  EXPECT_LE(s.rms_error_xyz_m[0], 0.05e-3);
  EXPECT_LE(s.rms_error_xyz_m[2], 0.05e-3);
  EXPECT_LE(s.rms_error_xyz_m[1], 0.13e-3);
  // The derived apparent-centre offset leaves no bias beyond a tenth of the height scatter.
  EXPECT_LE(std::abs(s.mean_error_xyz_m[1]), 0.04e-3);
  EXPECT_GE(s.found_fraction(), 0.90);
  // The smoothing is what brings them within 0.3 mm: as triangulated, 10 points fewer.
  TrackSet raw = tracks;
  raw.particle_position = raw.particle_triangulated;
  const PtvScore r = score_tracks(dir_->path / "seq400" / "truth.h5", raw);
  EXPECT_GE(s.found_fraction(), r.found_fraction() + 0.05);
}

// The flowing bed of examples/dem_ptv_bed.toml (3 mm glass, about 7.4 mm deep, 1.07 m/s at the
// surface, periodic over z ∈ [0.45, 0.55)) at 2000 fps, one tracer in ten: the bed height from
// track density within 1.5 mm (d/2, §4.7) of the DEM's 2·COM − d/2 (§4.5), and the surface
// velocity along the centreline within 2 % of the DEM's topmost particles (§3.3).
TEST_F(RigPtv, DemBedHeightAndSurfaceVelocity) {
  const std::string bed = std::string(CHUTELAB_EXAMPLES_DIR) + "/dem_ptv_bed.toml";
  write_text(dir_->path / "spinup.toml",
             replace_line(read_text(bed), "snapshot_interval", "snapshot_interval = 0.05"));
  dem::DemRunOptions spin;
  spin.case_path = (dir_->path / "spinup.toml").string();
  spin.out = (dir_->path / "spin.h5").string();
  spin.checkpoint = (dir_->path / "spin.ckpt.h5").string();
  dem::run_dem(spin);
  dem::DemRunOptions record;
  record.case_path = bed;
  record.restart = spin.checkpoint;
  record.duration_s = 0.15;
  record.out = (dir_->path / "run.h5").string();
  record.checkpoint = (dir_->path / "run.ckpt.h5").string();
  dem::run_dem(record);
  write_text(dir_->path / "rig_dem.toml",
             replace_line(read_text(std::string(CHUTELAB_EXAMPLES_DIR) + "/synth_ptv_rig.toml"),
                          "tracer_fraction", "tracer_fraction = 0.1"));
  synth::SynthRunOptions so;
  so.case_path = (dir_->path / "rig_dem.toml").string();
  so.from_run = record.out;
  so.out_dir = (dir_->path / "seqdem").string();
  synth::run_synth_ptv(so);
  run_ptv(ptv_options(dir_->path / "seqdem", "tracksdem.h5"));
  // Most of this bed's tracers are partly hidden. Reconstructions of those a camera sees little
  // of lie on their visible surface, more than d/2 from the centre, and counted 11.3 % ghosts
  // before they were dropped by their images' flux (visibility.hpp). Now 3.8 % in the Release
  // build and 6.5 % in the sanitizer build, whose DEM follows another realization of the flow.
  const PtvScore score =
      score_tracks(dir_->path / "seqdem" / "truth.h5", read_tracks(dir_->path / "tracksdem.h5"));
  std::printf("%s", score_text(score).c_str());
  EXPECT_LE(score.ghost_fraction(), 0.08);
  FieldsRunOptions fo;
  fo.tracks = (dir_->path / "tracksdem.h5").string();
  fo.out_h5 = (dir_->path / "fields.h5").string();
  const SurfaceFields f = run_ptv_fields(fo);

  // The DEM truth over the same snapshots: per bed-height column along z, 2·COM − d/2 of all
  // particles; on the centreline strip, the mean vz of the six highest particles per 5 mm.
  const double d = 0.003, z0 = 0.45, z1 = 0.55;
  const int nz = fo.fields.cells[0], nx = fo.fields.cells[1];
  const double dz = fo.fields.chute_length_m / nz;
  std::vector<double> y_sum(static_cast<std::size_t>(nz), 0.0),
      y_n(static_cast<std::size_t>(nz), 0.0);
  const double strip = 0.5 * fo.fields.chute_width_m / fo.fields.columns[1];
  double v_sum = 0.0, v_n = 0.0;
  const H5Reader run(record.out);
  for (const std::string& g : run.members("snapshots")) {
    const auto pos = run.read<double>("snapshots/" + g + "/position", {kAnyExtent, 3});
    const auto vel = run.read<double>("snapshots/" + g + "/velocity", {kAnyExtent, 3});
    std::vector<std::vector<std::pair<double, double>>> top(20);  // 5 mm bins: (y, vz)
    for (std::size_t i = 0; i < pos.size() / 3; ++i) {
      const double x = pos[3 * i], y = pos[3 * i + 1], z = pos[3 * i + 2];
      const int iz = static_cast<int>(z / dz);
      y_sum[iz] += y;
      y_n[iz] += 1.0;
      if (std::abs(x) < strip)
        top[static_cast<std::size_t>((z - z0) / 0.005)].push_back({y, vel[3 * i + 2]});
    }
    for (auto& bin : top) {
      std::sort(bin.begin(), bin.end(), [](auto& a, auto& b) { return a.first > b.first; });
      for (std::size_t k = 0; k < std::min<std::size_t>(6, bin.size()); ++k) {
        v_sum += bin[k].second;
        v_n += 1.0;
      }
    }
  }
  // Columns wholly inside the segment, and away from its ends by the filter's half width.
  int compared = 0;
  double worst = 0.0, bias = 0.0;
  for (int iz = 0; iz < nz; ++iz) {
    const double zc = (iz + 0.5) * dz;
    if (zc < z0 + 0.01 || zc > z1 - 0.01 || y_n[iz] == 0.0) continue;
    const double truth = 2.0 * y_sum[iz] / y_n[iz] - 0.5 * d;
    double sum = 0.0, n = 0.0;
    for (int ix = 0; ix < nx; ++ix) {
      const std::size_t c = static_cast<std::size_t>(iz) * nx + ix;
      if (f.masked[c]) continue;
      sum += f.bed_height[c];
      n += 1.0;
    }
    ASSERT_GT(n, 0.0) << "no tracks at z = " << zc;
    EXPECT_NEAR(sum / n, truth, 0.5 * d) << "z = " << zc;
    worst = std::max(worst, std::abs(sum / n - truth));
    bias += sum / n - truth;
    ++compared;
  }
  EXPECT_GE(compared, 15);
  std::printf("bed height: %d columns, PTV − DEM mean %.2f mm, worst %.2f mm\n", compared,
              1e3 * bias / compared, 1e3 * worst);
  const double truth_v = v_sum / v_n;
  const int cx = fo.fields.columns[1] / 2;
  double ptv_v = 0.0, points = 0.0;
  for (std::size_t iz = 0; iz < f.velocity_z_m.size(); ++iz) {
    const std::size_t c = iz * static_cast<std::size_t>(fo.fields.columns[1]) + cx;
    if (f.velocity_tracks[c] < fo.fields.min_tracks) continue;
    ptv_v += f.velocity[3 * c + 2] * f.velocity_points[c];
    points += f.velocity_points[c];
  }
  ASSERT_GT(points, 0.0);
  ptv_v /= points;
  std::printf("surface vz: PTV %.4f m/s, DEM %.4f m/s\n", ptv_v, truth_v);
  EXPECT_NEAR(ptv_v, truth_v, 0.02 * truth_v);
}

}  // namespace
}  // namespace chutelab::ptv
