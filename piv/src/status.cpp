#include "chutelab/piv/status.hpp"

namespace chutelab::piv {

std::string describe_status(std::uint32_t status) {
  if (status == 0) return "valid";
  static constexpr std::pair<std::uint32_t, const char*> kNames[] = {
      {kMasked, "masked"},
      {kNoPeak, "no peak"},
      {kFailedMedian, "failed median"},
      {kFailedPeakRatio, "failed peak ratio"},
      {kFailedCorrelation, "failed correlation"},
      {kOutOfLimits, "out of limits"},
      {kReplaced, "replaced"},
  };
  std::string s;
  for (const auto& [bit, name] : kNames) {
    if (status & bit) s += (s.empty() ? "" : ", ") + std::string(name);
  }
  return s;
}

}  // namespace chutelab::piv
