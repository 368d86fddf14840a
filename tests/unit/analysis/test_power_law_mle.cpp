#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <random>
#include <vector>

#include "grainpile/analysis/power_law_fit.hpp"
#include "grainpile/core/error.hpp"

using namespace grainpile;
using namespace grainpile::analysis;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

/// Uniform in [0, 1) from the top 53 bits, independent of the standard library.
double uniform01(std::mt19937_64& rng) { return double(rng() >> 11) * 0x1.0p-53; }

/// Inverse-CDF draws from p(s) = (tau - 1)/sMin (s/sMin)^-tau, s >= sMin.
std::vector<double> continuousPowerLaw(std::mt19937_64& rng, double tau, double sMin,
                                       std::size_t n) {
  std::vector<double> s(n);
  for (double& x : s) x = sMin * std::pow(1.0 - uniform01(rng), -1.0 / (tau - 1.0));
  return s;
}

/**
 * Draws from the zeta law p(k) = k^-tau / zeta(tau), k >= kMin, by Devroye's rejection
 * method (Non-Uniform Random Variate Generation, 1986, X.6.1), written without the module's
 * Hurwitz-zeta code so that the test does not check the estimator against itself. Draws
 * below kMin are rejected, which leaves the law conditioned on k >= kMin.
 */
std::vector<double> discretePowerLaw(std::mt19937_64& rng, double tau, double kMin,
                                     std::size_t n) {
  const double b = std::pow(2.0, tau - 1.0);
  std::vector<double> k;
  while (k.size() < n) {
    const double u = 1.0 - uniform01(rng), v = uniform01(rng);
    const double x = std::floor(std::pow(u, -1.0 / (tau - 1.0)));
    const double t = std::pow(1.0 + 1.0 / x, tau - 1.0);
    if (v * x * (t - 1.0) / (b - 1.0) <= t / b && x >= kMin && x < 1e15) k.push_back(x);
  }
  return k;
}

std::vector<double> exponentialSamples(std::mt19937_64& rng, double rate, double sMin,
                                       std::size_t n) {
  std::vector<double> s(n);
  for (double& x : s) x = sMin - std::log(1.0 - uniform01(rng)) / rate;
  return s;
}

}  // namespace

TEST_CASE("The continuous MLE lies within 2 reported sigma of the true tau in at least 90% "
          "of repeats", "[analysis]") {
  // 1 sigma covers ~68% of repeats by construction, so the 90% requirement is tested on the
  // 2-sigma interval (~95% expected). s_min is the true one: this tests the estimator and
  // its error, (tau - 1)/sqrt(n), not the s_min selection (tested below).
  constexpr int kRepeats = 50;
  for (const double tau : {1.5, 2.0, 3.5}) {
    for (const std::size_t n : {std::size_t(300), std::size_t(3000)}) {
      std::mt19937_64 rng(1000 + std::uint64_t(tau * 10) + n);
      PowerLawMleOptions options;
      options.sMin = 1e-3;
      options.compareAlternatives = false;
      int within1 = 0, within2 = 0;
      for (int r = 0; r < kRepeats; ++r) {
        const auto s = continuousPowerLaw(rng, tau, 1e-3, n);
        const PowerLawMleResult fit = fitPowerLawMle(s, options);
        REQUIRE(fit.tailCount == n);
        within1 += std::abs(fit.tau - tau) <= fit.tauError;
        within2 += std::abs(fit.tau - tau) <= 2.0 * fit.tauError;
      }
      std::cout << "continuous MLE, tau = " << tau << ", n = " << n << ": " << within1 << "/"
                << kRepeats << " within 1 sigma, " << within2 << "/" << kRepeats
                << " within 2 sigma\n";
      INFO("tau = " << tau << ", n = " << n << ", within 1 sigma: " << within1);
      CHECK(within2 >= 45);
    }
  }
}

TEST_CASE("The continuous MLE with KS-selected s_min keeps 2-sigma coverage above 85%",
          "[analysis]") {
  // Pure power laws, n = 300: the selection picks some s_min >= the true one and the
  // reported error (tau - 1)/sqrt(n_tail) leaves out the uncertainty of that choice (the
  // bootstrap includes it). Measured over 400 repeats: 92-94% within 2 sigma and 59-64%
  // within 1 sigma for tau = 1.5, 2, 3.5 at n = 300 and 1000, so the selected-s_min
  // criterion is set below the fixed-s_min one: at least 85% of 200 repeats.
  constexpr int kRepeats = 200;
  for (const double tau : {1.5, 2.0, 3.5}) {
    std::mt19937_64 rng(2000 + std::uint64_t(tau * 10));
    PowerLawMleOptions options;
    options.compareAlternatives = false;
    int within2 = 0;
    for (int r = 0; r < kRepeats; ++r) {
      const auto s = continuousPowerLaw(rng, tau, 1e-3, 300);
      const PowerLawMleResult fit = fitPowerLawMle(s, options);
      within2 += std::abs(fit.tau - tau) <= 2.0 * fit.tauError;
    }
    std::cout << "continuous MLE, KS-selected s_min, tau = " << tau << ", n = 300: " << within2
              << "/" << kRepeats << " within 2 sigma\n";
    INFO("tau = " << tau);
    CHECK(within2 >= 170);
  }
}

namespace {

/// Counts, over 50 seeded repeats per (tau, n), how often the discrete MLE with the true
/// k_min lies within 1 and 2 reported sigma; the error is 1/sqrt of the observed information.
void checkDiscreteCoverage(double kMin) {
  constexpr int kRepeats = 50;
  for (const double tau : {1.5, 2.0, 3.5}) {
    for (const std::size_t n : {std::size_t(300), std::size_t(3000)}) {
      std::mt19937_64 rng(3000 + std::uint64_t(tau * 10) + std::uint64_t(kMin) * 7 + n);
      PowerLawMleOptions options;
      options.discrete = true;
      options.sMin = kMin;
      options.compareAlternatives = false;
      int within1 = 0, within2 = 0;
      for (int r = 0; r < kRepeats; ++r) {
        const auto k = discretePowerLaw(rng, tau, kMin, n);
        const PowerLawMleResult fit = fitPowerLawMle(k, options);
        REQUIRE_FALSE(fit.tauAtSearchLimit);
        within1 += std::abs(fit.tau - tau) <= fit.tauError;
        within2 += std::abs(fit.tau - tau) <= 2.0 * fit.tauError;
      }
      std::cout << "discrete MLE, tau = " << tau << ", k_min = " << kMin << ", n = " << n
                << ": " << within1 << "/" << kRepeats << " within 1 sigma, " << within2
                << "/" << kRepeats << " within 2 sigma\n";
      INFO("tau = " << tau << ", k_min = " << kMin << ", n = " << n);
      CHECK(within2 >= 45);
    }
  }
}

}  // namespace

TEST_CASE("The discrete MLE with k_min = 1 lies within 2 reported sigma of the true tau in "
          "at least 90% of repeats", "[analysis]") {
  // 2 sigma, for the reason given for the continuous estimator.
  checkDiscreteCoverage(1.0);
}

TEST_CASE("The discrete MLE with k_min = 3 lies within 2 reported sigma of the true tau in "
          "at least 90% of repeats", "[analysis]") {
  checkDiscreteCoverage(3.0);
}

TEST_CASE("The finite-size corrected MLE removes the bias E(tau) = (n tau - 1)/(n - 1)",
          "[analysis]") {
  // n = 20, 4000 repeats, tau = 2.5: the bias (1.5/19 = 0.079) is ten times the standard
  // error of the mean (about 0.4 / sqrt(4000) = 0.006); both checks are at 3 standard errors.
  std::mt19937_64 rng(77);
  PowerLawMleOptions options;
  options.sMin = 1.0;
  options.compareAlternatives = false;
  const int repeats = 4000;
  const double n = 20.0, tau = 2.5;
  double sumRaw = 0.0, sumCorrected = 0.0, sumSquares = 0.0;
  for (int r = 0; r < repeats; ++r) {
    const auto s = continuousPowerLaw(rng, tau, 1.0, 20);
    const auto fit = fitPowerLawMle(s, options);
    sumRaw += fit.tau;
    sumSquares += fit.tau * fit.tau;
    sumCorrected += fit.tauFiniteSizeCorrected;
    CHECK_THAT(fit.tauFiniteSizeCorrected, WithinRel(1.0 + (n - 1.0) / n * (fit.tau - 1.0), 1e-14));
  }
  const double meanRaw = sumRaw / repeats;
  const double se = std::sqrt((sumSquares / repeats - meanRaw * meanRaw) / repeats);
  CHECK_THAT(meanRaw, WithinAbs((n * tau - 1.0) / (n - 1.0), 3.0 * se));
  CHECK_THAT(sumCorrected / repeats, WithinAbs(tau, 3.0 * se));
}

TEST_CASE("KS selection finds the s_min of a sample uniform below it and power law above",
          "[analysis]") {
  // 3000 samples: 40% uniform on (0, 1), 60% power law tau = 2.5 above s_min = 1. The
  // density jumps down at s = 1 (uniform part 0.4 versus tail 0.6 * 1.5 = 0.9), so s_min is
  // identifiable; "roughly" = within 20%, tau within 3 reported sigma.
  std::mt19937_64 rng(4242);
  std::vector<double> s = continuousPowerLaw(rng, 2.5, 1.0, 1800);
  for (int i = 0; i < 1200; ++i) s.push_back(1.0 - uniform01(rng));
  const PowerLawMleResult fit = fitPowerLawMle(s);
  INFO("selected s_min = " << fit.sMin << ", tau = " << fit.tau << " +- " << fit.tauError);
  CHECK(fit.sMinSelected);
  CHECK(fit.candidatesTried > 100);
  CHECK_THAT(fit.sMin, WithinRel(1.0, 0.2));
  CHECK_THAT(fit.tau, WithinAbs(2.5, 3.0 * fit.tauError));
  CHECK(fit.sampleCount == 3000);
  CHECK(fit.tailCount > 1000);
  CHECK(fit.tailCount < 2200);
}

TEST_CASE("The default s_min scan is exact: every distinct sample, as a brute-force scan finds",
          "[analysis]") {
  // 2500 samples (more than the old cap of 1000 candidates): 40 % uniform below 1, a
  // tau = 2.2 tail above. The brute force here is written out independently: for each
  // distinct value as s_min, tau = 1 + m / sum ln(s / s_min) and the KS distance of the tail.
  std::mt19937_64 rng(777);
  std::vector<double> s = continuousPowerLaw(rng, 2.2, 1.0, 1500);
  for (int i = 0; i < 1000; ++i) s.push_back(1.0 - uniform01(rng));
  std::vector<double> sorted = s;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t n = sorted.size(), minTail = 10;
  double bestKs = std::numeric_limits<double>::infinity(), bestMin = 0.0, bestTau = 0.0;
  std::size_t candidates = 0;
  for (std::size_t start = 0; n - start >= minTail; ++start) {
    if (start > 0 && sorted[start] == sorted[start - 1]) continue;
    ++candidates;
    const double m = double(n - start), xmin = sorted[start];
    double sumLog = 0.0;
    for (std::size_t i = start; i < n; ++i) sumLog += std::log(sorted[i] / xmin);
    const double tau = 1.0 + m / sumLog;
    double ks = 0.0;
    for (std::size_t i = start; i < n; ++i) {
      const double model = 1.0 - std::pow(sorted[i] / xmin, 1.0 - tau);
      const double k = double(i - start);
      ks = std::max({ks, (k + 1.0) / m - model, model - k / m});
    }
    if (ks < bestKs) {
      bestKs = ks;
      bestMin = xmin;
      bestTau = tau;
    }
  }
  PowerLawMleOptions options;
  options.compareAlternatives = false;
  const PowerLawMleResult fit = fitPowerLawMle(s, options);
  CHECK(candidates > 1000);
  CHECK(fit.candidatesTried == candidates);
  CHECK(fit.sMin == bestMin);
  CHECK_THAT(fit.tau, WithinRel(bestTau, 1e-12));
  CHECK_THAT(fit.ksDistance, WithinRel(bestKs, 1e-9));
  // Thinned to 100 candidates it tries 100 and cannot do better than the exact scan.
  options.maxCandidates = 100;
  const PowerLawMleResult thinned = fitPowerLawMle(s, options);
  CHECK(thinned.candidatesTried == 100);
  CHECK(thinned.ksDistance >= fit.ksDistance);
}

TEST_CASE("The discrete KS selection finds k_min of a sample flat below it", "[analysis]") {
  std::mt19937_64 rng(99);
  std::vector<double> k = discretePowerLaw(rng, 2.5, 8.0, 2000);
  for (int i = 0; i < 600; ++i) k.push_back(1.0 + std::floor(7.0 * uniform01(rng)));
  PowerLawMleOptions options;
  options.discrete = true;
  const PowerLawMleResult fit = fitPowerLawMle(k, options);
  INFO("selected k_min = " << fit.sMin << ", tau = " << fit.tau << " +- " << fit.tauError);
  CHECK(fit.sMin >= 6.0);
  CHECK(fit.sMin <= 10.0);
  CHECK_THAT(fit.tau, WithinAbs(2.5, 3.0 * fit.tauError));
}

TEST_CASE("The likelihood-ratio test prefers the power law for power-law data", "[analysis]") {
  std::mt19937_64 rng(5);
  const auto s = continuousPowerLaw(rng, 2.5, 1e-3, 2000);
  PowerLawMleOptions options;
  options.sMin = 1e-3;
  const PowerLawMleResult fit = fitPowerLawMle(s, options);
  REQUIRE(fit.comparisons.size() == 2);
  const LikelihoodRatioTest& exponential = fit.comparisons[0];
  CHECK(exponential.alternative == Alternative::Exponential);
  CHECK(exponential.logLikelihoodRatio > 0.0);
  CHECK(exponential.preferred == Preference::PowerLaw);
  CHECK(exponential.pValue < 1e-3);
  // The lognormal can imitate a power law over a finite range: it must at least not win.
  const LikelihoodRatioTest& lognormal = fit.comparisons[1];
  CHECK(lognormal.alternative == Alternative::Lognormal);
  CHECK(lognormal.preferred != Preference::Alternative);
}

TEST_CASE("The likelihood-ratio test prefers the exponential for exponential data, with "
          "Vuong's p = erfc(|R| / sqrt(2 n sigma^2))", "[analysis]") {
  std::mt19937_64 rng(6);
  const double sMin = 1e-3, rate = 500.0;  // mean excess 2 mm
  const auto s = exponentialSamples(rng, rate, sMin, 1000);
  PowerLawMleOptions options;
  options.sMin = sMin;
  const PowerLawMleResult fit = fitPowerLawMle(s, options);
  const LikelihoodRatioTest& test = fit.comparisons.at(0);
  CHECK(test.logLikelihoodRatio < 0.0);
  CHECK(test.preferred == Preference::Alternative);
  CHECK_THAT(test.exponentialRate, WithinRel(rate, 0.1));  // 1000 samples: 3% se, 3 sigma
  // Recompute R, sigma^2 and p from the fitted parameters.
  const double n = double(s.size());
  std::vector<double> l;
  double sum = 0.0;
  for (const double x : s) {
    const double pl = std::log(fit.tau - 1.0) - std::log(sMin) - fit.tau * std::log(x / sMin);
    const double ex = std::log(test.exponentialRate) - test.exponentialRate * (x - sMin);
    l.push_back(pl - ex);
    sum += pl - ex;
  }
  double variance = 0.0;
  for (const double v : l) variance += (v - sum / n) * (v - sum / n) / n;
  CHECK_THAT(test.logLikelihoodRatio, WithinRel(sum, 1e-10));
  CHECK_THAT(test.normalisedRatio, WithinRel(sum / std::sqrt(n * variance), 1e-8));
  CHECK_THAT(test.pValue,
             WithinAbs(std::erfc(std::abs(sum) / std::sqrt(2.0 * n * variance)), 1e-12));
  // The lognormal nests a steep decay too, but must not make the power law win.
  CHECK(fit.comparisons.at(1).preferred != Preference::PowerLaw);
}

TEST_CASE("The bootstrap interval covers the estimate and is reproducible for a fixed seed",
          "[analysis]") {
  std::mt19937_64 rng(8);
  const auto s = continuousPowerLaw(rng, 2.0, 1e-3, 300);
  PowerLawMleOptions options;
  options.bootstrapReplicas = 30;  // few replicas: this tests the plumbing, not the coverage
  options.goodnessReplicas = 20;
  options.compareAlternatives = false;
  options.seed = 12345;
  const PowerLawMleResult a = fitPowerLawMle(s, options);
  const PowerLawMleResult b = fitPowerLawMle(s, options);
  CHECK(a.bootstrapReplicas + a.bootstrapFailures == 30);
  CHECK(a.tauLow <= a.tau);
  CHECK(a.tauHigh >= a.tau);
  CHECK(a.bootstrapTauStdDev > 0.0);
  CHECK(a.tauLow == b.tauLow);
  CHECK(a.tauHigh == b.tauHigh);
  CHECK(a.goodnessPValue == b.goodnessPValue);
  CHECK(a.goodnessReplicas == 20);
  // Power-law data: the p-value must not rule the power law out (CSN threshold 0.1).
  CHECK(a.goodnessPValue > 0.1);
  options.seed = 54321;
  const PowerLawMleResult c = fitPowerLawMle(s, options);
  CHECK(c.tau == a.tau);  // the point estimate does not depend on the seed
  CHECK(c.tauLow != a.tauLow);
}

TEST_CASE("The goodness-of-fit p-value rules out a power law for exponential data",
          "[analysis]") {
  std::mt19937_64 rng(9);
  const auto s = exponentialSamples(rng, 500.0, 1e-3, 500);
  PowerLawMleOptions options;
  options.sMin = 1e-3;
  options.goodnessReplicas = 20;
  options.compareAlternatives = false;
  const PowerLawMleResult fit = fitPowerLawMle(s, options);
  CHECK(fit.goodnessReplicas == 20);
  CHECK(fit.goodnessPValue <= 0.05);
}

TEST_CASE("The power-law MLE rejects bad samples and options with clear messages",
          "[analysis]") {
  const std::vector<double> empty;
  CHECK_THROWS_WITH(fitPowerLawMle(empty), Catch::Contains("empty"));
  std::vector<double> good;
  for (int i = 1; i <= 30; ++i) good.push_back(1e-3 * i);
  auto nan = good;
  nan[4] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(fitPowerLawMle(nan), Catch::Contains("finite") && Catch::Contains("index 4"));
  auto zero = good;
  zero[2] = 0.0;
  CHECK_THROWS_WITH(fitPowerLawMle(zero), Catch::Contains("must be > 0"));
  auto negative = good;
  negative[0] = -1e-3;
  CHECK_THROWS_AS(fitPowerLawMle(negative), ConfigError);
  const std::vector<double> few(good.begin(), good.begin() + 9);
  CHECK_THROWS_WITH(fitPowerLawMle(few), Catch::Contains("too few for a tail of at least 10"));
  PowerLawMleOptions options;
  options.sMin = 0.025;
  CHECK_THROWS_WITH(fitPowerLawMle(good, options),
                    Catch::Contains("only 6 of 30 samples are >= s_min"));
  options.sMin = -1.0;
  CHECK_THROWS_WITH(fitPowerLawMle(good, options), Catch::Contains("s_min"));
  const std::vector<double> equal(20, 2e-3);
  CHECK_THROWS_WITH(fitPowerLawMle(equal), Catch::Contains("equal"));
  PowerLawMleOptions discrete;
  discrete.discrete = true;
  auto fractional = good;
  for (auto& x : fractional) x *= 1000.0;
  fractional[7] = 2.5;
  CHECK_THROWS_WITH(fitPowerLawMle(fractional, discrete), Catch::Contains("integers"));
  PowerLawMleOptions badLevel;
  badLevel.confidenceLevel = 1.0;
  CHECK_THROWS_WITH(fitPowerLawMle(good, badLevel), Catch::Contains("confidence level"));
  PowerLawMleOptions badTail;
  badTail.minTailCount = 1;
  CHECK_THROWS_AS(fitPowerLawMle(good, badTail), ConfigError);
}

TEST_CASE("The MLE formulas match a hand computation on a small sample", "[analysis]") {
  const std::vector<double> s = {1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 9.0, 12.0, 20.0, 50.0};
  PowerLawMleOptions options;
  options.sMin = 1.0;
  options.compareAlternatives = false;
  const PowerLawMleResult fit = fitPowerLawMle(s, options);
  double sumLog = 0.0;
  for (const double x : s) sumLog += std::log(x);
  const double n = 10.0, tau = 1.0 + n / sumLog;
  // Closed forms; only rounding separates them.
  CHECK_THAT(fit.tau, WithinRel(tau, 1e-13));
  CHECK_THAT(fit.tauError, WithinRel((tau - 1.0) / std::sqrt(n), 1e-13));
  CHECK_THAT(fit.logLikelihood, WithinRel(n * std::log(tau - 1.0) - tau * sumLog, 1e-12));

  // Discrete: lnL = -n ln zeta(tau, k_min) - tau sum ln k, zeta summed directly here
  // (terms to 10^6, then the Euler-Maclaurin tail K^(1-tau)/(tau-1) - K^-tau / 2).
  const std::vector<double> k = {1.0, 1.0, 2.0, 3.0, 4.0, 6.0, 9.0, 12.0, 20.0, 50.0};
  double sumLogK = 0.0;
  for (const double x : k) sumLogK += std::log(x);
  options.discrete = true;
  const PowerLawMleResult d = fitPowerLawMle(k, options);
  auto zeta = [](double t) {
    const double big = 1e6;
    double sum = 0.0;
    for (double k = big - 1.0; k >= 1.0; k -= 1.0) sum += std::pow(k, -t);
    return sum + std::pow(big, 1.0 - t) / (t - 1.0) + 0.5 * std::pow(big, -t);
  };
  auto logLikelihood = [&](double t) { return -n * std::log(zeta(t)) - t * sumLogK; };
  // The truncated tail's error is O(K^(-1-tau)), far below the 1e-9 asked.
  CHECK_THAT(d.logLikelihood, WithinRel(logLikelihood(d.tau), 1e-9));
  CHECK(d.logLikelihood > logLikelihood(d.tau - 0.01));
  CHECK(d.logLikelihood > logLikelihood(d.tau + 0.01));
  // Observed information from the directly summed likelihood, step 1e-3.
  const double h = 1e-3;
  const double curvature =
      -(logLikelihood(d.tau + h) - 2.0 * logLikelihood(d.tau) + logLikelihood(d.tau - h)) /
      (h * h);
  CHECK_THAT(d.tauError, WithinRel(1.0 / std::sqrt(curvature), 1e-3));  // O(h^2) difference
}
