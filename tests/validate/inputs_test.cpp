// validate's readers (inputs.hpp) on hand-made files of the documented layouts.
#include "chutelab/validate/inputs.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>

#include "../core/test_dir.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/validate/report.hpp"
#include "fake_inputs.hpp"

namespace chutelab::validate {
namespace {

using chutelab::testing::TempDir;

// PIV stores (rows across, columns along) with x running down the image; the reader must put
// every value back at its own (z, x).
TEST(Inputs, PivFieldsLandAtTheirChuteCoordinates) {
  TempDir dir;
  const auto vz = [](double z, double x) { return 1.0 + z + 0.1 * x; };
  const auto vx = [](double z, double x) { return -0.2 * z + x; };
  testing::write_fake_piv((dir / "piv.h5").string(), 0.1, 0.4, vz, vx, 0.01);
  const PivSurface p = read_piv_surface((dir / "piv.h5").string());
  ASSERT_TRUE(std::is_sorted(p.vz.grid.x.begin(), p.vz.grid.x.end()));
  EXPECT_EQ(p.pairs, 3u);
  for (std::size_t iz = 0; iz < p.vz.grid.z.size(); ++iz) {
    for (std::size_t ix = 0; ix < p.vz.grid.x.size(); ++ix) {
      const double z = p.vz.grid.z[iz], x = p.vz.grid.x[ix];
      EXPECT_DOUBLE_EQ(p.vz.at(iz, ix), vz(z, x));
      EXPECT_DOUBLE_EQ(p.vx.at(iz, ix), vx(z, x));
    }
  }
  EXPECT_EQ(p.vz.sigma.size(), p.vz.value.size());
}

TEST(Inputs, DemTruthAndItsSensorLines) {
  TempDir dir;
  const auto bed = [](double z, double x) { return 0.006 + 0.01 * z - 0.05 * x; };
  testing::write_fake_dem((dir / "m.h5").string(), {}, bed, [](double, double) { return 1.5; });
  const DemTruth t = read_dem_truth((dir / "m.h5").string());
  EXPECT_DOUBLE_EQ(*t.chute.width_m, 0.08);
  EXPECT_DOUBLE_EQ(t.diameter_m, 0.003);
  ASSERT_EQ(t.sensor_x_m.size(), 3u);
  // §3.3: 0.015, 0.045 and 0.065 m from the left (+x) wall of the 0.08 m chute.
  EXPECT_NEAR(t.sensor_x_m[0], 0.025, 1e-12);
  EXPECT_NEAR(t.sensor_x_m[1], -0.005, 1e-12);
  EXPECT_NEAR(t.sensor_x_m[2], -0.025, 1e-12);
  EXPECT_DOUBLE_EQ(t.sensor_height[2].at(4, 0), bed(t.bed_height.grid.z[4], -0.025) + 0.0015);
  EXPECT_DOUBLE_EQ(t.surface_vz.at(3, 2), 1.5);
}

TEST(Inputs, WrongFilesAreRefusedByName) {
  TempDir dir;
  testing::write_fake_dem((dir / "m.h5").string(), {}, [](double, double) { return 0.006; },
                          [](double, double) { return 1.5; });
  try {
    read_ptv_surface((dir / "m.h5").string());
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(e.problem().find("not a PTV fields file of chutelab ptv fields, but a DEM file"),
              std::string::npos)
        << e.problem();
  }
  try {
    read_dem_truth((dir / "nothing.h5").string());
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(e.input(), (dir / "nothing.h5").string());
  }
  {
    H5Writer out((dir / "piv_px.h5").string());  // a PIV run without --dt and --scale
    out.write<double>("grid/x", {1.0}, {1}, {"px", ""});
    out.write<std::int64_t>("pairs/frame_a", {0}, {1}, {"", ""});
    out.commit();
  }
  try {
    read_piv_surface((dir / "piv_px.h5").string());
    FAIL();
  } catch (const UserError& e) {
    EXPECT_NE(e.problem().find("velocity/mean_vz"), std::string::npos) << e.problem();
  }
}

TEST(Inputs, SensorLogsAverageEachSensor) {
  TempDir dir;
  std::ofstream(dir / "s.csv") << "t,z,x,height\n0,0.3,0.025,0.010\n0,0.3,-0.025,0.020\n"
                                  "1,0.3,0.025,0.012\n1,0.3,-0.025,0.020\n2,0.3,0.025,0.014\n";
  const SensorLog log = read_sensor_log((dir / "s.csv").string());
  ASSERT_EQ(log.sensors.size(), 2u);
  const auto& left = log.sensors[1].x_m > 0 ? log.sensors[1] : log.sensors[0];
  EXPECT_NEAR(left.mean_m, 0.012, 1e-15);
  EXPECT_EQ(left.samples, 3u);
  EXPECT_NEAR(left.sigma_m, 0.002 / std::sqrt(3.0), 1e-15);  // std 0.002 over √3
  std::ofstream(dir / "bad.csv") << "t,z,x,h\n0,0.3,0.025,0.010\n";
  EXPECT_THROW(read_sensor_log((dir / "bad.csv").string()), UserError);
}

// The comparisons of hand-made inputs that differ by known constants.
TEST(CompareInputs, KnownOffsetsAndMaskedColumns) {
  TempDir dir;
  const auto dry_right = [](double, double x) {  // the model's bed runs dry at x < −0.02
    return x < -0.02 ? std::numeric_limits<double>::quiet_NaN() : 0.006;
  };
  testing::write_fake_dem((dir / "m.h5").string(), {}, dry_right,
                          [](double, double) { return 1.5; });
  testing::write_fake_piv((dir / "piv.h5").string(), 0.05, 0.45,
                          [](double, double) { return 1.53; }, [](double, double) { return 0.0; },
                          0.01);
  testing::write_fake_ptv((dir / "f.h5").string(), 0.5, 0.08, [](double, double) { return 0.0055; },
                          [](double, double) { return 1.48; }, 0.02);
  ValidateInputs in{read_dem_truth((dir / "m.h5").string()),
                    read_piv_surface((dir / "piv.h5").string()),
                    0,
                    read_ptv_surface((dir / "f.h5").string()),
                    {}};
  const auto cs = compare_inputs(in, ValidateOptions{});
  const auto find = [&](const std::string& id) {
    for (const auto& c : cs) {
      if (c.id == id) return c.metrics;
    }
    ADD_FAILURE() << id;
    return Metrics{};
  };
  EXPECT_NEAR(find("surface_vz_piv_dem").bias, 0.03, 1e-12);
  EXPECT_NEAR(find("surface_vz_piv_dem").rms, 0.03, 1e-12);
  EXPECT_NEAR(find("surface_vz_ptv_dem").bias, -0.02, 1e-12);
  EXPECT_NEAR(find("surface_vz_piv_ptv").bias, 0.05, 1e-12);
  // PIV σ 0.01 and PTV σ 0.02: 0.05 is beyond 2·√(0.01² + 0.02²) = 0.045 everywhere.
  EXPECT_DOUBLE_EQ(find("surface_vz_piv_ptv").within_2sigma, 0.0);
  const Metrics bed = find("bed_height_ptv_dem");
  EXPECT_NEAR(bed.bias, -0.0005, 1e-12);
  // The model's dry columns are counted where PTV sees a bed, never compared.
  EXPECT_GT(bed.measured_only, 0u);
  EXPECT_EQ(bed.reference_only, 0u);
  EXPECT_NEAR(find("centreline_vz_ptv_dem").bias, -0.02, 1e-12);
  EXPECT_GT(find("centreline_vz_ptv_dem").compared, 40u);
}

// PTV fields on one column across the whole chute (ptv fields --columns 50x1): the model's
// columns are averaged onto it.
TEST(CompareInputs, OneColumnAcrossTheChute) {
  TempDir dir;
  testing::write_fake_dem((dir / "m.h5").string(), {}, [](double, double) { return 0.006; },
                          [](double z, double x) { return 1.5 + z + x; });
  testing::write_fake_ptv((dir / "f.h5").string(), 0.5, 0.08, [](double, double) { return 0.006; },
                          [](double z, double) { return 1.48 + z; }, 0.02, 0.08);
  ValidateInputs in{read_dem_truth((dir / "m.h5").string()),
                    {},
                    0,
                    read_ptv_surface((dir / "f.h5").string()),
                    {}};
  ASSERT_EQ(in.ptv->vz.grid.x.size(), 1u);
  for (const auto& c : compare_inputs(in, ValidateOptions{})) {
    if (c.id != "surface_vz_ptv_dem") continue;
    EXPECT_EQ(c.metrics.compared, 50u);
    // The model's 5 mm columns pair up inside each 10 mm PTV column, so their mean is at its
    // centre, and its x columns lie symmetric about 0: exactly −0.02.
    EXPECT_NEAR(c.metrics.bias, -0.02, 1e-12);
    return;
  }
  FAIL() << "no PTV comparison";
}

}  // namespace
}  // namespace chutelab::validate
