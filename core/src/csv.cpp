#include "chutelab/core/csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>

#include "chutelab/core/error.hpp"

namespace chutelab {

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(line.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

}  // namespace

double CsvTable::number(std::size_t r, std::size_t column) const {
  const std::string& text = rows[r][column];
  double v = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v)) {
    throw UserError("column '" + columns[column] + "': '" + text + "' is not a finite number",
                    path.string() + ":" + std::to_string(lines[r]));
  }
  return v;
}

CsvTable read_csv(const std::filesystem::path& path, const std::vector<std::string>& columns) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw UserError("file not found", path.string());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw UserError("cannot be read", path.string());
  CsvTable t;
  t.path = path;
  t.columns = columns;
  std::string line;
  std::size_t number = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    const auto fields = split(line);
    if (!header) {
      if (fields != columns) {
        throw UserError(
            "header is '" + line.substr(0, 80) + "', expected '" + joined(columns) + "'",
            path.string() + ":" + std::to_string(number));
      }
      header = true;
      continue;
    }
    if (fields.size() != columns.size()) {
      throw UserError(std::to_string(fields.size()) + " fields, expected " +
                          std::to_string(columns.size()) + " (" + joined(columns) + ")",
                      path.string() + ":" + std::to_string(number));
    }
    t.rows.push_back(fields);
    t.lines.push_back(number);
  }
  if (!header)
    throw UserError("empty: expected the header '" + joined(columns) + "'", path.string());
  if (t.rows.empty()) throw UserError("no rows after the header", path.string());
  return t;
}

}  // namespace chutelab
