#pragma once
// Progress of long work on stderr: fraction done, rate (items/s) and ETA. On a terminal one line
// is redrawn in place; otherwise (logs, CI) a line is printed every few seconds. Silent with
// --quiet. advance() may be called from any thread.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <iosfwd>
#include <mutex>
#include <string>

namespace chutelab {

// "piv: 120/1500 pairs (8.0%), 95.2 pairs/s, ETA 14 s" — the text of one progress line.
std::string format_progress(const std::string& label, std::uint64_t done, std::uint64_t total,
                            const std::string& unit, double elapsed_s);
// "14 s", "3 min 05 s", "2 h 07 min".
std::string format_duration(double seconds);

class Progress {
 public:
  // Reports to stderr unless run_context().quiet is set.
  Progress(std::string label, std::uint64_t total, std::string unit);
  // For tests: an explicit stream, terminal mode and line interval.
  Progress(std::string label, std::uint64_t total, std::string unit, std::ostream* out,
           bool terminal, double interval_s);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(std::uint64_t n = 1);
  // Extra text after the standard fields ("t = 0.12 s, 32400 particles"); thread-safe.
  void set_detail(std::string detail);
  // Prints the final line (once); called by the destructor if not before, unless an exception
  // is unwinding the stack.
  void finish();

  std::uint64_t done() const { return done_.load(); }

 private:
  void maybe_print(bool force);

  using Clock = std::chrono::steady_clock;
  std::string label_;
  std::uint64_t total_;
  std::string unit_;
  std::ostream* out_;  // null: silent
  bool terminal_;
  int uncaught_at_start_;  // a destructor run by an exception prints nothing
  double interval_s_;
  Clock::time_point start_;
  Clock::time_point last_print_;
  std::atomic<std::uint64_t> done_{0};
  std::mutex print_mutex_;
  std::string detail_;
  bool finished_ = false;
};

}  // namespace chutelab
