#pragma once
// Robust scale of residuals, shared by the fits.
#include <vector>

namespace chutelab::calib {

// σ of a zero-centred sample from its median absolute value (1.4826 · MAD for a Gaussian).
double robust_sigma(std::vector<double> values);

}  // namespace chutelab::calib
