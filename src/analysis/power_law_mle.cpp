// Maximum-likelihood power-law estimation after Clauset, Shalizi & Newman (2009): the tail
// fit, the KS selection of s_min, and fitPowerLawMle itself. The bootstrap, the goodness of
// fit and the likelihood-ratio tests are the estimator's inference part (bootstrapTau,
// goodnessOfFit, Estimator::compare).
#include <gsl/gsl_errno.h>
#include <gsl/gsl_min.h>
#include <gsl/gsl_sf_zeta.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include "grainpile/analysis/power_law_fit.hpp"
#include "grainpile/core/error.hpp"
#include "gsl_guard.hpp"
#include "power_law_mle_estimator.hpp"
#include "sample_checks.hpp"

namespace grainpile::analysis {

namespace mle {

namespace {

struct DiscreteObjective {
  double count, sumLog, kMin;
};

/// Minus the discrete log-likelihood, n ln zeta(tau, k_min) + tau sum ln k.
double discreteNegLogLikelihood(double tau, void* params) {
  const auto& o = *static_cast<const DiscreteObjective*>(params);
  const double zeta = hurwitzZeta(tau, o.kMin);
  if (!(zeta > 0.0) || !std::isfinite(zeta)) return 1e300;
  return o.count * std::log(zeta) + tau * o.sumLog;
}

struct MinimizerDeleter {
  void operator()(gsl_min_fminimizer* m) const { gsl_min_fminimizer_free(m); }
};

}  // namespace

double hurwitzZeta(double s, double q) {
  gsl_sf_result result;
  if (gsl_sf_hzeta_e(s, q, &result) != GSL_SUCCESS) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return result.val;
}

std::optional<TailFit> Estimator::fitTail(const SortedSamples& data, std::size_t start,
                                          double sMin) const {
  TailFit fit;
  fit.sMin = sMin;
  fit.start = start;
  fit.count = data.size() - start;
  if (data.x[start] == data.x.back() && data.x[start] == sMin) return std::nullopt;
  if (options_.discrete) {
    if (!fitDiscrete(data, fit)) return std::nullopt;
  } else {
    const double n = double(fit.count);
    const double sumLogRatio = data.suffixLog[start] - n * std::log(sMin);
    if (!(sumLogRatio > 0.0)) return std::nullopt;
    fit.tau = 1.0 + n / sumLogRatio;
    fit.tauError = (fit.tau - 1.0) / std::sqrt(n);
    fit.logLikelihood = n * std::log(fit.tau - 1.0) - n * std::log(sMin) - fit.tau * sumLogRatio;
    fit.ks = continuousKs(data, fit);
  }
  return fit;
}

Estimator::Selection Estimator::fitAll(const SortedSamples& data) const {
  const std::size_t n = data.size();
  Selection selection;
  if (!std::isnan(options_.sMin)) {
    const auto start = std::size_t(
        std::lower_bound(data.x.begin(), data.x.end(), options_.sMin) - data.x.begin());
    const std::size_t tail = n - start;
    if (tail < options_.minTailCount) {
      throw ConfigError("power-law MLE: only " + std::to_string(tail) + " of " +
                        std::to_string(n) + " samples are >= s_min = " +
                        detail::formatValue(options_.sMin) + " (need at least " +
                        std::to_string(options_.minTailCount) + ")");
    }
    auto fit = fitTail(data, start, options_.sMin);
    if (!fit) {
      throw ConfigError("power-law MLE: all " + std::to_string(tail) +
                        " samples >= s_min are equal; no exponent can be fitted");
    }
    selection.fit = *fit;
    selection.candidatesTried = 1;
    return selection;
  }
  // Candidates: the first index of each distinct value with a tail of minTailCount.
  std::vector<std::size_t> candidates;
  for (std::size_t i = 0; i < n && n - i >= options_.minTailCount; ++i) {
    if (i == 0 || data.x[i] != data.x[i - 1]) candidates.push_back(i);
  }
  if (candidates.empty()) {
    throw ConfigError("power-law MLE: " + std::to_string(n) +
                      " samples are too few for a tail of at least " +
                      std::to_string(options_.minTailCount));
  }
  if (options_.maxCandidates > 0 && candidates.size() > options_.maxCandidates) {
    std::vector<std::size_t> thinned;
    const std::size_t m = options_.maxCandidates;
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t pick =
          m == 1 ? 0 : std::size_t(std::llround(double(j) * double(candidates.size() - 1) /
                                                double(m - 1)));
      if (thinned.empty() || candidates[pick] != thinned.back()) {
        thinned.push_back(candidates[pick]);
      }
    }
    candidates = std::move(thinned);
  }
  bool found = false;
  for (const std::size_t start : candidates) {
    auto fit = fitTail(data, start, data.x[start]);
    ++selection.candidatesTried;
    if (!fit) continue;
    if (!found || fit->ks < selection.fit.ks) selection.fit = *fit;
    found = true;
  }
  if (!found) {
    throw ConfigError("power-law MLE: every candidate tail has all samples equal; no "
                      "exponent can be fitted");
  }
  selection.selected = true;
  return selection;
}

bool Estimator::fitDiscrete(const SortedSamples& data, TailFit& fit) const {
  DiscreteObjective objective{double(fit.count), data.suffixLog[fit.start], fit.sMin};
  void* params = &objective;
  // Coarse scan of tau - 1 from 1e-3 to tauMax - 1, log-spaced, then Brent.
  constexpr int kScan = 60;
  const double logLow = std::log(1e-3), logHigh = std::log(options_.tauMax - 1.0);
  std::vector<double> taus(kScan), values(kScan);
  for (int j = 0; j < kScan; ++j) {
    taus[j] = 1.0 + std::exp(logLow + (logHigh - logLow) * j / (kScan - 1));
    values[j] = discreteNegLogLikelihood(taus[j], params);
  }
  const int best = int(std::min_element(values.begin(), values.end()) - values.begin());
  double tau = taus[best];
  fit.atLimit = best == 0 || best == kScan - 1;
  if (!fit.atLimit) {
    gsl_function function{discreteNegLogLikelihood, params};
    std::unique_ptr<gsl_min_fminimizer, MinimizerDeleter> minimizer(
        gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent));
    if (!minimizer) throw Error("power-law MLE: cannot allocate the GSL minimiser");
    if (gsl_min_fminimizer_set_with_values(minimizer.get(), &function, taus[best],
                                           values[best], taus[best - 1], values[best - 1],
                                           taus[best + 1], values[best + 1]) == GSL_SUCCESS) {
      for (int iteration = 0; iteration < 200; ++iteration) {
        if (gsl_min_fminimizer_iterate(minimizer.get()) != GSL_SUCCESS) break;
        const double low = gsl_min_fminimizer_x_lower(minimizer.get());
        const double high = gsl_min_fminimizer_x_upper(minimizer.get());
        if (gsl_min_test_interval(low, high, 1e-12, 1e-12) == GSL_SUCCESS) break;
      }
      tau = gsl_min_fminimizer_x_minimum(minimizer.get());
    }
  }
  const double f0 = discreteNegLogLikelihood(tau, params);
  if (!(f0 < 1e300)) return false;
  fit.tau = tau;
  fit.logLikelihood = -f0;
  // Observed information: second derivative of -lnL by central differences.
  const double h = std::max(1e-7, 1e-3 * (tau - 1.0));
  const double curvature = (discreteNegLogLikelihood(tau + h, params) - 2.0 * f0 +
                            discreteNegLogLikelihood(tau - h, params)) / (h * h);
  fit.tauError = curvature > 0.0 ? 1.0 / std::sqrt(curvature)
                                 : std::numeric_limits<double>::infinity();
  fit.ks = discreteKs(data, fit);
  return true;
}

double Estimator::continuousKs(const SortedSamples& data, const TailFit& fit) {
  const double n = double(fit.count), logMin = std::log(fit.sMin);
  double distance = 0.0;
  for (std::size_t i = 0; i < fit.count; ++i) {
    const double model = 1.0 - std::exp((1.0 - fit.tau) * (data.logX[fit.start + i] - logMin));
    distance = std::max({distance, double(i + 1) / n - model, model - double(i) / n});
  }
  return distance;
}

double Estimator::discreteKs(const SortedSamples& data, const TailFit& fit) {
  const double n = double(fit.count);
  const double zetaMin = hurwitzZeta(fit.tau, fit.sMin);
  double distance = 0.0, below = 0.0, previous = fit.sMin - 1.0;
  std::size_t i = fit.start;
  while (i < data.size()) {
    const double value = data.x[i];
    std::size_t j = i;
    while (j < data.size() && data.x[j] == value) ++j;
    if (value - 1.0 > previous) {  // gap: the empirical CDF is flat up to value - 1
      const double model = 1.0 - hurwitzZeta(fit.tau, value) / zetaMin;
      distance = std::max(distance, std::abs(below - model));
    }
    const double empirical = double(j - fit.start) / n;
    const double model = 1.0 - hurwitzZeta(fit.tau, value + 1.0) / zetaMin;
    distance = std::max(distance, std::abs(empirical - model));
    below = empirical;
    previous = value;
    i = j;
  }
  return distance;
}

}  // namespace mle

namespace {

/// The largest integer sample accepted in the discrete case: doubles are exact up to 2^53.
constexpr double kMaxDiscrete = 9007199254740992.0;

void checkOptions(const PowerLawMleOptions& options) {
  requireParam(options.minTailCount >= 2, "power-law MLE minimum tail count",
               double(options.minTailCount), ">= 2");
  requireParam(std::isnan(options.sMin) || (std::isfinite(options.sMin) && options.sMin > 0.0),
               "power-law MLE s_min", options.sMin, "> 0 m (or NaN to select it)");
  if (options.discrete && !std::isnan(options.sMin)) {
    requireParam(options.sMin >= 1.0 && options.sMin == std::floor(options.sMin),
                 "discrete power-law MLE s_min", options.sMin, "an integer >= 1");
  }
  requireParam(std::isfinite(options.tauMax) && options.tauMax > 1.01, "power-law MLE tauMax",
               options.tauMax, "> 1.01");
  requireParam(options.confidenceLevel > 0.0 && options.confidenceLevel < 1.0,
               "power-law MLE confidence level", options.confidenceLevel, "in (0, 1)");
  requireParam(options.significance > 0.0 && options.significance < 1.0,
               "power-law MLE significance", options.significance, "in (0, 1)");
}

}  // namespace

std::string alternativeName(Alternative alternative) {
  return alternative == Alternative::Exponential ? "exponential" : "lognormal";
}

PowerLawMleResult fitPowerLawMle(std::span<const double> samples,
                                 const PowerLawMleOptions& options) {
  checkOptions(options);
  if (options.discrete) {
    detail::checkSamples(samples, "discrete power-law samples", 1.0, false);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (samples[i] != std::floor(samples[i]) || samples[i] > kMaxDiscrete) {
        throw ConfigError("discrete power-law samples must be integers <= 2^53 (got " +
                          detail::formatValue(samples[i]) + " at index " + std::to_string(i) +
                          ")");
      }
    }
  } else {
    detail::checkSamples(samples, "power-law samples s [m]", 0.0, true);
  }
  detail::GslErrorHandlerOff handlerOff;
  const mle::Estimator estimator(options);
  const mle::SortedSamples data(std::vector<double>(samples.begin(), samples.end()));
  const mle::Estimator::Selection selection = estimator.fitAll(data);
  const mle::TailFit& fit = selection.fit;

  PowerLawMleResult result;
  result.discrete = options.discrete;
  result.tau = fit.tau;
  result.tauError = fit.tauError;
  if (!options.discrete) {
    const double n = double(fit.count);
    result.tauFiniteSizeCorrected = 1.0 + (n - 1.0) / n * (fit.tau - 1.0);
  }
  result.sMin = fit.sMin;
  result.sMinSelected = selection.selected;
  result.candidatesTried = selection.candidatesTried;
  result.tailCount = fit.count;
  result.sampleCount = data.size();
  result.ksDistance = fit.ks;
  result.logLikelihood = fit.logLikelihood;
  result.tauAtSearchLimit = fit.atLimit;

  if (options.bootstrapReplicas > 0) bootstrapTau(estimator, data, options, result);
  if (options.goodnessReplicas > 0) goodnessOfFit(estimator, data, fit, options, result);
  if (options.compareAlternatives) result.comparisons = estimator.compare(data, fit);
  return result;
}

}  // namespace grainpile::analysis
