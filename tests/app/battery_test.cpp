// The battery of bad inputs (hardening issue): every one ends with exit code 1 and exactly one
// line on stderr in the documented form "chutelab CMD: error: WHAT (WHICH INPUT)", within a
// time bound, and leaves nothing under a real name (nor a .tmp) in the output folder; inputs
// named as outputs are left unchanged. Cases are generated from small valid inputs: every key
// of a case file and every flag with values that are wrong in kind (NaN, inf, text, negative,
// absurdly large), plus files that are missing, damaged or of the wrong kind.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <vector>

#include "../core/test_dir.hpp"
#include "chutelab/core/image.hpp"
#include "chutelab/core/image_io.hpp"
#include "run_program.hpp"

namespace chutelab {
namespace {

namespace fs = std::filesystem;
using chutelab::testing::read_text;
using chutelab::testing::TempDir;

// Generous: every case here fails in its checks, before any real work (the slowest, a damaged
// run file given to synth, reads a few kB). A hang is what this bound catches.
constexpr int kTimeoutS = 60;

struct BadInput {
  std::string name;
  std::string args;      // after `chutelab --quiet`
  std::string expected;  // a part of the message
};

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// Every file under a folder, with its size, to see that a failed command added nothing.
std::map<std::string, std::uintmax_t> listing(const fs::path& dir) {
  std::map<std::string, std::uintmax_t> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    out[e.path().string()] = e.is_regular_file() ? e.file_size() : 0;
  }
  return out;
}

int run_bounded(const std::string& args, std::string* err) {
  const fs::path err_file =
      fs::temp_directory_path() / ("chutelab_battery_err_" + std::to_string(::getpid()) + ".txt");
  const std::string cmd = "timeout " + std::to_string(kTimeoutS) + " " + CHUTELAB_EXE +
                          " --quiet " + args + " 2>" + err_file.string() + " >/dev/null";
  const int status = std::system(cmd.c_str());
  *err = read_text(err_file);
  fs::remove(err_file);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// The contract for one bad input.
void expect_refused(const BadInput& c, const fs::path& watched) {
  const auto before = listing(watched);
  std::string err;
  const int code = run_bounded(c.args, &err);
  EXPECT_EQ(code, 1) << c.name << " (124: timed out; -1 or >128: crashed): " << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << c.name << ": " << err;
  // "chutelab: error: …" or "chutelab synth piv: error: …"
  const auto colon = err.find(": error: ");
  EXPECT_EQ(err.rfind("chutelab", 0), 0u) << c.name << ": " << err;
  EXPECT_NE(colon, std::string::npos) << c.name << ": " << err;
  if (colon != std::string::npos) {
    for (char ch : err.substr(0, colon)) {
      EXPECT_TRUE(std::islower(static_cast<unsigned char>(ch)) || ch == ' ')
          << c.name << ": " << err;
    }
  }
  EXPECT_NE(err.find(c.expected), std::string::npos) << c.name << ": " << err;
  EXPECT_EQ(listing(watched), before) << c.name << ": outputs left behind";
}

// ------------------------------------------------------------------------------------ inputs

const char* kDemCase = R"([dem]
dt = 2.5e-6
duration = 0.0005
skin = 0.0006

[frame]
inclination_deg = 30
omega_rpm = 10
z_axis = 0.0
gravity = 9.81

[output]
snapshot_interval = 0.0001
double_frame_dt = 0.00005
checkpoint_interval = 0.0002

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
mu_r = 0.0

[[wall_contact]]
species = "*"
wall = "*"
kn = 1000
en = 0.96
et = 0.33
mu = 0.2

[periodic]
x = [-0.02, 0.02]
z = [0.0, 0.04]

[[lattice]]
species = "glass"
box = [-0.02, 0.02, 0.0, 0.0062, 0.0, 0.04]
spacing = 0.0031
velocity = [0, 0, 0.5]
)";

const char* kParticleCsvHeader = "id,species,x,y,z,vx,vy,vz,wx,wy,wz\n";

// A small analytic PIV scene: 2 pairs of 256 × 64 px.
const char* kSynthCase = R"([camera]
height = 1.6
z = 0.45
focal_length = 0.028
pixel_pitch = 12.152778e-6
width_px = 256
height_px = 64

[beads]
diameter = 0.003
coverage = 0.5

[flow]
type = "uniform"
speed = 1.5

[sequence]
pairs = 2
dt = 1.2e-3
pair_interval = 0.01
seed = 3

[render]
supersampling = 2
)";

class Battery : public ::testing::Test {
 protected:
  void SetUp() override {
    out_ = dir_ / "out";
    fs::create_directories(out_);
    write(dir_ / "case.toml", kDemCase);
    write(dir_ / "synth.toml", kSynthCase);
  }
  // `chutelab dem` on a variant of the case, its run file in the watched folder.
  BadInput dem_case(const std::string& name, const std::string& text, const std::string& expected) {
    const fs::path p = dir_ / ("dem_" + std::to_string(counter_++) + ".toml");
    write(p, text);
    return {name, "dem " + p.string() + " --out " + (out_ / "run.h5").string(), expected};
  }
  BadInput synth_case(const std::string& name, const std::string& text,
                      const std::string& expected) {
    const fs::path p = dir_ / ("synth_" + std::to_string(counter_++) + ".toml");
    write(p, text);
    return {name, "synth piv " + p.string() + " --out " + (out_ / "frames").string(), expected};
  }
  // Two 64 × 64 frames of random dots.
  void make_pair() {
    Image a(64, 64, 1, PixelType::u8), b(64, 64, 1, PixelType::u8);
    std::uint32_t state = 7;
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 64; ++x) {
        state = state * 1664525u + 1013904223u;
        a.at<std::uint8_t>(x, y) = static_cast<std::uint8_t>(state >> 24);
        b.at<std::uint8_t>((x + 2) % 64, y) = a.at<std::uint8_t>(x, y);
      }
    }
    write_image(dir_ / "a.png", a);
    write_image(dir_ / "b.png", b);
    Image small(32, 32, 1, PixelType::u8);
    write_image(dir_ / "small.png", small);
    Image f(64, 64, 1, PixelType::f32), g(64, 64, 1, PixelType::f32);
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 64; ++x) f.at<float>(x, y) = g.at<float>(x, y) = 0.5f;
    }
    f.at<float>(10, 20) = std::nanf("");
    g.at<float>(30, 5) = INFINITY;
    write_image(dir_ / "nan.tif", f);
    write_image(dir_ / "inf.tif", g);
    fs::create_directories(dir_ / "seq");
    write_image(dir_ / "seq" / "f1.png", a);
    write_image(dir_ / "seq" / "f2.png", b);
    fs::create_directories(dir_ / "empty_seq");
    fs::create_directories(dir_ / "one_frame");
    write_image(dir_ / "one_frame" / "f1.png", a);
  }
  void TearDown() override { std::printf("[ battery  ] %zu bad inputs refused\n", count_); }
  void run_all(const std::vector<BadInput>& cases) {
    for (const auto& c : cases) expect_refused(c, out_);
    count_ += cases.size();
  }

  TempDir dir_;
  fs::path out_;
  int counter_ = 0;
  std::size_t count_ = 0;
};

// ---------------------------------------------------------------------------------- the DEM

TEST_F(Battery, DemCaseKeysWithBadValues) {
  const std::string base = kDemCase;
  // key = value as in kDemCase, then values that are wrong for it.
  const std::vector<std::pair<std::string, std::vector<std::string>>> keys = {
      {"dt = 2.5e-6", {"nan", "inf", "-1e-6", "0", "1e-3", "\"fast\""}},
      {"duration = 0.0005", {"nan", "inf", "-1", "0"}},
      {"skin = 0.0006", {"nan", "inf", "0", "-0.001"}},
      {"inclination_deg = 30", {"nan", "inf", "91", "-100", "\"steep\""}},
      {"omega_rpm = 10", {"nan", "inf", "1e9"}},
      {"z_axis = 0.0", {"nan", "inf"}},
      {"gravity = 9.81", {"nan", "inf", "-9.81"}},
      {"snapshot_interval = 0.0001", {"nan", "inf", "0", "-1"}},
      {"double_frame_dt = 0.00005", {"nan", "inf", "-1", "0.0001", "0.5"}},
      {"checkpoint_interval = 0.0002", {"nan", "inf", "-1"}},
      {"diameter = 0.003", {"nan", "inf", "0", "-0.003", "[1, 2]"}},
      {"density = 2550", {"nan", "inf", "0", "-1"}},
      {"kn = 1000\nen = 0.96\net = 0.33\nmu = 0.1", {"nan", "inf", "0", "-5"}},
      {"en = 0.96\net = 0.33\nmu = 0.1", {"nan", "inf", "0", "1.5"}},
      {"et = 0.33\nmu = 0.1", {"nan", "inf", "0", "2"}},
      {"mu = 0.1", {"nan", "inf", "-0.1"}},
      {"mu_r = 0.0", {"nan", "inf", "-1"}},
      {"mu = 0.2", {"nan", "-1"}},
      {"normal = [0, 1, 0]", {"[0, 0, 0]", "[nan, 1, 0]", "[0, inf, 0]", "[0, 1]"}},
      {"point = [0, 0, 0]", {"[nan, 0, 0]", "[0, inf, 0]"}},
      {"x = [-0.02, 0.02]", {"[0.02, -0.02]", "[nan, 0.02]", "[-inf, 0.02]", "[0, 0.001]"}},
      {"spacing = 0.0031", {"nan", "inf", "0", "0.001", "1e-9"}},
      {"velocity = [0, 0, 0.5]", {"[0, 0, inf]", "[nan, 0, 0]", "[0, 0, 1e5]"}},
      {"box = [-0.02, 0.02, 0.0, 0.0062, 0.0, 0.04]",
       {"[0.02, -0.02, 0.0, 0.0062, 0.0, 0.04]", "[-0.02, 0.02, 0.0, nan, 0.0, 0.04]",
        "[-1e3, 1e3, 0.0, 1e3, -1e3, 1e3]"}},
  };
  std::vector<BadInput> cases;
  for (const auto& [line, values] : keys) {
    const std::string key = line.substr(0, line.find(" = "));
    const std::string rest = line.substr(line.find(" = ") + 3);
    const std::string first_value = rest.substr(0, rest.find('\n'));
    const std::string tail = rest.substr(first_value.size());
    for (const auto& v : values) {
      cases.push_back(dem_case(key + " = " + v, replace(base, line, key + " = " + v + tail), ""));
    }
  }
  cases.push_back(
      dem_case("unknown key", replace(base, "mu = 0.2", "mu = 0.2\nmu_pw = 1"), "unknown key"));
  cases.push_back(
      dem_case("unknown wall type", replace(base, "type = \"plane\"", "type = \"cone\""), ""));
  cases.push_back(dem_case("no species", replace(base, "name = \"glass\"\n", ""), ""));
  cases.push_back(dem_case("TOML syntax", base + "\n[[[broken\n", ""));
  cases.push_back(dem_case("empty file", "", ""));
  cases.push_back(dem_case("not TOML", "\x89PNG\r\n\x1a\n binary", ""));
  run_all(cases);
  EXPECT_GE(count_, 90u);
}

TEST_F(Battery, DemStartingStates) {
  const std::string base = kDemCase;
  const std::string no_lattice =
      base.substr(0, base.find("[[lattice]]")) + "[particles]\ncsv = \"p.csv\"\n";
  const auto particles = [&](const std::string& name, const std::string& rows,
                             const std::string& expected) {
    write(dir_ / (name + ".csv"), std::string(kParticleCsvHeader) + rows);
    return dem_case(name, replace(no_lattice, "p.csv", name + ".csv"), expected);
  };
  const std::vector<BadInput> cases = {
      // Overlap through the periodic boundary at x = ±0.02: 1 mm apart as images.
      particles("periodic_overlap",
                "0,glass,-0.0195,0.0015,0.01,0,0,0,0,0,0\n"
                "1,glass,0.0195,0.0015,0.01,0,0,0,0,0,0\n",
                "overlap"),
      particles("below_base", "0,glass,0,-0.01,0.01,0,0,0,0,0,0\n", "inside wall 'base'"),
      particles("in_base", "0,glass,0,0.001,0.01,0,0,0,0,0,0\n", "inside wall 'base'"),
      particles("outside_box", "0,glass,0.05,0.0015,0.01,0,0,0,0,0,0\n", "periodic box"),
      particles("nan_position", "0,glass,nan,0.0015,0.01,0,0,0,0,0,0\n", "finite"),
      particles("inf_velocity", "0,glass,0,0.0015,0.01,inf,0,0,0,0,0\n", "finite"),
      particles("huge_velocity", "0,glass,0,0.0015,0.01,0,0,1e300,0,0,0\n", "speed"),
      particles("nan_spin", "0,glass,0,0.0015,0.01,0,0,0,0,nan,0\n", "angular velocity"),
      particles("absurd_spin", "0,glass,0,0.0015,0.01,0,0,0,0,1e12,0\n", "angular velocity"),
      particles("text_value", "0,glass,0,0.0015,abc,0,0,0,0,0,0\n", "not a number"),
      particles("short_row", "0,glass,0,0.0015\n", "columns"),
      particles("negative_id", "-4,glass,0,0.0015,0.01,0,0,0,0,0,0\n", "not a number"),
      particles("unknown_species", "0,steel,0,0.0015,0.01,0,0,0,0,0,0\n", "unknown species"),
      particles("duplicate_id",
                "0,glass,0,0.0015,0.01,0,0,0,0,0,0\n"
                "0,glass,0.01,0.0015,0.01,0,0,0,0,0,0\n",
                "used twice"),
      particles("id_too_large", "99999999999,glass,0,0.0015,0.01,0,0,0,0,0,0\n", "2^32"),
      dem_case("missing csv", replace(no_lattice, "p.csv", "nowhere.csv"), "cannot read"),
      dem_case("csv without header",
               (write(dir_ / "nohead.csv", "1,2,3\n"), replace(no_lattice, "p.csv", "nohead.csv")),
               "header"),
      dem_case(
          "TOML particle inside the wall",
          base + "\n[[particle]]\nid = 900000\nspecies = \"glass\"\nposition = [0, -0.5, 0.01]\n",
          "inside wall"),
      dem_case("TOML particle with infinite velocity",
               base + "\n[[particle]]\nid = 900000\nspecies = \"glass\"\nposition = [0, 0.05, "
                      "0.01]\nvelocity = [inf, 0, 0]\n",
               "finite"),
      dem_case("lattice of 10^13 particles",
               replace(base, "box = [-0.02, 0.02, 0.0, 0.0062, 0.0, 0.04]",
                       "box = [-0.02, 0.02, 0.0, 100, -50, 50]"),
               "at most"),
      dem_case("lattice of 10^8 particles",
               replace(base, "box = [-0.02, 0.02, 0.0, 0.0062, 0.0, 0.04]",
                       "box = [-1, 1, 0.0, 1, -1, 1]"),
               "at most"),
      dem_case("dt = 1e-300 is 10^296 steps", replace(base, "dt = 2.5e-6", "dt = 1e-300"), "steps"),
      dem_case(
          "a million snapshots and more",
          replace(replace(replace(base, "snapshot_interval = 0.0001", "snapshot_interval = 2.5e-6"),
                          "double_frame_dt = 0.00005", "double_frame_dt = 0"),
                  "duration = 0.0005", "duration = 3"),
          "snapshots"),
  };
  run_all(cases);
}

TEST_F(Battery, DemStateThatTurnsNonFiniteStopsWithTheStepAndKeepsTheCheckpoint) {
  // Gravity of 1e300 m/s² overflows the velocities within a step: the run must stop with an
  // error naming the step and a particle, leaving the last good checkpoint (none here) and no
  // run file.
  const auto c =
      dem_case("exploding", replace(kDemCase, "gravity = 9.81", "gravity = 1e300"), "non-finite");
  expect_refused(c, out_);
}

TEST_F(Battery, DemFlags) {
  const std::string ok_case = (dir_ / "case.toml").string();
  const std::string run = (out_ / "run.h5").string();
  const std::string dem = "dem " + ok_case + " --out " + run;
  // A finished run to restart from, outside the watched folder.
  fs::create_directories(dir_ / "done");
  std::string err;
  ASSERT_EQ(run_bounded("dem " + ok_case + " --out " + (dir_ / "done" / "r.h5").string(), &err), 0)
      << err;
  const std::string ckpt = (dir_ / "done" / "r.checkpoint.h5").string();
  write(dir_ / "other_physics.toml", replace(kDemCase, "mu = 0.1", "mu = 0.3"));
  write(dir_ / "other_dt.toml", replace(kDemCase, "dt = 2.5e-6", "dt = 2e-6"));
  write(dir_ / "other_omega.toml", replace(kDemCase, "omega_rpm = 10", "omega_rpm = 12"));
  write(dir_ / "junk.h5", "not an HDF5 file at all");
  fs::create_directories(out_ / "a_folder.h5");
  const std::vector<BadInput> cases = {
      {"--duration 0", dem + " --duration 0", "--duration"},
      {"--duration -1", dem + " --duration -1", "--duration"},
      {"--duration inf", dem + " --duration inf", "--duration"},
      {"--duration nan", dem + " --duration nan", "--duration"},
      {"--duration 1e300", dem + " --duration 1e300", "steps"},
      {"--duration abc", dem + " --duration abc", "--duration"},
      {"--ids without csv", dem + " --ids 0,1", "--ids"},
      {"--trajectory-csv without ids", dem + " --trajectory-csv " + (out_ / "t.csv").string(),
       "--ids"},
      {"--ids that do not exist",
       dem + " --trajectory-csv " + (out_ / "t.csv").string() + " --ids 0,123456", "123456"},
      {"--ids not numbers", dem + " --trajectory-csv " + (out_ / "t.csv").string() + " --ids a,b",
       "--ids"},
      {"--restart missing", dem + " --restart " + (dir_ / "nope.h5").string(), "no such file"},
      {"--restart not HDF5", dem + " --restart " + (dir_ / "junk.h5").string(), "not an HDF5"},
      {"--restart a run file", dem + " --restart " + (dir_ / "done" / "r.h5").string(),
       "checkpoint"},
      {"--restart with other friction",
       "dem " + (dir_ / "other_physics.toml").string() + " --out " + run + " --restart " + ckpt,
       "physics differs"},
      {"--restart with other dt",
       "dem " + (dir_ / "other_dt.toml").string() + " --out " + run + " --restart " + ckpt, "dt_s"},
      {"--restart with other rotation",
       "dem " + (dir_ / "other_omega.toml").string() + " --out " + run + " --restart " + ckpt,
       "omega"},
      {"--restart at its end", dem + " --restart " + ckpt, "nothing to do"},
      {"--out is the case", "dem " + ok_case + " --out " + ok_case, "overwrite an input"},
      {"--checkpoint is the case", dem + " --checkpoint " + ok_case, "overwrite an input"},
      {"--trajectory-csv is the run file", dem + " --trajectory-csv " + run + " --ids 0",
       "another output"},
      {"--out is a folder", "dem " + ok_case + " --out " + (out_ / "a_folder.h5").string(),
       "is a folder"},
      {"--out in a missing folder", "dem " + ok_case + " --out " + (out_ / "no/run.h5").string(),
       "does not exist"},
      {"--trajectory-csv in a missing folder",
       dem + " --trajectory-csv " + (out_ / "no/t.csv").string() + " --ids 0", "does not exist"},
      {"case missing", "dem " + (dir_ / "none.toml").string() + " --out " + run, "no such file"},
      {"case is a folder", "dem " + dir_.path().string() + " --out " + run, ""},
      {"no --out", "dem " + ok_case, "--out"},
      {"extra argument", dem + " extra", "extra"},
      {"unknown flag", dem + " --speed 3", "--speed"},
  };
  run_all(cases);
  EXPECT_EQ(read_text(ok_case), kDemCase);  // named as an output, never touched
}

// --------------------------------------------------------------------------------------- PIV

TEST_F(Battery, PivFlagsAndImages) {
  make_pair();
  const std::string a = (dir_ / "a.png").string(), b = (dir_ / "b.png").string();
  const std::string out = " --out " + (out_ / "p.h5").string();
  const std::string pair = "piv " + a + " " + b + out;
  const std::string seq = "piv --sequence " + (dir_ / "seq").string() + out;
  fs::create_directories(out_ / "dir.h5");
  std::vector<BadInput> cases = {
      {"--window 7", pair + " --window 7", "--window"},
      {"--window 0", pair + " --window 0", "--window"},
      {"--window -16", pair + " --window -16", "--window"},
      {"--window 2048", pair + " --window 2048", "--window"},
      {"--window 15", pair + " --window 32,15", "--window"},
      {"--window abc", pair + " --window abc", "--window"},
      {"--window 32,abc", pair + " --window 32,abc", "--window"},
      {"--window 1e3", pair + " --window 1e3", "--window"},
      {"--overlap 1", pair + " --overlap 1", "--overlap"},
      {"--overlap -0.1", pair + " --overlap -0.1", "--overlap"},
      {"--overlap nan", pair + " --overlap nan", "--overlap"},
      {"--overlap inf", pair + " --overlap inf", "--overlap"},
      {"--overlap for 3 of 2 passes", pair + " --overlap 0.5,0.5,0.5", "--overlap"},
      {"--repeats -1", pair + " --repeats -1", "--repeats"},
      {"--repeats 21", pair + " --repeats 21", "--repeats"},
      {"--tolerance -1", pair + " --tolerance -1", "--tolerance"},
      {"--tolerance nan", pair + " --tolerance nan", "--tolerance"},
      {"--median-threshold 0", pair + " --median-threshold 0", "--median-threshold"},
      {"--median-threshold nan", pair + " --median-threshold nan", "--median-threshold"},
      {"--median-threshold inf", pair + " --median-threshold inf", "--median-threshold"},
      {"--median-epsilon -1", pair + " --median-epsilon -1", "--median-epsilon"},
      {"--median-epsilon nan", pair + " --median-epsilon nan", "--median-epsilon"},
      {"--min-peak-ratio 0.5", pair + " --min-peak-ratio 0.5", "--min-peak-ratio"},
      {"--min-peak-ratio nan", pair + " --min-peak-ratio nan", "--min-peak-ratio"},
      {"--min-peak-ratio inf", pair + " --min-peak-ratio inf", "--min-peak-ratio"},
      {"--min-correlation 1", pair + " --min-correlation 1", "--min-correlation"},
      {"--min-correlation -0.1", pair + " --min-correlation -0.1", "--min-correlation"},
      {"--limits of 3", pair + " --limits 1,2,3", "--limits"},
      {"--limits reversed", pair + " --limits 5,1,0,1", "--limits"},
      {"--limits nan", pair + " --limits nan,1,0,1", "--limits"},
      {"--highpass 1e6", pair + " --highpass 1e6", "--highpass"},
      {"--highpass -1", pair + " --highpass -1", "--highpass"},
      {"--highpass nan", pair + " --highpass nan", "--highpass"},
      {"--cap -1", pair + " --cap -1", "--cap"},
      {"--cap inf", pair + " --cap inf", "--cap"},
      {"--clahe -1", pair + " --clahe -1", "--clahe"},
      {"--clahe 1e9", pair + " --clahe 1e9", "--clahe"},
      {"--dry-threshold 0", pair + " --dry-threshold 0", "--dry-threshold"},
      {"--dry-threshold 1", pair + " --dry-threshold 1", "--dry-threshold"},
      {"--dry-threshold nan", pair + " --dry-threshold nan", "--dry-threshold"},
      {"--interpolation lanczos", pair + " --interpolation lanczos", "--interpolation"},
      {"--correlation phase", pair + " --correlation phase", "--correlation"},
      {"--replace mean", pair + " --replace mean", "--replace"},
      {"--dry-mask always", pair + " --dry-mask always", "--dry-mask"},
      {"--background max", seq + " --background max", "--background"},
      {"--downstream up", pair + " --downstream up", "--downstream"},
      {"--pairing ba", seq + " --pairing ba", "--pairing"},
      {"--pairing skip:0", seq + " --pairing skip:0", "--pairing"},
      {"--pairing skip:-1", seq + " --pairing skip:-1", "--pairing"},
      {"--first-pair -1", seq + " --first-pair -1", "--first-pair"},
      {"--max-pairs -1", seq + " --max-pairs -1", "--max-pairs"},
      {"--first-pair beyond the end", seq + " --first-pair 5", ""},
      {"--dt inf", pair + " --dt inf --scale 1e-4", "--dt"},
      {"--dt nan", pair + " --dt nan --scale 1e-4", "--dt"},
      {"--dt -1", pair + " --dt -1 --scale 1e-4", "--dt"},
      {"--dt without --scale", pair + " --dt 1e-3", "--scale"},
      {"--scale without --dt", pair + " --scale 1e-4", "--dt"},
      {"--scale inf", pair + " --dt 1e-3 --scale inf", "--scale"},
      {"--origin nan,nan", pair + " --origin nan,nan", "--origin"},
      {"--origin inf,0", pair + " --origin inf,0", "--origin"},
      {"--origin of one value", pair + " --origin 3", "--origin"},
      {"--background with a pair", pair + " --background min", "--background"},
      {"--ensemble with a pair", pair + " --ensemble", "--ensemble"},
      {"pair and sequence", pair + " --sequence " + (dir_ / "seq").string(), "not both"},
      {"one image", "piv " + a + out, "two images"},
      {"three images", "piv " + a + " " + b + " " + a + out, "two images"},
      {"no output", "piv " + a + " " + b, "nothing to write"},
      {"image missing", "piv " + a + " " + (dir_ / "none.png").string() + out, "no such file"},
      {"image is text", "piv " + a + " " + (dir_ / "synth.toml").string() + out, ""},
      {"image sizes differ", "piv " + a + " " + (dir_ / "small.png").string() + out, "px"},
      {"NaN pixel", "piv " + (dir_ / "nan.tif").string() + " " + b + out, "not finite"},
      {"inf pixel", "piv " + a + " " + (dir_ / "inf.tif").string() + out, "not finite"},
      {"mask missing", pair + " --mask " + (dir_ / "none.png").string(), "no such file"},
      {"mask of another size", pair + " --mask " + (dir_ / "small.png").string(), "mask"},
      {"--out is image A", "piv " + a + " " + b + " --out " + a, "overwrite an input"},
      {"--csv is image B", pair + " --csv " + b, "overwrite an input"},
      {"--csv is --out", pair + " --csv " + (out_ / "p.h5").string(), "another output"},
      {"--csv is a device", pair + " --csv /dev/null", "not a regular file"},
      {"--out is a folder", "piv " + a + " " + b + " --out " + (out_ / "dir.h5").string(),
       "is a folder"},
      {"--out in a missing folder",
       "piv " + a + " " + b + " --out " + (out_ / "none" / "p.h5").string(), "does not exist"},
      {"--csv in a missing folder", pair + " --csv " + (out_ / "none" / "p.csv").string(),
       "does not exist"},
      {"empty sequence", "piv --sequence " + (dir_ / "empty_seq").string() + out, ""},
      {"sequence of one frame", "piv --sequence " + (dir_ / "one_frame").string() + out, ""},
      {"sequence glob matching nothing",
       "piv --sequence '" + (dir_ / "seq").string() + "/*.tif'" + out, ""},
      {"sequence missing", "piv --sequence " + (dir_ / "nowhere").string() + out, ""},
      {"unknown flag", pair + " --windows 32", "--windows"},
  };
  run_all(cases);
  EXPECT_GE(count_, 80u);
}

// ------------------------------------------------------------------- synth, info, the program

TEST_F(Battery, SynthCasesAndFlags) {
  const std::string base = kSynthCase;
  std::vector<BadInput> cases;
  const std::vector<std::pair<std::string, std::vector<std::string>>> keys = {
      {"height = 1.6", {"nan", "inf", "0", "-1"}},
      {"focal_length = 0.028", {"nan", "inf", "0"}},
      {"width_px = 256", {"0", "8", "100000", "nan"}},
      {"diameter = 0.003", {"nan", "inf", "0"}},
      {"coverage = 0.5", {"nan", "1", "-0.1"}},
      {"speed = 1.5", {"nan", "inf", "1e30"}},
      {"pairs = 2", {"0", "-1", "1e9"}},
      {"dt = 1.2e-3", {"nan", "inf", "0"}},
      {"seed = 3", {"-1", "1e20"}},
      {"supersampling = 2", {"0", "9", "nan"}},
  };
  for (const auto& [line, values] : keys) {
    const std::string key = line.substr(0, line.find(" = "));
    for (const auto& v : values) {
      cases.push_back(synth_case(key + " = " + v, replace(base, line, key + " = " + v), ""));
    }
  }
  cases.push_back(
      synth_case("bit_depth = 12 is fine, 9 is not", base + "bit_depth = 9\n", "bit_depth"));
  cases.push_back(synth_case("bit_depth = 32", base + "bit_depth = 32\n", "bit_depth"));
  cases.push_back(synth_case("unknown flow", replace(base, "\"uniform\"", "\"turbulent\""), ""));
  cases.push_back(synth_case("unknown key", base + "glow = 1\n", "unknown key"));
  // The output folder: an earlier run's frames must not mix with these.
  fs::create_directories(out_ / "used");
  write(out_ / "used" / "frame_000007.png", "old");
  const std::string synth_toml = (dir_ / "synth.toml").string();
  cases.push_back({"non-empty --out",
                   "synth piv " + synth_toml + " --out " + (out_ / "used").string(), "--force"});
  cases.push_back(
      {"--out is a file",
       "synth piv " + synth_toml + " --out " + (out_ / "used" / "frame_000007.png").string(),
       "not a folder"});
  cases.push_back({"--out in a missing folder",
                   "synth piv " + synth_toml + " --out " + (out_ / "a" / "b").string(),
                   "does not exist"});
  cases.push_back({"--from missing",
                   "synth piv " + synth_toml + " --from " + (dir_ / "none.h5").string() +
                       " --out " + (out_ / "f").string(),
                   "no such file"});
  cases.push_back(
      {"--from not HDF5",
       "synth piv " + synth_toml + " --from " + synth_toml + " --out " + (out_ / "f").string(),
       ""});
  cases.push_back({"calib with --from",
                   "synth calib " + synth_toml + " --from x.h5 --out " + (out_ / "f").string(),
                   ""});
  cases.push_back({"no scene", "synth --out " + (out_ / "f").string(), ""});
  cases.push_back(
      {"unknown scene", "synth lidar " + synth_toml + " --out " + (out_ / "f").string(), ""});
  run_all(cases);
  EXPECT_EQ(read_text(out_ / "used" / "frame_000007.png"), "old");
}

// ---------------------------------------------------------------------------------- calib

TEST_F(Battery, CalibInputs) {
  // The rig's calibration views at three heights, from the shipped case.
  std::ifstream rig(std::string(CHUTELAB_SOURCE_DIR) + "/examples/synth_ptv_rig.toml");
  std::stringstream text;
  text << rig.rdbuf();
  write(dir_ / "rig.toml", replace(text.str(), "heights = [0.009, 0.019, 0.034, 0.054]",
                                   "heights = [0.009, 0.019, 0.034]"));
  std::string err;
  ASSERT_EQ(run_bounded("synth calib " + (dir_ / "rig.toml").string() + " --out " +
                            (dir_ / "views").string(),
                        &err),
            0)
      << err;
  const fs::path views = dir_ / "views";
  const std::string manifest = read_text(views / "manifest.toml");
  const std::string out = " --out " + (out_ / "calib.h5").string();
  std::vector<BadInput> cases;
  const auto variant = [&](const std::string& name, const std::string& m,
                           const std::string& expected) {
    const fs::path p = views / ("manifest_" + std::to_string(counter_++) + ".toml");
    write(p, m);
    cases.push_back({name, "calib " + p.string() + out, expected});
  };
  // A blank plate: a view with too few dots.
  {
    const Image view = read_image(views / "middle" / "plate_000001.png");
    Image blank = view;
    if (blank.type() == PixelType::u8) {
      for (auto& v : blank.samples<std::uint8_t>()) v = 200;
    } else {
      for (auto& v : blank.samples<std::uint16_t>()) v = 50000;
    }
    write_image(views / "blank.png", blank);
    Image small(512, 64, view.channels(), view.type());
    write_image(views / "small.png", small);
  }
  variant("a view with too few dots",
          replace(manifest, "image = \"middle/plate_000001.png\"", "image = \"blank.png\""),
          "camera 'middle', view at height 0.019 m");
  variant("markers elsewhere on the plate",
          replace(manifest, "markers = [[2, 30], [2, 32], [1, 30]]",
                  "markers = [[0, 3], [0, 5], [1, 3]]"),
          "markers not found");
  variant("a missing image",
          replace(manifest, "image = \"upstream/plate_000002.png\"", "image = \"nowhere.png\""),
          "camera 'upstream' at height 0.034 m: image");
  variant("two views of one camera at one height",
          replace(manifest, "camera = \"downstream\"\nheight = 0.019",
                  "camera = \"downstream\"\nheight = 0.009"),
          "two views of camera 'downstream' at height 0.009 m");
  variant("an image of another size",
          replace(manifest, "image = \"middle/plate_000002.png\"", "image = \"small.png\""),
          "512x64 px, camera 'middle' is 1024x128 px");
  variant("an unknown key", replace(manifest, "[plate]\n", "[plate]\nthickness = 0.009\n"),
          "unknown key 'plate.thickness'");
  variant("a marker off the plate", replace(manifest, "markers = [[2, 30]", "markers = [[7, 30]"),
          "outside the plate");
  variant("markers no larger than dots",
          replace(manifest, "marker_diameter = 0.006", "marker_diameter = 0.003"),
          "must be larger");
  variant("a reference height of no view",
          replace(manifest, "reference_height = 0.009", "reference_height = 0.01"),
          "not the height of any view");
  variant("no views", manifest.substr(0, manifest.find("[[view]]")), "no [[view]] sections");
  variant("markers ten columns off",
          replace(manifest, "markers = [[2, 30], [2, 32], [1, 30]]",
                  "markers = [[2, 20], [2, 22], [1, 20]]"),
          "lie off the plate");
  variant("another camera's image",
          replace(manifest, "image = \"middle/plate_000001.png\"",
                  "image = \"upstream/plate_000001.png\""),
          "agree with the camera's other views");
  {
    // Only the 9 and 19 mm views: two plates cannot determine a polynomial of height order 2.
    std::string two = manifest.substr(0, manifest.find("\n[[view]]"));
    for (std::size_t at = manifest.find("\n[[view]]"); at != std::string::npos;) {
      const std::size_t next = manifest.find("\n[[view]]", at + 1);
      const std::string block = manifest.substr(at, next - at);
      if (block.find("height = 0.034") == std::string::npos) two += block;
      at = next;
    }
    variant("views at two heights for the polynomial", two, "needs 3");
  }
  variant("a camera named ..", replace(manifest, "camera = \"middle\"", "camera = \"..\""),
          "is not a camera name");
  variant("bright dots on a dark plate that is not",
          replace(manifest, "dots = \"dark\"", "dots = \"grey\""), "'grey' is not one of");
  // Flags and tables.
  const std::string m = (views / "manifest.toml").string();
  cases.push_back({"no input", "calib" + out, "either a manifest or a points table"});
  cases.push_back({"manifest and points", "calib " + m + " --points x.csv" + out, "not both"});
  cases.push_back({"no --out", "calib " + m, "no calibration file"});
  cases.push_back({"unknown model", "calib " + m + " --model fisheye" + out, "--model"});
  cases.push_back({"height order 4", "calib " + m + " --height-order 4" + out, "--height-order"});
  cases.push_back({"--out is the manifest", "calib " + m + " --out " + m, ""});
  cases.push_back({"--out is one of the images",
                   "calib " + m + " --out " + (views / "middle" / "plate_000000.png").string(),
                   "(--out)"});
  cases.push_back({"--out in a missing folder",
                   "calib " + m + " --out " + (out_ / "a" / "c.h5").string(), "does not exist"});
  write(dir_ / "bad_header.csv", "cam,u,v,x,y,z\nmiddle,1,2,0,0,0\n");
  write(dir_ / "bad_number.csv", "camera,u,v,x,y,z\nmiddle,1,2,0,zero,0\n");
  write(dir_ / "one_height.csv", "camera,u,v,x,y,z\nmiddle,1,2,0,0,0\nmiddle,3,4,0,0,0.1\n");
  cases.push_back({"points: wrong header",
                   "calib --points " + (dir_ / "bad_header.csv").string() + out,
                   "expected 'camera,u,v,x,y,z'"});
  cases.push_back({"points: not a number",
                   "calib --points " + (dir_ / "bad_number.csv").string() + out,
                   "bad_number.csv:2"});
  cases.push_back({"points: one height",
                   "calib --points " + (dir_ / "one_height.csv").string() + out,
                   "camera 'middle'"});
  cases.push_back(
      {"points: missing", "calib --points " + (dir_ / "none.csv").string() + out, "not found"});
  cases.push_back({"project: not a calibration",
                   "calib project " + (dir_ / "rig.toml").string() + " --camera middle --points " +
                       (dir_ / "bad_header.csv").string() + " --csv " + (out_ / "uv.csv").string(),
                   ""});
  run_all(cases);
}

// ------------------------------------------------------------------------------------ ptv

TEST_F(Battery, PtvInputs) {
  // A short rig sequence, its calibration, and sequences that are wrong in one way each.
  std::ifstream rig(std::string(CHUTELAB_SOURCE_DIR) + "/examples/synth_ptv_rig.toml");
  std::stringstream text;
  text << rig.rdbuf();
  write(dir_ / "rig.toml", replace(text.str(), "frames = 40", "frames = 6"));
  std::string err;
  ASSERT_EQ(run_bounded("synth calib " + (dir_ / "rig.toml").string() + " --out " +
                            (dir_ / "views").string(),
                        &err),
            0)
      << err;
  ASSERT_EQ(run_bounded("calib " + (dir_ / "views" / "manifest.toml").string() + " --out " +
                            (dir_ / "calib.h5").string() + " --no-figures",
                        &err),
            0)
      << err;
  ASSERT_EQ(
      run_bounded("synth ptv " + (dir_ / "rig.toml").string() + " --out " + (dir_ / "seq").string(),
                  &err),
      0)
      << err;
  const fs::path seq = dir_ / "seq";
  // Five frames of the middle camera; frames of another size; blank frames; gray frames.
  fs::create_directories(dir_ / "short");
  for (int f = 0; f < 5; ++f) {
    const std::string name = "frame_00000" + std::to_string(f) + ".png";
    fs::copy_file(seq / "middle" / name, dir_ / "short" / name);
  }
  for (const char* d : {"small", "blank", "gray"}) fs::create_directories(dir_ / d);
  for (int f = 0; f < 6; ++f) {
    const std::string name = "f" + std::to_string(f) + ".png";
    write_image(dir_ / "small" / name, Image(512, 128, 3, PixelType::u8));
    write_image(dir_ / "blank" / name, Image(1024, 128, 3, PixelType::u8));
    Image g(1024, 128, 1, PixelType::u8);
    for (std::uint8_t& v : g.samples<std::uint8_t>()) v = 200;
    write_image(dir_ / "gray" / name, g);
  }
  const auto cam = [&](const std::string& name, const fs::path& images) {
    return " --cam " + name + "='" + images.string() + "/*.png'";
  };
  const std::string calib = " --calib " + (dir_ / "calib.h5").string();
  const std::string good = cam("upstream", seq / "upstream") + cam("middle", seq / "middle") +
                           cam("downstream", seq / "downstream");
  const std::string out = " --out " + (out_ / "tracks.h5").string();
  const std::string ok = "ptv" + calib + good + " --fps 2000" + out;
  std::vector<BadInput> cases = {
      {"sequences of different lengths",
       "ptv" + calib + cam("upstream", seq / "upstream") + cam("middle", dir_ / "short") +
           cam("downstream", seq / "downstream") + " --fps 2000" + out,
       "has 5 frames but 'upstream' has 6"},
      {"camera not calibrated",
       "ptv" + calib + cam("upstream", seq / "upstream") + cam("cam9", seq / "middle") +
           " --fps 2000" + out,
       "camera 'cam9' is not in the calibration"},
      {"image size differs",
       "ptv" + calib + cam("upstream", seq / "upstream") + cam("middle", dir_ / "small") +
           cam("downstream", seq / "downstream") + " --fps 2000" + out,
       "512 x 128 px but it was calibrated at 1024 x 128"},
      {"no particles found",
       "ptv" + calib + cam("upstream", dir_ / "blank") + cam("middle", dir_ / "blank") +
           cam("downstream", dir_ / "blank") + " --fps 2000" + out,
       "no particles found"},
      {"blue tracers in gray images",
       "ptv" + calib + cam("upstream", dir_ / "gray") + cam("middle", dir_ / "gray") +
           cam("downstream", dir_ / "gray") + " --fps 2000 --tracers blue" + out,
       "--tracers"},
      {"one camera", "ptv" + calib + cam("middle", seq / "middle") + " --fps 2000" + out, "--cam"},
      {"camera twice", "ptv" + calib + good + cam("middle", seq / "middle") + " --fps 2000" + out,
       "twice"},
      {"--cam without =", "ptv" + calib + " --cam middle" + good + " --fps 2000" + out,
       "NAME=IMAGES"},
      {"images missing",
       "ptv" + calib + cam("upstream", dir_ / "none") + cam("middle", seq / "middle") +
           " --fps 2000" + out,
       ""},
      {"no --fps", "ptv" + calib + good + out, "--fps"},
      {"--fps 0", ok + " --fps 0", "--fps"},
      {"--fps nan", ok + " --fps nan", "--fps"},
      {"--fps -2000", ok + " --fps -2000", "--fps"},
      {"no --calib", "ptv" + good + " --fps 2000" + out, "--calib"},
      {"calibration missing",
       "ptv --calib " + (dir_ / "none.h5").string() + good + " --fps 2000" + out, ""},
      {"calibration is a case file",
       "ptv --calib " + (dir_ / "rig.toml").string() + good + " --fps 2000" + out, ""},
      {"no --out", "ptv" + calib + good + " --fps 2000", "--out"},
      {"--out is the calibration",
       "ptv" + calib + good + " --fps 2000 --out " + (dir_ / "calib.h5").string(), "--out"},
      {"--out in a missing folder",
       "ptv" + calib + good + " --fps 2000 --out " + (out_ / "a" / "t.h5").string(),
       "does not exist"},
      {"--tracers red", ok + " --tracers red", "--tracers"},
      {"--background mean", ok + " --background mean", "--background"},
      {"--centre peak", ok + " --centre peak", "--centre"},
      {"--volume reversed", ok + " --volume 0.02,0", "--volume"},
      {"--volume one number", ok + " --volume 0.02", "--volume"},
      {"--band 0", ok + " --band 0", "--band"},
      {"--max-residual inf", ok + " --max-residual inf", "--max-residual"},
      {"--ambiguity 0.5", ok + " --ambiguity 0.5", "--ambiguity"},
      {"--min-seen 1.5", ok + " --min-seen 1.5", "--min-seen"},
      {"--min-seen nan", ok + " --min-seen nan", "--min-seen"},
      {"--threshold nan", ok + " --threshold nan", "--threshold"},
      {"--highpass -1", ok + " --highpass -1", "--highpass"},
      {"--min-length 1", ok + " --min-length 1", "--min-length"},
      {"--max-gap 11", ok + " --max-gap 11", "--max-gap"},
      {"--max-speed 0", ok + " --max-speed 0", "--max-speed"},
      {"--height-offset 1", ok + " --height-offset 1", "--height-offset"},
      {"--position-smoothing 4", ok + " --position-smoothing 4", "--position-smoothing"},
      {"--position-smoothing 3", ok + " --position-smoothing 3", "--position-smoothing"},
      {"--background-frames 0", ok + " --background-frames 0", "--background-frames"},
  };
  // ptv fields
  ASSERT_EQ(run_bounded(ok + " --min-length 3", &err), 0) << err;
  const fs::path tracks = out_ / "tracks.h5";
  fs::rename(tracks, dir_ / "tracks.h5");
  const std::string t = (dir_ / "tracks.h5").string();
  const std::string fout = " --out " + (out_ / "fields.h5").string();
  for (const BadInput& c : std::vector<BadInput>{
           {"fields: tracks missing", "ptv fields " + (dir_ / "none.h5").string() + fout, ""},
           {"fields: not a tracks file", "ptv fields " + (dir_ / "calib.h5").string() + fout,
            "not a PTV tracks file"},
           {"fields: no --out", "ptv fields " + t, "--out"},
           {"fields: --columns 0x9", "ptv fields " + t + fout + " --columns 0x9", "--columns"},
           {"fields: --columns 250", "ptv fields " + t + fout + " --columns 250", "--columns"},
           {"fields: --cells 250x16", "ptv fields " + t + fout + " --cells 250x16", "--cells"},
           {"fields: --cells axbxc", "ptv fields " + t + fout + " --cells axbxc", "--cells"},
           {"fields: --filter-width -1", "ptv fields " + t + fout + " --filter-width -1",
            "--filter-width"},
           {"fields: --smoothing 4", "ptv fields " + t + fout + " --smoothing 4", "--smoothing"},
           {"fields: --chute-width 0", "ptv fields " + t + fout + " --chute-width 0",
            "--chute-width"},
           {"fields: --out is the tracks", "ptv fields " + t + " --out " + t, "--out"},
       })
    cases.push_back(c);
  run_all(cases);
  // The tracks file with one byte changed at offsets spread over it: refused with one line or
  // read as if whole, never a crash.
  const std::string whole = read_text(dir_ / "tracks.h5");
  const fs::path bad = dir_ / "bad_tracks.h5";
  for (int k = 0; k < 24; ++k) {
    std::string copy = whole;
    const std::size_t at = (copy.size() - 1) * k / 23;
    copy[at] = static_cast<char>(copy[at] ^ 0x5a);
    write(bad, copy);
    const int code = run_bounded("ptv fields " + bad.string() + fout, &err);
    EXPECT_TRUE(code == 0 || code == 1) << "byte " << at << ": " << code << " " << err;
    if (code == 1) {
      EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    }
    fs::remove(out_ / "fields.h5");
  }
}

TEST_F(Battery, SynthFromRunsWithoutDoubleFrames) {
  // A run written at even spacing has no PIV pairs: refused, not paired 10 ms apart.
  const std::string even = replace(kDemCase, "double_frame_dt = 0.00005", "double_frame_dt = 0");
  write(dir_ / "even.toml", even);
  std::string err;
  ASSERT_EQ(
      run_bounded("dem " + (dir_ / "even.toml").string() + " --out " + (dir_ / "even.h5").string(),
                  &err),
      0)
      << err;
  expect_refused({"evenly spaced run",
                  "synth piv " + (dir_ / "synth.toml").string() + " --from " +
                      (dir_ / "even.h5").string() + " --out " + (out_ / "f").string(),
                  "double_frame_dt"},
                 out_);
}

TEST_F(Battery, DamagedRunFilesAreRefusedNeverCrash) {
  // A valid run file with one byte changed, at offsets spread over the file. Metadata and data
  // are checksummed: each damaged copy is refused with one line (or, where the byte is free
  // space, read as if whole). Never a crash or a hang.
  std::string err;
  ASSERT_EQ(
      run_bounded("dem " + (dir_ / "case.toml").string() + " --out " + (dir_ / "run.h5").string(),
                  &err),
      0)
      << err;
  const std::string good = read_text(dir_ / "run.h5");
  ASSERT_GT(good.size(), 1000u);
  const fs::path bad = dir_ / "bad.h5";
  int refused = 0;
  for (int k = 0; k < 24; ++k) {
    std::string copy = good;
    const std::size_t at = (copy.size() - 1) * k / 23;
    copy[at] = static_cast<char>(copy[at] ^ 0x5a);
    write(bad, copy);
    for (const std::string& args :
         {"info " + bad.string(), "synth piv " + (dir_ / "synth.toml").string() + " --from " +
                                      bad.string() + " --out " + (out_ / "f").string()}) {
      const auto before = listing(out_);
      const int code = run_bounded(args, &err);
      EXPECT_TRUE(code == 0 || code == 1) << "byte " << at << ": " << args << ": " << code;
      if (code == 1) {
        ++refused;
        EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
        EXPECT_EQ(listing(out_), before);
      }
      fs::remove_all(out_ / "f");
    }
  }
  EXPECT_GE(refused, 12);  // synth reads every byte that matters
}

TEST_F(Battery, ProgramFlagsAndInfo) {
  write(dir_ / "text.h5", "plain text");
  const std::vector<BadInput> cases = {
      {"--threads 0", "--threads 0 info " + (dir_ / "case.toml").string(), "--threads"},
      {"--threads -3", "--threads -3 info x", "--threads"},
      {"--threads 100000", "--threads 100000 info x", "--threads"},
      {"--threads 1e9", "--threads 99999999999 info x", "--threads"},
      {"--threads abc", "--threads abc info x", "--threads"},
      {"unknown command", "fly", ""},
      {"info of nothing", "info " + (dir_ / "nothing").string(), ""},
      {"info of text", "info " + (dir_ / "text.h5").string(), ""},
      {"info without input", "info", "input"},
  };
  run_all(cases);
}

}  // namespace
}  // namespace chutelab
