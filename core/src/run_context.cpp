#include "chutelab/core/run_context.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <thread>

namespace chutelab {
namespace {
RunContext& mutable_context() {
  static RunContext context;
  return context;
}
}  // namespace

std::optional<std::string> thread_count_error(long long threads) {
  const long long cores = std::max(1u, std::thread::hardware_concurrency());
  if (threads >= 1 && threads <= 4 * cores) return std::nullopt;
  return std::to_string(threads) + " threads: give 1 to " + std::to_string(4 * cores) +
         " (4 x the " + std::to_string(cores) + " cores)";
}

void set_run_context(RunContext context) {
  if (context.threads > 0) omp_set_num_threads(context.threads);
  mutable_context() = std::move(context);
}

const RunContext& run_context() {
  return mutable_context();
}

int thread_count() {
  return omp_get_max_threads();
}

double physical_memory_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), size = ::sysconf(_SC_PAGE_SIZE);
  return pages > 0 && size > 0 ? static_cast<double>(pages) * static_cast<double>(size) : 0.0;
}

std::string utc_timestamp() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace chutelab
