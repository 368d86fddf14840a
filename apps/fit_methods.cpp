#include "fit_methods.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "grainpile/core/error.hpp"

namespace grainpile::app::fit {

using nlohmann::json;

analysis::FitRange leastSquaresRange(const analysis::Histogram& histogram,
                                     const FitArguments& args) {
  const auto& counts = histogram.counts();
  const auto centres = histogram.centres();
  const auto density = histogram.density();
  const std::size_t peak = std::size_t(
      std::max_element(density.begin(), density.end(),
                       [](const auto& a, const auto& b) { return a.value < b.value; }) -
      density.begin());
  std::size_t last = counts.size() - 1;
  while (last > 0 && counts[last] == 0) --last;
  analysis::FitRange range;
  range.sMin = args.sMin ? *args.sMin : centres[std::min(peak + 1, last)];
  range.sMax = args.sMax ? *args.sMax : centres[last];
  return range;
}

ResultRow runPaper(const analysis::Histogram& histogram, analysis::FitRange range) {
  const analysis::PaperFormFit fit = analysis::fitPaperForm(histogram, range);
  ResultRow row;
  row.method = "paper";
  row.n = std::to_string(fit.pointsUsed) + " bins";
  row.sMin = range.sMin;
  row.tau = fit.tau;
  row.tauError = fit.tauError;
  std::ostringstream notes;
  notes << "s0=" << formatNumber(fit.s0, 4) << " m, a=" << formatNumber(fit.a, 4)
        << ", b=" << formatNumber(fit.b, 4)
        << ", chi2_red=" << formatNumber(fit.reducedChiSquared, 3);
  if (!fit.converged) notes << ", NOT CONVERGED (" << fit.solverMessage << ")";
  row.notes = notes.str();
  row.details = {{"a", fit.a},         {"a_stderr", fit.aError},   {"b", fit.b},
                 {"b_stderr", fit.bError}, {"s0_m", fit.s0},       {"s0_stderr_m", fit.s0Error},
                 {"chi2", fit.chiSquared}, {"chi2_reduced", fit.reducedChiSquared},
                 {"bins_used", fit.pointsUsed}, {"weighted", fit.weighted},
                 {"converged", fit.converged}, {"solver", fit.solverMessage},
                 {"iterations", fit.iterations}, {"s_max_m", range.sMax}};
  row.fitted = true;
  return row;
}

ResultRow runLogLog(const analysis::Histogram& histogram, analysis::FitRange range) {
  const analysis::LogLogFit fit = analysis::fitLogLog(histogram, range);
  ResultRow row;
  row.method = "loglog";
  row.n = std::to_string(fit.pointsUsed) + " bins";
  row.sMin = range.sMin;
  row.tau = fit.tau;
  row.tauError = fit.tauError;
  row.notes = "R^2=" + formatNumber(fit.rSquared, 4) + ", empty bins skipped";
  row.details = {{"intercept", fit.intercept}, {"r_squared", fit.rSquared},
                 {"bins_used", fit.pointsUsed}, {"s_max_m", range.sMax}};
  row.fitted = true;
  return row;
}

namespace {

std::string preferenceText(const analysis::LikelihoodRatioTest& test) {
  switch (test.preferred) {
    case analysis::Preference::PowerLaw: return "power law";
    case analysis::Preference::Alternative: return analysis::alternativeName(test.alternative);
    case analysis::Preference::Neither: break;
  }
  return "neither";
}

}  // namespace

ResultRow runMle(const std::vector<double>& samples, const FitArguments& args) {
  analysis::PowerLawMleOptions options;
  if (args.sMin) options.sMin = *args.sMin;
  options.minTailCount = args.minTail;
  options.maxCandidates = args.maxCandidates;
  options.discrete = args.discrete;
  options.bootstrapReplicas = args.bootstrap;
  options.goodnessReplicas = args.bootstrap;
  options.seed = args.seed;
  const analysis::PowerLawMleResult fit = analysis::fitPowerLawMle(samples, options);
  ResultRow row;
  row.method = fit.discrete ? "mle-discrete" : "mle";
  row.n = std::to_string(fit.tailCount) + "/" + std::to_string(fit.sampleCount);
  row.sMin = fit.sMin;
  row.tau = fit.tau;
  row.tauError = fit.tauError;
  row.ciLow = fit.tauLow;
  row.ciHigh = fit.tauHigh;
  row.pValue = fit.goodnessPValue;
  std::ostringstream notes;
  notes << "tau*=" << formatNumber(fit.tauFiniteSizeCorrected, 4) << ", KS D="
        << formatNumber(fit.ksDistance, 3)
        << (fit.sMinSelected ? ", s_min by KS" : ", s_min given");
  json comparisons = json::array();
  for (const auto& test : fit.comparisons) {
    notes << "; vs " << analysis::alternativeName(test.alternative) << ": R="
          << formatNumber(test.logLikelihoodRatio, 3) << " p=" << formatNumber(test.pValue, 2)
          << " -> " << preferenceText(test);
    comparisons.push_back({{"alternative", analysis::alternativeName(test.alternative)},
                           {"log_likelihood_ratio", test.logLikelihoodRatio},
                           {"normalised_ratio", test.normalisedRatio},
                           {"p_value", test.pValue},
                           {"preferred", preferenceText(test)},
                           {"exponential_rate_per_m", test.exponentialRate},
                           {"lognormal_mu", test.lognormalMu},
                           {"lognormal_sigma", test.lognormalSigma},
                           {"alternative_converged", test.alternativeConverged}});
  }
  if (args.bootstrap == 0) notes << "; no CI or p-value (--bootstrap 0)";
  row.notes = notes.str();
  row.details = {{"tail_count", fit.tailCount},
                 {"sample_count", fit.sampleCount},
                 {"s_min_selected_by_ks", fit.sMinSelected},
                 {"candidates_tried", fit.candidatesTried},
                 {"discrete", fit.discrete},
                 {"tau_stderr_note", fit.sMinSelected
                      ? "asymptotic, conditional on s_min: too small when s_min is selected (use the bootstrap interval)"
                      : "asymptotic, at the given s_min"},
                 {"tau_finite_size_corrected", fit.tauFiniteSizeCorrected},
                 {"ks_distance", fit.ksDistance},
                 {"bootstrap_replicas", fit.bootstrapReplicas},
                 {"bootstrap_failures", fit.bootstrapFailures},
                 {"bootstrap_tau_mean", fit.bootstrapTauMean},
                 {"bootstrap_tau_stddev", fit.bootstrapTauStdDev},
                 {"bootstrap_s_min_stddev_m", fit.bootstrapSMinStdDev},
                 {"confidence_level", fit.confidenceLevel},
                 {"goodness_replicas", fit.goodnessReplicas},
                 {"comparisons", comparisons}};
  row.fitted = true;
  return row;
}

std::vector<SpreadRow> runSpread(const std::vector<double>& selected, const FitArguments& args,
                                 double binWidth) {
  std::vector<SpreadRow> rows;
  auto attempt = [&](const std::string& choice, const std::string& method, auto&& run) {
    SpreadRow row;
    row.choice = choice;
    row.method = method;
    try {
      run(row);
    } catch (const ConfigError& e) {
      row.error = e.what();
    }
    rows.push_back(row);
  };
  for (const double factor : {1.0, 10.0, 100.0}) {
    const double threshold = args.minS * factor;
    std::vector<double> samples;
    for (const double s : selected) {
      if (s >= threshold && s > 0.0) samples.push_back(s);
    }
    const std::string cut = "min-s " + formatNumber(threshold) + " m";
    struct Rule {
      std::string name;
      double sMin;
      std::size_t minTail;
    };
    const std::vector<Rule> rules = {
        {"s_min by KS, tail >= " + std::to_string(args.minTail), kNaN, args.minTail},
        {"s_min by KS, tail >= 50", kNaN, 50},
        {"s_min = bin width " + formatNumber(binWidth) + " m", binWidth, args.minTail}};
    for (const auto& rule : rules) {
      attempt(cut + ", " + rule.name, "mle", [&](SpreadRow& row) {
        if (samples.empty()) throw ConfigError("no samples at or above the threshold");
        analysis::PowerLawMleOptions options;
        options.sMin = rule.sMin;
        options.minTailCount = rule.minTail;
        options.maxCandidates = args.maxCandidates;
        options.compareAlternatives = false;
        const auto fit = analysis::fitPowerLawMle(samples, options);
        row.n = fit.tailCount;
        row.tau = fit.tau;
        row.tauError = fit.tauError;
      });
    }
    if (samples.empty()) continue;
    for (const bool logarithmic : {false, true}) {
      std::optional<analysis::Histogram> histogram;
      std::string binning;
      try {
        histogram = logarithmic
            ? analysis::Histogram::logarithmic(
                  samples, *std::min_element(samples.begin(), samples.end()), 5.0)
            : analysis::Histogram::linear(samples, binWidth);
        binning = logarithmic ? "5 log bins/decade" : "bins " + formatNumber(binWidth) + " m";
      } catch (const ConfigError&) {
        continue;
      }
      const analysis::FitRange range = leastSquaresRange(*histogram, args);
      attempt(cut + ", " + binning, "paper", [&](SpreadRow& row) {
        const auto fit = analysis::fitPaperForm(*histogram, range);
        if (!fit.converged) throw ConfigError("not converged (" + fit.solverMessage + ")");
        row.n = fit.pointsUsed;
        row.tau = fit.tau;
        row.tauError = fit.tauError;
      });
      attempt(cut + ", " + binning, "loglog", [&](SpreadRow& row) {
        const auto fit = analysis::fitLogLog(*histogram, range);
        row.n = fit.pointsUsed;
        row.tau = fit.tau;
        row.tauError = fit.tauError;
      });
    }
  }
  return rows;
}

SpreadSummary summarise(const std::vector<SpreadRow>& rows, const std::string& method) {
  std::vector<double> taus;
  for (const auto& row : rows) {
    if (row.error.empty() && (method.empty() || row.method == method)) taus.push_back(row.tau);
  }
  SpreadSummary summary;
  summary.fitted = taus.size();
  if (taus.empty()) return summary;
  summary.minimum = *std::min_element(taus.begin(), taus.end());
  summary.maximum = *std::max_element(taus.begin(), taus.end());
  if (taus.size() >= 2) {
    double mean = 0.0, sum = 0.0;
    for (const double v : taus) mean += v / double(taus.size());
    for (const double v : taus) sum += (v - mean) * (v - mean);
    summary.stdDev = std::sqrt(sum / double(taus.size() - 1));
  }
  return summary;
}

}  // namespace grainpile::app::fit
