#include "ensemble_report.hpp"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "grainpile/analysis/ensemble_stats.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/core/output_file.hpp"
#include "grainpile/version.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace grainpile::app {

namespace {

/// Tilts of one schedule agree to far better than this [deg].
constexpr double kTiltToleranceDeg = 1e-6;
constexpr int kFormatVersion = 1;

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json summaryJson(const std::vector<double>& values) {
  if (values.empty()) return {{"count", 0}, {"mean", nullptr}, {"std", nullptr}, {"stderr", nullptr}};
  const analysis::SampleSummary s = analysis::summarize(values);
  return {{"count", s.count}, {"mean", number(s.mean)}, {"std", number(s.standardDeviation)},
          {"stderr", number(s.standardError)}};
}

analysis::TauRule tauRule(const EnsembleSettings& settings) {
  analysis::TauRule rule;
  rule.minDisplacement = settings.minDisplacement;
  rule.options.compareAlternatives = false;  // a per-member tail is too short to tell
  return rule;
}

json fitJson(const analysis::PowerLawMleResult& fit) {
  return {{"tau", number(fit.tau)},
          {"tau_stderr", number(fit.tauError)},
          {"tau_finite_size_corrected", number(fit.tauFiniteSizeCorrected)},
          {"s_min_m", number(fit.sMin)},
          {"tail_count", fit.tailCount},
          {"sample_count", fit.sampleCount},
          {"ks_distance", number(fit.ksDistance)}};
}

/// A member's tau entry: where the samples came from and the fit, or why there is none.
json memberTau(const std::vector<double>& s, const std::optional<double>& tilt, const std::optional<double>& time,
               const analysis::TauRule& rule, std::optional<double>& tauOut) {
  json j = {{"tilt_deg", tilt ? json(*tilt) : json(nullptr)},
            {"time_s", time ? json(*time) : json(nullptr)},
            {"samples", s.size()}};
  try {
    j["samples_at_least_min_s"] = analysis::samplesAtLeast(s, rule.minDisplacement).size();
    j["fit"] = fitJson(analysis::fitMemberTau(s, rule));
    tauOut = j["fit"]["tau"].is_null() ? std::nullopt : std::optional<double>(j["fit"]["tau"].get<double>());
  } catch (const ConfigError& e) {
    j["fit"] = nullptr;
    j["fit_error"] = e.what();
  }
  return j;
}

json pooledTau(const std::vector<std::vector<double>>& sources, const analysis::TauRule& rule) {
  json j = {{"members", sources.size()}};
  if (sources.empty()) {
    j["fit"] = nullptr;
    j["fit_error"] = "no member has samples";
    return j;
  }
  try {
    j["fit"] = fitJson(analysis::fitPooledTau(sources, rule));
  } catch (const ConfigError& e) {
    j["fit"] = nullptr;
    j["fit_error"] = e.what();
  }
  return j;
}

std::string csvField(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string out = "\"";
    for (const char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
  }
  if (v.is_number_float()) {
    std::ostringstream out;
    out << std::setprecision(12) << v.get<double>();
    return out.str();
  }
  return v.dump();
}

const json& at(const json& j, std::initializer_list<const char*> path) {
  static const json null = nullptr;
  const json* node = &j;
  for (const char* key : path) {
    if (!node->is_object() || !node->contains(key)) return null;
    node = &(*node)[key];
  }
  return *node;
}

/// Written whole or not at all (writeFileAtomically): a rerun replaces it.
void writeCsv(const fs::path& path, const std::vector<std::string>& header, const std::vector<std::vector<json>>& rows) {
  writeFileAtomically(path, [&](std::ostream& out) {
    out << "# grainpile " << kVersion << " (" << kGitRevision << ") ensemble; rules and settings in ensemble.json\n";
    for (std::size_t i = 0; i < header.size(); ++i) out << (i ? "," : "") << header[i];
    out << '\n';
    for (const auto& row : rows) {
      for (std::size_t i = 0; i < row.size(); ++i) out << (i ? "," : "") << csvField(row[i]);
      out << '\n';
    }
  });
}

}  // namespace

json buildEnsembleReport(const EnsembleSettings& settings, const EnsemblePlan& plan,
                         const std::vector<MemberRecord>& records, const json& run) {
  if (records.size() != plan.members.size()) throw Error("ensemble report: a record is missing");
  const analysis::TauRule rule = tauRule(settings);

  json report;
  report["format"] = "grainpile-ensemble";
  report["version"] = kFormatVersion;
  report["grainpile_version"] = kVersion;
  report["git_revision"] = kGitRevision;
  json grid = json::array();
  for (const GridAxis& axis : settings.grid) grid.push_back({{"key", axis.key}, {"values", axis.values}});
  report["settings"] = {{"config_file", settings.configFile ? json(*settings.configFile) : json(nullptr)},
                        {"preset", settings.preset},
                        {"sets", settings.sets},
                        {"grid", grid},
                        {"seeds", settings.seeds},
                        {"seed0", settings.seed0},
                        {"min_s_m", settings.minDisplacement},
                        {"grid_points", plan.points.size()},
                        {"members", plan.members.size()}};
  std::ostringstream fit;
  fit << "s < min_s (" << settings.minDisplacement
      << " m) dropped; continuous power-law MLE (Clauset, Shalizi & Newman 2009), s_min by the KS distance, "
         "tail >= " << rule.options.minTailCount << " samples, no bootstrap; stderr (tau - 1) / sqrt(n_tail)";
  report["rules"] = {
      {"tau_below_onset",
       "s of the surface grains at the highest tilt without onset (the tilt before Theta_aval, or the last tilt "
       "when there was no avalanche), at that tilt's last grid sample time (displacements.csv)"},
      {"tau_after_onset",
       "s of the surface grains in the rows tagged \"end\" at Theta_aval in displacement_events.csv (the end of "
       "the avalanche tilt); none without an avalanche"},
      {"tau_fit", fit.str()},
      {"tau_members", "mean, sample standard deviation (n - 1) and standard error of the per-member tau over the "
                      "completed members of the grid point with a fit"},
      {"tau_pooled", "the same fit on the cut samples of all completed members of the grid point, concatenated "
                     "in member order"},
      {"theta_aval", "counts per tilt over completed members with an avalanche; no_avalanche counts the others"},
      {"t_aval_ge_t_W", "fraction of completed members with both t_aval and t_W (t_W_at_aval_s) where "
                        "t_aval >= t_W"}};

  json members = json::array();
  std::vector<std::optional<double>> tauBelow(records.size()), tauAfter(records.size());
  for (std::size_t i = 0; i < records.size(); ++i) {
    const MemberRecord& r = records[i];
    const Member& m = plan.members[i];
    if (r.index != m.index) throw Error("ensemble report: records out of member order");
    json j = {{"index", m.index},
              {"grid_point", m.gridPoint},
              {"label", plan.points[m.gridPoint].label},
              {"seed", m.seed},
              {"status", r.status},
              {"directory", m.directory.string()},
              {"theta_aval_deg", r.thetaAvalDeg ? json(*r.thetaAvalDeg) : json(nullptr)},
              {"t_aval_s", r.tAval ? json(*r.tAval) : json(nullptr)},
              {"t_W_s", r.tW ? json(*r.tW) : json(nullptr)},
              {"tau_below_onset", nullptr},
              {"tau_after_onset", nullptr},
              {"error", r.status == "failed" ? json(r.error) : json(nullptr)}};
    if (r.status == "completed") {
      if (r.tiltBelowDeg) j["tau_below_onset"] = memberTau(r.sBelow, r.tiltBelowDeg, r.timeBelow, rule, tauBelow[i]);
      if (r.thetaAvalDeg) j["tau_after_onset"] = memberTau(r.sAfter, r.thetaAvalDeg, r.timeAfter, rule, tauAfter[i]);
    }
    j["execution"] = {{"ran_now", r.ranNow},
                      {"wall_s", r.wallSeconds},
                      {"rank", r.rank},
                      {"host", r.host},
                      {"log", (m.directory.parent_path() / (m.directory.filename().string() + ".log")).string()}};
    members.push_back(j);
  }
  report["members"] = members;

  json aggregates = json::array();
  for (const GridPoint& point : plan.points) {
    json values = json::object();
    for (const auto& [key, value] : point.values) values[key] = value;
    std::size_t total = 0, completed = 0, failed = 0, noAvalanche = 0, belowWithout = 0, afterWithout = 0;
    std::vector<double> theta, tAval, tW, pairAval, pairW, tauB, tauA;
    std::vector<std::vector<double>> poolB, poolA;
    json failures = json::array();
    for (std::size_t i = 0; i < records.size(); ++i) {
      if (plan.members[i].gridPoint != point.index) continue;
      const MemberRecord& r = records[i];
      ++total;
      if (r.status != "completed") {
        ++failed;
        failures.push_back({{"index", r.index}, {"seed", plan.members[i].seed}, {"error", r.error}});
        continue;
      }
      ++completed;
      if (r.thetaAvalDeg) theta.push_back(*r.thetaAvalDeg);
      else ++noAvalanche;
      if (r.tAval) tAval.push_back(*r.tAval);
      if (r.tW) tW.push_back(*r.tW);
      if (r.tAval && r.tW) pairAval.push_back(*r.tAval), pairW.push_back(*r.tW);
      if (r.tiltBelowDeg) {
        poolB.push_back(r.sBelow);
        if (tauBelow[i]) tauB.push_back(*tauBelow[i]);
        else ++belowWithout;
      }
      if (r.thetaAvalDeg) {
        poolA.push_back(r.sAfter);
        if (tauAfter[i]) tauA.push_back(*tauAfter[i]);
        else ++afterWithout;
      }
    }
    json histogram = json::array();
    if (!theta.empty())
      for (const auto& v : analysis::countValues(theta, kTiltToleranceDeg))
        histogram.push_back({{"tilt_deg", v.value}, {"count", v.count}});
    json thetaJson = summaryJson(theta);
    thetaJson["histogram"] = histogram;
    thetaJson["no_avalanche"] = noAvalanche;
    json fraction = {{"pairs", pairAval.size()}, {"at_least", 0}, {"fraction", nullptr}};
    if (!pairAval.empty()) {
      const analysis::PairFraction f = analysis::fractionAtLeast(pairAval, pairW);
      fraction = {{"pairs", f.pairs}, {"at_least", f.atLeast}, {"fraction", f.fraction}};
    }
    json below = {{"members", summaryJson(tauB)}, {"members_without_fit", belowWithout}, {"pooled", pooledTau(poolB, rule)}};
    json after = {{"members", summaryJson(tauA)}, {"members_without_fit", afterWithout}, {"pooled", pooledTau(poolA, rule)}};
    aggregates.push_back({{"grid_point", point.index},
                          {"label", point.label},
                          {"values", values},
                          {"members", total},
                          {"completed", completed},
                          {"failed", failed},
                          {"failures", failures},
                          {"theta_aval_deg", thetaJson},
                          {"t_aval_s", summaryJson(tAval)},
                          {"t_W_s", summaryJson(tW)},
                          {"t_aval_ge_t_W", fraction},
                          {"tau_below_onset", below},
                          {"tau_after_onset", after}});
  }
  report["aggregates"] = aggregates;
  report["run"] = run;
  return report;
}

void writeEnsembleOutputs(const fs::path& dir, const json& report) {
  writeFileAtomically(dir / "ensemble.json", [&](std::ostream& out) { out << std::setw(2) << report << '\n'; });

  auto tauColumns = [](const json& t) -> std::vector<json> {
    return {at(t, {"tilt_deg"}), at(t, {"samples_at_least_min_s"}), at(t, {"fit", "tau"}),
            at(t, {"fit", "tau_stderr"}), at(t, {"fit", "s_min_m"}), at(t, {"fit", "tail_count"})};
  };
  std::vector<std::vector<json>> memberRows;
  for (const json& m : report["members"]) {
    std::vector<json> row = {m["index"], m["grid_point"], m["label"], m["seed"], m["status"],
                             m["theta_aval_deg"], m["t_aval_s"], m["t_W_s"]};
    for (const char* key : {"tau_below_onset", "tau_after_onset"})
      for (json& v : tauColumns(m[key])) row.push_back(v);
    row.push_back(m["directory"]);
    row.push_back(m["error"]);
    memberRows.push_back(row);
  }
  writeCsv(dir / "members.csv",
           {"index", "grid_point", "label", "seed", "status", "theta_aval_deg", "t_aval_s", "t_W_s",
            "below_tilt_deg", "below_n", "tau_below", "tau_below_stderr", "below_s_min_m", "below_tail",
            "after_tilt_deg", "after_n", "tau_after", "tau_after_stderr", "after_s_min_m", "after_tail",
            "directory", "error"},
           memberRows);

  std::vector<std::string> header = {"grid_point", "label"};
  for (const json& axis : report["settings"]["grid"]) header.push_back(axis["key"].get<std::string>());
  for (const char* h : {"members", "completed", "failed", "no_avalanche", "theta_aval_histogram", "theta_aval_mean_deg",
                        "theta_aval_stderr_deg", "t_aval_count", "t_aval_mean_s", "t_aval_std_s", "t_aval_stderr_s",
                        "t_W_count", "t_W_mean_s", "t_W_std_s", "t_W_stderr_s", "t_aval_ge_t_W_pairs",
                        "t_aval_ge_t_W_fraction"})
    header.push_back(h);
  for (const char* side : {"below", "after"})
    for (const char* h : {"_members", "_mean", "_std", "_stderr", "_pooled", "_pooled_stderr", "_pooled_s_min_m",
                          "_pooled_tail", "_pooled_samples"})
      header.push_back(std::string("tau_") + side + h);
  std::vector<std::vector<json>> aggregateRows;
  for (const json& a : report["aggregates"]) {
    std::vector<json> row = {a["grid_point"], a["label"]};
    for (const json& axis : report["settings"]["grid"]) row.push_back(a["values"][axis["key"].get<std::string>()]);
    std::string histogram;
    for (const json& h : a["theta_aval_deg"]["histogram"])
      histogram += (histogram.empty() ? "" : ";") + csvField(h["tilt_deg"]) + ":" + csvField(h["count"]);
    const json& th = a["theta_aval_deg"];
    for (const json& v : {a["members"], a["completed"], a["failed"], th["no_avalanche"], json(histogram), th["mean"],
                          th["stderr"], a["t_aval_s"]["count"], a["t_aval_s"]["mean"], a["t_aval_s"]["std"],
                          a["t_aval_s"]["stderr"], a["t_W_s"]["count"], a["t_W_s"]["mean"], a["t_W_s"]["std"],
                          a["t_W_s"]["stderr"], a["t_aval_ge_t_W"]["pairs"], a["t_aval_ge_t_W"]["fraction"]})
      row.push_back(v);
    for (const char* key : {"tau_below_onset", "tau_after_onset"}) {
      const json& t = a[key];
      for (const json& v : {at(t, {"members", "count"}), at(t, {"members", "mean"}), at(t, {"members", "std"}),
                            at(t, {"members", "stderr"}), at(t, {"pooled", "fit", "tau"}),
                            at(t, {"pooled", "fit", "tau_stderr"}), at(t, {"pooled", "fit", "s_min_m"}),
                            at(t, {"pooled", "fit", "tail_count"}), at(t, {"pooled", "fit", "sample_count"})})
        row.push_back(v);
    }
    aggregateRows.push_back(row);
  }
  writeCsv(dir / "aggregate.csv", header, aggregateRows);
}

}  // namespace grainpile::app
