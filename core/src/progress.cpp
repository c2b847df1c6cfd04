#include "chutelab/core/progress.hpp"

#include <exception>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <iostream>

#include "chutelab/core/run_context.hpp"

namespace chutelab {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto s = static_cast<long long>(std::llround(seconds));
  char buf[48];
  if (s < 60) {
    std::snprintf(buf, sizeof buf, "%lld s", s);
  } else if (s < 3600) {
    std::snprintf(buf, sizeof buf, "%lld min %02lld s", s / 60, s % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lld h %02lld min", s / 3600, (s % 3600) / 60);
  }
  return buf;
}

std::string format_progress(const std::string& label, std::uint64_t done, std::uint64_t total,
                            const std::string& unit, double elapsed_s) {
  char buf[256];
  const double rate = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
  std::string line = label + ": " + std::to_string(done) + "/" + std::to_string(total) + " " + unit;
  if (total > 0) {
    std::snprintf(buf, sizeof buf, " (%.1f%%)", 100.0 * static_cast<double>(done) / total);
    line += buf;
  }
  if (rate > 0) {
    std::snprintf(buf, sizeof buf, ", %.3g %s/s", rate, unit.c_str());
    line += buf;
    if (done < total) line += ", ETA " + format_duration(static_cast<double>(total - done) / rate);
  }
  if (done >= total) line += ", took " + format_duration(elapsed_s);
  return line;
}

Progress::Progress(std::string label, std::uint64_t total, std::string unit)
    : Progress(std::move(label), total, std::move(unit), run_context().quiet ? nullptr : &std::cerr,
               isatty(STDERR_FILENO) != 0, isatty(STDERR_FILENO) != 0 ? 0.2 : 5.0) {}

Progress::Progress(std::string label, std::uint64_t total, std::string unit, std::ostream* out,
                   bool terminal, double interval_s)
    : label_(std::move(label)),
      total_(total),
      unit_(std::move(unit)),
      out_(out),
      terminal_(terminal),
      uncaught_at_start_(std::uncaught_exceptions()),
      interval_s_(interval_s),
      start_(Clock::now()),
      last_print_(start_) {}

Progress::~Progress() {
  // Unwinding from an error: the error's one line is what the user reads, not a final tally.
  if (std::uncaught_exceptions() > uncaught_at_start_) return;
  finish();
}

void Progress::advance(std::uint64_t n) {
  done_.fetch_add(n);
  if (out_ != nullptr) maybe_print(false);
}

void Progress::set_detail(std::string detail) {
  std::lock_guard lock(print_mutex_);
  detail_ = std::move(detail);
}

void Progress::maybe_print(bool force) {
  // Only one thread prints; the others skip rather than wait.
  std::unique_lock lock(print_mutex_, std::try_to_lock);
  if (!lock.owns_lock() && !force) return;
  if (!lock.owns_lock()) lock.lock();
  if (finished_) return;
  const auto now = Clock::now();
  if (!force && std::chrono::duration<double>(now - last_print_).count() < interval_s_) return;
  last_print_ = now;
  const std::string line = format_progress(label_, done_.load(), total_, unit_,
                                           std::chrono::duration<double>(now - start_).count());
  if (terminal_) {
    *out_ << "\r" << line << "\x1b[K" << (force ? "\n" : "") << std::flush;
  } else {
    *out_ << line << "\n" << std::flush;
  }
}

void Progress::finish() {
  if (out_ == nullptr) return;
  maybe_print(true);
  std::lock_guard lock(print_mutex_);
  finished_ = true;
}

}  // namespace chutelab
