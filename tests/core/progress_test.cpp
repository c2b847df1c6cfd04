#include "chutelab/core/progress.hpp"

#include <gtest/gtest.h>

#include <sstream>

namespace chutelab {
namespace {

TEST(Progress, LineGivesFractionRateAndEta) {
  // 120 of 1500 in 2 s: 60 pairs/s, 1380 left → 23 s.
  EXPECT_EQ(format_progress("piv", 120, 1500, "pairs", 2.0),
            "piv: 120/1500 pairs (8.0%), 60 pairs/s, ETA 23 s");
  EXPECT_EQ(format_progress("dem", 10, 10, "steps", 4.0),
            "dem: 10/10 steps (100.0%), 2.5 steps/s, took 4 s");
  EXPECT_EQ(format_progress("x", 0, 5, "frames", 0.0), "x: 0/5 frames (0.0%)");
}

TEST(Progress, DurationsReadNaturally) {
  EXPECT_EQ(format_duration(14.4), "14 s");
  EXPECT_EQ(format_duration(185), "3 min 05 s");
  EXPECT_EQ(format_duration(7620), "2 h 07 min");
  EXPECT_EQ(format_duration(-1), "?");
}

TEST(Progress, LogModePrintsLinesAndAFinalOne) {
  std::ostringstream out;
  {
    Progress p("synth", 3, "frames", &out, /*terminal=*/false, /*interval_s=*/0.0);
    for (int k = 0; k < 3; ++k) p.advance();
  }
  const std::string s = out.str();
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 4) << s;  // 3 advances + the final line
  EXPECT_NE(s.find("synth: 3/3 frames (100.0%)"), std::string::npos);
  EXPECT_EQ(s.find('\r'), std::string::npos);
}

TEST(Progress, TerminalModeRedrawsOneLine) {
  std::ostringstream out;
  {
    Progress p("synth", 2, "frames", &out, /*terminal=*/true, /*interval_s=*/0.0);
    p.advance(2);
  }
  const std::string s = out.str();
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 1) << s;
  EXPECT_EQ(s.front(), '\r');
}

TEST(Progress, SilentWithoutStream) {
  Progress p("x", 1, "y", nullptr, false, 0.0);
  p.advance();
  EXPECT_EQ(p.done(), 1u);
}

}  // namespace
}  // namespace chutelab
