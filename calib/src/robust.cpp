#include "chutelab/calib/robust.hpp"

#include <algorithm>
#include <cmath>

namespace chutelab::calib {

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

double robust_sigma(std::vector<double> values) {
  for (double& v : values) v = std::abs(v);
  return 1.4826 * median(std::move(values));
}

}  // namespace chutelab::calib
