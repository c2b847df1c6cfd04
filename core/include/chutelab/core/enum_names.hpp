#pragma once
// Choices by name: each library declares one name table per enum (EnumNames<E>::table, as
// piv/src/options.cpp started it), and to_string, from_string and parse_enum read it, for CLI
// flags, case keys and file attributes alike. No choice is parsed by string comparison.

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "chutelab/core/error.hpp"

namespace chutelab {

// Specialised next to each enum: static constexpr std::array<std::pair<E, std::string_view>, N>
// table.
template <class E>
struct EnumNames;

template <class E>
std::optional<E> enum_from_string(std::string_view s) {
  for (const auto& [value, name] : EnumNames<E>::table) {
    if (name == s) return value;
  }
  return std::nullopt;
}

template <class E>
std::string_view enum_to_string(E v) {
  for (const auto& [value, name] : EnumNames<E>::table) {
    if (value == v) return name;
  }
  return "?";
}

// "off, min, mean"
template <class E>
std::string enum_choices() {
  std::string s;
  for (const auto& entry : EnumNames<E>::table)
    s += (s.empty() ? "" : ", ") + std::string(entry.second);
  return s;
}

// The value named `text`, or a UserError "'x' is not one of: a, b (input)".
template <class E>
E parse_enum(std::string_view text, std::string_view input) {
  if (const auto v = enum_from_string<E>(text)) return *v;
  throw UserError("'" + std::string(text) + "' is not one of: " + enum_choices<E>(),
                  std::string(input));
}

}  // namespace chutelab
