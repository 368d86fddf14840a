#pragma once
/**
 * Estimators of the exponent tau of a displacement distribution D(s) ~ s^-tau, with their
 * errors. tau is fragile (docs/physics.md, "Observables", D(s)), so every estimator reports
 * its statistical error and the choices it made (range, s_min, points used); run several and
 * report the spread.
 *
 * 1. fitPaperForm: weighted nonlinear least squares of the paper's form (PRE 1997, Fig. 1b)
 *      D(s) = a + b / (s - s0)^tau
 *    to histogram points, with s0 = s_first - exp(u) so that s - s0 > 0 at every point
 *    (s_first: smallest s in the range). Trust-region Levenberg-Marquardt
 *    (gsl_multifit_nlinear), started from the best point of a grid over (s0, tau) on which
 *    a and b are solved linearly. Errors come from the covariance (J^T J)^-1; see
 *    PaperFormFit for how it is scaled. Binned least squares is biased for sparse tails
 *    (CSN 2009, section 3): prefer the MLE for the headline number.
 * 2. fitLogLog: ordinary least squares of ln D against ln s over points with D > 0; tau is
 *    minus the slope, its error the textbook slope error sqrt(RSS / (m - 2) / Sxx). This is
 *    what a "slope on a log-log plot" means; it shares the bias of 1.
 * 3. fitPowerLawMle: maximum likelihood after Clauset, Shalizi & Newman, SIAM Review 51, 661
 *    (2009), "CSN" below, for the tail s >= s_min of the raw samples:
 *    - continuous: p(s) = (tau - 1) / s_min (s / s_min)^-tau, with
 *        tau = 1 + n / sum ln(s_i / s_min),  error (tau - 1) / sqrt(n)      (CSN eq. 3.1, 3.2)
 *      and the unbiased tau* = 1 + (n - 1)/n (tau - 1) (E[tau] = (n tau_true - 1)/(n - 1)).
 *    - discrete (samples are integers k >= 1, e.g. s in units of a bin width):
 *        p(k) = k^-tau / zeta(tau, k_min), Hurwitz zeta, likelihood maximised numerically
 *      (Brent, gsl_min); error 1 / sqrt(-d2 lnL / dtau2) from the observed information.
 *    - s_min: given, or chosen to minimise the Kolmogorov-Smirnov distance between the tail
 *      and its fitted model over candidate values with at least minTailCount samples above
 *      (CSN section 3.3).
 *    - bootstrap: the whole procedure (s_min selection included) repeated on resamples with
 *      replacement; a percentile confidence interval and a standard deviation of tau.
 *    - goodness of fit (CSN section 4.1): semi-parametric bootstrap. Each synthetic data set
 *      has the size of the data; each of its points is, with probability n_tail/n, drawn
 *      from the fitted power law above s_min, and otherwise drawn uniformly from the
 *      observed samples below s_min. It is fitted like the data (s_min selection included)
 *      and p is the fraction of synthetic KS distances >= the observed one. p <= 0.1 rules
 *      the power law out (CSN); a large p does not prove it.
 *    - likelihood ratios (CSN section 5) against an exponential and a lognormal fitted by
 *      maximum likelihood to the same tail (both truncated at s_min; in the discrete case
 *      their discrete forms, a geometric law and a lognormal binned on [k - 1/2, k + 1/2)).
 *      R = sum ln(p_pl(s_i) / p_alt(s_i)) > 0 favours the power law; Vuong's two-sided
 *      p = erfc(|R| / sqrt(2 n sigma^2)), sigma^2 the variance of the pointwise log ratios.
 *      The lognormal can mimic a power law over a finite range: "neither" is common.
 * All random draws use std::mt19937_64 seeded from the options, turned into numbers by
 * this module's own arithmetic (not std::*_distribution, whose output differs between
 * standard libraries), so results are reproducible everywhere.
 * GSL's error handler is switched off while a GSL routine runs (it is restored afterwards):
 * the functions are not safe to call from several threads at once.
 */
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "grainpile/analysis/histogram.hpp"

namespace grainpile::analysis {

/// A closed range of s [m] that a fit uses; the default is everything.
struct FitRange {
  double sMin = 0.0;                                       ///< lowest s used [m]
  double sMax = std::numeric_limits<double>::infinity();   ///< highest s used [m]
};

struct PaperFormOptions {
  /// Weight each point by 1/error^2 when all used points have error > 0.
  bool useErrors = true;
  std::size_t maxIterations = 1000;
};

/**
 * Result of fitPaperForm: D(s) = a + b / (s - s0)^tau.
 * Errors: from the covariance C = (J^T W J)^-1. Weighted: C as is, multiplied by chi2_red
 * when chi2_red > 1 (the errors cannot be smaller than the scatter says). Unweighted: C
 * times chi2 / dof, the residual variance. A noiseless exact curve therefore has zero
 * errors.
 */
struct PaperFormFit {
  double a = 0.0, b = 0.0, s0 = 0.0, tau = 0.0;  ///< [D], [D m^tau], [m], [1]
  double aError = 0.0, bError = 0.0, s0Error = 0.0, tauError = 0.0;
  double chiSquared = 0.0;         ///< weighted: sum of squared normalised residuals
  double reducedChiSquared = 0.0;  ///< chiSquared / (pointsUsed - 4)
  std::size_t pointsUsed = 0;
  bool weighted = false;
  bool converged = false;          ///< the solver met its tolerances
  std::size_t iterations = 0;
  std::string solverMessage;       ///< GSL's word on how it stopped
  FitRange range;                  ///< the range requested
};

/**
 * Fits D(s) = a + b / (s - s0)^tau to the points with s in range.
 * @param points finite s [m] and D; D >= 0 not required; error >= 0
 * @throws ConfigError on empty or non-finite input, a negative error, or fewer than 5
 *         points (of distinct s) in range
 * @throws Error when the GSL workspace cannot be set up
 */
PaperFormFit fitPaperForm(std::span<const DistributionPoint> points, FitRange range = {},
                          const PaperFormOptions& options = {});
/// Fits the histogram's density() points.
PaperFormFit fitPaperForm(const Histogram& histogram, FitRange range = {},
                          const PaperFormOptions& options = {});

/// Result of fitLogLog: ln D = intercept - tau ln(s / 1 m).
struct LogLogFit {
  double tau = 0.0;        ///< minus the slope
  double tauError = 0.0;   ///< standard error of the slope
  double intercept = 0.0;  ///< ln D at s = 1 m
  double rSquared = 0.0;   ///< coefficient of determination
  std::size_t pointsUsed = 0;  ///< points in range with D > 0
  FitRange range;
};

/**
 * Least squares of ln D on ln s over the points in range with D > 0 (empty bins skipped).
 * @throws ConfigError on empty or non-finite input, a negative D, s <= 0 in range, or
 *         fewer than 3 usable points of distinct s
 */
LogLogFit fitLogLog(std::span<const DistributionPoint> points, FitRange range = {});
LogLogFit fitLogLog(const Histogram& histogram, FitRange range = {});

enum class Alternative { Exponential, Lognormal };
enum class Preference { PowerLaw, Alternative, Neither };
/// "exponential" or "lognormal".
std::string alternativeName(Alternative alternative);

/// Vuong's likelihood-ratio test of the tail's power law against one alternative.
struct LikelihoodRatioTest {
  Alternative alternative = Alternative::Exponential;
  double logLikelihoodRatio = 0.0;  ///< R = sum ln(p_pl / p_alt); > 0 favours the power law
  double normalisedRatio = 0.0;     ///< R / (sigma sqrt(n))
  double pValue = 1.0;              ///< two-sided; small means the sign of R is significant
  Preference preferred = Preference::Neither;  ///< at the options' significance
  /// Exponential: rate lambda [1/m] of exp(-lambda (s - s_min)) (discrete: per unit k).
  double exponentialRate = std::numeric_limits<double>::quiet_NaN();
  /// Lognormal: mean and standard deviation of ln(s / 1 m) before truncation.
  double lognormalMu = std::numeric_limits<double>::quiet_NaN();
  double lognormalSigma = std::numeric_limits<double>::quiet_NaN();
  bool alternativeConverged = true;  ///< the alternative's numerical MLE converged
};

struct PowerLawMleOptions {
  /// Samples are integers k >= 1 and the discrete (Hurwitz zeta) likelihood is used.
  bool discrete = false;
  /// Fixed s_min [m] (> 0); NaN selects s_min by the KS distance.
  double sMin = std::numeric_limits<double>::quiet_NaN();
  /// Fewest samples a tail may have, for selection and for the fit (>= 2).
  std::size_t minTailCount = 10;
  /// Most candidate s_min values tried, spread evenly over the sorted distinct samples;
  /// 0 (the default) tries every distinct sample value with a tail of minTailCount, as
  /// Clauset, Shalizi & Newman's code and the powerlaw package do. A selection costs
  /// O(candidates x n): about 0.1 s for 5000 distinct samples, and each bootstrap and
  /// goodness-of-fit replica repeats it.
  std::size_t maxCandidates = 0;
  /// Upper end of the tau search in the discrete case.
  double tauMax = 20.0;
  /// Bootstrap resamples for the confidence interval; 0 skips it.
  std::size_t bootstrapReplicas = 0;
  double confidenceLevel = 0.95;  ///< of the percentile interval, in (0, 1)
  /// Synthetic data sets for the goodness-of-fit p-value; 0 skips it.
  std::size_t goodnessReplicas = 0;
  /// Run the likelihood-ratio tests against the exponential and the lognormal.
  bool compareAlternatives = true;
  /// Vuong p-value below which a likelihood-ratio test states a preference (CSN use 0.1).
  double significance = 0.1;
  std::uint64_t seed = 1;
};

struct PowerLawMleResult {
  bool discrete = false;
  double tau = 0.0;
  double tauError = 0.0;  ///< asymptotic standard error (see file comment)
  /// Continuous: the unbiased 1 + (n - 1)/n (tau - 1); discrete: NaN (no closed form).
  double tauFiniteSizeCorrected = std::numeric_limits<double>::quiet_NaN();
  double sMin = 0.0;           ///< [m] (discrete: in sample units)
  bool sMinSelected = false;   ///< chosen by the KS distance (false: given)
  std::size_t candidatesTried = 0;
  std::size_t tailCount = 0;   ///< samples >= s_min
  std::size_t sampleCount = 0; ///< all samples
  double ksDistance = 0.0;     ///< between the tail and the fitted model
  double logLikelihood = 0.0;  ///< of the tail under the fitted power law
  bool tauAtSearchLimit = false;  ///< discrete: the maximum sits at tauMax or near 1

  std::size_t bootstrapReplicas = 0;  ///< resamples that gave a fit
  std::size_t bootstrapFailures = 0;  ///< resamples with too few tail samples
  double bootstrapTauMean = std::numeric_limits<double>::quiet_NaN();
  double bootstrapTauStdDev = std::numeric_limits<double>::quiet_NaN();
  double bootstrapSMinStdDev = std::numeric_limits<double>::quiet_NaN();
  double confidenceLevel = std::numeric_limits<double>::quiet_NaN();
  double tauLow = std::numeric_limits<double>::quiet_NaN();   ///< percentile interval
  double tauHigh = std::numeric_limits<double>::quiet_NaN();

  std::size_t goodnessReplicas = 0;  ///< synthetic sets that gave a fit
  double goodnessPValue = std::numeric_limits<double>::quiet_NaN();

  std::vector<LikelihoodRatioTest> comparisons;  ///< exponential, then lognormal
};

/**
 * Maximum-likelihood power-law fit of the tail of samples (see file comment).
 * @param samples continuous: s [m], each finite and > 0 (drop grains that did not move
 *        first); discrete: integers >= 1
 * @throws ConfigError on empty or non-finite samples, s <= 0, a non-integer sample in the
 *         discrete case, an option out of range, fewer than minTailCount samples >= s_min,
 *         or a tail whose samples are all equal
 */
PowerLawMleResult fitPowerLawMle(std::span<const double> samples,
                                 const PowerLawMleOptions& options = {});

/**
 * Concatenates samples from several sources (seeds, sample times, tilts) into one set,
 * in the order given, for fitting as one distribution.
 * @throws ConfigError when there is no source, every source is empty, or a sample is
 *         non-finite (the message names the source)
 */
std::vector<double> poolSamples(const std::vector<std::vector<double>>& sources);

}  // namespace grainpile::analysis
