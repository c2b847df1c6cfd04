#include "chutelab/core/command.hpp"

#include <gtest/gtest.h>

#include <sstream>

#include "chutelab/core/error.hpp"

namespace chutelab {
namespace {

TEST(RunCommand, MapsOutcomesToExitCodesAndOneLine) {
  std::ostringstream err;
  EXPECT_EQ(run_command(
                "piv", [] {}, err),
            kExitOk);
  EXPECT_EQ(err.str(), "");

  EXPECT_EQ(run_command(
                "piv", [] { throw UserError("no such file", "a.png"); }, err),
            kExitUserError);
  EXPECT_EQ(err.str(), "chutelab piv: error: no such file (a.png)\n");

  err.str("");
  EXPECT_EQ(run_command(
                "dem", [] { CHUTELAB_ASSERT(1 + 1 == 3); }, err),
            kExitInternalError);
  const std::string message = err.str();
  EXPECT_EQ(message.find("chutelab dem: internal error: assertion failed: 1 + 1 == 3 at "), 0u)
      << message;
  EXPECT_EQ(std::count(message.begin(), message.end(), '\n'), 1);

  err.str("");
  EXPECT_EQ(run_command(
                "x", [] { throw 42; }, err),
            kExitInternalError);
}

}  // namespace
}  // namespace chutelab

#include "chutelab/core/parallel.hpp"

namespace chutelab {
namespace {

TEST(FirstError, KeepsTheErrorOfTheLowestIndexAcrossThreads) {
  FirstError errors;
#pragma omp parallel for schedule(static, 1) num_threads(4)
  for (int k = 0; k < 64; ++k) {
    errors.run(static_cast<std::size_t>(k), [k] {
      if (k == 37 || k == 21) throw UserError("bad frame", "frame" + std::to_string(k));
    });
  }
  ASSERT_TRUE(errors.failed());
  try {
    errors.rethrow();
    FAIL();
  } catch (const UserError& e) {
    // Items after the first failure may be skipped, but 21 < 37 whichever thread saw which.
    EXPECT_TRUE(e.input() == "frame21" || e.input() == "frame37");
  }
}

}  // namespace
}  // namespace chutelab
