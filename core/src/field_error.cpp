#include "chutelab/core/field_error.hpp"

#include "chutelab/core/case_file.hpp"
#include "chutelab/core/error.hpp"

namespace chutelab {

FieldUserError::FieldUserError(FieldError error)
    : UserError(error.problem, error.field), error_(std::move(error)) {}

FieldError field_error(std::string field, double value, std::string_view rule) {
  return {std::move(field), format_number(value) + " " + std::string(rule)};
}

std::string field_pattern(std::string_view field) {
  std::string out;
  bool in_index = false;
  for (char c : field) {
    if (c == '[') in_index = true;
    if (!in_index) out += c;
    if (c == ']') in_index = false;
  }
  return out;
}

std::optional<std::string_view> input_for_field(std::string_view field,
                                                std::span<const FieldInput> table) {
  const std::string pattern = field_pattern(field);
  std::optional<std::string_view> best;
  std::size_t best_length = 0;
  for (const FieldInput& entry : table) {
    const std::string_view f = entry.field;
    const bool match =
        pattern == f || (pattern.size() > f.size() && pattern.compare(0, f.size(), f) == 0 &&
                         pattern[f.size()] == '.');
    if (match && f.size() >= best_length) {
      best = entry.input;
      best_length = f.size();
    }
  }
  return best;
}

void throw_field_error(const FieldError& error, std::span<const FieldInput> table,
                       std::string_view fallback_input) {
  const auto input = input_for_field(error.field, table);
  const bool indexed = error.field.find('[') != std::string::npos;
  const std::string where = input                     ? std::string(*input)
                            : !fallback_input.empty() ? std::string(fallback_input)
                                                      : error.field;
  throw UserError(indexed ? error.field + ": " + error.problem : error.problem, where);
}

}  // namespace chutelab
