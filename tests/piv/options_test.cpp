#include "chutelab/piv/options.hpp"

#include <gtest/gtest.h>

#include <limits>

namespace chutelab::piv {
namespace {

TEST(PivOptions, DefaultsAreValid) {
  EXPECT_EQ(PivOptions{}.validate(), std::nullopt);
}

TEST(PivOptions, BadValuesNameTheFieldAndRule) {
  const auto error = [](const PivOptions& o) {
    const auto e = o.validate();
    return e ? e->field + ": " + e->problem : std::string();
  };
  PivOptions o;
  o.passes = {{32, 0.5}, {15, 0.5}};
  EXPECT_EQ(error(o), "passes[1].window: 15 is odd: windows must be even");
  o.passes = {{0, 0.5}};
  EXPECT_EQ(error(o), "passes[0].window: 0 is too small: windows are at least 8 px");
  o.passes = {{32, 1.0}};
  EXPECT_EQ(error(o), "passes[0].overlap: 1 must be in [0, 1)");
  o = PivOptions{};
  o.validation.min_peak_ratio = 0.5;
  EXPECT_EQ(error(o), "validation.min_peak_ratio: 0.5 must be finite and ≥ 1 (1 disables)");
  o = PivOptions{};
  o.validation.median.keep_correlation = 1.5;
  EXPECT_EQ(error(o), "validation.median.keep_correlation: 1.5 must be in [0, 1] (0 disables)");
  o = PivOptions{};
  o.preprocess.highpass_sigma_px = 1e6;  // would need gigabytes for the blur kernel
  EXPECT_EQ(o.validate()->field, "preprocess.highpass_sigma_px");
  o = PivOptions{};
  o.validation.u_min_px = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(o.validate()->field, "validation.limits");
}

TEST(PivOptions, EnumsRoundTripThroughTheirNameTable) {
  for (auto v : {Interpolation::bspline5, Interpolation::bspline3, Interpolation::bicubic}) {
    EXPECT_EQ(enum_from_string<Interpolation>(to_string(v)), v);
  }
  for (auto v : {CorrelationMode::circular, CorrelationMode::linear}) {
    EXPECT_EQ(enum_from_string<CorrelationMode>(to_string(v)), v);
  }
  for (auto v : {Replacement::local_fit, Replacement::median, Replacement::inverse_distance}) {
    EXPECT_EQ(enum_from_string<Replacement>(to_string(v)), v);
  }
  for (auto v : {DryMask::off, DryMask::pair, DryMask::sequence}) {
    EXPECT_EQ(enum_from_string<DryMask>(to_string(v)), v);
  }
  for (auto v : {Background::off, Background::min, Background::mean}) {
    EXPECT_EQ(enum_from_string<Background>(to_string(v)), v);
  }
  EXPECT_EQ(enum_from_string<Interpolation>("lanczos"), std::nullopt);
  EXPECT_THROW(parse_enum<Interpolation>("lanczos", "--interpolation"), UserError);
  EXPECT_EQ(enum_choices<Background>(), "off, min, mean");
}

}  // namespace
}  // namespace chutelab::piv
