#pragma once
// Case files: TOML read through a schema. Every getter names its key, type, default and allowed
// range; a wrong type or an out-of-range value is a UserError naming the dotted key and the file
// and line; after reading, reject_unknown_keys() makes every key nobody asked for an error
// ("unknown key 'dem.contact.mu_pw'"). Degrees and rpm are converted to SI here, once.

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

namespace chutelab {

// An interval of allowed values; printed like "(0, inf)" or "[0, 1]".
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_inclusive = true;
  bool max_inclusive = true;

  static Range any() { return {}; }
  static Range positive() { return {0.0, std::numeric_limits<double>::infinity(), false, true}; }
  static Range non_negative() { return {0.0, std::numeric_limits<double>::infinity(), true, true}; }
  static Range closed(double lo, double hi) { return {lo, hi, true, true}; }
  static Range half_open(double lo, double hi) { return {lo, hi, true, false}; }  // [lo, hi)
  static Range open(double lo, double hi) { return {lo, hi, false, false}; }
  static Range at_least(double lo) {
    return {lo, std::numeric_limits<double>::infinity(), true, true};
  }

  bool contains(double x) const;
  std::string to_string() const;
};

// Shortest decimal text that reads back to the same double ("0.1", "2.5e-06").
std::string format_number(double x);

class CaseSection;

class CaseFile {
 public:
  // Parse errors are UserErrors "FILE:LINE:COL".
  static CaseFile load(const std::filesystem::path& path);
  static CaseFile parse(std::string_view text, std::string source_name);

  CaseSection root() const;
  // Throws a UserError for the first key (in file order) that no getter asked for.
  void reject_unknown_keys() const;
  const std::string& source_name() const;
  // The file's text, for the `parameters` attribute of output files.
  const std::string& text() const;

 private:
  struct State;
  std::shared_ptr<State> state_;
  friend class CaseSection;
};

class CaseSection {
 public:
  // Optional keys with a default; required ones without.
  double number(std::string_view key, double fallback, const Range& range = Range::any()) const;
  double number(std::string_view key, const Range& range = Range::any()) const;
  std::int64_t integer(std::string_view key, std::int64_t fallback,
                       const Range& range = Range::any()) const;
  std::int64_t integer(std::string_view key, const Range& range = Range::any()) const;
  bool boolean(std::string_view key, bool fallback) const;
  // allowed: if not empty, the value must be one of these.
  std::string string(std::string_view key, std::string_view fallback,
                     std::initializer_list<std::string_view> allowed = {}) const;
  std::string string(std::string_view key,
                     std::initializer_list<std::string_view> allowed = {}) const;
  std::vector<double> numbers(std::string_view key, const std::vector<double>& fallback,
                              const Range& range = Range::any()) const;
  // Integers of an array ([2, 30]), each in range; required.
  std::vector<std::int64_t> integers(std::string_view key, const Range& range = Range::any()) const;
  // Arrays of `width` integers each ([[2, 30], [2, 32]]), each integer in range; required.
  std::vector<std::vector<std::int64_t>> integer_tuples(std::string_view key, std::size_t width,
                                                        const Range& range = Range::any()) const;
  // Angles given in degrees, returned in radians; range in degrees.
  double angle_deg(std::string_view key, double fallback_deg, const Range& range_deg) const;
  // Rotation rates given in rpm, returned in rad/s; range in rpm.
  double rate_rpm(std::string_view key, double fallback_rpm, const Range& range_rpm) const;

  bool has(std::string_view key) const;
  // A sub-table; a missing one is an empty section whose getters return their defaults.
  CaseSection section(std::string_view key) const;
  // An array of tables ([[species]]); missing: empty.
  std::vector<CaseSection> sections(std::string_view key) const;

  // "dem.contact.mu" for key "mu" of section "dem.contact".
  std::string key_path(std::string_view key) const;
  // "case.toml:12" where the key's value is, or the file name if it is absent.
  std::string location(std::string_view key) const;

 private:
  friend class CaseFile;
  CaseSection(std::shared_ptr<CaseFile::State> state, const toml::table* table, std::string prefix);
  const toml::node* node(std::string_view key) const;  // marks the key as used
  double checked_number(std::string_view key, const toml::node& value, const Range& range) const;
  [[noreturn]] void wrong_type(std::string_view key, const toml::node& value,
                               std::string_view expected) const;

  std::shared_ptr<CaseFile::State> state_;
  const toml::table* table_;  // nullptr for a missing section
  std::string prefix_;
};

}  // namespace chutelab
