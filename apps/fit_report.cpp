#include "fit_report.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "grainpile/version.hpp"

namespace grainpile::app::fit {

using nlohmann::json;

std::string formatNumber(double value, int precision) {
  if (std::isnan(value)) return "-";
  std::ostringstream out;
  out << std::setprecision(precision) << value;
  return out.str();
}

namespace {

void printTable(const std::vector<ResultRow>& rows) {
  const std::vector<std::string> header = {"method", "n", "s_min[m]", "tau", "stderr",
                                           "95% CI", "p-value", "notes"};
  std::vector<std::vector<std::string>> cells;
  for (const auto& row : rows) {
    std::string ci = "-";
    if (!std::isnan(row.ciLow)) {
      // Appended piece by piece: "[" + std::string trips GCC 12's -Wrestrict when inlined.
      ci = "[";
      ci += formatNumber(row.ciLow, 4);
      ci += ", ";
      ci += formatNumber(row.ciHigh, 4);
      ci += "]";
    }
    cells.push_back({row.method, row.fitted ? row.n : "-", formatNumber(row.sMin, 4),
                     formatNumber(row.tau, 4), formatNumber(row.tauError, 2), ci,
                     formatNumber(row.pValue, 3), row.notes});
  }
  std::vector<std::size_t> widths(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) {
    widths[c] = header[c].size();
    for (const auto& line : cells) widths[c] = std::max(widths[c], line[c].size());
  }
  auto print = [&](const std::vector<std::string>& line) {
    for (std::size_t c = 0; c < line.size(); ++c) {
      std::cout << line[c];
      if (c + 1 < line.size()) std::cout << std::string(widths[c] - line[c].size() + 2, ' ');
    }
    std::cout << "\n";
  };
  print(header);
  for (const auto& line : cells) print(line);
}

json spreadJson(const std::vector<SpreadRow>& rows) {
  json out;
  out["choices"] = json::array();
  for (const auto& row : rows) {
    json r = {{"choice", row.choice}, {"method", row.method}};
    if (row.error.empty()) {
      r["n"] = row.n;
      r["tau"] = row.tau;
      r["tau_stderr"] = row.tauError;
    } else {
      r["error"] = row.error;
    }
    out["choices"].push_back(r);
  }
  for (const std::string method : {"", "mle", "paper", "loglog"}) {
    const SpreadSummary s = summarise(rows, method);
    out[method.empty() ? "all" : method] = {
        {"fitted", s.fitted}, {"tau_min", s.minimum}, {"tau_max", s.maximum},
        {"tau_stddev", s.stdDev}};
  }
  return out;
}

void printSpread(const std::vector<SpreadRow>& rows) {
  std::size_t width = 6;
  for (const auto& row : rows) width = std::max(width, row.choice.size());
  std::cout << "\nspread over analysis choices (no bootstrap):\n"
            << std::left << std::setw(int(width) + 2) << "choice" << std::setw(8) << "method"
            << std::setw(7) << "n" << std::setw(8) << "tau" << "stderr\n";
  for (const auto& row : rows) {
    std::cout << std::setw(int(width) + 2) << row.choice << std::setw(8) << row.method;
    if (row.error.empty()) {
      std::cout << std::setw(7) << row.n << std::setw(8) << formatNumber(row.tau, 4)
                << formatNumber(row.tauError, 2) << "\n";
    } else {
      std::cout << "not fitted: " << row.error << "\n";
    }
  }
  std::cout << std::right;
  for (const std::string method : {"mle", "paper", "loglog", ""}) {
    const SpreadSummary s = summarise(rows, method);
    std::cout << "tau over " << s.fitted << " " << (method.empty() ? "fits in all" : method)
              << " choices: ";
    if (s.fitted == 0) {
      std::cout << "-\n";
      continue;
    }
    std::cout << "[" << formatNumber(s.minimum, 4) << ", " << formatNumber(s.maximum, 4)
              << "], standard deviation " << formatNumber(s.stdDev, 2) << "\n";
  }
}

/// The headline: the MLE's tau with its bootstrap interval, or (without a bootstrap) its
/// asymptotic +-1.96 stderr, marked as such; null when no MLE was fitted.
json headline(const std::vector<ResultRow>& rows) {
  for (const auto& row : rows) {
    if (!row.fitted || row.method.rfind("mle", 0) != 0) continue;
    const bool bootstrap = !std::isnan(row.ciLow);
    return {{"method", row.method},
            {"tau", row.tau},
            {"low", bootstrap ? row.ciLow : row.tau - 1.96 * row.tauError},
            {"high", bootstrap ? row.ciHigh : row.tau + 1.96 * row.tauError},
            {"interval", bootstrap ? "bootstrap 95% percentile interval"
                                   : "asymptotic tau +- 1.96 stderr (no bootstrap: conditional on s_min)"}};
  }
  return nullptr;
}

}  // namespace

void printJsonReport(const FitOutcome& outcome, const FitArguments& args) {
  json out;
  out["grainpile_version"] = std::string(kVersion) + " (" + kGitRevision + ")";
  out["input"] = args.input;
  out["file"] = outcome.file;
  out["column"] = outcome.column.empty() ? json(nullptr) : json(outcome.column);
  out["selection"] = outcome.selection.description;
  out["samples"] = {{"rows_read", outcome.rowsRead},
                    {"selected", outcome.selection.samples.size()},
                    {"dropped_below_min_s", outcome.selection.samples.size() - outcome.used},
                    {"used", outcome.used},
                    {"min_s_m", args.minS}};
  out["bins"] = outcome.binsJson;
  out["seed"] = args.seed;
  out["bootstrap"] = args.bootstrap;
  out["results"] = json::array();
  for (const auto& row : outcome.rows) {
    json r = {{"method", row.method}, {"fitted", row.fitted}};
    if (row.fitted) {
      r["s_min_m"] = row.sMin;
      r["tau"] = row.tau;
      r["tau_stderr"] = row.tauError;
      r["ci_low"] = row.ciLow;
      r["ci_high"] = row.ciHigh;
      r["p_value"] = row.pValue;
      r["details"] = row.details;
    } else {
      r["error"] = row.notes;
    }
    out["results"].push_back(r);
  }
  out["headline"] = headline(outcome.rows);
  if (args.spread) out["spread"] = spreadJson(outcome.spread);
  std::cout << out.dump(2) << "\n";
}

void printTextReport(const FitOutcome& outcome, const FitArguments& args) {
  std::cout << "input: " << outcome.file;
  if (!outcome.column.empty()) std::cout << ", column " << outcome.column;
  std::cout << "\nselection: " << outcome.selection.text << "\n";
  std::cout << "dropped " << outcome.selection.samples.size() - outcome.used << " of "
            << outcome.selection.samples.size() << " samples with s < " << formatNumber(args.minS)
            << " m (not moved); " << outcome.used << " used\n";
  if (outcome.histogram) {
    std::cout << "bins: " << outcome.binsText << "; least-squares range [" << formatNumber(outcome.range.sMin, 4)
              << ", " << formatNumber(outcome.range.sMax, 4) << "] m\n";
  }
  printTable(outcome.rows);
  if (const json h = headline(outcome.rows); !h.is_null()) {
    std::cout << "headline: tau = " << formatNumber(h["tau"].get<double>(), 4) << ", "
              << h["interval"].get<std::string>() << " [" << formatNumber(h["low"].get<double>(), 4) << ", "
              << formatNumber(h["high"].get<double>(), 4) << "] (" << h["method"].get<std::string>() << ")\n";
  }
  if (args.spread) printSpread(outcome.spread);
}

}  // namespace grainpile::app::fit
