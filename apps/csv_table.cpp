#include "csv_table.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "grainpile/core/error.hpp"

namespace grainpile::app {

namespace {

std::string_view stripBlanks(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

std::string trimField(std::string_view text) {
  std::string_view out = stripBlanks(text);
  if (out.size() >= 2 && out.front() == '"' && out.back() == '"') out = out.substr(1, out.size() - 2);
  return std::string(out);
}

std::vector<std::string> splitFields(const std::string& line, bool trim) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream stream(line);
  while (std::getline(stream, field, ',')) fields.push_back(trim ? trimField(field) : field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

}  // namespace

std::optional<double> parseCsvNumber(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  if (text.empty()) return std::nullopt;
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) return std::nullopt;
  return value;
}

double csvCellNumber(const std::string& text, const std::string& where, const std::string& column) {
  const auto value = parseCsvNumber(text);
  if (!value) throw ConfigError(where + "column '" + column + "': '" + text + "' is not a number");
  if (!std::isfinite(*value)) throw ConfigError(where + "column '" + column + "': '" + text + "' is not a finite number");
  return *value;
}

CsvTable CsvTable::read(const std::filesystem::path& path, const Options& options) {
  std::ifstream in(path);
  if (!in) throw ConfigError("cannot open '" + path.string() + "'");
  return parse(in, path.string(), options);
}

CsvTable CsvTable::parse(std::istream& in, const std::string& name, const Options& options) {
  CsvTable table;
  table.name_ = name;
  std::string raw;
  std::size_t number = 0;
  while (std::getline(in, raw)) {
    ++number;
    std::string line;
    if (options.trim) {
      line = std::string(stripBlanks(raw));
    } else {
      line = std::move(raw);
      if (!line.empty() && line.back() == '\r') line.pop_back();
    }
    if (line.empty()) continue;
    if (line.front() == '#') {
      table.comments_.push_back({number, line});
      continue;
    }
    Line parsed{number, splitFields(line, options.trim)};
    if (!table.header_) table.header_ = std::move(parsed);
    else table.rows_.push_back(std::move(parsed));
  }
  if (in.bad()) throw ConfigError(name + ": read error");
  return table;
}

std::optional<std::size_t> CsvTable::findColumn(std::string_view name) const {
  if (!header_) return std::nullopt;
  for (std::size_t i = 0; i < header_->fields.size(); ++i)
    if (header_->fields[i] == name) return i;
  return std::nullopt;
}

std::size_t CsvTable::column(std::string_view name) const {
  if (!header_) throw ConfigError(name_ + ": no header row (no column '" + std::string(name) + "')");
  if (const auto index = findColumn(name)) return *index;
  std::string names;
  for (const auto& f : header_->fields) names += (names.empty() ? "" : ", ") + f;
  throw ConfigError(name_ + ":" + std::to_string(header_->number) + ": no column '" + std::string(name) +
                    "' (columns: " + names + ")");
}

std::string CsvTable::where(std::size_t row) const {
  return name_ + ":" + std::to_string(rows_.at(row).number) + ": ";
}

std::string CsvTable::columnName(std::size_t col) const {
  return header_ && col < header_->fields.size() ? header_->fields[col] : std::to_string(col + 1);
}

const std::string& CsvTable::text(std::size_t row, std::size_t col) const {
  const Line& line = rows_.at(row);
  if (col >= line.fields.size())
    throw ConfigError(where(row) + "expected at least " + std::to_string(col + 1) + " fields, got " +
                      std::to_string(line.fields.size()));
  return line.fields[col];
}

double CsvTable::number(std::size_t row, std::size_t col) const {
  return csvCellNumber(text(row, col), where(row), columnName(col));
}

std::vector<double> CsvTable::numbers(std::string_view name) const {
  const std::size_t col = column(name);
  std::vector<double> values;
  values.reserve(rows_.size());
  for (std::size_t row = 0; row < rows_.size(); ++row) values.push_back(number(row, col));
  return values;
}

void CsvTable::requireHeaderWidth() const {
  if (!header_) throw ConfigError(name_ + ": no header row");
  for (std::size_t row = 0; row < rows_.size(); ++row)
    if (rows_[row].fields.size() != header_->fields.size())
      throw ConfigError(where(row) + "a row has " + std::to_string(rows_[row].fields.size()) +
                        " fields, the header " + std::to_string(header_->fields.size()));
}

}  // namespace grainpile::app
