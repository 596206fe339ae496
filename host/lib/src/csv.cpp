#include "hostlib/csv.hpp"

#include "hostlib/number.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace hddservo::hostlib {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return fields;
}

}  // namespace

std::size_t CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  std::string present;
  for (const auto& c : columns) present += (present.empty() ? "" : ", ") + c;
  throw CsvError(fmt::format("{}:1: no column '{}' (columns: {})", source, name, present));
}

std::vector<double> CsvTable::values(const std::string& name) const {
  const std::size_t c = column(name);
  std::vector<double> out;
  out.reserve(rows.size());
  for (const auto& row : rows) out.push_back(row[c]);
  return out;
}

bool CsvTable::has_column(const std::string& name) const {
  for (const auto& c : columns)
    if (c == name) return true;
  return false;
}

CsvTable parse_csv(const std::string& text, const std::string& source_name) {
  CsvTable table;
  table.source = source_name;
  std::istringstream in(text);
  std::string line;
  std::size_t line_number = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string_view content = trim(line);
    if (content.empty() || content.front() == '#') continue;
    const auto fields = split(content);
    if (!have_header) {
      for (const auto f : fields) {
        if (f.empty()) throw CsvError(fmt::format("{}:{}: empty column name in the header", source_name, line_number));
        if (table.has_column(std::string(f)))
          throw CsvError(fmt::format("{}:{}: column '{}' appears twice in the header", source_name, line_number, f));
        table.columns.emplace_back(f);
      }
      have_header = true;
      continue;
    }
    if (fields.size() != table.columns.size())
      throw CsvError(fmt::format("{}:{}: {} fields, the header has {}", source_name, line_number, fields.size(),
                                 table.columns.size()));
    std::vector<double> row(fields.size());
    for (std::size_t j = 0; j < fields.size(); ++j) {
      const auto f = fields[j];
      const std::optional<double> parsed = parse_number(f);
      if (!parsed)
        throw CsvError(
            fmt::format("{}:{}: column '{}': '{}' is not a number", source_name, line_number, table.columns[j], f));
      const double v = *parsed;
      if (!std::isfinite(v))
        throw CsvError(
            fmt::format("{}:{}: column '{}': '{}' is not finite", source_name, line_number, table.columns[j], f));
      row[j] = v;
    }
    table.rows.push_back(std::move(row));
    table.line_numbers.push_back(line_number);
  }
  if (!have_header) throw CsvError(fmt::format("{}: empty file (no header row)", source_name));
  if (table.rows.empty())
    throw CsvError(fmt::format("{}: no data rows after the header (line {})", source_name, line_number));
  return table;
}

CsvTable read_csv(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CsvError(fmt::format("{}: cannot open", path.string()));
  std::stringstream text;
  text << in.rdbuf();
  return parse_csv(text.str(), path.string());
}

}  // namespace hddservo::hostlib
