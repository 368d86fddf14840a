// Run directories and ensemble directories read back into dicts of NumPy arrays, through
// RunDirectory and CsvTable (as `grainpile fit`, `ensemble` and `run --resume` read them).
#include <pybind11/stl.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "common.hpp"
#include "csv_table.hpp"
#include "grainpile/core/error.hpp"
#include "run_directory.hpp"

namespace fs = std::filesystem;

namespace grainpile::python {

namespace {

/// Columns of counts and flags: int64 (every other numeric column is float64).
const std::set<std::string>& integerColumns() {
  static const std::set<std::string> names = {"grain", "count", "arrested", "onset", "n_surface", "n_top", "steps",
                                              "rhs_evaluations", "rejected_steps", "index", "grid_point", "seed", "members",
                                              "completed", "failed", "no_avalanche", "below_n", "after_n", "below_tail",
                                              "after_tail", "t_aval_count", "t_W_count"};
  return names;
}

/**
 * A table as a dict column -> array: float64 (an empty cell is NaN), int64 for counts and
 * flags whose cells are all integers, and a list of str for a column with any other text.
 */
py::dict tableDict(const app::CsvTable& t) {
  py::dict out;
  if (!t.hasHeader()) return out;
  t.requireHeaderWidth();
  const auto& header = t.header().fields;
  for (std::size_t c = 0; c < header.size(); ++c) {
    std::vector<double> numbers;
    bool numeric = true;
    bool integral = integerColumns().count(header[c]) > 0;
    for (std::size_t r = 0; r < t.rowCount(); ++r) {
      const std::string& text = t.text(r, c);
      if (text.empty()) {
        numbers.push_back(std::nan(""));
        integral = false;
        continue;
      }
      const std::optional<double> x = app::parseCsvNumber(text);
      if (!x) {
        numeric = false;
        break;
      }
      if (*x != std::floor(*x) || !std::isfinite(*x)) integral = false;
      numbers.push_back(*x);
    }
    if (!numeric) {
      std::vector<std::string> texts;
      for (std::size_t r = 0; r < t.rowCount(); ++r) texts.push_back(t.text(r, c));
      out[py::str(header[c])] = texts;
    } else if (integral) {
      std::vector<std::int64_t> ints(numbers.begin(), numbers.end());
      out[py::str(header[c])] = copyOf(ints);
    } else {
      out[py::str(header[c])] = copyOf(numbers);
    }
  }
  return out;
}

std::string stem(const std::string& name) { return fs::path(name).stem().string(); }

py::dict readRun(const fs::path& dir) {
  const app::RunDirectory run(dir);
  if (!fs::is_directory(dir)) throw ConfigError(dir.string() + ": no such directory");
  if (!run.hasMarker())
    throw ConfigError(dir.string() + ": not a grainpile run directory (no " + app::run_files::kMarker + ")");
  py::dict out;
  out["path"] = dir.string();
  out["summary"] = run.hasSummary() ? toPython(run.readSummary()) : py::object(py::none());
  for (const char* name : {app::run_files::kDisplacements, app::run_files::kDisplacementEvents, app::run_files::kDsd,
                           app::run_files::kRoughness, app::run_files::kEnergies, app::run_files::kTilts})
    if (fs::exists(run.file(name))) out[py::str(stem(name))] = tableDict(run.readTable(name));
  if (fs::exists(run.file(app::run_files::kInitialState)))
    out["initial_state"] = tableDict(run.readTable(app::run_files::kInitialState));
  return out;
}

}  // namespace

void bindReader(py::module_& m) {
  m.def(
      "read_table", [](const std::string& path) { return tableDict(app::CsvTable::read(path)); }, py::arg("path"),
      "a grainpile CSV table as a dict column -> array");
  m.def(
      "read_run", [](const std::string& dir) { return readRun(dir); }, py::arg("dir"),
      "a run directory: summary (summary.json) and every table present, each a dict column -> array");
  m.def(
      "read_ensemble",
      [](const std::string& dir, bool members) {
        const fs::path root(dir);
        if (!fs::exists(root / "ensemble.json"))
          throw ConfigError(dir + ": not an ensemble directory (no ensemble.json)");
        py::dict out;
        out["path"] = dir;
        std::ifstream in(root / "ensemble.json");
        nlohmann::json report;
        try {
          report = nlohmann::json::parse(in);
        } catch (const std::exception& e) {
          throw ConfigError((root / "ensemble.json").string() + ": not valid JSON (" + e.what() + ")");
        }
        out["ensemble"] = toPython(report);
        for (const char* name : {"members.csv", "aggregate.csv"})
          if (fs::exists(root / name)) out[py::str(stem(name))] = tableDict(app::CsvTable::read(root / name));
        if (members) {
          py::dict runs;
          for (const auto& member : report.value("members", nlohmann::json::array())) {
            const std::string rel = member.value("directory", "");
            if (rel.empty()) continue;
            if (fs::exists(root / rel / app::run_files::kMarker)) runs[py::str(rel)] = readRun(root / rel);
          }
          out["runs"] = runs;
        }
        return out;
      },
      py::arg("dir"), py::arg("members") = true,
      "an ensemble directory: ensemble.json, members.csv, aggregate.csv and (members=True) every member's run");
}

}  // namespace grainpile::python
