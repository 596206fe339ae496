// Strict numeric CSV, the one reader of every host tool: a header row naming the columns (each
// once), then at least one row per sample with as many fields as the header, each a finite number
// (a leading '+' is allowed). Blank lines and lines starting with '#' are skipped anywhere
// (comments in recorded data). Every error names the file and the line: a missing column, a short
// row, a field that is not a finite number, a file without data rows. Column names: docs/csv.md.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace hddservo::hostlib {

struct CsvError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;  // rows[i][j]: row i, column j
  std::vector<std::size_t> line_numbers;  // the file line of each row, for later messages

  // Index of a column; throws CsvError naming the file and the columns present.
  std::size_t column(const std::string& name) const;
  bool has_column(const std::string& name) const;
  // Every row's value in one column (throws like column()).
  std::vector<double> values(const std::string& name) const;
  std::string source;
};

CsvTable read_csv(const std::filesystem::path& path);
CsvTable parse_csv(const std::string& text, const std::string& source_name);

}  // namespace hddservo::hostlib
