// The uncertainty and the alternatives of a power-law MLE fit (Clauset, Shalizi & Newman
// 2009): the bootstrap of tau, the goodness-of-fit p-value from synthetic sets, and Vuong's
// likelihood-ratio tests against the exponential and the lognormal, each fitted to the tail.
#include <gsl/gsl_errno.h>
#include <gsl/gsl_multimin.h>
#include <gsl/gsl_sf_erf.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <numeric>

#include "grainpile/core/error.hpp"
#include "power_law_mle_estimator.hpp"

namespace grainpile::analysis::mle {

namespace {

/// ln Q(z), Q the standard normal upper tail 0.5 erfc(z / sqrt 2), accurate for large z.
double logUpperTail(double z) { return gsl_sf_log_erfc(z / std::sqrt(2.0)) - std::log(2.0); }

/// ln(Q(a) - Q(b)) for a < b, without cancellation in either tail.
double logNormalMass(double a, double b) {
  if (a >= 0.0) {
    const double la = logUpperTail(a), lb = logUpperTail(b);
    return la + std::log1p(-std::exp(lb - la));
  }
  if (b <= 0.0) {  // Q(a) - Q(b) = Phi(b) - Phi(a) = Q(-b) - Q(-a)
    const double lb = logUpperTail(-b), la = logUpperTail(-a);
    return lb + std::log1p(-std::exp(la - lb));
  }
  return std::log(1.0 - std::exp(logUpperTail(-a)) - std::exp(logUpperTail(b)));
}

struct MultiminDeleter {
  void operator()(gsl_multimin_fminimizer* m) const { gsl_multimin_fminimizer_free(m); }
};
struct VectorDeleter {
  void operator()(gsl_vector* v) const { gsl_vector_free(v); }
};

/// Quantile q of sorted values, linear interpolation between order statistics.
double quantile(const std::vector<double>& sorted, double q) {
  const double position = q * double(sorted.size() - 1);
  const auto low = std::size_t(std::floor(position));
  const std::size_t high = std::min(low + 1, sorted.size() - 1);
  return sorted[low] + (position - double(low)) * (sorted[high] - sorted[low]);
}

double standardDeviation(const std::vector<double>& values) {
  const double n = double(values.size());
  const double mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  double sum = 0.0;
  for (const double v : values) sum += (v - mean) * (v - mean);
  return std::sqrt(sum / (n - 1.0));
}

struct LognormalData {
  const std::vector<double>* tail;
  double sMin;
  bool discrete;
};

/// ln of the probability that the untruncated lognormal puts at or above s_min.
double lognormalLogNorm(double mu, double sigma, double sMin, bool discrete) {
  return logUpperTail((std::log(discrete ? sMin - 0.5 : sMin) - mu) / sigma);
}

/// ln p of one tail sample under the lognormal truncated at s_min, given logNorm.
double lognormalLogDensity(double x, double mu, double sigma, double logNorm,
                           bool discrete) {
  if (discrete) {
    return logNormalMass((std::log(x - 0.5) - mu) / sigma, (std::log(x + 0.5) - mu) / sigma) -
           logNorm;
  }
  const double z = (std::log(x) - mu) / sigma;
  return -std::log(x) - std::log(sigma) - 0.5 * std::log(2.0 * std::numbers::pi) -
         0.5 * z * z - logNorm;
}

double lognormalObjective(const gsl_vector* v, void* params) {
  const auto& d = *static_cast<const LognormalData*>(params);
  const double mu = gsl_vector_get(v, 0), sigma = std::exp(gsl_vector_get(v, 1));
  const double logNorm = lognormalLogNorm(mu, sigma, d.sMin, d.discrete);
  double sum = 0.0;
  for (const double x : *d.tail) sum -= lognormalLogDensity(x, mu, sigma, logNorm, d.discrete);
  return std::isfinite(sum) ? sum : 1e300;
}

}  // namespace

double Estimator::samplePowerLaw(Rng& rng, const TailFit& fit) const {
  const double u = 1.0 - uniform01(rng);  // in (0, 1]
  if (!options_.discrete) return fit.sMin * std::pow(u, -1.0 / (fit.tau - 1.0));
  // Smallest k >= k_min with P(X > k) < u, P(X >= k) = zeta(tau, k) / zeta(tau, k_min).
  const double zetaMin = hurwitzZeta(fit.tau, fit.sMin);
  double k = std::floor((fit.sMin - 0.5) * std::pow(u, -1.0 / (fit.tau - 1.0)) + 0.5);
  k = std::max(k, fit.sMin);
  if (k > 1e15) return k;  // the continuous approximation is exact enough there
  while (k > fit.sMin && hurwitzZeta(fit.tau, k) / zetaMin < u) k -= 1.0;
  while (hurwitzZeta(fit.tau, k + 1.0) / zetaMin >= u) k += 1.0;
  return k;
}

std::vector<LikelihoodRatioTest> Estimator::compare(const SortedSamples& data, const TailFit& fit) const {
  const std::vector<double> tail(data.x.begin() + std::ptrdiff_t(fit.start), data.x.end());
  std::vector<double> powerLaw(tail.size());
  const double zetaMin = options_.discrete ? hurwitzZeta(fit.tau, fit.sMin) : 0.0;
  for (std::size_t i = 0; i < tail.size(); ++i) {
    powerLaw[i] = options_.discrete
                      ? -fit.tau * std::log(tail[i]) - std::log(zetaMin)
                      : std::log(fit.tau - 1.0) - std::log(fit.sMin) -
                            fit.tau * std::log(tail[i] / fit.sMin);
  }
  std::vector<LikelihoodRatioTest> tests;
  tests.push_back(exponentialTest(tail, fit.sMin, powerLaw));
  tests.push_back(lognormalTest(tail, fit.sMin, powerLaw));
  return tests;
}

LikelihoodRatioTest Estimator::vuong(Alternative alternative, const std::vector<double>& powerLaw,
                                     const std::vector<double>& other) const {
  LikelihoodRatioTest test;
  test.alternative = alternative;
  const double n = double(powerLaw.size());
  double ratio = 0.0;
  for (std::size_t i = 0; i < powerLaw.size(); ++i) ratio += powerLaw[i] - other[i];
  const double mean = ratio / n;
  double variance = 0.0;
  for (std::size_t i = 0; i < powerLaw.size(); ++i) {
    const double d = powerLaw[i] - other[i] - mean;
    variance += d * d / n;
  }
  test.logLikelihoodRatio = ratio;
  if (variance > 0.0) {
    test.normalisedRatio = ratio / std::sqrt(n * variance);
    test.pValue = std::erfc(std::abs(ratio) / std::sqrt(2.0 * n * variance));
  } else {
    test.normalisedRatio = 0.0;
    test.pValue = 1.0;
  }
  if (test.pValue < options_.significance) {
    test.preferred = ratio > 0.0 ? Preference::PowerLaw : Preference::Alternative;
  }
  return test;
}

LikelihoodRatioTest Estimator::exponentialTest(const std::vector<double>& tail, double sMin,
                                               const std::vector<double>& powerLaw) const {
  double excess = 0.0;
  for (const double x : tail) excess += (x - sMin) / double(tail.size());
  std::vector<double> logDensity(tail.size());
  double rate;
  if (options_.discrete) {  // geometric: (1 - q) q^(k - k_min), q = m / (1 + m)
    const double q = excess / (1.0 + excess);
    rate = -std::log(q);
    for (std::size_t i = 0; i < tail.size(); ++i) {
      logDensity[i] = std::log1p(-q) + (tail[i] - sMin) * std::log(q);
    }
  } else {  // lambda exp(-lambda (s - s_min)), lambda = 1 / mean excess
    rate = 1.0 / excess;
    for (std::size_t i = 0; i < tail.size(); ++i) {
      logDensity[i] = std::log(rate) - rate * (tail[i] - sMin);
    }
  }
  LikelihoodRatioTest test = vuong(Alternative::Exponential, powerLaw, logDensity);
  test.exponentialRate = rate;
  return test;
}

LikelihoodRatioTest Estimator::lognormalTest(const std::vector<double>& tail, double sMin,
                                             const std::vector<double>& powerLaw) const {
  double mean = 0.0, meanSquare = 0.0;
  for (const double x : tail) {
    mean += std::log(x) / double(tail.size());
    meanSquare += std::log(x) * std::log(x) / double(tail.size());
  }
  const double sd = std::sqrt(std::max(meanSquare - mean * mean, 0.0));
  LognormalData data{&tail, sMin, options_.discrete};
  gsl_multimin_function function{lognormalObjective, 2, &data};
  std::unique_ptr<gsl_multimin_fminimizer, MultiminDeleter> minimizer(
      gsl_multimin_fminimizer_alloc(gsl_multimin_fminimizer_nmsimplex2, 2));
  std::unique_ptr<gsl_vector, VectorDeleter> x(gsl_vector_alloc(2)), step(gsl_vector_alloc(2));
  if (!minimizer || !x || !step) throw Error("power-law MLE: cannot allocate the GSL minimiser");
  gsl_vector_set(x.get(), 0, mean);
  gsl_vector_set(x.get(), 1, std::log(sd > 0.0 ? sd : 1.0));
  bool converged = false;
  // Two rounds: Nelder-Mead can stall on a flat ridge, a restart with fresh steps helps.
  for (int round = 0; round < 2; ++round) {
    gsl_vector_set_all(step.get(), 0.5);
    gsl_multimin_fminimizer_set(minimizer.get(), &function, x.get(), step.get());
    converged = false;
    for (int iteration = 0; iteration < 2000; ++iteration) {
      if (gsl_multimin_fminimizer_iterate(minimizer.get()) != GSL_SUCCESS) break;
      if (gsl_multimin_test_size(gsl_multimin_fminimizer_size(minimizer.get()), 1e-8) ==
          GSL_SUCCESS) {
        converged = true;
        break;
      }
    }
    gsl_vector_memcpy(x.get(), gsl_multimin_fminimizer_x(minimizer.get()));
  }
  const double mu = gsl_vector_get(x.get(), 0), sigma = std::exp(gsl_vector_get(x.get(), 1));
  std::vector<double> logDensity(tail.size());
  const double logNorm = lognormalLogNorm(mu, sigma, sMin, options_.discrete);
  for (std::size_t i = 0; i < tail.size(); ++i) {
    logDensity[i] = lognormalLogDensity(tail[i], mu, sigma, logNorm, options_.discrete);
  }
  LikelihoodRatioTest test = vuong(Alternative::Lognormal, powerLaw, logDensity);
  test.lognormalMu = mu;
  test.lognormalSigma = sigma;
  test.alternativeConverged = converged;
  return test;
}

void bootstrapTau(const Estimator& estimator, const SortedSamples& data, const PowerLawMleOptions& options,
                  PowerLawMleResult& result) {
  Rng rng(options.seed);
  std::vector<double> taus, sMins, resample(data.size());
  for (std::size_t r = 0; r < options.bootstrapReplicas; ++r) {
    for (double& value : resample) value = data.x[uniformIndex(rng, data.size())];
    try {
      const auto replica = estimator.fitAll(SortedSamples(resample));
      taus.push_back(replica.fit.tau);
      sMins.push_back(replica.fit.sMin);
    } catch (const ConfigError&) {
      ++result.bootstrapFailures;
    }
  }
  result.bootstrapReplicas = taus.size();
  result.confidenceLevel = options.confidenceLevel;
  if (taus.size() >= 2) {
    result.bootstrapTauMean =
        std::accumulate(taus.begin(), taus.end(), 0.0) / double(taus.size());
    result.bootstrapTauStdDev = standardDeviation(taus);
    result.bootstrapSMinStdDev = standardDeviation(sMins);
    std::sort(taus.begin(), taus.end());
    result.tauLow = quantile(taus, 0.5 * (1.0 - options.confidenceLevel));
    result.tauHigh = quantile(taus, 0.5 * (1.0 + options.confidenceLevel));
  }
}

void goodnessOfFit(const Estimator& estimator, const SortedSamples& data, const TailFit& fit,
                   const PowerLawMleOptions& options, PowerLawMleResult& result) {
  // A second stream, so that enabling one bootstrap does not change the other.
  Rng rng(options.seed ^ 0x9E3779B97F4A7C15ULL);
  const std::size_t below = fit.start;
  const double tailFraction = double(fit.count) / double(data.size());
  std::vector<double> synthetic(data.size());
  std::size_t atLeastAsFar = 0, fitted = 0;
  for (std::size_t r = 0; r < options.goodnessReplicas; ++r) {
    for (double& value : synthetic) {
      value = (below == 0 || uniform01(rng) < tailFraction)
                  ? estimator.samplePowerLaw(rng, fit)
                  : data.x[uniformIndex(rng, below)];
    }
    try {
      const auto replica = estimator.fitAll(SortedSamples(synthetic));
      ++fitted;
      if (replica.fit.ks >= fit.ks) ++atLeastAsFar;
    } catch (const ConfigError&) {
      // A synthetic set with too few distinct tail values: not counted.
    }
  }
  result.goodnessReplicas = fitted;
  if (fitted > 0) result.goodnessPValue = double(atLeastAsFar) / double(fitted);
}

}  // namespace grainpile::analysis::mle
