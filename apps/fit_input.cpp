#include "fit_input.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>

#include "csv_table.hpp"
#include "grainpile/core/error.hpp"

namespace grainpile::app::fit {

using nlohmann::json;

SampleTable readSampleTable(const std::string& path, const std::string& requestedColumn) {
  CsvTable::Options options;
  options.trim = true;
  const CsvTable csv = CsvTable::read(path, options);
  SampleTable table;
  table.path = path;
  auto at = [&](std::size_t line) { return path + ":" + std::to_string(line) + ": "; };
  auto add = [&](double s, const std::string& text, std::size_t line) {
    if (s < 0.0) throw ConfigError(at(line) + "displacement s must be >= 0 m (got " + text + ")");
    table.s.push_back(s);
    table.line.push_back(line);
  };
  if (!csv.hasHeader()) throw ConfigError(path + ": no samples (the file has no data rows)");
  const CsvTable::Line& header = csv.header();
  const bool allNumeric = std::all_of(header.fields.begin(), header.fields.end(),
                                      [](const auto& f) { return parseCsvNumber(f).has_value(); });
  if (allNumeric && header.fields.size() == 1) {
    // One number per line: the first line is data.
    if (!requestedColumn.empty()) {
      throw ConfigError(path + " has no header row, so --column '" + requestedColumn + "' cannot be found");
    }
    add(csvCellNumber(header.fields[0], at(header.number), "s"), header.fields[0], header.number);
    for (const CsvTable::Line& row : csv.rows()) {
      if (row.fields.size() != 1) {
        throw ConfigError(at(row.number) + "expected one number, got " + std::to_string(row.fields.size()) +
                          " fields");
      }
      add(csvCellNumber(row.fields[0], at(row.number), "s"), row.fields[0], row.number);
    }
  } else if (allNumeric) {
    throw ConfigError(at(header.number) + "no header row (a file without header must hold one number per line)");
  } else {
    std::optional<std::size_t> sIndex;
    if (!requestedColumn.empty()) {
      sIndex = csv.findColumn(requestedColumn);
    } else {
      sIndex = csv.findColumn("s");
      if (!sIndex) sIndex = csv.findColumn("s_m");
    }
    if (!sIndex) {
      std::string names;
      for (const auto& f : header.fields) names += (names.empty() ? "" : ", ") + f;
      throw ConfigError(at(header.number) + "no column '" +
                        (requestedColumn.empty() ? std::string("s' or 's_m") : requestedColumn) +
                        "' in the header (columns: " + names + ")");
    }
    table.column = header.fields[*sIndex];
    const auto tiltIndex = csv.findColumn("tilt_deg"), timeIndex = csv.findColumn("time_s");
    const std::size_t needed = std::max({*sIndex, tiltIndex.value_or(0), timeIndex.value_or(0)}) + 1;
    for (std::size_t row = 0; row < csv.rowCount(); ++row) {
      const CsvTable::Line& line = csv.rows()[row];
      if (line.fields.size() < needed) {
        throw ConfigError(at(line.number) + "expected at least " + std::to_string(needed) + " fields, got " +
                          std::to_string(line.fields.size()));
      }
      const double s = csv.number(row, *sIndex);
      if (tiltIndex) table.tilt.push_back(csv.number(row, *tiltIndex));
      if (timeIndex) table.time.push_back(csv.number(row, *timeIndex));
      add(s, line.fields[*sIndex], line.number);
    }
  }
  if (table.s.empty()) throw ConfigError(path + ": no samples (the file has no data rows)");
  return table;
}

Selection selectRows(const SampleTable& table, const FitArguments& args) {
  Selection selection;
  std::vector<std::size_t> rows(table.s.size());
  for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = i;
  const bool hasTilt = !table.tilt.empty(), hasTime = !table.time.empty();
  if (args.tilt && !hasTilt) {
    throw ConfigError("--tilt needs a tilt_deg column; " + table.path + " has none");
  }
  if (args.time && !hasTime) {
    throw ConfigError("--time needs a time_s column; " + table.path + " has none");
  }
  std::ostringstream text;
  json description = json::object();
  if (hasTilt) {
    const std::set<double> tilts(table.tilt.begin(), table.tilt.end());
    double chosen = *tilts.rbegin();
    if (args.tilt) {
      const double wanted = *args.tilt;
      const auto match = std::find_if(tilts.begin(), tilts.end(), [&](double t) {
        return std::abs(t - wanted) <= 1e-6 * std::max(1.0, std::abs(wanted));
      });
      if (match == tilts.end()) {
        std::string list;
        for (const double t : tilts) list += (list.empty() ? "" : ", ") + formatNumber(t);
        throw ConfigError("no rows with tilt_deg = " + formatNumber(wanted) + " in " +
                          table.path + " (tilts present: " + list + ")");
      }
      chosen = *match;
      text << "tilt_deg = " << formatNumber(chosen) << " (requested)";
    } else {
      text << "tilt_deg = " << formatNumber(chosen) << " (largest of " << tilts.size()
           << (tilts.size() == 1 ? " tilt)" : " tilts)");
    }
    std::erase_if(rows, [&](std::size_t i) { return table.tilt[i] != chosen; });
    description["tilt_deg"] = chosen;
    description["tilt_rule"] = args.tilt ? "requested" : "largest";
  }
  if (hasTime) {
    std::set<double> times;
    for (const std::size_t i : rows) times.insert(table.time[i]);
    double chosen = *times.rbegin();
    if (hasTilt) text << ", ";
    if (args.time) {
      const double wanted = *args.time;
      chosen = *std::min_element(times.begin(), times.end(), [&](double a, double b) {
        return std::abs(a - wanted) < std::abs(b - wanted);
      });
      text << "time_s = " << formatNumber(chosen) << " (nearest to requested "
           << formatNumber(wanted) << ")";
    } else {
      text << "time_s = " << formatNumber(chosen) << " (last of " << times.size()
           << (times.size() == 1 ? " sample time)" : " sample times)");
    }
    std::erase_if(rows, [&](std::size_t i) { return table.time[i] != chosen; });
    description["time_s"] = chosen;
    description["time_rule"] = args.time ? "nearest to requested" : "last";
  }
  for (const std::size_t i : rows) selection.samples.push_back(table.s[i]);
  if (hasTilt || hasTime) {
    text << ": " << rows.size() << " of " << table.s.size() << " rows";
    description["rows"] = rows.size();
    selection.description = description;
  } else {
    text << "all " << rows.size() << " rows";
  }
  selection.text = text.str();
  return selection;
}

}  // namespace grainpile::app::fit
