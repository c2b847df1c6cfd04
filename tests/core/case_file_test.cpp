#include "chutelab/core/case_file.hpp"

#include <gtest/gtest.h>

#include <numbers>

#include "chutelab/core/error.hpp"

namespace chutelab {
namespace {

// Runs body and returns the full UserError text ("problem (input)"), or "" if nothing threw.
template <class F>
std::string user_error_of(F&& body) {
  try {
    body();
  } catch (const UserError& e) {
    return e.what();
  }
  return "";
}

constexpr const char* kCase = R"(# a DEM case
[dem]
dt = 2.5e-6
duration = 6
threads_hint = 2
name = "chute30"
periodic = true
inclination = 30
omega = 16

[dem.contact]
kn = 1.0e5
mu = 0.5
en = [0.9, 0.8]

[[species]]
diameter = 0.003

[[species]]
diameter = 0.002
)";

TEST(CaseFile, TypedGettersConvertUnitsOnce) {
  const CaseFile file = CaseFile::parse(kCase, "case.toml");
  const CaseSection dem = file.root().section("dem");
  EXPECT_EQ(dem.number("dt", Range::positive()), 2.5e-6);
  EXPECT_EQ(dem.number("duration", 1.0, Range::positive()), 6.0);  // integer accepted as number
  EXPECT_EQ(dem.integer("threads_hint", 1, Range::at_least(1)), 2);
  EXPECT_EQ(dem.string("name", "x"), "chute30");
  EXPECT_TRUE(dem.boolean("periodic", false));
  EXPECT_NEAR(dem.angle_deg("inclination", 0, Range::closed(0, 90)), std::numbers::pi / 6, 1e-15);
  EXPECT_NEAR(dem.rate_rpm("omega", 0, Range::any()), 16 * 2 * std::numbers::pi / 60, 1e-15);
  EXPECT_EQ(dem.number("missing", 7.0), 7.0);
  const CaseSection contact = dem.section("contact");
  EXPECT_EQ(contact.number("kn", Range::positive()), 1e5);
  EXPECT_EQ(contact.number("mu", Range::non_negative()), 0.5);
  EXPECT_EQ(contact.numbers("en", {}, Range::closed(0, 1)), (std::vector<double>{0.9, 0.8}));
  const auto species = file.root().sections("species");
  ASSERT_EQ(species.size(), 2u);
  EXPECT_EQ(species[0].number("diameter", Range::positive()), 0.003);
  EXPECT_EQ(species[1].number("diameter", Range::positive()), 0.002);
  EXPECT_EQ(species[1].key_path("diameter"), "species[1].diameter");
  EXPECT_NO_THROW(file.reject_unknown_keys());
}

TEST(CaseFile, EveryEntryOfAnArrayOfTablesIsChecked) {
  const CaseFile file = CaseFile::parse(kCase, "case.toml");
  file.root().section("dem");  // the whole [dem] table is read elsewhere; skip its keys here
  const auto species = file.root().sections("species");
  species[1].number("diameter", Range::positive());
  EXPECT_THROW(file.reject_unknown_keys(), UserError);
}

TEST(CaseFile, UnknownKeyNamesTheDottedKeyAndLine) {
  const CaseFile file =
      CaseFile::parse("[dem]\ndt = 1e-6\n[dem.contact]\nmu = 0.5\nmu_pw = 0.3\n", "case.toml");
  const auto dem = file.root().section("dem");
  dem.number("dt", Range::positive());
  dem.section("contact").number("mu", 0.4);
  EXPECT_EQ(user_error_of([&] { file.reject_unknown_keys(); }),
            "unknown key 'dem.contact.mu_pw' (case.toml:5)");
}

TEST(CaseFile, UnknownKeysInsideArraysOfTablesAndUnreadSections) {
  const CaseFile file = CaseFile::parse(
      "[[species]]\ndiameter = 1\n[[species]]\ndiamter = 2\n[piv]\nx = 1\n", "c.toml");
  for (const auto& s : file.root().sections("species")) s.number("diameter", 1.0);
  EXPECT_EQ(user_error_of([&] { file.reject_unknown_keys(); }),
            "unknown key 'species[1].diamter' (c.toml:4)");
  const CaseFile file2 = CaseFile::parse("[piv]\nx = 1\n", "c.toml");
  EXPECT_EQ(user_error_of([&] { file2.reject_unknown_keys(); }), "unknown key 'piv' (c.toml:1)");
}

TEST(CaseFile, WrongTypeSaysWhatWasExpected) {
  const CaseFile file = CaseFile::parse("[dem]\ndt = \"fast\"\nn = 1.5\nflag = 1\n", "case.toml");
  const auto dem = file.root().section("dem");
  EXPECT_EQ(user_error_of([&] { dem.number("dt", 1.0); }),
            "key 'dem.dt' must be a number, not a string (case.toml:2)");
  EXPECT_EQ(user_error_of([&] { dem.integer("n", 1); }),
            "key 'dem.n' must be an integer, not a float (case.toml:3)");
  EXPECT_EQ(user_error_of([&] { dem.boolean("flag", false); }),
            "key 'dem.flag' must be true or false, not an integer (case.toml:4)");
  EXPECT_EQ(user_error_of([&] { file.root().section("dem").section("dt"); }),
            "key 'dem.dt' must be a table, not a string (case.toml:2)");
}

TEST(CaseFile, OutOfRangeNamesTheAllowedRange) {
  const CaseFile file =
      CaseFile::parse("[dem]\ndiameter = -0.003\nen = 1.5\nmode = \"fast\"\n", "case.toml");
  const auto dem = file.root().section("dem");
  EXPECT_EQ(user_error_of([&] { dem.number("diameter", Range::positive()); }),
            "key 'dem.diameter' = -0.003 is outside the allowed range (0, inf) (case.toml:2)");
  EXPECT_EQ(user_error_of([&] { dem.number("en", 0.5, Range::closed(0, 1)); }),
            "key 'dem.en' = 1.5 is outside the allowed range [0, 1] (case.toml:3)");
  EXPECT_EQ(user_error_of([&] {
              dem.string("mode", "a", {"verlet", "euler"});
            }),
            "key 'dem.mode' = 'fast' is not one of: verlet, euler (case.toml:4)");
  EXPECT_EQ(user_error_of([&] { dem.number("kn", Range::positive()); }),
            "missing key 'dem.kn' (case.toml)");
}

TEST(CaseFile, SyntaxErrorsNameLineAndColumn) {
  const std::string msg = user_error_of([] { CaseFile::parse("[dem]\ndt = = 3\n", "bad.toml"); });
  EXPECT_NE(msg.find("(bad.toml:2:"), std::string::npos) << msg;
  EXPECT_EQ(user_error_of([] { CaseFile::load("/nonexistent/case.toml"); }),
            "no such file (/nonexistent/case.toml)");
}

TEST(Range, ContainsAndPrints) {
  EXPECT_FALSE(Range::positive().contains(0.0));
  EXPECT_TRUE(Range::non_negative().contains(0.0));
  EXPECT_FALSE(Range::half_open(0, 1).contains(1.0));
  EXPECT_FALSE(Range::any().contains(std::nan("")));
  EXPECT_EQ(Range::half_open(0, 1).to_string(), "[0, 1)");
  EXPECT_EQ(format_number(0.1), "0.1");
  EXPECT_EQ(format_number(2.5e-6), "2.5e-06");
}

}  // namespace
}  // namespace chutelab
