#include "chutelab/dem/work_split.hpp"

#include <omp.h>

#include <algorithm>

namespace chutelab::dem {

std::size_t force_chunks(std::size_t n) {
  return std::clamp<std::size_t>(n / 2048, 1, 16);
}

void WorkSplit::reset(std::size_t n) {
  const int threads = n > kParallelMin ? omp_get_max_threads() : 1;
  const std::size_t chunks = force_chunks(n);
  if (first.size() == static_cast<std::size_t>(threads) + 1 && first.back() == chunks) return;
  const auto T = static_cast<std::size_t>(std::min<std::size_t>(threads, chunks));
  first.resize(T + 1);
  for (std::size_t t = 0; t <= T; ++t) first[t] = chunks * t / T;
  seconds.assign(T, 0.0);
  last.assign(T, 0.0);
  bounds.resize(T + 1);
}

const std::vector<std::size_t>& WorkSplit::thread_bounds(std::size_t n) {
  for (std::size_t t = 0; t < bounds.size(); ++t) bounds[t] = chunk_begin(n, first[t]);
  return bounds;
}

// The times are smoothed over steps, and the split changes no result (forces are summed by
// chunk), only who computes what.
void WorkSplit::balance() {
  constexpr double kSmoothing = 0.2;
  for (std::size_t t = 0; t < last.size(); ++t) seconds[t] += kSmoothing * (last[t] - seconds[t]);
  for (std::size_t t = 0; t + 1 < last.size(); ++t) {
    const std::size_t a = first[t + 1] - first[t];
    const std::size_t b = first[t + 2] - first[t + 1];
    const double ta = seconds[t], tb = seconds[t + 1];
    if (a > 1 && ta - tb > 1.5 * ta / static_cast<double>(a)) {
      --first[t + 1];
    } else if (b > 1 && tb - ta > 1.5 * tb / static_cast<double>(b)) {
      ++first[t + 1];
    }
  }
}

}  // namespace chutelab::dem
