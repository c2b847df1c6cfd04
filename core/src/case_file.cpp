#include "chutelab/core/case_file.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <optional>
#include <set>

#include "chutelab/core/error.hpp"

namespace chutelab {

bool Range::contains(double x) const {
  if (!std::isfinite(x)) return false;  // no setting of ours means anything at inf or NaN
  const bool above_min = min_inclusive ? x >= min : x > min;
  const bool below_max = max_inclusive ? x <= max : x < max;
  return above_min && below_max;
}

std::string format_number(double x) {
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, res.ptr);
}

std::string Range::to_string() const {
  return std::string(min_inclusive && std::isfinite(min) ? "[" : "(") + format_number(min) + ", " +
         format_number(max) + (max_inclusive && std::isfinite(max) ? "]" : ")");
}

struct CaseFile::State {
  toml::table root;
  std::string source_name;
  std::string text;
  std::set<std::string> used;  // dotted paths of every key a getter asked for
};

namespace {

std::string type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    default:
      return "a date or time";
  }
}

std::string line_of(const std::string& file, const toml::source_region& where) {
  if (where.begin.line == 0) return file;
  return file + ":" + std::to_string(where.begin.line);
}

}  // namespace

CaseFile CaseFile::parse(std::string_view text, std::string source_name) {
  CaseFile file;
  file.state_ = std::make_shared<State>();
  file.state_->source_name = std::move(source_name);
  file.state_->text = std::string(text);
  try {
    file.state_->root = toml::parse(file.state_->text, file.state_->source_name);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw UserError(
        std::string(e.description()),
        file.state_->source_name + ":" + std::to_string(b.line) + ":" + std::to_string(b.column));
  }
  return file;
}

CaseFile CaseFile::load(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw UserError("no such file", path.string());
  std::ifstream in(path);
  if (!in) throw UserError("cannot read file", path.string());
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return parse(text, path.string());
}

CaseSection CaseFile::root() const {
  return CaseSection(state_, &state_->root, "");
}
const std::string& CaseFile::source_name() const {
  return state_->source_name;
}
const std::string& CaseFile::text() const {
  return state_->text;
}

void CaseFile::reject_unknown_keys() const {
  // toml++ tables iterate in key order; report the unknown key that comes first in the file.
  std::optional<std::pair<toml::source_position, std::string>> first;
  const auto walk = [&](const auto& self, const toml::table& table,
                        const std::string& prefix) -> void {
    for (const auto& [key, value] : table) {
      const std::string path =
          prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
      if (!state_->used.contains(path)) {
        const toml::source_position at = key.source().begin;
        const bool earlier = !first || at.line < first->first.line ||
                             (at.line == first->first.line && at.column < first->first.column);
        if (earlier) first = std::make_pair(at, path);
        continue;
      }
      if (const auto* sub = value.as_table()) {
        self(self, *sub, path);
      } else if (const auto* arr = value.as_array(); arr && arr->is_array_of_tables()) {
        for (std::size_t k = 0; k < arr->size(); ++k) {
          self(self, *arr->get(k)->as_table(), path + "[" + std::to_string(k) + "]");
        }
      }
    }
  };
  walk(walk, state_->root, "");
  if (first) {
    throw UserError("unknown key '" + first->second + "'",
                    state_->source_name + ":" + std::to_string(first->first.line));
  }
}

CaseSection::CaseSection(std::shared_ptr<CaseFile::State> state, const toml::table* table,
                         std::string prefix)
    : state_(std::move(state)), table_(table), prefix_(std::move(prefix)) {}

std::string CaseSection::key_path(std::string_view key) const {
  return prefix_.empty() ? std::string(key) : prefix_ + "." + std::string(key);
}

const toml::node* CaseSection::node(std::string_view key) const {
  state_->used.insert(key_path(key));
  if (table_ == nullptr) return nullptr;
  return table_->get(key);
}

bool CaseSection::has(std::string_view key) const {
  return table_ != nullptr && table_->get(key) != nullptr;
}

std::string CaseSection::location(std::string_view key) const {
  const toml::node* n = table_ ? table_->get(key) : nullptr;
  if (n == nullptr) return state_->source_name;
  return line_of(state_->source_name, n->source());
}

void CaseSection::wrong_type(std::string_view key, const toml::node& value,
                             std::string_view expected) const {
  throw UserError(
      "key '" + key_path(key) + "' must be " + std::string(expected) + ", not " + type_name(value),
      location(key));
}

double CaseSection::checked_number(std::string_view key, const toml::node& value,
                                   const Range& range) const {
  std::optional<double> x;
  if (value.is_integer()) x = static_cast<double>(value.as_integer()->get());
  if (value.is_floating_point()) x = value.as_floating_point()->get();
  if (!x) wrong_type(key, value, "a number");
  if (!std::isfinite(*x)) {
    throw UserError(
        "key '" + key_path(key) + "' = " + format_number(*x) + " is not a finite number",
        location(key));
  }
  if (!range.contains(*x)) {
    throw UserError("key '" + key_path(key) + "' = " + format_number(*x) +
                        " is outside the allowed range " + range.to_string(),
                    location(key));
  }
  return *x;
}

double CaseSection::number(std::string_view key, double fallback, const Range& range) const {
  const toml::node* n = node(key);
  return n ? checked_number(key, *n, range) : fallback;
}

double CaseSection::number(std::string_view key, const Range& range) const {
  const toml::node* n = node(key);
  if (!n) throw UserError("missing key '" + key_path(key) + "'", state_->source_name);
  return checked_number(key, *n, range);
}

std::int64_t CaseSection::integer(std::string_view key, std::int64_t fallback,
                                  const Range& range) const {
  if (!has(key)) {
    node(key);
    return fallback;
  }
  return integer(key, range);
}

std::int64_t CaseSection::integer(std::string_view key, const Range& range) const {
  const toml::node* n = node(key);
  if (!n) throw UserError("missing key '" + key_path(key) + "'", state_->source_name);
  if (!n->is_integer()) wrong_type(key, *n, "an integer");
  const std::int64_t v = n->as_integer()->get();
  checked_number(key, *n, range);
  return v;
}

bool CaseSection::boolean(std::string_view key, bool fallback) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  if (!n->is_boolean()) wrong_type(key, *n, "true or false");
  return n->as_boolean()->get();
}

namespace {
std::string one_of(std::initializer_list<std::string_view> allowed) {
  std::string s;
  for (auto a : allowed) s += (s.empty() ? "" : ", ") + std::string(a);
  return s;
}
}  // namespace

std::string CaseSection::string(std::string_view key, std::string_view fallback,
                                std::initializer_list<std::string_view> allowed) const {
  if (!has(key)) {
    node(key);
    return std::string(fallback);
  }
  return string(key, allowed);
}

std::string CaseSection::string(std::string_view key,
                                std::initializer_list<std::string_view> allowed) const {
  const toml::node* n = node(key);
  if (!n) throw UserError("missing key '" + key_path(key) + "'", state_->source_name);
  if (!n->is_string()) wrong_type(key, *n, "a string");
  std::string v = n->as_string()->get();
  if (allowed.size() > 0) {
    bool ok = false;
    for (auto a : allowed) ok = ok || a == v;
    if (!ok) {
      throw UserError("key '" + key_path(key) + "' = '" + v + "' is not one of: " + one_of(allowed),
                      location(key));
    }
  }
  return v;
}

std::vector<double> CaseSection::numbers(std::string_view key, const std::vector<double>& fallback,
                                         const Range& range) const {
  const toml::node* n = node(key);
  if (!n) return fallback;
  const toml::array* arr = n->as_array();
  if (!arr) wrong_type(key, *n, "an array of numbers");
  std::vector<double> out;
  for (const auto& item : *arr) out.push_back(checked_number(key, item, range));
  return out;
}

namespace {

std::vector<std::int64_t> integer_array(const toml::array& arr) {
  std::vector<std::int64_t> out;
  for (const auto& item : arr) {
    if (!item.is_integer()) return {};
    out.push_back(item.as_integer()->get());
  }
  return out;
}

}  // namespace

std::vector<std::int64_t> CaseSection::integers(std::string_view key, const Range& range) const {
  const toml::node* n = node(key);
  if (!n) throw UserError("missing key '" + key_path(key) + "'", state_->source_name);
  const toml::array* arr = n->as_array();
  if (!arr || integer_array(*arr).size() != arr->size() || arr->empty())
    wrong_type(key, *n, "an array of integers");
  for (const auto& item : *arr) checked_number(key, item, range);
  return integer_array(*arr);
}

std::vector<std::vector<std::int64_t>> CaseSection::integer_tuples(std::string_view key,
                                                                   std::size_t width,
                                                                   const Range& range) const {
  const toml::node* n = node(key);
  if (!n) throw UserError("missing key '" + key_path(key) + "'", state_->source_name);
  const std::string expected = "an array of [" + std::to_string(width) + " integers] arrays";
  const toml::array* arr = n->as_array();
  if (!arr || arr->empty()) wrong_type(key, *n, expected);
  std::vector<std::vector<std::int64_t>> out;
  for (const auto& item : *arr) {
    const toml::array* inner = item.as_array();
    if (!inner || inner->size() != width || integer_array(*inner).size() != width)
      wrong_type(key, *n, expected);
    for (const auto& v : *inner) checked_number(key, v, range);
    out.push_back(integer_array(*inner));
  }
  return out;
}

double CaseSection::angle_deg(std::string_view key, double fallback_deg,
                              const Range& range_deg) const {
  return number(key, fallback_deg, range_deg) * std::numbers::pi / 180.0;
}

double CaseSection::rate_rpm(std::string_view key, double fallback_rpm,
                             const Range& range_rpm) const {
  return number(key, fallback_rpm, range_rpm) * 2.0 * std::numbers::pi / 60.0;
}

CaseSection CaseSection::section(std::string_view key) const {
  const toml::node* n = node(key);
  if (!n) return CaseSection(state_, nullptr, key_path(key));
  if (!n->is_table()) wrong_type(key, *n, "a table");
  return CaseSection(state_, n->as_table(), key_path(key));
}

std::vector<CaseSection> CaseSection::sections(std::string_view key) const {
  const toml::node* n = node(key);
  std::vector<CaseSection> out;
  if (!n) return out;
  const toml::array* arr = n->as_array();
  if (!arr || !arr->is_array_of_tables()) wrong_type(key, *n, "an array of tables");
  for (std::size_t k = 0; k < arr->size(); ++k) {
    const std::string path = key_path(key) + "[" + std::to_string(k) + "]";
    state_->used.insert(path);
    out.push_back(CaseSection(state_, arr->get(k)->as_table(), path));
  }
  return out;
}

}  // namespace chutelab
