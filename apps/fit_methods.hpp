#pragma once
/**
 * The methods of `grainpile fit` on selected samples: the paper's form and the log-log slope
 * on a histogram, the continuous MLE on the raw samples, and the spread of tau over the
 * analysis choices one selection allows. Each gives a row for the report.
 */
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fit_options.hpp"
#include "grainpile/analysis/histogram.hpp"
#include "grainpile/analysis/power_law_fit.hpp"

namespace grainpile::app::fit {

/// One method's result, as the table and the JSON document show it.
struct ResultRow {
  std::string method;
  std::string n;  ///< e.g. "12 bins" or "214/298"
  double sMin = kNaN, tau = kNaN, tauError = kNaN, ciLow = kNaN, ciHigh = kNaN, pValue = kNaN;
  std::string notes;
  nlohmann::json details = nlohmann::json::object();
  bool fitted = false;
};

/**
 * The default range of the least-squares fits: from the bin after the one of highest density
 * to the last non-empty bin (--s-min / --s-max replace either end). The paper's D(s) peaks
 * at s0, where its form diverges, so the peak bin itself is left out; a partly filled first
 * bin is left out with it.
 */
analysis::FitRange leastSquaresRange(const analysis::Histogram& histogram, const FitArguments& args);

/// @throws ConfigError as analysis::fitPaperForm
ResultRow runPaper(const analysis::Histogram& histogram, analysis::FitRange range);
/// @throws ConfigError as analysis::fitLogLog
ResultRow runLogLog(const analysis::Histogram& histogram, analysis::FitRange range);
/// The MLE with s_min by KS (or --s-min), --bootstrap replicas and the likelihood-ratio tests.
/// @throws ConfigError as analysis::fitPowerLawMle
ResultRow runMle(const std::vector<double>& samples, const FitArguments& args);

/// One analysis choice of the spread and its tau, or why it gave none.
struct SpreadRow {
  std::string choice;
  std::string method;
  std::size_t n = 0;
  double tau = kNaN, tauError = kNaN;
  std::string error;  ///< why the choice gave no fit
};

/**
 * Re-fits the selected samples under the analysis choices that one selection allows: the
 * movement threshold (--min-s times 1, 10, 100), the s_min rule of the MLE (KS selection
 * with a tail of at least --min-tail or 50 samples, or s_min fixed at one bin width), and
 * the binning of the least-squares fits (linear bins of the bin width, or 5 logarithmic
 * bins per decade). No bootstrap is run for these. The sample time and the pooling of
 * tilts are choices of the selection: run the command once per selection to vary them.
 * @param binWidth [m]
 */
std::vector<SpreadRow> runSpread(const std::vector<double>& selected, const FitArguments& args, double binWidth);

/// The range and spread of tau over the fitted choices of one method ("" for all).
struct SpreadSummary {
  std::size_t fitted = 0;
  double minimum = kNaN, maximum = kNaN, stdDev = kNaN;
};
SpreadSummary summarise(const std::vector<SpreadRow>& rows, const std::string& method);

}  // namespace grainpile::app::fit
