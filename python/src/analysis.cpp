// The power-law estimators on arrays (include/grainpile/analysis/power_law_fit.hpp): the
// continuous or discrete MLE with s_min by KS, bootstrap and goodness of fit; the paper's form
// D(s) = a + b / (s - s0)^tau and the log-log slope on a histogram or on points; histograms;
// the roughness minimum rule (include/grainpile/analysis/roughness_minimum.hpp).
#include <pybind11/stl.h>

#include <cmath>

#include "common.hpp"
#include "fit_methods.hpp"
#include "grainpile/analysis/histogram.hpp"
#include "grainpile/analysis/power_law_fit.hpp"
#include "grainpile/analysis/roughness_minimum.hpp"

namespace grainpile::python {

namespace {

using Doubles = py::array_t<double, py::array::forcecast | py::array::c_style>;

std::vector<double> samplesOf(const Doubles& a, const char* what) {
  if (a.ndim() != 1) throw py::value_error(std::string(what) + " must be one-dimensional");
  return std::vector<double>(a.data(), a.data() + a.size());
}

py::dict histogramDict(const analysis::Histogram& h) {
  py::dict d;
  d["edges"] = copyOf(h.edges());
  std::vector<std::int64_t> counts(h.counts().begin(), h.counts().end());
  d["counts"] = copyOf(counts);
  d["centres"] = copyOf(h.centres());
  std::vector<double> density, error;
  for (const auto& p : h.density()) density.push_back(p.value), error.push_back(p.error);
  d["density"] = copyOf(density);
  d["density_error"] = copyOf(error);
  d["total"] = h.total();
  d["underflow"] = h.underflow();
  return d;
}

analysis::Histogram makeHistogram(const std::vector<double>& samples, std::optional<double> binWidth,
                                  std::optional<double> firstEdge, std::optional<double> binsPerDecade) {
  if (binsPerDecade) {
    if (!firstEdge) throw py::value_error("logarithmic bins need first_edge");
    return analysis::Histogram::logarithmic(samples, *firstEdge, *binsPerDecade);
  }
  if (!binWidth) throw py::value_error("give bin_width (linear bins) or bins_per_decade and first_edge");
  return analysis::Histogram::linear(samples, *binWidth);
}

py::dict paperDict(const analysis::PaperFormFit& f) {
  py::dict d;
  d["a"] = f.a, d["b"] = f.b, d["s0"] = f.s0, d["tau"] = f.tau;
  d["a_error"] = f.aError, d["b_error"] = f.bError, d["s0_error"] = f.s0Error, d["tau_error"] = f.tauError;
  d["chi_squared"] = f.chiSquared, d["reduced_chi_squared"] = f.reducedChiSquared;
  d["points_used"] = f.pointsUsed, d["weighted"] = f.weighted, d["converged"] = f.converged;
  d["iterations"] = f.iterations, d["solver_message"] = f.solverMessage;
  d["s_min"] = f.range.sMin, d["s_max"] = f.range.sMax;
  return d;
}

py::dict logLogDict(const analysis::LogLogFit& f) {
  py::dict d;
  d["tau"] = f.tau, d["tau_error"] = f.tauError, d["intercept"] = f.intercept, d["r_squared"] = f.rSquared;
  d["points_used"] = f.pointsUsed, d["s_min"] = f.range.sMin, d["s_max"] = f.range.sMax;
  return d;
}

std::vector<analysis::DistributionPoint> points(const Doubles& s, const Doubles& value, const std::optional<Doubles>& error) {
  const std::vector<double> x = samplesOf(s, "s"), y = samplesOf(value, "D");
  std::vector<double> e = error ? samplesOf(*error, "errors") : std::vector<double>(x.size(), 0.0);
  if (y.size() != x.size() || e.size() != x.size()) throw py::value_error("s, D and errors must have the same length");
  std::vector<analysis::DistributionPoint> out(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) out[i] = {x[i], y[i], e[i]};
  return out;
}

/// The range of the least-squares fits `grainpile fit` uses on a histogram, with either end given.
analysis::FitRange rangeFor(const analysis::Histogram& h, std::optional<double> sMin, std::optional<double> sMax) {
  app::fit::FitArguments args;
  args.sMin = sMin;
  args.sMax = sMax;
  return app::fit::leastSquaresRange(h, args);
}

}  // namespace

void bindAnalysis(py::module_& m) {
  const analysis::PowerLawMleOptions mle;
  const analysis::PaperFormOptions paper;
  m.def(
      "histogram",
      [](const Doubles& samples, std::optional<double> binWidth, std::optional<double> firstEdge,
         std::optional<double> binsPerDecade) {
        return histogramDict(makeHistogram(samplesOf(samples, "samples"), binWidth, firstEdge, binsPerDecade));
      },
      py::arg("samples"), py::arg("bin_width") = py::none(), py::arg("first_edge") = py::none(),
      py::arg("bins_per_decade") = py::none(),
      "linear bins of bin_width from 0, or bins_per_decade logarithmic bins from first_edge");
  m.def(
      "fit_power_law_mle",
      [](const Doubles& samples, bool discrete, std::optional<double> sMin, std::size_t minTail, std::size_t maxCandidates,
         double tauMax, std::size_t bootstrap, double confidence, std::size_t goodness, bool compare, double significance,
         std::uint64_t seed) {
        analysis::PowerLawMleOptions o;
        o.discrete = discrete;
        if (sMin) o.sMin = *sMin;
        o.minTailCount = minTail;
        o.maxCandidates = maxCandidates;
        o.tauMax = tauMax;
        o.bootstrapReplicas = bootstrap;
        o.confidenceLevel = confidence;
        o.goodnessReplicas = goodness;
        o.compareAlternatives = compare;
        o.significance = significance;
        o.seed = seed;
        const std::vector<double> s = samplesOf(samples, "samples");
        analysis::PowerLawMleResult r;
        {
          py::gil_scoped_release release;
          r = analysis::fitPowerLawMle(s, o);
        }
        py::dict d;
        d["discrete"] = r.discrete, d["tau"] = r.tau, d["tau_error"] = r.tauError;
        d["tau_finite_size_corrected"] = r.tauFiniteSizeCorrected;
        d["s_min"] = r.sMin, d["s_min_selected"] = r.sMinSelected, d["candidates_tried"] = r.candidatesTried;
        d["tail_count"] = r.tailCount, d["sample_count"] = r.sampleCount, d["ks_distance"] = r.ksDistance;
        d["log_likelihood"] = r.logLikelihood, d["tau_at_search_limit"] = r.tauAtSearchLimit;
        d["bootstrap_replicas"] = r.bootstrapReplicas, d["bootstrap_failures"] = r.bootstrapFailures;
        d["bootstrap_tau_mean"] = r.bootstrapTauMean, d["bootstrap_tau_std"] = r.bootstrapTauStdDev;
        d["bootstrap_s_min_std"] = r.bootstrapSMinStdDev, d["confidence_level"] = r.confidenceLevel;
        d["tau_low"] = r.tauLow, d["tau_high"] = r.tauHigh;
        d["goodness_replicas"] = r.goodnessReplicas, d["goodness_p_value"] = r.goodnessPValue;
        py::list comparisons;
        for (const auto& t : r.comparisons) {
          py::dict c;
          c["alternative"] = analysis::alternativeName(t.alternative);
          c["log_likelihood_ratio"] = t.logLikelihoodRatio, c["normalised_ratio"] = t.normalisedRatio;
          c["p_value"] = t.pValue;
          c["preferred"] = t.preferred == analysis::Preference::PowerLaw ? "power law"
                           : t.preferred == analysis::Preference::Alternative ? analysis::alternativeName(t.alternative)
                                                                              : "neither";
          c["exponential_rate"] = t.exponentialRate, c["lognormal_mu"] = t.lognormalMu;
          c["lognormal_sigma"] = t.lognormalSigma, c["alternative_converged"] = t.alternativeConverged;
          comparisons.append(c);
        }
        d["comparisons"] = comparisons;
        return d;
      },
      py::arg("samples"), py::arg("discrete") = mle.discrete, py::arg("s_min") = py::none(),
      py::arg("min_tail") = mle.minTailCount, py::arg("max_candidates") = mle.maxCandidates,
      py::arg("tau_max") = mle.tauMax, py::arg("bootstrap") = mle.bootstrapReplicas,
      py::arg("confidence") = mle.confidenceLevel, py::arg("goodness") = mle.goodnessReplicas,
      py::arg("compare_alternatives") = mle.compareAlternatives, py::arg("significance") = mle.significance,
      py::arg("seed") = mle.seed,
      "maximum-likelihood tau of the tail s >= s_min (s_min None: chosen by the KS distance)");
  m.def(
      "fit_paper_form",
      [](const Doubles& s, const Doubles& value, const std::optional<Doubles>& errors, double sMin, double sMax,
         bool useErrors, std::size_t maxIterations) {
        analysis::PaperFormOptions o;
        o.useErrors = useErrors;
        o.maxIterations = maxIterations;
        return paperDict(analysis::fitPaperForm(points(s, value, errors), analysis::FitRange{sMin, sMax}, o));
      },
      py::arg("s"), py::arg("D"), py::arg("errors") = py::none(), py::arg("s_min") = 0.0,
      py::arg("s_max") = std::numeric_limits<double>::infinity(), py::arg("use_errors") = paper.useErrors,
      py::arg("max_iterations") = paper.maxIterations, "D(s) = a + b / (s - s0)^tau fitted to the points in [s_min, s_max]");
  m.def(
      "fit_paper_form_samples",
      [](const Doubles& samples, std::optional<double> binWidth, std::optional<double> firstEdge,
         std::optional<double> binsPerDecade, std::optional<double> sMin, std::optional<double> sMax) {
        const analysis::Histogram h = makeHistogram(samplesOf(samples, "samples"), binWidth, firstEdge, binsPerDecade);
        const analysis::FitRange range = rangeFor(h, sMin, sMax);
        py::dict d = paperDict(analysis::fitPaperForm(h, range));
        d["histogram"] = histogramDict(h);
        return d;
      },
      py::arg("samples"), py::arg("bin_width") = py::none(), py::arg("first_edge") = py::none(),
      py::arg("bins_per_decade") = py::none(), py::arg("s_min") = py::none(), py::arg("s_max") = py::none(),
      "the paper's form fitted to the histogram density of samples, over the range `grainpile fit` uses\n"
      "(from the bin after the peak to the last non-empty bin; s_min, s_max replace either end)");
  m.def(
      "fit_log_log",
      [](const Doubles& s, const Doubles& value, double sMin, double sMax) {
        return logLogDict(analysis::fitLogLog(points(s, value, std::nullopt), analysis::FitRange{sMin, sMax}));
      },
      py::arg("s"), py::arg("D"), py::arg("s_min") = 0.0, py::arg("s_max") = std::numeric_limits<double>::infinity());
  m.def(
      "fit_log_log_samples",
      [](const Doubles& samples, std::optional<double> binWidth, std::optional<double> firstEdge,
         std::optional<double> binsPerDecade, std::optional<double> sMin, std::optional<double> sMax) {
        const analysis::Histogram h = makeHistogram(samplesOf(samples, "samples"), binWidth, firstEdge, binsPerDecade);
        py::dict d = logLogDict(analysis::fitLogLog(h, rangeFor(h, sMin, sMax)));
        d["histogram"] = histogramDict(h);
        return d;
      },
      py::arg("samples"), py::arg("bin_width") = py::none(), py::arg("first_edge") = py::none(),
      py::arg("bins_per_decade") = py::none(), py::arg("s_min") = py::none(), py::arg("s_max") = py::none());
  const analysis::MinimumRule rule;
  m.def(
      "prominent_minimum",
      [](const Doubles& time, const Doubles& signal, double skipTime, double breathingWindow, double prominenceFactor,
         std::size_t minBreathingMinima) {
        const std::vector<double> t = samplesOf(time, "time"), w = samplesOf(signal, "signal");
        analysis::MinimumRule r;
        r.skipTime = skipTime;
        r.breathingWindow = breathingWindow;
        r.prominenceFactor = prominenceFactor;
        r.minBreathingMinima = minBreathingMinima;
        const analysis::ProminentMinimum found = analysis::prominentMinimum(t, w, r);
        py::dict d;
        d["found"] = found.found;
        d["time"] = found.time, d["value"] = found.value;
        d["prominence"] = found.prominence, d["breathing"] = found.breathing;
        d["candidates"] = found.candidates, d["judged"] = found.judged;
        return d;
      },
      py::arg("time"), py::arg("signal"), py::arg("skip_time") = rule.skipTime,
      py::arg("breathing_window") = rule.breathingWindow, py::arg("prominence_factor") = rule.prominenceFactor,
      py::arg("min_breathing_minima") = rule.minBreathingMinima,
      "the roughness minimum t_W of a signal by the run's rule (docs/physics.md, Events): the real minimum of "
      "largest prominence after skip_time, a real one standing prominence_factor times above the median prominence "
      "of at least min_breathing_minima other minima within +- breathing_window; NaN samples are left out. "
      "time, value, prominence, breathing are NaN when found is False");
}

}  // namespace grainpile::python
