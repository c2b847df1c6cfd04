#pragma once
// The program boundary: runs a sub-command and turns what it throws into an exit code and one
// line on stderr (DESIGN.md "Errors"): 0 success, 1 user error, 2 internal error.

#include <functional>
#include <iosfwd>
#include <string_view>

namespace chutelab {

inline constexpr int kExitOk = 0;
inline constexpr int kExitUserError = 1;
inline constexpr int kExitInternalError = 2;

// "chutelab <command>: error: <what> (<which input>)" for a UserError; an internal error says
// so and asks for a report. Never a stack trace.
int run_command(std::string_view command, const std::function<void()>& body, std::ostream& err);

}  // namespace chutelab
