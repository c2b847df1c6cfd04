// chutelab calib as a user runs it: synth calib's folder calibrates unchanged, the files appear,
// `calib project` reproduces the true cameras, and a table of points calibrates too.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "../core/test_dir.hpp"
#include "chutelab/core/camera_io.hpp"
#include "chutelab/core/csv.hpp"
#include "chutelab/core/hdf5.hpp"
#include "run_program.hpp"

namespace chutelab {
namespace {

using testing::run_chutelab;
using testing::TempDir;

// Issue acceptance: projections through the fit agree with the true camera within 0.1 px RMS.
constexpr double kProjectRmsPx = 0.1;

class CalibCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string err;
    ASSERT_EQ(run_chutelab("synth calib " + std::string(CHUTELAB_SOURCE_DIR) +
                               "/examples/synth_ptv_rig.toml --out " + (dir_ / "views").string(),
                           &err),
              0)
        << err;
  }
  // The true image of view 0's dots in one camera, and their positions as x,y,z.
  std::vector<Eigen::Vector2d> truth_of_view0(const std::string& camera, std::size_t cam) {
    const H5Reader t(dir_ / "views" / "truth.h5");
    const auto pos = t.read<double>("views/000000/position");
    const auto proj = t.read<double>("views/000000/projected");
    const auto in = t.read<std::uint8_t>("views/000000/in_image");
    const std::size_t nd = pos.size() / 3;
    std::ofstream csv(dir_ / (camera + "_world.csv"));
    csv << "x,y,z\n";
    std::vector<Eigen::Vector2d> truth;
    for (std::size_t k = 0; k < nd; ++k) {
      if (!in[cam * nd + k]) continue;
      char line[128];
      std::snprintf(line, sizeof line, "%.9g,%.9g,%.9g\n", pos[3 * k], pos[3 * k + 1],
                    pos[3 * k + 2]);
      csv << line;
      truth.push_back({proj[2 * (cam * nd + k)], proj[2 * (cam * nd + k) + 1]});
    }
    return truth;
  }
  double projection_rms(const std::string& calib, const std::string& camera, std::size_t cam) {
    const auto truth = truth_of_view0(camera, cam);
    std::string err;
    EXPECT_EQ(run_chutelab("calib project " + calib + " --camera " + camera + " --points " +
                               (dir_ / (camera + "_world.csv")).string() + " --csv " +
                               (dir_ / (camera + "_uv.csv")).string(),
                           &err),
              0)
        << err;
    const CsvTable uv = read_csv(dir_ / (camera + "_uv.csv"), {"u", "v"});
    EXPECT_EQ(uv.rows.size(), truth.size());
    double sum = 0.0;
    for (std::size_t r = 0; r < uv.rows.size(); ++r)
      sum += (Eigen::Vector2d(uv.number(r, 0), uv.number(r, 1)) - truth[r]).squaredNorm();
    return std::sqrt(sum / static_cast<double>(uv.rows.size()));
  }
  TempDir dir_;
};

TEST_F(CalibCli, SynthCalibOutputCalibratesUnchanged) {
  const std::string calib = (dir_ / "rig.h5").string();
  const std::string out_file = (dir_ / "table.txt").string();
  std::string err;
  ASSERT_EQ(run_chutelab("calib " + (dir_ / "views" / "manifest.toml").string() + " --out " +
                             calib + " >" + out_file,
                         &err),
            0)
      << err;
  std::ifstream table(out_file);
  std::string header;
  std::getline(table, header);
  EXPECT_NE(header.find("found"), std::string::npos) << header;
  EXPECT_NE(header.find("rms_px"), std::string::npos) << header;
  for (const char* cam : {"upstream", "middle", "downstream"})
    EXPECT_TRUE(std::filesystem::exists(dir_ / (std::string("rig_") + cam + "_residuals.png")));
  const H5Reader file(calib);
  EXPECT_EQ(file.attribute_string("/", "format"), "chutelab-calibration 1");
  EXPECT_EQ(file.attribute_string("cameras/middle", "model"), "polynomial");
  EXPECT_EQ(file.read<double>("placements/height").size(), 4u);
  const std::size_t cams[] = {0, 1, 2};
  const char* names[] = {"upstream", "middle", "downstream"};
  for (std::size_t k : cams) {
    const double rms = projection_rms(calib, names[k], k);
    std::printf("%s: calib project RMS %.4f px against the true camera\n", names[k], rms);
    EXPECT_LT(rms, kProjectRmsPx) << names[k];
  }
  EXPECT_EQ(run_chutelab("info " + calib, &err), 0) << err;
}

TEST_F(CalibCli, ATableOfPointsCalibratesBothModels) {
  // The true images of every dot of every placement: what another tool's dot finder would give.
  const H5Reader t(dir_ / "views" / "truth.h5");
  std::ofstream csv(dir_ / "dots.csv");
  csv << "camera,u,v,x,y,z\n";
  const char* names[] = {"upstream", "middle", "downstream"};
  for (int h = 0; h < 4; ++h) {
    char g[32];
    std::snprintf(g, sizeof g, "views/%06d", h);
    const auto pos = t.read<double>(std::string(g) + "/position");
    const auto proj = t.read<double>(std::string(g) + "/projected");
    const auto in = t.read<std::uint8_t>(std::string(g) + "/in_image");
    const std::size_t nd = pos.size() / 3;
    for (std::size_t cam = 0; cam < 3; ++cam) {
      for (std::size_t k = 0; k < nd; ++k) {
        if (!in[cam * nd + k]) continue;
        char line[192];
        std::snprintf(line, sizeof line, "%s,%.6f,%.6f,%.9g,%.9g,%.9g\n", names[cam],
                      proj[2 * (cam * nd + k)], proj[2 * (cam * nd + k) + 1], pos[3 * k],
                      pos[3 * k + 1], pos[3 * k + 2]);
        csv << line;
      }
    }
  }
  csv.close();
  for (const char* model : {"polynomial", "pinhole"}) {
    const std::string calib = (dir_ / (std::string(model) + ".h5")).string();
    std::string err;
    ASSERT_EQ(run_chutelab("calib --points " + (dir_ / "dots.csv").string() +
                               " --image-size 1024x128 --model " + model + " --out " + calib +
                               " >/dev/null",
                           &err),
              0)
        << err;
    for (std::size_t k = 0; k < 3; ++k) {
      // Exact points: the fit is only as wrong as the model (the pinhole is the true one).
      const double rms = projection_rms(calib, names[k], k);
      EXPECT_LT(rms, 0.02) << model << " " << names[k];
    }
  }
}

}  // namespace
}  // namespace chutelab
