#pragma once
/**
 * The report of `grainpile fit`: a table of one row per method (and the spread table with
 * --spread), or one JSON document with the same content (--json), on stdout.
 */
#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fit_input.hpp"
#include "fit_methods.hpp"
#include "fit_options.hpp"

namespace grainpile::app::fit {

/// What one `grainpile fit` found, for the report.
struct FitOutcome {
  std::string file;              ///< the CSV read
  std::string column;            ///< the s column, "" for a file without header
  std::size_t rowsRead = 0;
  Selection selection;
  std::size_t used = 0;          ///< samples at or above --min-s
  bool histogram = false;        ///< whether paper or loglog ran (bins and range below)
  std::string binsText;
  nlohmann::json binsJson = nullptr;
  analysis::FitRange range;
  std::vector<ResultRow> rows;
  std::vector<SpreadRow> spread;  ///< with --spread
};

/// The table (and the spread table with --spread).
void printTextReport(const FitOutcome& outcome, const FitArguments& args);
/// The JSON document.
void printJsonReport(const FitOutcome& outcome, const FitArguments& args);

}  // namespace grainpile::app::fit
