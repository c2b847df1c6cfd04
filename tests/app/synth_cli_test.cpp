// End-to-end self-test of the measurement chain: `chutelab synth piv` renders a flow whose
// truth is known, `chutelab piv` measures it, and the two must agree.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "../core/test_dir.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/image_io.hpp"
#include "run_program.hpp"

namespace chutelab {
namespace {

using chutelab::testing::run_chutelab;
using chutelab::testing::TempDir;

// 3 mm glass beads on a smooth base: the species and contact sections of the DEM cases below.
constexpr const char* kGlassOnABase = R"([[species]]
name = "glass"
diameter = 0.003
density = 2550
[[wall]]
name = "base"
type = "plane"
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
mu = 0.1
)";

// The sections of a shipped example named `keep` (e.g. "[camera]"), as text: the tests use the
// rig's camera presets, which live in the examples, not in code.
std::string example_sections(const std::string& file, const std::string& keep) {
  std::ifstream in(std::string(CHUTELAB_SOURCE_DIR) + "/examples/" + file);
  std::stringstream text;
  std::string line;
  bool skip = true;
  while (std::getline(in, line)) {
    if (line.rfind("[", 0) == 0) skip = line != keep;
    if (!skip) text << line << "\n";
  }
  return text.str();
}

std::string piv_camera() {
  return example_sections("synth_piv_chute.toml", "[camera]");
}

TEST(SynthCli, PivOfASyntheticShearFlowMatchesItsTruth) {
  TempDir dir;
  std::ofstream(dir / "case.toml") << piv_camera() << R"([flow]
type = "shear"
speed = 2.0
shear = 10.0

[sequence]
pairs = 2
seed = 3
)";
  std::string err;
  ASSERT_EQ(
      run_chutelab("synth piv " + (dir / "case.toml").string() + " --out " + (dir / "out").string(),
                   &err),
      0)
      << err;
  const ImageSequence frames = ImageSequence::open((dir / "out").string());
  EXPECT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames.width(), 1080);  // the rig's PIV camera
  EXPECT_EQ(frames.height(), 170);
  ASSERT_EQ(run_chutelab("piv --sequence '" + (dir / "out" / "frame_*.png").string() +
                             "' --pairing ab --window 32,16 --out " + (dir / "piv.h5").string(),
                         &err),
            0)
      << err;
  const H5Reader truth(dir / "out" / "truth.h5"), measured(dir / "piv.h5");
  const auto tu = truth.read<double>("piv/u"), tv = truth.read<double>("piv/v");
  const auto count = truth.read<std::int32_t>("piv/count");
  const auto mu = measured.read<float>("pairs/u"), mv = measured.read<float>("pairs/v");
  const auto flag = measured.read<std::uint8_t>("pairs/flag");
  ASSERT_EQ(tu.size(), mu.size());  // the truth is on the PIV grid
  double sq = 0.0, mean_u = 0.0;
  int n = 0, with_truth = 0;
  for (std::size_t k = 0; k < tu.size(); ++k) {
    if (count[k] < 3) continue;  // the image is wider than the chute: rows of bare base
    ++with_truth;
    if (flag[k] != 0) continue;
    sq += (mu[k] - tu[k]) * (mu[k] - tu[k]) + (mv[k] - tv[k]) * (mv[k] - tv[k]);
    mean_u += tu[k];
    ++n;
  }
  ASSERT_GT(with_truth, static_cast<int>(0.5 * tu.size()));
  EXPECT_GT(n, static_cast<int>(0.9 * with_truth));
  const double rms = std::sqrt(sq / (2.0 * n));
  std::printf("synthetic shear: mean u %.3f px, PIV vs truth rms %.4f px over %d vectors\n",
              mean_u / n, rms, n);
  // 4.3 px beads covering 60 % of the base, 8-bit with noise: 0.1 px is the error PIV can
  // promise on real-looking images (the thesis quotes O(0.1) px for 16 px windows, §2.2).
  EXPECT_LT(rms, 0.1);
  EXPECT_NEAR(mean_u / n, 2.0 * 1.2e-3 / (0.75 / 1080.0), 0.3);  // 3.46 px at the centreline
}

TEST(SynthCli, ADemRunRenderedAndMeasuredAgreesWithItsTruth) {
  // A sheet of beads sliding down a 30° incline in a periodic section under the camera, written
  // at the rig's double-frame timing, rendered, and measured by PIV.
  TempDir dir;
  std::ofstream(dir / "dem.toml") << R"([dem]
dt = 2.5e-6
duration = 0.0032
[frame]
inclination_deg = 30
[output]
snapshot_interval = 0.002
double_frame_dt = 0.0012
)" << kGlassOnABase << R"([periodic]
x = [-0.04, 0.04]
z = [0.35, 0.55]
[particles]
csv = "beads.csv"
)";
  // A random bed (a lattice would make a periodic image, which PIV cannot resolve): beads
  // dropped at random, rejecting overlaps, all sliding at 2 m/s.
  {
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> ux(-0.0385, 0.0385), uz(0.35, 0.55);
    std::vector<std::array<double, 2>> beads;
    for (int attempt = 0; attempt < 40000 && beads.size() < 2200; ++attempt) {
      const std::array<double, 2> p{ux(rng), uz(rng)};
      bool free = true;
      for (const auto& q : beads) {
        // Minimum image along the periodic z: beads at the two ends must not overlap either.
        const double dx = q[0] - p[0], dz = std::remainder(q[1] - p[1], 0.2);
        free = free && dx * dx + dz * dz >= 0.0031 * 0.0031;
      }
      if (free) beads.push_back(p);
    }
    std::ofstream csv(dir / "beads.csv");
    csv << "id,species,x,y,z,vx,vy,vz,wx,wy,wz\n";
    for (std::size_t k = 0; k < beads.size(); ++k) {
      csv << k << ",glass," << beads[k][0] << ",0.0015," << beads[k][1] << ",0.1,0,2.0,0,0,0\n";
    }
  }
  std::ofstream(dir / "synth.toml") << piv_camera() << "[sequence]\nseed = 5\n";
  std::string err;
  ASSERT_EQ(run_chutelab(
                "dem " + (dir / "dem.toml").string() + " --out " + (dir / "run.h5").string(), &err),
            0)
      << err;
  ASSERT_EQ(run_chutelab("synth piv " + (dir / "synth.toml").string() + " --from " +
                             (dir / "run.h5").string() + " --out " + (dir / "img").string(),
                         &err),
            0)
      << err;
  ASSERT_EQ(run_chutelab("piv --sequence '" + (dir / "img" / "frame_*.png").string() +
                             "' --pairing ab --out " + (dir / "piv.h5").string(),
                         &err),
            0)
      << err;
  const H5Reader truth(dir / "img" / "truth.h5"), measured(dir / "piv.h5");
  const auto tu = truth.read<double>("piv/u"), tv = truth.read<double>("piv/v");
  const auto count = truth.read<std::int32_t>("piv/count");
  const auto mu = measured.read<float>("pairs/u"), mv = measured.read<float>("pairs/v");
  const auto flag = measured.read<std::uint8_t>("pairs/flag");
  ASSERT_EQ(tu.size(), mu.size());
  // The periodic section is 0.2 m of the 0.75 m view; at its two ends beads wrap between the
  // frames of a pair (vanishing at one end, appearing at the other), which neither PIV nor a
  // truth of beads seen in both frames can follow. Compare 40 px (2.5 windows) inside them.
  const auto gx = truth.read<double>("piv/grid_x");
  const std::size_t nx = gx.size();
  double lo = 1e9, hi = -1e9;
  for (std::size_t k = 0; k < tu.size(); ++k) {
    if (count[k] >= 3) {
      lo = std::min(lo, gx[k % nx]);
      hi = std::max(hi, gx[k % nx]);
    }
  }
  double sq = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < tu.size(); ++k) {
    if (count[k] < 3 || flag[k] != 0 || gx[k % nx] < lo + 40 || gx[k % nx] > hi - 40) continue;
    sq += (mu[k] - tu[k]) * (mu[k] - tu[k]) + (mv[k] - tv[k]) * (mv[k] - tv[k]);
    ++n;
  }
  ASSERT_GT(n, 200);
  const double rms = std::sqrt(sq / (2.0 * n));
  std::printf("DEM sheet: PIV vs truth rms %.4f px over %d vectors\n", rms, n);
  EXPECT_LT(rms, 0.1);  // as for the analytic flows: O(0.1) px on realistic images (§2.2)
}

// A small PTV case: the shipped rig's cameras, 12 frames of a short bed section.
std::string small_ptv_case() {
  std::stringstream text;
  text << example_sections("synth_ptv_rig.toml", "[[camera]]");
  text << R"(
[bed]
volume_fraction = 0.2
[sequence]
frames = 6
seed = 4
[render]
side_gradient = 3.0
[plate]
heights = [0.009, 0.034]
max_offset = 0.5e-3
)";
  return text.str();
}

TEST(SynthCli, PtvImagesShowTheTruthsTracersWhereItProjectsThem) {
  TempDir dir;
  std::ofstream(dir / "case.toml") << small_ptv_case();
  std::string err;
  for (const char* threads : {"1", "2"}) {
    ASSERT_EQ(run_chutelab(std::string("--threads ") + threads + " synth ptv " +
                               (dir / "case.toml").string() + " --out " +
                               (dir / (std::string("out") + threads)).string(),
                           &err),
              0)
        << err;
  }
  const std::array<std::string, 3> names = {"upstream", "middle", "downstream"};
  const H5Reader truth(dir / "out1" / "truth.h5");
  EXPECT_EQ(truth.attribute_string("cameras", "names"), "upstream,middle,downstream");
  EXPECT_EQ(truth.read<double>("frames/time").size(), 6u);
  std::size_t tracers_seen = 0, on_blue = 0, beads_seen = 0, beads_on_blue = 0;
  for (std::size_t cam = 0; cam < 3; ++cam) {
    const ImageSequence seq = ImageSequence::open((dir / "out1" / names[cam]).string());
    ASSERT_EQ(seq.size(), 6u);
    for (std::size_t f = 0; f < 6; ++f) {
      char g[32];
      std::snprintf(g, sizeof g, "frames/%06zu", f);
      const auto tracer = truth.read<std::uint8_t>(std::string(g) + "/tracer");
      const std::int64_t n = static_cast<std::int64_t>(tracer.size());
      const auto visible = truth.read<std::uint8_t>(std::string(g) + "/visible", {3, n});
      const auto proj = truth.read<double>(std::string(g) + "/projected", {3, n, 2});
      const Image img = seq.read(f);
      ASSERT_EQ(img.channels(), 3);  // colour: the tracers are blue
      // Same seed, same bytes, whatever the thread count.
      const Image again = read_image(
          (dir / "out2" / names[cam] / std::filesystem::path(seq.frame_name(f)).filename())
              .string());
      ASSERT_TRUE(std::equal(img.bytes().begin(), img.bytes().end(), again.bytes().begin()));
      for (std::int64_t b = 0; b < n; ++b) {
        if (!visible[cam * n + b]) continue;
        const int x = static_cast<int>(std::lround(proj[(cam * n + b) * 2])),
                  y = static_cast<int>(std::lround(proj[(cam * n + b) * 2 + 1]));
        ASSERT_TRUE(x >= 0 && y >= 0 && x < img.width() && y < img.height());
        const bool blue = img.at<std::uint8_t>(x, y, 2) - img.at<std::uint8_t>(x, y, 0) > 60;
        if (tracer[b]) {
          ++tracers_seen;
          on_blue += blue;
        } else {
          ++beads_seen;
          beads_on_blue += blue;
        }
      }
    }
  }
  std::printf("tracers: %zu of %zu visible centres blue; beads: %zu of %zu\n", on_blue,
              tracers_seen, beads_on_blue, beads_seen);
  ASSERT_GT(tracers_seen, 300u);
  // A visible bead can be mostly covered by a neighbour above it, so not every centre shows
  // its own colour; nearly all must.
  EXPECT_GT(on_blue, 0.9 * tracers_seen);
  EXPECT_LT(beads_on_blue, 0.01 * beads_seen);
}

TEST(SynthCli, CalibrationViewsOfThePlateAtEachHeight) {
  TempDir dir;
  std::ofstream(dir / "case.toml") << small_ptv_case();
  std::string err;
  ASSERT_EQ(run_chutelab("synth calib " + (dir / "case.toml").string() + " --out " +
                             (dir / "calib").string(),
                         &err),
            0)
      << err;
  for (const char* cam : {"upstream", "middle", "downstream"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "calib" / cam / "plate_000000.png")) << cam;
    EXPECT_TRUE(std::filesystem::exists(dir / "calib" / cam / "plate_000001.png")) << cam;
    EXPECT_FALSE(std::filesystem::exists(dir / "calib" / cam / "plate_000002.png")) << cam;
  }
  const H5Reader truth(dir / "calib" / "truth.h5");
  const auto height = truth.read<double>("plate/height", {2});
  const auto offset = truth.read<double>("plate/offset", {2, 3});
  EXPECT_EQ(height[1], 0.034);
  for (double e : offset) EXPECT_LE(std::abs(e), 0.5e-3);
  // The lowest placement lies on the base, the reference of the manifest; the other has an error.
  EXPECT_EQ(offset[0], 0.0);
  EXPECT_EQ(offset[1], 0.0);
  EXPECT_EQ(offset[2], 0.0);
  EXPECT_GT(std::abs(offset[3]) + std::abs(offset[4]), 0.0);
  EXPECT_TRUE(std::filesystem::exists(dir / "calib" / "manifest.toml"));
  const auto marker = truth.read<std::uint8_t>("plate/marker", {310});
  EXPECT_EQ(std::count(marker.begin(), marker.end(), 1), 3);
  // Each dot sits at its nominal height plus the placement's error.
  const auto pos = truth.read<double>("views/000001/position", {310, 3});
  EXPECT_NEAR(pos[1], 0.034 + offset[4], 1e-15);
  // The middle camera sees nearly every dot at the lower height: the plate spans the chute.
  const auto in_image = truth.read<std::uint8_t>("views/000000/in_image", {3, 310});
  EXPECT_GT(std::count(in_image.begin() + 310, in_image.begin() + 620, 1), 300);
}

TEST(SynthCli, PtvRendersEverySnapshotOfADemRun) {
  TempDir dir;
  std::ofstream(dir / "dem.toml") << R"([dem]
dt = 2e-6
duration = 0.002
[output]
snapshot_interval = 0.0005
)" << kGlassOnABase << R"([[particle]]
id = 0
species = "glass"
position = [0.0, 0.0015, 0.5]
velocity = [0.0, 0.0, 1.0]
[[particle]]
id = 1
species = "glass"
position = [0.01, 0.0015, 0.45]
velocity = [0.0, 0.0, 1.0]
)";
  std::ofstream(dir / "case.toml") << small_ptv_case();
  std::string err;
  ASSERT_EQ(run_chutelab(
                "dem " + (dir / "dem.toml").string() + " --out " + (dir / "run.h5").string(), &err),
            0)
      << err;
  ASSERT_EQ(run_chutelab("synth ptv " + (dir / "case.toml").string() + " --from " +
                             (dir / "run.h5").string() + " --out " + (dir / "img").string(),
                         &err),
            0)
      << err;
  const H5Reader run(dir / "run.h5"), truth(dir / "img" / "truth.h5");
  const auto times = truth.read<double>("frames/time");
  ASSERT_EQ(times.size(), 5u);  // t = 0, 0.5, 1, 1.5, 2 ms
  EXPECT_EQ(ImageSequence::open((dir / "img" / "middle").string()).size(), 5u);
  const auto pos = truth.read<double>("frames/000004/position", {2, 3});
  const auto vis = truth.read<std::uint8_t>("frames/000004/visible", {3, 2});
  const auto id = truth.read<std::int64_t>("frames/000004/id", {2});
  const std::size_t first = id[0] == 0 ? 0 : 1;  // the run stores particles in cell order
  EXPECT_NEAR(pos[3 * first + 2], 0.502, 1e-4);  // 2 ms at 1 m/s down the chute
  EXPECT_NEAR(pos[3 * (1 - first) + 2], 0.452, 1e-4);
  for (auto v : vis) EXPECT_EQ(v, 1);  // two beads alone on the base: every camera sees both
}

TEST(SynthCli, BadPtvCasesAreOneLineErrors) {
  TempDir dir;
  struct Case {
    std::string text, message;
  };
  const std::string cam =
      "[[camera]]\nname = \"a\"\nposition = [0, 1.6, 0.5]\nlook_at = [0, 0, 0.5]\n";
  const std::string lens =
      "focal_length = 0.028\npixel_pitch = 17e-6\nwidth_px = 1024\nheight_px = 128\n";
  const std::vector<Case> cases = {
      {"[bed]\ndepth = 0.006\n", "no [[camera]] sections"},
      {cam, "missing key 'camera[0].focal_length'"},
      {cam + lens + cam + lens, "key 'camera[1].name' = 'a' names two cameras"},
      {cam + lens + "[render]\nexposure = 0.001\n", "longer than a frame"},
      {cam + lens + "look_x = 1\n", "unknown key 'camera[0].look_x'"},
      {cam + lens + "[bed]\ndepth = 0.001\n", "key 'bed.depth' = 0.001 is less than one bead"},
  };
  for (const Case& c : cases) {
    std::ofstream(dir / "case.toml") << c.text;
    std::string err;
    EXPECT_EQ(
        run_chutelab(
            "synth ptv " + (dir / "case.toml").string() + " --out " + (dir / "out").string(), &err),
        1)
        << c.text;
    EXPECT_NE(err.find(c.message), std::string::npos) << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_FALSE(std::filesystem::exists(dir / "out")) << c.text;
  }
}

TEST(SynthCli, BadCaseIsAOneLineErrorAndWritesNothing) {
  TempDir dir;
  std::ofstream(dir / "case.toml") << piv_camera() << "[flow]\ntype = \"tornado\"\n";
  std::string err;
  EXPECT_EQ(
      run_chutelab("synth piv " + (dir / "case.toml").string() + " --out " + (dir / "out").string(),
                   &err),
      1);
  EXPECT_NE(err.find("key 'flow.type' = 'tornado' is not one of: uniform, shear, vortex, chute"),
            std::string::npos)
      << err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  // The camera preset is the case's: without it there is no camera.
  std::ofstream(dir / "case.toml") << "[flow]\ntype = \"shear\"\n";
  EXPECT_EQ(
      run_chutelab("synth piv " + (dir / "case.toml").string() + " --out " + (dir / "out").string(),
                   &err),
      1);
  EXPECT_NE(err.find("missing key 'camera.height'"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  EXPECT_EQ(run_chutelab("synth", &err), 1);  // which scene?
}

}  // namespace
}  // namespace chutelab

namespace chutelab {
namespace {

TEST(SynthCli, ARestartedRunPairsItsSnapshotsByTime) {
  // Double frames 1.2 ms apart every 2 ms. The run is cut at t = 2.6 ms, between A (2 ms) and
  // B (3.2 ms): the restarted file starts with a B. Its pairs must still be 1.2 ms apart, never
  // B of one pair with A of the next (0.8 ms).
  chutelab::testing::TempDir dir;
  std::ofstream(dir / "dem.toml") << R"([dem]
dt = 2.5e-6
duration = 0.0065
[output]
snapshot_interval = 0.002
double_frame_dt = 0.0012
)" << kGlassOnABase << R"([periodic]
x = [-0.04, 0.04]
z = [0.4, 0.5]
[[lattice]]
species = "glass"
box = [-0.04, 0.04, 0.0, 0.0031, 0.4, 0.5]
spacing = 0.0031
velocity = [0, 0, 1.5]
)";
  const std::string dem = "dem " + (dir / "dem.toml").string();
  std::string err;
  ASSERT_EQ(
      run_chutelab(dem + " --out " + (dir / "first.h5").string() + " --duration 0.0026", &err), 0)
      << err;
  ASSERT_EQ(run_chutelab(dem + " --out " + (dir / "rest.h5").string() + " --restart " +
                             (dir / "first.checkpoint.h5").string(),
                         &err),
            0)
      << err;
  std::ofstream(dir / "synth.toml") << piv_camera() << "[sequence]\nseed = 2\n";
  ASSERT_EQ(run_chutelab("synth piv " + (dir / "synth.toml").string() + " --from " +
                             (dir / "rest.h5").string() + " --out " + (dir / "frames").string(),
                         &err),
            0)
      << err;
  const H5Reader truth(dir / "frames" / "truth.h5");
  const auto t = truth.read<double>("frames/time");
  // Snapshots of the restarted file: 3.2 (B), 4, 5.2, 6 (A without its B) ms: one pair.
  ASSERT_EQ(t.size(), 2u);
  EXPECT_NEAR(t[0], 0.004, 1e-9);
  EXPECT_NEAR(t[1] - t[0], 0.0012, 1e-9);
}

}  // namespace
}  // namespace chutelab

namespace chutelab {
namespace {

TEST(SynthCli, AnEmptyFolderIsUsedAndAFullOneReplacedOnlyWithForce) {
  chutelab::testing::TempDir dir;
  std::ofstream(dir / "case.toml") << R"([camera]
height = 1.6
z = 0.45
focal_length = 0.028
pixel_pitch = 12.152778e-6
width_px = 128
height_px = 64
[sequence]
pairs = 1
)";
  const std::string synth = "synth piv " + (dir / "case.toml").string() + " --out ";
  const auto out = dir / "frames";
  std::filesystem::create_directories(out);  // empty: fine
  std::string err;
  ASSERT_EQ(run_chutelab(synth + out.string(), &err), 0) << err;
  ASSERT_TRUE(std::filesystem::exists(out / "frame_000001.png"));
  std::ofstream(out / "mine.txt") << "a file of the user's";
  EXPECT_EQ(run_chutelab(synth + out.string(), &err), 1);  // not empty
  EXPECT_NE(err.find("(--force)"), std::string::npos) << err;
  EXPECT_TRUE(std::filesystem::exists(out / "mine.txt"));
  ASSERT_EQ(run_chutelab(synth + out.string() + " --force", &err), 0) << err;
  EXPECT_FALSE(std::filesystem::exists(out / "mine.txt"));  // replaced, as asked
  EXPECT_TRUE(std::filesystem::exists(out / "truth.h5"));
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().rfind("frames.", 0), std::string::npos) << e.path();
  }
  // The case inside the folder it would replace: refused, the case kept.
  std::filesystem::copy_file(dir / "case.toml", out / "case.toml");
  EXPECT_EQ(run_chutelab(
                "synth piv " + (out / "case.toml").string() + " --out " + out.string() + " --force",
                &err),
            1);
  EXPECT_NE(err.find("holds an input"), std::string::npos) << err;
  EXPECT_TRUE(std::filesystem::exists(out / "case.toml"));
}

}  // namespace
}  // namespace chutelab
