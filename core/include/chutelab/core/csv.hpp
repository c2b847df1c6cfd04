#pragma once
// CSV tables in the form of DESIGN.md's contracts: one header line, comma separators, '.' as the
// decimal point, no quoting. A table whose header is not the expected one, a row with the wrong
// number of fields or a field that is not a finite number is a UserError naming FILE:LINE.

#include <filesystem>
#include <string>
#include <vector>

namespace chutelab {

struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::size_t> lines;  // line number of each row, for messages
  std::filesystem::path path;

  // The field of row r in `column` as a finite number.
  double number(std::size_t r, std::size_t column) const;
};

// Reads a table whose header must be exactly `columns` ("camera,u,v,x,y,z"); blank lines are
// skipped, and a table without rows is an error.
CsvTable read_csv(const std::filesystem::path& path, const std::vector<std::string>& columns);

}  // namespace chutelab
