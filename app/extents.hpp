#pragma once
// "250x16x200" → {250, 16, 200}: counts joined by 'x' (grid sizes, image sizes), for the
// sub-commands' flags.
#include <array>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "chutelab/core/error.hpp"

namespace chutelab::app {

// Exactly N positive integers up to 100000; otherwise a UserError "'TEXT' is not WHAT, such as
// EXAMPLE (FLAG)".
template <std::size_t N>
std::array<int, N> parse_extents(const std::string& text, const char* flag, const char* what,
                                 const char* example) {
  std::array<int, N> out{};
  std::size_t at = 0;
  for (std::size_t k = 0; k < N; ++k) {
    std::size_t used = 0;
    long v = 0;
    try {
      v = std::stol(text.substr(at), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    const std::size_t end = at + used;
    const bool last = k + 1 == N;
    if (used == 0 || v <= 0 || v > 100000 || text[at] == '+' || text[at] == '-' ||
        (last ? end != text.size() : (end >= text.size() || text[end] != 'x')))
      throw UserError("'" + text + "' is not " + what + ", such as " + example, flag);
    out[k] = static_cast<int>(v);
    at = end + 1;
  }
  return out;
}

}  // namespace chutelab::app
