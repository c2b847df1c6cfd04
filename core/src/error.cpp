#include "chutelab/core/error.hpp"

namespace chutelab {

UserError::UserError(std::string problem, std::string input)
    : std::runtime_error(input.empty() ? problem : problem + " (" + input + ")"),
      problem_(std::move(problem)),
      input_(std::move(input)) {}

void assertion_failed(const char* expr, const char* file, int line) {
  throw InternalError(std::string("assertion failed: ") + expr + " at " + file + ":" +
                      std::to_string(line));
}

}  // namespace chutelab
