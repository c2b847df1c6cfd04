// The error vocabulary (fields to inputs) and the output rules: paths checked before the work,
// outputs committed together, folders staged under NAME.tmp/.
#include "chutelab/core/outputs.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "chutelab/core/error.hpp"
#include "chutelab/core/field_error.hpp"
#include "test_dir.hpp"

namespace chutelab {
namespace {

using chutelab::testing::TempDir;

constexpr FieldInput kTable[] = {
    {"passes", "--window"}, {"passes.overlap", "--overlap"}, {"units.dt_s", "--dt"}};

TEST(FieldError, IndexedFieldsMatchTheirPatternAndTheLongestEntryWins) {
  EXPECT_EQ(field_pattern("passes[1].window"), "passes.window");
  EXPECT_EQ(field_pattern("contact[glass,steel].kn"), "contact.kn");
  EXPECT_EQ(input_for_field("passes[1].window", kTable), "--window");  // by its prefix
  EXPECT_EQ(input_for_field("passes[0].overlap", kTable), "--overlap");
  EXPECT_EQ(input_for_field("units.dt_s", kTable), "--dt");
  EXPECT_EQ(input_for_field("units.dt", kTable), std::nullopt);  // no partial words
  try {
    throw_field_error({"passes[1].window", "15 is odd"}, kTable, "");
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(std::string(e.what()), "passes[1].window: 15 is odd (--window)");
  }
  try {
    with_field_inputs(kTable, [] { throw FieldUserError({"units.dt_s", "inf must be finite"}); });
    FAIL();
  } catch (const UserError& e) {
    EXPECT_EQ(std::string(e.what()), "inf must be finite (--dt)");
  }
}

TEST(Outputs, PathsAreCheckedBeforeTheWork) {
  TempDir dir;
  std::ofstream(dir / "in.png") << "x";
  std::filesystem::create_directories(dir / "folder.h5");
  std::filesystem::create_directories(dir / "sub");
  const auto check = [&](const std::filesystem::path& out) {
    const auto e = check_output_files({{dir / "in.png", "frame_a"}},
                                      {{out, "out_h5"}, {dir / "other.csv", "out_csv"}});
    return e ? e->problem : std::string();
  };
  EXPECT_EQ(check(dir / "ok.h5"), "");
  EXPECT_NE(check(dir / "in.png").find("would overwrite an input"), std::string::npos);
  EXPECT_NE(check(dir / "sub" / ".." / "in.png").find("overwrite an input"), std::string::npos);
  EXPECT_NE(check(dir / "other.csv").find("another output"), std::string::npos);
  EXPECT_NE(check(dir / "folder.h5").find("is a folder"), std::string::npos);
  EXPECT_NE(check(dir / "none" / "x.h5").find("does not exist"), std::string::npos);
  EXPECT_NE(check("/dev/null").find("not a regular file"), std::string::npos);
}

TEST(Outputs, AFolderAppearsWhenPublishedAndReplacesOnlyWhenAskedTo) {
  TempDir dir;
  const auto out = dir / "frames";
  std::filesystem::create_directories(out);
  std::ofstream(out / "old.png") << "old";
  const auto error = check_output_folder({out, "out_dir"}, {false, "force"});  // not empty
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->field, "force");  // the option that would allow it
  EXPECT_FALSE(check_output_folder({out, "out_dir"}, {true, "force"}).has_value());
  {
    StagedFolder staged(out, /*replace=*/true);
    std::ofstream(staged.path() / "new.png") << "new";
    EXPECT_TRUE(std::filesystem::exists(out / "old.png"));  // untouched until published
  }  // not published: the temporary folder goes, the old one stays
  EXPECT_TRUE(std::filesystem::exists(out / "old.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "frames.tmp"));
  StagedFolder staged(out, /*replace=*/true);
  std::ofstream(staged.path() / "new.png") << "new";
  staged.publish();
  EXPECT_TRUE(std::filesystem::exists(out / "new.png"));
  EXPECT_FALSE(std::filesystem::exists(out / "old.png"));
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find("frames."), std::string::npos) << e.path();
  }
  // An input inside the folder would go with it.
  std::ofstream(out / "case.toml") << "x";
  EXPECT_TRUE(
      check_output_folder({out, "out_dir"}, {true, "force"}, {{out / "case.toml", "case_path"}})
          .has_value());
}

TEST(Outputs, ASetPublishesNothingWhenOneFails) {
  std::vector<std::string> done;
  OutputSet set;
  set.add([&] { done.push_back("finish a"); }, [&] { done.push_back("publish a"); });
  set.add([] { throw UserError("disk full", "b"); }, [&] { done.push_back("publish b"); });
  EXPECT_THROW(set.commit(), UserError);
  EXPECT_EQ(done, std::vector<std::string>{"finish a"});
}

}  // namespace
}  // namespace chutelab
