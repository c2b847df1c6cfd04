#pragma once
// One error vocabulary from library to program (DESIGN.md "Errors"): a library's validate()
// names which of *its* fields is wrong, as Ceres' Options::IsValid does, never a CLI flag or a
// case key. The program holds the field → flag table and the case readers the field → key
// table; as_user_error() turns the one into the other.

#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "chutelab/core/error.hpp"

namespace chutelab {

struct FieldError {
  std::string field;    // the library's own name: "passes[1].window", "species[0].density"
  std::string problem;  // what is wrong with its value: "15 is odd: windows must be even"
};

// "15 " + rule, with the value printed as format_number does.
FieldError field_error(std::string field, double value, std::string_view rule);

// A FieldError thrown by a library function that validates as it runs (run_piv, run_dem): a
// UserError naming the field, which the program re-throws naming the flag (rethrow_with_inputs).
class FieldUserError : public UserError {
 public:
  explicit FieldUserError(FieldError error);
  const FieldError& error() const { return error_; }

 private:
  FieldError error_;
};

// A field and the input a user set it with ("passes.window" → "--window").
struct FieldInput {
  std::string_view field;  // indices dropped: "passes[1].window" matches "passes.window"
  std::string_view input;
};

// The field without its indices: "passes[1].window" → "passes.window".
std::string field_pattern(std::string_view field);

// The input of the longest table entry that is the field's pattern or a dotted prefix of it.
std::optional<std::string_view> input_for_field(std::string_view field,
                                                std::span<const FieldInput> table);

// The UserError a user reads, naming the input the table gives for the field (else
// fallback_input, else the field). An indexed field keeps its name in the message: it says which
// pass, species or wall is meant ("passes[1].window: 15 is odd ... (--window)").
[[noreturn]] void throw_field_error(const FieldError& error, std::span<const FieldInput> table,
                                    std::string_view fallback_input);

// Runs body; a FieldUserError from it leaves as the UserError naming the table's input.
template <class F>
void with_field_inputs(std::span<const FieldInput> table, F&& body) {
  try {
    body();
  } catch (const FieldUserError& e) {
    throw_field_error(e.error(), table, "");
  }
}

}  // namespace chutelab
