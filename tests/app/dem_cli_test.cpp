// End-to-end tests of `chutelab dem`: case files, run files, restart, errors.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "../core/test_dir.hpp"
#include "chutelab/core/hdf5.hpp"
#include "chutelab/dem/run_file.hpp"
#include "run_program.hpp"

namespace chutelab {
namespace {

using chutelab::testing::TempDir;

int run(const std::string& args, std::string* err = nullptr) {
  return chutelab::testing::run_chutelab(args, err);
}

// A small settling bed on a rotating, periodic chute section.
const char* kCase = R"([dem]
dt = 2.5e-6
duration = 0.005

[frame]
inclination_deg = 30
omega_rpm = 16

[output]
snapshot_interval = 0.001
checkpoint_interval = 0.0025

[[species]]
name = "glass"
diameter = 0.003
density = 2550

[[wall]]
name = "base"
type = "plane"
point = [0, 0, 0]
normal = [0, 1, 0]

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

[periodic]
x = [-0.012, 0.012]
z = [0, 0.04]

[[lattice]]
species = "glass"
box = [-0.012, 0.012, 0.0001, 0.01, 0, 0.04]
spacing = 0.0031
)";

void write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(DemCli, RunWritesSnapshotsSidecarAndTrajectory) {
  TempDir dir;
  write(dir / "case.toml", kCase);
  std::string err;
  ASSERT_EQ(run("dem " + (dir / "case.toml").string() + " --out " + (dir / "run.h5").string() +
                    " --trajectory-csv " + (dir / "t.csv").string() + " --ids 0,7",
                &err),
            0)
      << err;
  const dem::RunReader reader(dir / "run.h5");
  EXPECT_EQ(reader.snapshot_count(), 6u);  // t = 0, 1, …, 5 ms
  EXPECT_EQ(reader.species().front().name, "glass");
  const dem::Snapshot last = reader.read(5);
  EXPECT_NEAR(last.time, 0.005, 1e-15);
  EXPECT_EQ(last.position.size(), 3 * last.id.size());
  std::ifstream xmf(dir / "run.xmf");
  std::stringstream ss;
  ss << xmf.rdbuf();
  EXPECT_NE(ss.str().find("run.h5:/snapshots/000005/position"), std::string::npos);
  std::ifstream csv(dir / "t.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "t,id,x,y,z,vx,vy,vz,wx,wy,wz");
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 12);  // two particles at six snapshots
  EXPECT_TRUE(std::filesystem::exists(dir / "run.checkpoint.h5"));
}

TEST(DemCli, DoubleFrameSnapshotsFollowThePivCameraTiming) {
  TempDir dir;
  // Pairs every 2 ms with 0.3 ms between their frames, over 5 ms: 0, 0.3, 2, 2.3, 4, 4.3 ms.
  write(dir / "case.toml", replace(kCase, "snapshot_interval = 0.001",
                                   "snapshot_interval = 0.002\ndouble_frame_dt = 0.0003"));
  std::string err;
  ASSERT_EQ(
      run("dem " + (dir / "case.toml").string() + " --out " + (dir / "run.h5").string(), &err), 0)
      << err;
  const dem::RunReader reader(dir / "run.h5");
  ASSERT_EQ(reader.snapshot_count(), 6u);
  const double expected[6] = {0.0, 0.0003, 0.002, 0.0023, 0.004, 0.0043};
  for (std::size_t k = 0; k < 6; ++k) EXPECT_NEAR(reader.read(k).time, expected[k], 1e-12) << k;
}

TEST(DemCli, RestartFromTheMidRunCheckpointIsBitwiseIdentical) {
  TempDir dir;
  // The base's normal not of unit length: the checkpoint's physics is compared as the engine
  // holds it (normalised), so the restart must still be accepted.
  write(dir / "case.toml", replace(kCase, "normal = [0, 1, 0]", "normal = [0, 2, 0]"));
  const std::string c = (dir / "case.toml").string();
  // Unbroken: 2000 steps with a checkpoint at 1000 (checkpoint_interval 2.5 ms).
  ASSERT_EQ(run("dem " + c + " --out " + (dir / "full.h5").string()), 0);
  // Broken: 1000 steps, then a restart from its checkpoint for the other 1000.
  ASSERT_EQ(run("dem " + c + " --duration 0.0025 --out " + (dir / "first.h5").string() +
                " --checkpoint " + (dir / "mid.h5").string()),
            0);
  std::string err;
  ASSERT_EQ(run("dem " + c + " --restart " + (dir / "mid.h5").string() + " --out " +
                    (dir / "second.h5").string() + " --checkpoint " + (dir / "end.h5").string(),
                &err),
            0)
      << err;
  const dem::RunReader full(dir / "full.h5"), second(dir / "second.h5");
  const dem::Snapshot a = full.read(full.snapshot_count() - 1);
  const dem::Snapshot b = second.read(second.snapshot_count() - 1);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.position, b.position);  // bit for bit
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.angular_velocity, b.angular_velocity);
  EXPECT_EQ(second.snapshot_count(), 3u);  // the snapshots at 3, 4 and 5 ms
  EXPECT_NE(b.velocity, full.read(3).velocity);
}

// A short rough chute, fed and drained, rotating: the thesis' runs in miniature.
const char* kChuteCase = R"([dem]
dt = 2.5e-6
duration = 0.03

[frame]
inclination_deg = 30
omega_rpm = 16
z_axis = 0.02

[output]
snapshot_interval = 0.005
checkpoint_interval = 0.015

[chute]
length = 0.06
width = 0.024
side_height = 0.02
rough_species = "base"

[inflow]
mass_rate = 0.2
sluice_height = 0.015

[outflow]
interval = 2.5e-4

[[species]]
name = "glass"
diameter = 0.003
density = 2550

[[species]]
name = "base"
diameter = 0.003
density = 2550
fixed = true

[[contact]]
species_a = "glass"
species_b = "glass"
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
)";

TEST(DemCli, ChuteRunFeedsDrainsAndRestartsBitForBit) {
  TempDir dir;
  write(dir / "chute.toml", kChuteCase);
  const std::string c = (dir / "chute.toml").string();
  std::string err;
  ASSERT_EQ(run("dem " + c + " --out " + (dir / "full.h5").string(), &err), 0) << err;
  {
    const H5Reader in(dir / "full.h5");
    const auto fed = in.read<double>("chute/inflow/mass", {kAnyExtent});
    const auto t = in.read<double>("chute/inflow/time", {kAnyExtent});
    ASSERT_GT(fed.size(), 5u);
    // The rate between the first slab and the last, against the case's 0.2 kg/s.
    EXPECT_NEAR((fed.back() - fed.front()) / (t.back() - t.front()), 0.2, 0.004);
    EXPECT_TRUE(in.exists("chute/exits/landing_radius"));
    // The rough base: 8 beads across (0.024 / 0.003), 20 along, fixed where they were put.
    const dem::RunReader run_file(dir / "full.h5");
    const dem::Snapshot last = run_file.read(run_file.snapshot_count() - 1);
    std::size_t beads = 0;
    for (auto s : last.species) beads += s == 1 ? 1 : 0;
    EXPECT_EQ(beads, 8u * 20u);
  }
  // The same run broken at its mid-run checkpoint: the feed continues where it was.
  ASSERT_EQ(run("dem " + c + " --duration 0.015 --out " + (dir / "first.h5").string() +
                " --checkpoint " + (dir / "mid.h5").string()),
            0);
  ASSERT_EQ(run("dem " + c + " --restart " + (dir / "mid.h5").string() + " --out " +
                    (dir / "second.h5").string() + " --checkpoint " + (dir / "end.h5").string(),
                &err),
            0)
      << err;
  const dem::RunReader full(dir / "full.h5"), second(dir / "second.h5");
  const dem::Snapshot a = full.read(full.snapshot_count() - 1);
  const dem::Snapshot b = second.read(second.snapshot_count() - 1);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.position, b.position);  // bit for bit
  EXPECT_EQ(a.velocity, b.velocity);
}

TEST(DemCli, MeasureRecomputesAChuteRunsMeasurements) {
  TempDir dir;
  write(dir / "chute.toml", kChuteCase);
  const std::string runfile = (dir / "run.h5").string();
  ASSERT_EQ(run("dem " + (dir / "chute.toml").string() + " --out " + runfile), 0);
  {
    const H5Reader in(runfile);  // the run measured itself
    EXPECT_TRUE(in.exists("measurements/bed_height"));
  }
  std::string err;
  ASSERT_EQ(run("dem measure " + runfile + " --out " + (dir / "meas.h5").string() +
                    " --window 0.01,0.03 --column-dx 0.004",
                &err),
            0)
      << err;
  const H5Reader meas(dir / "meas.h5");
  // 0.06 m in 5 mm along; 0.024 m in 4 mm across, symmetric about the centreline.
  EXPECT_EQ(meas.shape("measurements/bed_height"), (std::vector<std::size_t>{12, 6}));
  EXPECT_NEAR(meas.attribute_double("measurements", "t0_s"), 0.01, 1e-15);
  EXPECT_EQ(meas.attribute_int("measurements", "snapshots"), 5);  // 10, 15, …, 30 ms
  EXPECT_EQ(
      run("dem measure " + runfile + " --out " + (dir / "m2.h5").string() + " --window 1,2", &err),
      1);
  EXPECT_NE(err.find("holds no snapshot"), std::string::npos) << err;
  EXPECT_NE(err.find("(--window)"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(dir / "m2.h5"));
  // A window past the run is clipped to its snapshots, and says it was given.
  ASSERT_EQ(
      run("dem measure " + runfile + " --out " + (dir / "m3.h5").string() + " --window 0.02,5"), 0);
  const H5Reader clipped(dir / "m3.h5");
  EXPECT_NEAR(clipped.attribute_double("measurements", "t1_s"), 0.03, 1e-12);
  EXPECT_EQ(clipped.attribute_int("measurements", "window_given"), 1);
  // Never over its own input.
  EXPECT_EQ(run("dem measure " + runfile + " --out " + runfile, &err), 1);
  EXPECT_NE(err.find("(--out)"), std::string::npos) << err;
  const dem::RunReader still(runfile);
  EXPECT_GT(still.snapshot_count(), 1u);
}

TEST(DemCli, EveryShippedCaseStarts) {
  // cases/: the thesis' runs; each must start and run 2 steps (the issue's --duration 0.005 is
  // scripts/check_cases.sh, which CI runs: 2000 steps of each is a minute in all).
  const std::filesystem::path dir = std::filesystem::path(CHUTELAB_SOURCE_DIR) / "cases";
  TempDir out;
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".toml") continue;
    ++count;
    std::string err;
    EXPECT_EQ(run("--quiet dem " + entry.path().string() + " --duration 5e-6 --out " +
                      (out / "run.h5").string(),
                  &err),
              0)
        << entry.path() << ": " << err;
  }
  EXPECT_GE(count, 30);
}

TEST(DemCli, BadCaseFilesAreOneLineErrorsAndLeaveNoOutput) {
  TempDir dir;
  const std::string out = " --out " + (dir / "o.h5").string();
  struct Case {
    const char* name;
    std::string text;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"unknown key", replace(kCase, "mu = 0.22", "mu = 0.22\nmu_pw = 0.3"),
       "unknown key 'wall_contact[0].mu_pw' ("},
      {"negative diameter", replace(kCase, "diameter = 0.003", "diameter = -0.003"),
       "key 'species[0].diameter' = -0.003 is outside the allowed range (0, inf)"},
      {"restitution above 1",
       replace(kCase, "en = 0.96\net = 0.33\nmu = 0.1", "en = 1.2\net = 0.33\nmu = 0.1"),
       "key 'contact[0].en' = 1.2 is outside the allowed range (0, 1]"},
      {"dt above tc/20", replace(kCase, "dt = 2.5e-6", "dt = 5e-5"),
       "key 'dem.dt': 5e-05 s is above tc/20"},
      {"overlapping particles",
       replace(kCase, "spacing = 0.0031",
               "spacing = 0.0031\n\n[[particle]]\nid = 100000\nspecies = \"glass\"\nposition = "
               "[-0.01045, 0.00165, 0.00155]"),
       "overlap by"},
      {"unknown species", replace(kCase, "species = \"glass\"\nbox", "species = \"steel\"\nbox"),
       "unknown species 'steel'"},
      {"missing contact",
       replace(kCase,
               "[[contact]]\nspecies_a = \"*\"\nspecies_b = \"*\"\nkn = 1000\nen = 0.96\net = "
               "0.33\nmu = 0.1\n",
               ""),
       "no [[contact]] for species glass and glass"},
      {"unknown chute key", replace(kChuteCase, "length = 0.06", "length = 0.06\nlenght = 0.9"),
       "unknown key 'chute.lenght'"},
      {"unknown chute shape",
       replace(kChuteCase, "length = 0.06", "length = 0.06\nshape = \"round\""),
       "'round' is not one of: rectangular, semi_cylindrical"},
      {"rough beads that move",
       replace(kChuteCase, "rough_species = \"base\"", "rough_species = \"glass\""),
       "must name a species with fixed = true"},
      {"chute narrower than four beads", replace(kChuteCase, "width = 0.024", "width = 0.01"),
       "key 'chute.width': 0.01 m is too narrow"},
      {"sluice above the side walls",
       replace(kChuteCase, "sluice_height = 0.015", "sluice_height = 0.05"),
       "key 'inflow.sluice_height' = 0.05 is above the side walls"},
      {"inflow without a chute", std::string(kCase) + "\n[inflow]\nmass_rate = 1\n",
       "[inflow] feeds a [chute]"},
      {"a particle outside the side wall",
       std::string(kChuteCase) +
           "\n[[particle]]\nid = 9000000\nspecies = \"glass\"\nposition = [0.02, 0.005, 0.01]\n",
       "reaches into or through the chute's wall 'left'"},
      {"a species fed twice",
       replace(kChuteCase, "sluice_height = 0.015",
               "sluice_height = 0.015\n[[inflow.feed]]\nspecies = \"glass\"\nfraction = "
               "0.5\n[[inflow.feed]]\nspecies = \"glass\"\nfraction = 0.5"),
       "is fed twice"},
  };
  for (const auto& c : cases) {
    write(dir / "bad.toml", c.text);
    std::string err;
    EXPECT_EQ(run("dem " + (dir / "bad.toml").string() + out, &err), 1) << c.name;
    EXPECT_EQ(err.rfind("chutelab dem: error: ", 0), 0u) << c.name << ": " << err;
    EXPECT_NE(err.find(c.expected), std::string::npos) << c.name << ": " << err;
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << c.name;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.h5")) << c.name;
    EXPECT_FALSE(std::filesystem::exists(dir / "o.h5.tmp")) << c.name;
  }
  std::string err;
  EXPECT_EQ(run("dem " + (dir / "none.toml").string() + out, &err), 1);
  EXPECT_NE(err.find("no such file"), std::string::npos);
}

}  // namespace
}  // namespace chutelab
