#include "chutelab/calib/robust.hpp"

#include <algorithm>
#include <cmath>

namespace chutelab::calib {

double robust_sigma(std::vector<double> values) {
  if (values.empty()) return 0.0;
  for (double& v : values) v = std::abs(v);
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return 1.4826 * *mid;
}

}  // namespace chutelab::calib
