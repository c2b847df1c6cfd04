#include "chutelab/piv/options.hpp"

#include <gtest/gtest.h>

namespace chutelab::piv {
namespace {

TEST(PivOptions, DefaultsAreValid) {
  EXPECT_EQ(PivOptions{}.validate(), std::nullopt);
}

TEST(PivOptions, BadValuesNameTheFieldAndRule) {
  PivOptions o;
  o.passes = {{32, 0.5}, {15, 0.5}};
  EXPECT_EQ(o.validate(), "passes[1].window = 15 is odd: windows must be even");
  o.passes = {{0, 0.5}};
  EXPECT_EQ(o.validate(), "passes[0].window = 0 is too small: windows are at least 8 px");
  o.passes = {{32, 1.0}};
  EXPECT_EQ(o.validate(), "passes[0].overlap = 1 must be in [0, 1)");
  o = PivOptions{};
  o.validation.min_peak_ratio = 0.5;
  EXPECT_EQ(o.validate(), "min_peak_ratio = 0.5 must be ≥ 1 (1 disables)");
}

TEST(PivOptions, EnumsRoundTripThroughStrings) {
  for (auto v : {Interpolation::bspline5, Interpolation::bspline3, Interpolation::bicubic}) {
    EXPECT_EQ(interpolation_from_string(to_string(v)), v);
  }
  for (auto v : {CorrelationMode::circular, CorrelationMode::linear}) {
    EXPECT_EQ(correlation_mode_from_string(to_string(v)), v);
  }
  for (auto v : {Replacement::median, Replacement::inverse_distance}) {
    EXPECT_EQ(replacement_from_string(to_string(v)), v);
  }
  for (auto v : {DryMask::off, DryMask::pair, DryMask::sequence}) {
    EXPECT_EQ(dry_mask_from_string(to_string(v)), v);
  }
  EXPECT_EQ(interpolation_from_string("lanczos"), std::nullopt);
}

}  // namespace
}  // namespace chutelab::piv
