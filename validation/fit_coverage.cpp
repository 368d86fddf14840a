/*
Case:        the power-law MLE's error bars: how often do they cover the true tau?
Question:    with s_min selected by the KS distance (the CSN 2009 rule, `grainpile fit`'s
             default), the asymptotic standard error (tau - 1)/sqrt(n_tail) is conditional
             on s_min and ignores its selection. How often do tau +- 1 and +- 2 stderr, and
             the bootstrap 95 % percentile interval (the headline of `grainpile fit`), hold
             the true tau?
Reference:   the true tau of the synthetic samples
Integrators: none (analysis::fitPowerLawMle, exact s_min scan)
Problems:    R synthetic samples of n = 500 from p(s) ~ s^-2 above s = 1 (inverse CDF,
             mt19937_64 seeded 1..R), each fitted with s_min by KS (tail >= 10) and a
             bootstrap of B resamples (seed = sample seed); full mode R = 300, B = 200;
             quick mode R = 40, B = 50
Metric:      coverage = fraction of the R samples whose interval holds tau = 2
Pass if:     the bootstrap interval covers at least 0.85 (quick) / 0.90 (full) of the
             samples; the asymptotic coverages are the finding, reported, not asserted
Runtime:     quick about 5 s; full about 2 min
*/
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "grainpile/analysis/power_law_fit.hpp"
#include "validation_support.hpp"

using namespace grainpile;
using namespace grainpile::validation;

int main(int argc, char** argv) {
  return guardedMain([&] {
    const Options options = parseOptions(argc, argv, "fit_coverage");
    const bool full = !options.quick;
    const std::size_t replicas = full ? 300 : 40, bootstrap = full ? 200 : 50, n = 500;
    const double tau = 2.0;
    std::size_t within1 = 0, within2 = 0, bootstrapCovered = 0, fitted = 0;
    const Stopwatch clock;
    for (std::size_t r = 1; r <= replicas; ++r) {
      std::mt19937_64 rng(r);
      std::vector<double> s(n);
      for (double& x : s) x = std::pow(1.0 - double(rng() >> 11) * 0x1.0p-53, -1.0 / (tau - 1.0));
      analysis::PowerLawMleOptions o;
      o.bootstrapReplicas = bootstrap;
      o.compareAlternatives = false;
      o.seed = r;
      const analysis::PowerLawMleResult fit = analysis::fitPowerLawMle(s, o);
      ++fitted;
      const double error = std::fabs(fit.tau - tau);
      within1 += error <= fit.tauError;
      within2 += error <= 2.0 * fit.tauError;
      bootstrapCovered += fit.tauLow <= tau && tau <= fit.tauHigh;
    }
    const double wall = clock.seconds();
    Table table("fit_coverage: coverage of the true tau = 2 (n = 500, s_min by KS)",
                {"problem", "integrator", "setting", "metric", "steps", "rhs_evals", "wall_s", "covered", "samples"});
    const std::string problem = "tau=2 n=500 s_min by KS";
    auto row = [&](const std::string& interval, std::size_t covered) {
      table.add({problem, "mle", interval, fmt(double(covered) / double(fitted)), "-", "-", fmt(wall),
                 fmtInt(covered), fmtInt(fitted)});
    };
    row("tau +- 1 stderr", within1);
    row("tau +- 2 stderr", within2);
    row("bootstrap 95% (B=" + std::to_string(bootstrap) + ")", bootstrapCovered);
    table.writeCsv(options.outDir, "fit_coverage.csv");
    const double coverage = double(bootstrapCovered) / double(fitted);
    return verdict(coverage >= (full ? 0.90 : 0.85), "the bootstrap 95% interval covers tau = 2 in " +
                                                        fmt(coverage) + " of " + fmtInt(fitted) + " samples")
               ? 0
               : 1;
  });
}
