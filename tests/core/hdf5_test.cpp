#include "chutelab/core/hdf5.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "chutelab/core/error.hpp"
#include "chutelab/core/version.hpp"
#include "test_dir.hpp"

namespace chutelab {
namespace {

using chutelab::testing::TempDir;

TEST(Hdf5, DatasetsAndAttributesRoundTrip) {
  TempDir dir;
  const auto path = dir / "run.h5";
  const std::vector<double> positions = {0.1, 0.2, 0.3, 1.1, 1.2, 1.3};
  const std::vector<std::int64_t> ids = {7, 42};
  const std::vector<float> field = {1.5f, -2.25f, 3.0f, 4.0f};
  const std::vector<std::uint8_t> flags = {0, 1, 2, 0};
  {
    H5Writer out(path);
    out.write<double>("snapshots/000000/position", positions, {2, 3},
                      {"m", "particle centres, chute frame"});
    out.write<std::int64_t>("snapshots/000000/id", ids, {2}, {"", "stable particle ids"});
    out.write<float>("field/u", field, {2, 2}, {"px", "displacement"});
    out.write<std::uint8_t>("field/flag", flags, {2, 2}, {"1", "status"});
    out.set_attribute("snapshots/000000", "time", 0.25);
    out.set_attribute("/", "steps", std::int64_t{1000});
    out.write_provenance("dt = 2.5e-6\n");
    out.commit();
  }
  const H5Reader in(path);
  EXPECT_EQ(in.read<double>("snapshots/000000/position", {kAnyExtent, 3}), positions);
  EXPECT_EQ(in.read<std::int64_t>("snapshots/000000/id"), ids);
  EXPECT_EQ(in.read<float>("field/u", {2, 2}), field);
  EXPECT_EQ(in.read<std::uint8_t>("field/flag"), flags);
  EXPECT_EQ((in.shape("snapshots/000000/position")), (std::vector<std::size_t>{2, 3}));
  EXPECT_EQ(in.info("field/u").unit, "px");
  EXPECT_EQ(in.info("snapshots/000000/position").description, "particle centres, chute frame");
  EXPECT_EQ(in.attribute_double("snapshots/000000", "time"), 0.25);
  EXPECT_EQ(in.attribute_int("/", "steps"), 1000);
  EXPECT_EQ(in.attribute_string("/", "chutelab_version"), version_string());
  EXPECT_EQ(in.attribute_string("/", "parameters"), "dt = 2.5e-6\n");
  EXPECT_TRUE(in.has_attribute("/", "created_utc"));
  EXPECT_EQ(in.members("/"), (std::vector<std::string>{"field", "snapshots"}));
  const std::string listing = in.describe();
  EXPECT_NE(listing.find("position  float64 (2, 3) [m]"), std::string::npos) << listing;
}

TEST(Hdf5, EmptyDatasetRoundTrips) {
  TempDir dir;
  {
    H5Writer out(dir / "e.h5");
    out.write<double>("empty", std::vector<double>{}, {0, 3}, {"m", "nothing yet"});
    out.commit();
  }
  const H5Reader in(dir / "e.h5");
  EXPECT_TRUE(in.read<double>("empty", {0, 3}).empty());
}

TEST(Hdf5, NothingAppearsUnderTheFinalNameUntilCommit) {
  TempDir dir;
  const auto path = dir / "out.h5";
  H5Writer out(path);
  out.write<double>("x", std::vector<double>{1.0}, {1}, {"m", "x"});
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::exists(dir / "out.h5.tmp"));
  out.commit();
  EXPECT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.h5.tmp"));
}

TEST(Hdf5, AFailureBeforeCommitLeavesNoFileAndKeepsTheOldOne) {
  TempDir dir;
  const auto path = dir / "out.h5";
  const auto simulated_run = [&](bool fail) {
    H5Writer out(path);
    out.write<double>("x", std::vector<double>{fail ? 2.0 : 1.0}, {1}, {"m", "x"});
    if (fail) throw std::runtime_error("simulated crash in the middle of a run");
    out.commit();
  };
  EXPECT_THROW(simulated_run(true), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.h5.tmp"));
  simulated_run(false);
  EXPECT_THROW(simulated_run(true), std::runtime_error);
  // The earlier complete file is untouched by the failed rewrite.
  EXPECT_EQ(H5Reader(path).read<double>("x"), std::vector<double>{1.0});
}

TEST(Hdf5, TypeAndShapeMismatchesAreUserErrors) {
  TempDir dir;
  const auto path = dir / "m.h5";
  {
    H5Writer out(path);
    out.write<float>("u", std::vector<float>(6, 0.f), {2, 3}, {"px", "u"});
    out.commit();
  }
  const H5Reader in(path);
  try {
    in.read<double>("u");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(e.problem(), "dataset 'u' has type float32, expected float64");
    EXPECT_EQ(e.input(), path.string());
  }
  try {
    in.read<float>("u", {kAnyExtent, 2});
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(e.problem(), "dataset 'u' has shape (2, 3), expected (any, 2)");
  }
  try {
    in.read<float>("v");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(e.problem(), "missing dataset 'v'");
  }
  EXPECT_FALSE(in.exists("a/b/c"));
}

TEST(Hdf5, MissingOrForeignFilesAreUserErrors) {
  TempDir dir;
  EXPECT_THROW(H5Reader(dir / "none.h5"), UserError);
  std::ofstream(dir / "text.h5") << "plain text";
  try {
    H5Reader reader(dir / "text.h5");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(e.problem(), "not an HDF5 file");
  }
  EXPECT_THROW(H5Writer(dir / "no_such_dir" / "x.h5"), UserError);
}

}  // namespace
}  // namespace chutelab
