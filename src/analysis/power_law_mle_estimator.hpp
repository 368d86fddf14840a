#pragma once
// The estimator behind analysis::fitPowerLawMle, shared by its two halves: the tail fit, the
// KS selection of s_min and the driver; and the inference on a fit (the bootstrap of tau,
// the goodness of fit, the likelihood-ratio tests against the exponential and the
// lognormal). Clauset, Shalizi & Newman (2009).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <random>
#include <vector>

#include "grainpile/analysis/power_law_fit.hpp"

namespace grainpile::analysis::mle {

using Rng = std::mt19937_64;

/// Uniform in [0, 1) from the top 53 bits of one draw.
inline double uniform01(Rng& rng) { return double(rng() >> 11) * 0x1.0p-53; }
/// Uniform index in [0, n); the modulo bias is below n / 2^64.
inline std::size_t uniformIndex(Rng& rng, std::size_t n) { return std::size_t(rng() % n); }

/// Samples sorted ascending, with suffix sums of their logarithms for tail sums.
struct SortedSamples {
  std::vector<double> x, logX, suffixLog;  // suffixLog[k] = sum over i >= k of ln x_i

  explicit SortedSamples(std::vector<double> values) : x(std::move(values)) {
    std::sort(x.begin(), x.end());
    logX.resize(x.size());
    suffixLog.assign(x.size() + 1, 0.0);
    for (std::size_t i = 0; i < x.size(); ++i) logX[i] = std::log(x[i]);
    for (std::size_t i = x.size(); i-- > 0;) suffixLog[i] = suffixLog[i + 1] + logX[i];
  }
  std::size_t size() const { return x.size(); }
};

/// A power law fitted to the samples x[start..] >= sMin.
struct TailFit {
  double sMin = 0.0, tau = 0.0, tauError = 0.0, ks = 0.0, logLikelihood = 0.0;
  std::size_t start = 0, count = 0;
  bool atLimit = false;
};

/// Hurwitz zeta(s, q); NaN where GSL fails.
double hurwitzZeta(double s, double q);

class Estimator {
 public:
  explicit Estimator(const PowerLawMleOptions& options) : options_(options) {}

  /// Fits the tail x[start..] with lower cut sMin; nullopt when every tail sample is equal.
  std::optional<TailFit> fitTail(const SortedSamples& data, std::size_t start, double sMin) const;

  struct Selection {
    TailFit fit;
    std::size_t candidatesTried = 0;
    bool selected = false;
  };

  /// The full procedure on one data set: a fixed s_min, or the KS selection.
  /// @throws ConfigError when no tail can be fitted
  Selection fitAll(const SortedSamples& data) const;

  /// One draw from the fitted power law above sMin.
  double samplePowerLaw(Rng& rng, const TailFit& fit) const;

  /// Likelihood-ratio tests of the fitted tail against the exponential and the lognormal.
  std::vector<LikelihoodRatioTest> compare(const SortedSamples& data, const TailFit& fit) const;

 private:
  bool fitDiscrete(const SortedSamples& data, TailFit& fit) const;
  static double continuousKs(const SortedSamples& data, const TailFit& fit);
  /// Sup distance of the step CDFs: at each distinct value and just below it.
  static double discreteKs(const SortedSamples& data, const TailFit& fit);
  LikelihoodRatioTest vuong(Alternative alternative, const std::vector<double>& powerLaw,
                            const std::vector<double>& other) const;
  LikelihoodRatioTest exponentialTest(const std::vector<double>& tail, double sMin,
                                      const std::vector<double>& powerLaw) const;
  LikelihoodRatioTest lognormalTest(const std::vector<double>& tail, double sMin,
                                    const std::vector<double>& powerLaw) const;

  const PowerLawMleOptions& options_;
};

/// The bootstrap of tau: options.bootstrapReplicas resamples of the data, each fitted by the
/// full procedure; fills the bootstrap fields and the percentile interval of result.
void bootstrapTau(const Estimator& estimator, const SortedSamples& data, const PowerLawMleOptions& options,
                  PowerLawMleResult& result);

/// The goodness-of-fit p-value: the fraction of options.goodnessReplicas synthetic sets (the
/// fitted power law above s_min, the data below it) whose KS distance is at least the data's.
void goodnessOfFit(const Estimator& estimator, const SortedSamples& data, const TailFit& fit,
                   const PowerLawMleOptions& options, PowerLawMleResult& result);

}  // namespace grainpile::analysis::mle
