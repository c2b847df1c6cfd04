#pragma once
// Robust statistics shared by detection, indexing and the fits.
#include <vector>

namespace chutelab::calib {

// A residual below this is measurement noise or model error, never a dot taken for another (a
// pitch, ~16 px) or two blobs run together (~1 px): outlier rejection never goes beneath it.
inline constexpr double kOutlierFloorPx = 0.1;

// The median (the upper one of an even count); 0 for none.
double median(std::vector<double> values);

// σ of a zero-centred sample from its median absolute value (1.4826 · MAD for a Gaussian).
double robust_sigma(std::vector<double> values);

}  // namespace chutelab::calib
