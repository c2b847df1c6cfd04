// End-to-end self-test of the measurement chain: `chutelab synth piv` renders a flow whose
// truth is known, `chutelab piv` measures it, and the two must agree.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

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
