// End-to-end self-test of the measurement chain: `chutelab synth piv` renders a flow whose
// truth is known, `chutelab piv` measures it, and the two must agree.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <random>
#include <vector>

#include "../core/test_dir.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/core/image_io.hpp"
#include "run_program.hpp"

namespace chutelab {
namespace {

using chutelab::testing::run_chutelab;
using chutelab::testing::TempDir;

TEST(SynthCli, PivOfASyntheticShearFlowMatchesItsTruth) {
  TempDir dir;
  std::ofstream(dir / "case.toml") << R"([flow]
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
[[species]]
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
[periodic]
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
        const double dx = q[0] - p[0], dz = q[1] - p[1];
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
  std::ofstream(dir / "synth.toml") << "[sequence]\nseed = 5\n";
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

TEST(SynthCli, BadCaseIsAOneLineErrorAndWritesNothing) {
  TempDir dir;
  std::ofstream(dir / "case.toml") << "[flow]\ntype = \"tornado\"\n";
  std::string err;
  EXPECT_EQ(
      run_chutelab("synth piv " + (dir / "case.toml").string() + " --out " + (dir / "out").string(),
                   &err),
      1);
  EXPECT_NE(err.find("key 'flow.type' = 'tornado' is not one of: uniform, shear, vortex, chute"),
            std::string::npos)
      << err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));
  EXPECT_EQ(run_chutelab("synth", &err), 1);  // which scene?
}

}  // namespace
}  // namespace chutelab
