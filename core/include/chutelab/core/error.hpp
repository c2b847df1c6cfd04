#pragma once
// Two kinds of failure (STYLE.md): a user or data error becomes one line and exit code 1 at the
// program boundary; a broken internal invariant is an assertion with file and line, exit code 2.

#include <stdexcept>
#include <string>

namespace chutelab {

// A mistake in the user's input: a missing file, an unreadable image, a bad value.
// `problem` says what is wrong, `input` names the file, key or flag it is about.
class UserError : public std::runtime_error {
 public:
  UserError(std::string problem, std::string input);
  const std::string& problem() const { return problem_; }
  const std::string& input() const { return input_; }

 private:
  std::string problem_;
  std::string input_;
};

// A bug in chutelab: something that cannot happen if the code is right.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] void assertion_failed(const char* expr, const char* file, int line);

}  // namespace chutelab

// Checked in all build types: the cost is negligible outside hot loops, where we do not use it.
#define CHUTELAB_ASSERT(expr) \
  ((expr) ? static_cast<void>(0) : ::chutelab::assertion_failed(#expr, __FILE__, __LINE__))
