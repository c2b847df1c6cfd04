// chutelab ptv as a user runs it: synth calib → calib → synth ptv → ptv → ptv fields, with the
// CSV contracts (track,frame,x,y,z and camera,frame,x,y) and the tracks file readable by info.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "../core/test_dir.hpp"
#include "chutelab/core/csv.hpp"
#include "chutelab/core/hdf5.hpp"
#include "run_program.hpp"

namespace chutelab {
namespace {

using testing::run_chutelab;
using testing::TempDir;

TEST(PtvCli, SynthCalibratedSequenceToTracksAndFields) {
  TempDir dir;
  const std::string rig = std::string(CHUTELAB_SOURCE_DIR) + "/examples/synth_ptv_rig.toml";
  std::string err;
  ASSERT_EQ(run_chutelab("synth calib " + rig + " --out " + (dir / "views").string(), &err), 0)
      << err;
  ASSERT_EQ(run_chutelab("calib " + (dir / "views" / "manifest.toml").string() + " --out " +
                             (dir / "calib.h5").string() + " --no-figures",
                         &err),
            0)
      << err;
  ASSERT_EQ(run_chutelab("synth ptv " + rig + " --out " + (dir / "seq").string(), &err), 0) << err;
  std::string cams;
  for (const char* c : {"upstream", "middle", "downstream"})
    cams += std::string(" --cam ") + c + "='" + (dir / "seq" / c).string() + "/*.png'";
  ASSERT_EQ(
      run_chutelab("ptv --calib " + (dir / "calib.h5").string() + cams + " --fps 2000 --out " +
                       (dir / "tracks.h5").string() + " --csv " + (dir / "tracks.csv").string() +
                       " --particles-csv " + (dir / "particles.csv").string(),
                   &err),
      0)
      << err;
  // The contract's columns, in order; frames from 0 within the 40 given.
  const CsvTable tracks = read_csv(dir / "tracks.csv", {"track", "frame", "x", "y", "z"});
  ASSERT_GT(tracks.rows.size(), 1000u);
  for (std::size_t r = 0; r < tracks.rows.size(); ++r) {
    EXPECT_GE(tracks.number(r, 1), 0.0);
    EXPECT_LT(tracks.number(r, 1), 40.0);
    EXPECT_LT(std::abs(tracks.number(r, 2)), 0.04);  // inside the chute's walls
    EXPECT_GT(tracks.number(r, 3), 0.0);             // above the base
  }
  std::ifstream csv(dir / "tracks.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "track,frame,x,y,z");
  std::ifstream parts(dir / "particles.csv");
  std::getline(parts, header);
  EXPECT_EQ(header, "camera,frame,x,y");
  std::getline(parts, header);
  EXPECT_TRUE(header.rfind("upstream,0,", 0) == 0 || header.rfind("middle,0,", 0) == 0 ||
              header.rfind("downstream,0,", 0) == 0)
      << header;
  ASSERT_EQ(run_chutelab("ptv fields " + (dir / "tracks.h5").string() + " --out " +
                             (dir / "fields.h5").string() + " --columns 50x3 --cells 50x4x200",
                         &err),
            0)
      << err;
  const H5Reader f(dir / "fields.h5");
  EXPECT_EQ(f.attribute_string("/", "format"), "chutelab-ptv-fields 1");
  EXPECT_EQ(f.shape("velocity/mean"), (std::vector<std::size_t>{50, 3, 3}));
  EXPECT_EQ(f.shape("bed_height/filtered"), (std::vector<std::size_t>{50, 4}));
  ASSERT_EQ(run_chutelab(
                "info " + (dir / "tracks.h5").string() + " > " + (dir / "info.txt").string(), &err),
            0)
      << err;
  EXPECT_NE(testing::read_text(dir / "info.txt").find("position"), std::string::npos);
}

}  // namespace
}  // namespace chutelab
