// chutelab validate as a user runs it, on hand-made inputs whose differences are known.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>

#include "../core/test_dir.hpp"
#include "../validate/fake_inputs.hpp"
#include "run_program.hpp"

namespace chutelab {
namespace {

using testing::read_text;
using testing::run_chutelab;
using testing::TempDir;

struct Inputs {
  explicit Inputs(const TempDir& dir)
      : dem((dir / "dem.h5").string()),
        piv((dir / "piv.h5").string()),
        ptv((dir / "fields.h5").string()),
        sensors((dir / "sensors.csv").string()) {
    testing::write_fake_dem(
        dem, {}, [](double, double) { return 0.006; }, [](double, double) { return 1.5; });
    testing::write_fake_piv(
        piv, 0.05, 0.45, [](double, double) { return 1.53; }, [](double, double) { return 0.0; },
        0.01);
    testing::write_fake_ptv(
        ptv, 0.5, 0.08, [](double, double) { return 0.0055; }, [](double, double) { return 1.48; },
        0.02);
    std::ofstream(sensors) << "t,z,x,height\n0,0.3,0.025,0.0070\n1,0.3,0.025,0.0072\n";
  }
  std::string dem, piv, ptv, sensors;
};

TEST(ValidateCli, WritesAReportWithTheKnownDifferences) {
  TempDir dir;
  const Inputs in(dir);
  const std::string out = (dir / "report").string();
  std::string err;
  ASSERT_EQ(run_chutelab("validate --dem " + in.dem + " --piv " + in.piv + " --ptv " + in.ptv +
                             " --sensors " + in.sensors + " --out " + out,
                         &err),
            0)
      << err;
  const auto metrics = nlohmann::json::parse(read_text(dir / "report/metrics.json"));
  std::map<std::string, nlohmann::json> by_id;
  for (const auto& c : metrics["comparisons"]) by_id[c["id"]] = c["metrics"];
  EXPECT_NEAR(by_id.at("surface_vz_piv_dem")["bias"].get<double>(), 0.03, 1e-12);
  EXPECT_NEAR(by_id.at("surface_vz_ptv_dem")["bias"].get<double>(), -0.02, 1e-12);
  EXPECT_NEAR(by_id.at("bed_height_ptv_dem")["bias"].get<double>(), -0.0005, 1e-12);
  // One sensor reading 7.1 mm where the model's sensor-like height (the tops) is 7.5 mm.
  EXPECT_NEAR(by_id.at("sensors_dem")["bias"].get<double>(), -0.0004, 1e-12);
  EXPECT_EQ(by_id.at("sensors_dem")["compared"].get<int>(), 1);
  EXPECT_EQ(metrics["inputs"].size(), 4u);
  const std::string page = read_text(dir / "report/index.html");
  EXPECT_NE(page.find("Fig. 2.8"), std::string::npos);
  std::size_t figures = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "report")) {
    figures += e.path().extension() == ".png";
  }
  EXPECT_GE(figures, 4u);
}

// Each mistake: exit 1, one line naming the input and the problem, and no report folder.
void expect_refused(const TempDir& dir, const std::string& args, const std::string& words) {
  std::string err;
  EXPECT_EQ(run_chutelab("validate " + args + " --out " + (dir / "r").string(), &err), 1) << err;
  EXPECT_NE(err.find(words), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_FALSE(std::filesystem::exists(dir / "r"));
  EXPECT_FALSE(std::filesystem::exists(dir / "r.tmp"));
}

TEST(ValidateCli, RefusesInputsThatDoNotFit) {
  TempDir dir;
  const Inputs in(dir);
  // A PTV run of a 0.9 m chute against a 0.5 m model.
  testing::write_fake_ptv((dir / "long.h5").string(), 0.9, 0.08,
                          [](double, double) { return 0.005; }, [](double, double) { return 1.0; },
                          0.02);
  expect_refused(dir, "--dem " + in.dem + " --ptv " + (dir / "long.h5").string(),
                 "length 0.9 m against 0.5 m");
  // A PIV field of another stretch of chute.
  testing::write_fake_piv((dir / "far.h5").string(), 1.2, 1.6, [](double, double) { return 1.0; },
                          [](double, double) { return 0.0; }, 0.01);
  expect_refused(dir, "--dem " + in.dem + " --piv " + (dir / "far.h5").string(),
                 "does not overlap");
  // A run without its measurements.
  {
    H5Writer out((dir / "bare.h5").string());
    out.set_attribute("/", "format", std::string("chutelab-dem-run 2"));
    out.create_group("chute");
    out.commit();
  }
  expect_refused(dir, "--dem " + (dir / "bare.h5").string() + " --piv " + in.piv,
                 "no dataset measurements/bed_height");
  expect_refused(dir, "--dem " + in.dem, "no measurement given");
  // A PIV run that recorded another inclination.
  testing::write_fake_piv((dir / "steep.h5").string(), 0.05, 0.45,
                          [](double, double) { return 1.0; }, [](double, double) { return 0.0; },
                          0.01, 40.0 * std::numbers::pi / 180.0);
  expect_refused(dir, "--dem " + in.dem + " --piv " + (dir / "steep.h5").string(),
                 "inclination 40 deg against 30 deg");
  expect_refused(dir, "--dem " + in.dem + " --ptv " + in.piv,
                 "not a PTV fields file of chutelab ptv fields, but a PIV result");
  std::ofstream(dir / "outside.csv") << "t,z,x,height\n0,0.3,0.06,0.007\n";
  expect_refused(dir, "--dem " + in.dem + " --sensors " + (dir / "outside.csv").string(),
                 "outside the DEM's chute");
}

// The figures' interpreter is checked before any work; a figure script that fails leaves
// neither the report nor its temporary folder.
TEST(ValidateCli, AFigureScriptThatFailsLeavesNoReport) {
  TempDir dir;
  const Inputs in(dir);
  const std::string args = " validate --dem " + in.dem + " --piv " + in.piv + " --out " +
                           (dir / "r").string() + " 2>" + (dir / "err.txt").string();
  const auto run = [&](const std::string& python) {
    const std::string cmd = "CHUTELAB_PYTHON=" + python + " " + CHUTELAB_EXE + " --quiet" + args;
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  EXPECT_EQ(run("/bin/false"), 1);
  EXPECT_NE(read_text(dir / "err.txt").find("python3-matplotlib"), std::string::npos);
  // Passes the check, then fails drawing.
  std::ofstream(dir / "python") << "#!/bin/sh\ncase \"$1\" in -c) exit 0;; esac\n"
                                   "echo 'drawing failed' >&2\nexit 3\n";
  std::filesystem::permissions(dir / "python", std::filesystem::perms::owner_all);
  EXPECT_EQ(run((dir / "python").string()), 1);
  EXPECT_NE(read_text(dir / "err.txt").find("drawing failed"), std::string::npos)
      << read_text(dir / "err.txt");
  EXPECT_FALSE(std::filesystem::exists(dir / "r"));
  EXPECT_FALSE(std::filesystem::exists(dir / "r.tmp"));
}

}  // namespace
}  // namespace chutelab
