#pragma once
// Exceptions must not leave an OpenMP region (the program would terminate). Work items run
// through FirstError::run; after the loop, rethrow() raises the error of the lowest item index,
// so the message a user sees does not depend on thread scheduling.

#include <atomic>
#include <cstddef>
#include <exception>
#include <limits>
#include <mutex>

namespace chutelab {

class FirstError {
 public:
  // Runs body unless an earlier item already failed; captures what it throws.
  template <class F>
  void run(std::size_t index, F&& body) noexcept {
    if (failed_.load(std::memory_order_relaxed)) return;
    try {
      body();
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (index < index_) {
        index_ = index;
        error_ = std::current_exception();
      }
      failed_.store(true, std::memory_order_relaxed);
    }
  }
  bool failed() const { return failed_.load(std::memory_order_relaxed); }
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  std::atomic<bool> failed_{false};
  std::mutex mutex_;
  std::size_t index_ = std::numeric_limits<std::size_t>::max();
  std::exception_ptr error_;
};

}  // namespace chutelab
