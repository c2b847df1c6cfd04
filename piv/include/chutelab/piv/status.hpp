#pragma once
// Why a PIV vector is what it is: a bitmask per node (fluidimage keeps the same record). 0 means
// a valid, measured vector. The CSV `flag` condenses it: 0 valid, 1 replaced, 2 masked/no data.

#include <cstdint>
#include <string>
#include <utility>

namespace chutelab::piv {

enum StatusBit : std::uint32_t {
  kMasked = 1u << 0,             // static mask or dry region: not analysed, never filled
  kNoPeak = 1u << 1,             // no usable correlation: flat window or peak on the plane border
  kFailedMedian = 1u << 2,       // normalised median test
  kFailedPeakRatio = 1u << 3,    // first/second peak ratio below the threshold
  kFailedCorrelation = 1u << 4,  // correlation coefficient of the peak below the threshold
  kOutOfLimits = 1u << 5,        // outside the global displacement limits
  kReplaced = 1u << 6,           // value interpolated from valid neighbours
};

// Any reason for which a measured vector is not trusted.
inline constexpr std::uint32_t kRejected =
    kNoPeak | kFailedMedian | kFailedPeakRatio | kFailedCorrelation | kOutOfLimits;

inline bool is_valid(std::uint32_t status) {
  return status == 0;
}
inline bool is_masked(std::uint32_t status) {
  return (status & kMasked) != 0;
}
// Valid or replaced: a vector that carries a usable value.
inline bool has_value(std::uint32_t status) {
  return status == 0 || ((status & kReplaced) != 0 && (status & kMasked) == 0);
}

// The CSV flag (DESIGN.md): 0 valid, 1 replaced, 2 masked or no value at all.
inline std::uint8_t csv_flag(std::uint32_t status) {
  if (status == 0) return 0;
  if (has_value(status)) return 1;
  return 2;
}

// "failed median, replaced": for messages and `chutelab info`.
std::string describe_status(std::uint32_t status);

}  // namespace chutelab::piv
