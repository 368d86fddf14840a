// `grainpile fit`: the command line, the input (a file or a run directory) and the methods
// run in turn (readSampleTable and selectRows; runPaper, runLogLog, runMle, runSpread; the
// report).
#include "fit_command.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fit_input.hpp"
#include "fit_methods.hpp"
#include "fit_options.hpp"
#include "fit_report.hpp"
#include "grainpile/analysis/histogram.hpp"
#include "grainpile/core/error.hpp"
#include "run_directory.hpp"

namespace {

using grainpile::ConfigError;
namespace analysis = grainpile::analysis;
using namespace grainpile::app::fit;
const char* const kHelpFooter = R"(Input:
  FILE    CSV with a header row; s [m] is read from the column --column (default "s",
          else "s_m"); other columns are ignored. Or one number per line, no header.
          Lines that are empty or start with '#' are skipped.
  RUNDIR  a directory with displacements.csv (header tilt_deg,time_s,grain,s_m, one row
          per surface grain and sample time) and, optionally, summary.json: its
          config.observe.bin_width [m] is the bin width; without it config.model.type
          ("A" or "B") and config.grain.radius [m] set it.
Row selection (whenever the table has tilt_deg and/or time_s columns):
  tilt:   --tilt T keeps the rows with tilt_deg = T; default: the largest tilt_deg.
  time:   --time t keeps, within that tilt, the rows of the sample time nearest to t;
          default: the last sample time of that tilt. Nothing is pooled across tilts
          or times. The selection used is printed.
Samples with s < --min-s are dropped (grains that did not move are not part of D(s));
their number is printed.
Methods:
  paper   D(s) = a + b/(s - s0)^tau, nonlinear least squares on the histogram (bins of
          --bin-width; default 1.6 r for model A, 2 r for model B, r = 1e-3 m unless
          summary.json gives it), Poisson-weighted.
  loglog  least squares of ln D on ln s over the non-empty bins.
  mle     continuous maximum likelihood (Clauset, Shalizi & Newman 2009) on the raw
          samples; s_min by minimum KS distance over every distinct sample (thinned to
          --max-candidates if given) unless --s-min is given; --bootstrap N resamples for
          a 95% percentile interval and N synthetic sets for the goodness-of-fit p-value;
          likelihood-ratio tests against exponential and lognormal in the notes.
          --discrete: integer samples k >= 1 and the discrete (Hurwitz zeta) likelihood.
          The headline is tau with its bootstrap interval: the stderr column is the
          asymptotic error at a fixed s_min, too small when s_min is selected.
  all     the three (default); each reports its own failure (a histogram too large for
          the least-squares methods leaves the MLE standing).
  --log-bins M replaces the linear bins by M logarithmic bins per decade starting at the
  smallest sample used (D is then count / bin width).
  The least-squares fits use the bins from the one after the densest bin (D peaks at s0,
  where the paper's form diverges) to the last non-empty bin, unless --s-min/--s-max
  are given. The four-parameter form is often ill-determined on sparse tails (it can
  drift to its exponential limit s0 -> -inf, tau -> inf): read its notes, and prefer
  the MLE for the headline number.
Spread (--spread): tau is fragile (docs/physics.md, D(s)), so the selected samples are fitted again
  with --min-s x 1, 10, 100; for the MLE with s_min by KS (tail >= --min-tail, or >= 50)
  and s_min fixed at one bin width; for paper and loglog with linear bins of the bin
  width and 5 logarithmic bins per decade. The table gives each choice and the range and
  standard deviation of tau per method. The headline row above is the default choice.
  Sample time and pooling are choices of the selection: vary --tilt/--time for them.
Exit codes: 0 success, 2 input or configuration error, 1 failure during the fit.)";

void checkArguments(const FitArguments& args) {
  grainpile::requireParam(std::isfinite(args.minS) && args.minS >= 0.0, "--min-s", args.minS, ">= 0 m");
  if (args.binWidth) {
    grainpile::requireParam(std::isfinite(*args.binWidth) && *args.binWidth > 0.0, "--bin-width", *args.binWidth,
                            "> 0 m");
  }
  if (args.logBins) {
    grainpile::requireParam(std::isfinite(*args.logBins) && *args.logBins > 0.0, "--log-bins", *args.logBins,
                            "> 0 bins per decade");
  }
  if (args.sMin) {
    grainpile::requireParam(std::isfinite(*args.sMin) && *args.sMin > 0.0, "--s-min", *args.sMin, "> 0 m");
  }
  if (args.sMax) {
    const double lower = args.sMin ? *args.sMin : 0.0;
    grainpile::requireParam(std::isfinite(*args.sMax) && *args.sMax > lower, "--s-max", *args.sMax,
                            "> --s-min (and > 0 m)");
  }
  grainpile::requireParam(args.minTail >= 2, "--min-tail", double(args.minTail), ">= 2");
  if (args.discrete && args.spread)
    throw ConfigError("--spread applies to continuous samples (its thresholds and bins are in m), not with --discrete");
  if (args.discrete && args.logBins)
    throw ConfigError("--log-bins applies to continuous samples, not with --discrete (the bins are the integers)");
}

/// The CSV to read and the bin width: a file as given, or a run directory's
/// displacements.csv with the bin width its summary.json records.
struct Input {
  std::string csv;
  grainpile::app::RunBinWidth binWidth = grainpile::app::defaultBinWidth();
};

Input locateInput(const FitArguments& args) {
  namespace fs = std::filesystem;
  using grainpile::app::RunDirectory;
  namespace run_files = grainpile::app::run_files;
  const fs::path input(args.input);
  if (!fs::exists(input)) throw ConfigError("cannot open '" + args.input + "': no such file");
  Input located;
  located.csv = input.string();
  if (fs::is_directory(input)) {
    const RunDirectory run(input);
    located.csv = run.file(run_files::kDisplacements).string();
    if (!fs::exists(located.csv)) {
      throw ConfigError("run directory '" + args.input + "' has no " + run_files::kDisplacements);
    }
    if (run.hasSummary()) {
      located.binWidth = grainpile::app::binWidthFromSummary(run.readSummary(), run.file(run_files::kSummary).string());
    } else {
      located.binWidth.source += " (no summary.json)";
    }
  }
  if (args.discrete) located.binWidth = {1.0, "--discrete: one bin per integer"};
  if (args.binWidth) located.binWidth = {*args.binWidth, "--bin-width"};
  return located;
}

void runFit(const FitArguments& args) {
  checkArguments(args);
  const Input input = locateInput(args);
  const SampleTable table = readSampleTable(input.csv, args.column);

  FitOutcome outcome;
  outcome.file = input.csv;
  outcome.column = table.column;
  outcome.rowsRead = table.s.size();
  outcome.selection = selectRows(table, args);
  std::vector<double> samples;
  for (const double s : outcome.selection.samples) {
    if (s >= args.minS) samples.push_back(s);
  }
  outcome.used = samples.size();
  if (samples.empty()) {
    throw ConfigError("no samples left: all " + std::to_string(outcome.selection.samples.size()) +
                      " selected samples are below --min-s = " + formatNumber(args.minS) + " m");
  }

  // With --method all each method stands alone: one method's failure (the histogram too,
  // e.g. more than 1e7 bins for a heavy tail) is its own row and never loses another's result.
  std::optional<ConfigError> firstError;
  auto attempt = [&](const std::string& method, auto&& run) {
    try {
      outcome.rows.push_back(run());
    } catch (const ConfigError& e) {
      if (args.method != "all") throw;
      if (!firstError) firstError = e;
      ResultRow row;
      row.method = method;
      row.notes = std::string("not fitted: ") + e.what();
      outcome.rows.push_back(row);
    }
  };
  std::optional<analysis::Histogram> histogram;
  std::optional<ConfigError> histogramError;
  outcome.histogram = args.method == "paper" || args.method == "loglog" || args.method == "all";
  if (outcome.histogram) {
    try {
      if (args.logBins) {
        const double first = *std::min_element(samples.begin(), samples.end());
        histogram = analysis::Histogram::logarithmic(samples, first, *args.logBins);
        outcome.binsText = "logarithmic, " + formatNumber(*args.logBins) + " per decade from " + formatNumber(first) + " m";
        outcome.binsJson = {{"spacing", "logarithmic"}, {"per_decade", *args.logBins}, {"first_edge_m", first}};
      } else {
        histogram = analysis::Histogram::linear(samples, input.binWidth.width);
        outcome.binsText =
            "linear, width " + formatNumber(input.binWidth.width) + " m (" + input.binWidth.source + ")";
        outcome.binsJson = {{"spacing", "linear"}, {"width_m", input.binWidth.width},
                            {"width_source", input.binWidth.source}};
      }
      outcome.range = leastSquaresRange(*histogram, args);
    } catch (const ConfigError& e) {
      if (args.method != "all") throw;
      histogramError = ConfigError(std::string("histogram: ") + e.what());
      outcome.histogram = false;
      outcome.binsText = histogramError->what();
      outcome.binsJson = {{"error", histogramError->what()}};
    }
  }
  auto withHistogram = [&](auto&& run) {
    if (histogramError) throw *histogramError;
    return run(*histogram);
  };
  if (args.method == "paper" || args.method == "all") {
    attempt("paper", [&] { return withHistogram([&](const auto& h) { return runPaper(h, outcome.range); }); });
  }
  if (args.method == "loglog" || args.method == "all") {
    attempt("loglog", [&] { return withHistogram([&](const auto& h) { return runLogLog(h, outcome.range); }); });
  }
  if (args.method == "mle" || args.method == "all") {
    attempt(args.discrete ? "mle-discrete" : "mle", [&] { return runMle(samples, args); });
  }
  if (std::none_of(outcome.rows.begin(), outcome.rows.end(), [](const auto& r) { return r.fitted; })) {
    throw *firstError;
  }
  if (args.spread) outcome.spread = runSpread(outcome.selection.samples, args, input.binWidth.width);

  if (args.json) printJsonReport(outcome, args);
  else printTextReport(outcome, args);
}

}  // namespace

void addFitCommand(CLI::App& app) {
  auto args = std::make_shared<FitArguments>();
  CLI::App* fit = app.add_subcommand(
      "fit", "Estimate the exponent tau of D(s) ~ s^-tau from displacement samples");
  fit->add_option("input", args->input, "CSV file of s values, or a run directory")
      ->required();
  fit->add_option("--method", args->method, "paper, mle, loglog or all")
      ->check(CLI::IsMember({"paper", "mle", "loglog", "all"}))
      ->capture_default_str();
  fit->add_option("--tilt", args->tilt, "tilt_deg of the rows to use [deg] (default: largest)");
  fit->add_option("--time", args->time,
                  "sample time to use [s]; the nearest is taken (default: last of the tilt)");
  fit->add_option("--column", args->column, "CSV column holding s [m] (default: s, else s_m)");
  fit->add_option("--bin-width", args->binWidth,
                  "histogram bin width [m] (default: 1.6 r model A, 2 r model B)");
  fit->add_option("--log-bins", args->logBins,
                  "bins per decade: logarithmic bins for paper/loglog instead of --bin-width");
  fit->add_option("--s-min", args->sMin,
                  "lower end of the fits [m]: fixed s_min of the MLE and start of the "
                  "least-squares range");
  fit->add_option("--s-max", args->sMax, "upper end of the least-squares range [m]");
  fit->add_option("--min-s", args->minS, "movement threshold: samples below it are dropped [m]")
      ->capture_default_str();
  fit->add_option("--min-tail", args->minTail, "fewest samples in the MLE tail")
      ->capture_default_str();
  fit->add_option("--bootstrap", args->bootstrap,
                  "MLE bootstrap resamples (CI) and synthetic sets (p-value); 0 skips both")
      ->capture_default_str();
  fit->add_option("--seed", args->seed, "seed of the bootstrap draws")->capture_default_str();
  fit->add_option("--max-candidates", args->maxCandidates,
                  "most s_min candidates the MLE's KS scan tries, spread evenly; 0 tries every distinct sample")
      ->capture_default_str();
  fit->add_flag("--discrete", args->discrete,
                "integer samples k >= 1 (e.g. counts): the discrete MLE (Hurwitz zeta likelihood), bins of 1");
  fit->add_flag("--json", args->json, "print a JSON document instead of the table");
  fit->add_flag("--spread", args->spread,
                "also fit under other analysis choices (threshold, s_min rule, binning) and "
                "print the spread of tau");
  fit->footer(kHelpFooter);
  fit->callback([args] { runFit(*args); });
}
