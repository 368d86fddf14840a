// `grainpile ensemble`: many seeds and parameter grids of one configuration, run as child
// processes on the cores of one machine or over MPI ranks, resumable, then aggregated.
#include "ensemble_command.hpp"

#include <sched.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include "config.hpp"
#include "config_schema.hpp"
#include "ensemble_member.hpp"
#include "ensemble_mpi.hpp"
#include "ensemble_plan.hpp"
#include "ensemble_report.hpp"
#include "exit_code.hpp"
#include "plot_script.hpp"
#include "run_command.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/core/output_file.hpp"
#include "run_directory.hpp"

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;

namespace grainpile::app {

namespace {

/// The default --plot-script: plot_ensemble.py where scriptCandidates() finds it (an installed
/// prefix's share/grainpile/, else the source tree), else where an installed one would be.
std::string defaultPlotScript() {
  if (const auto found = findScript("plot_ensemble.py")) return found->string();
  const std::vector<fs::path> candidates = scriptCandidates("plot_ensemble.py");
  return candidates.empty() ? std::string("plot_ensemble.py") : candidates.front().string();
}
constexpr const char* kMarker = ".grainpile-ensemble";
constexpr int kExitInterrupted = 130;
constexpr const char* kSystemPython = "/usr/bin/python3";
/// This executable. Spawning /proc/self/exe runs the very binary the ensemble runs, even if
/// the file at its path is rebuilt or removed meanwhile.
constexpr const char* kSelf = "/proc/self/exe";

const char* const kHelpFooter = R"(Members: every combination of the --grid values (the first --grid varies slowest) times
  the seeds --seed0 ... --seed0 + K - 1. Member configuration: the preset, the file, every
  --set, then the grid values, then seed = s (all as --set overrides). Each member is a
  `grainpile run` into DIR/members/<grid label>/seed-<s>/ (label "base" without --grid),
  its stdout and stderr in DIR/members/<grid label>/seed-<s>.log.
Parallel: members run as child processes of this binary, --jobs at once (default: the
  number of cores). Under mpirun (built with MPI): members are handed out by rank 0 on
  request, --jobs at once per rank (default 1); DIR must be on a filesystem all ranks share.
Resume: a member whose summary.json says "completed" is not run again; one that says
  "failed" is reported and not run again unless --retry-failed; any other is run. A member
  found with another configuration than the command's stops the command (exit 2).
Outputs: DIR/ensemble.json (settings, rules, members, aggregates, run), DIR/members.csv,
  DIR/aggregate.csv; with --plot DIR/plots/<grid label>.png.
Aggregates per grid point: Theta_aval histogram; tau below and after onset (mean and
  standard error over members, and the MLE of the pooled samples); t_aval and t_W mean,
  std, standard error, count; the fraction of members with t_aval >= t_W. The rules are
  written into ensemble.json ("rules").
Exit codes: 0 every member completed, 1 a member failed (the others are aggregated),
  2 configuration or input error (nothing run), 130 interrupted (rerun to resume).)";

struct EnsembleOptions {
  EnsembleSettings settings;
  std::vector<std::string> gridTexts;
  std::string seedsText, seed0Text = "1";  ///< --seeds, --seed0 as given (parsed without wrapping)
  std::string plotScript = defaultPlotScript();
  bool pythonGiven = false;  ///< --python was given: no fallback interpreter
};

double wallNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::size_t coreCount() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return std::size_t(std::max(1, CPU_COUNT(&set)));
  return std::max(1u, std::thread::hardware_concurrency());
}

std::string hostName() {
  char name[256] = {};
  if (gethostname(name, sizeof(name) - 1) != 0) return "";
  return name;
}

std::string format(double v, int precision = 6) {
  std::ostringstream out;
  out << std::setprecision(precision) << v;
  return out.str();
}

/// DIR: created with a marker; an existing DIR must be empty or an ensemble directory.
void prepareEnsembleDirectory(const fs::path& dir) {
  if (fs::exists(dir)) {
    if (!fs::is_directory(dir)) throw ConfigError("--out " + dir.string() + " exists and is not a directory");
    if (!fs::is_empty(dir) && !fs::exists(dir / kMarker))
      throw ConfigError("--out " + dir.string() +
                        " exists, is not empty and is not a grainpile ensemble directory; choose another");
  }
  fs::create_directories(dir);
  if (!fs::exists(dir / kMarker))
    writeFileAtomically(dir / kMarker, [](std::ostream& out) { out << "grainpile ensemble directory\n"; });
}

/// The first key where two resolved configurations differ, as "a.b.c".
std::string firstDifference(const json& a, const json& b) {
  const json patch = json::diff(a, b);
  if (patch.empty()) return "";
  std::string path = patch[0].value("path", "");
  if (!path.empty() && path.front() == '/') path.erase(0, 1);
  std::replace(path.begin(), path.end(), '/', '.');
  return path;
}

struct Scan {
  std::vector<std::size_t> todo;      ///< to run, ascending
  std::vector<MemberRecord> found;    ///< completed, or failed and not retried
  std::size_t complete = 0, failedKept = 0, failedRetried = 0;
};

/// What DIR already holds: members to run and members to take as they are.
Scan scanMembers(const EnsemblePlan& plan, const fs::path& out, bool retryFailed) {
  Scan scan;
  for (const Member& m : plan.members) {
    const fs::path dir = out / m.directory;
    const std::string status = memberStatus(dir);
    if (status != "completed" && status != "failed") {
      scan.todo.push_back(m.index);
      continue;
    }
    // memberStatus found the summary readable.
    const json summary = RunDirectory(dir).readSummary();
    const json config = summary.is_object() && summary.contains("config") ? summary["config"] : json(nullptr);
    if (!sameConfiguration(config, m.resolved)) {
      const std::string key = firstDifference(config, m.resolved);
      throw ConfigError((out / m.directory).string() + " was run with another configuration" +
                        (key.empty() ? "" : " (" + key + " differs)") +
                        "; use another --out, or remove that member directory to run it again");
    }
    if (status == "failed" && retryFailed) {
      scan.todo.push_back(m.index);
      ++scan.failedRetried;
      continue;
    }
    try {
      scan.found.push_back(readMemberRecord(dir, m.index));
      ++(status == "completed" ? scan.complete : scan.failedKept);
    } catch (const Error& e) {
      std::cerr << "note: " << m.directory.string() << " says " << status << " but cannot be read (" << e.what()
                << "); running it again\n";
      scan.todo.push_back(m.index);
    }
  }
  std::sort(scan.todo.begin(), scan.todo.end());
  return scan;
}

/// Prints one line per finished member.
class Progress {
 public:
  Progress(const EnsemblePlan& plan, std::size_t toRun, bool quiet) : plan_(plan), total_(toRun), quiet_(quiet) {}
  void operator()(const MemberRecord& r) {
    ++done_;
    if (quiet_) return;
    std::ostringstream line;
    line << "[" << done_ << "/" << total_ << "] " << plan_.members[r.index].directory.string() << ": " << r.status;
    if (r.status == "completed") {
      if (r.thetaAvalDeg)
        line << ", Theta_aval = " << format(*r.thetaAvalDeg) << " deg, t_aval = " << format(*r.tAval) << " s";
      else
        line << ", no avalanche";
    } else {
      line << ": " << r.error;
    }
    line << " (" << std::fixed << std::setprecision(1) << r.wallSeconds << " s";
    if (r.rank != 0) line << ", rank " << r.rank;
    line << ")";
    std::cout << line.str() << std::endl;
  }

 private:
  const EnsemblePlan& plan_;
  std::size_t total_, done_ = 0;
  bool quiet_;
};

/// Runs the plotting script; returns what happened, for ensemble.json.
json runPlot(const EnsembleOptions& opt, const fs::path& out) {
  const EnsembleSettings& s = opt.settings;
  if (!s.plot) return {{"requested", false}};
  json note = {{"requested", true}, {"script", opt.plotScript}, {"python", s.python}};
  if (!fs::exists(opt.plotScript)) {
    note["status"] = "skipped";
    note["note"] = "plot script " + opt.plotScript + " not found (--plot-script)";
    return note;
  }
  // Exit code of `python script DIR`; -errno when it cannot be started.
  auto runScript = [&](const std::string& python) {
    std::vector<std::string> args = {python, opt.plotScript, out.string()};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawnp(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
    if (rc != 0) return -rc;
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  };
  int code = runScript(s.python);
  // The default interpreter may be a virtual environment's without matplotlib; Debian's
  // python3-matplotlib belongs to /usr/bin/python3.
  if ((code == 3 || code < 0) && !opt.pythonGiven && s.python != kSystemPython && fs::exists(kSystemPython)) {
    note["python"] = kSystemPython;
    note["python_tried_first"] = s.python;
    code = runScript(kSystemPython);
  }
  const std::string python = note["python"].get<std::string>();
  if (code < 0) {
    note["status"] = "skipped";
    note["note"] = python + " cannot be started (" + std::strerror(-code) + "): no plots";
  } else if (code == 0) {
    note["status"] = "written";
    note["directory"] = "plots";
  } else if (code == 3) {
    note["status"] = "skipped";
    note["note"] = python + " has no matplotlib (install python3-matplotlib, or --python another interpreter)";
  } else {
    note["status"] = "failed";
    note["note"] = "the plot script ended with code " + std::to_string(code);
  }
  return note;
}

/// Rank 0 (or the only process): merges, aggregates, writes, plots; returns the exit code.
int finishEnsemble(const EnsembleOptions& opt, const EnsemblePlan& plan, const fs::path& out, Scan& scan,
                   std::vector<MemberRecord>& ran, json run, double started) {
  std::vector<MemberRecord> records(plan.members.size());
  std::vector<bool> have(plan.members.size(), false);
  for (auto* list : {&scan.found, &ran})
    for (MemberRecord& r : *list) {
      if (r.index >= records.size() || have[r.index]) throw Error("ensemble: member record " + std::to_string(r.index) + " is duplicated or out of range");
      have[r.index] = true;
      records[r.index] = std::move(r);
    }
  for (std::size_t i = 0; i < have.size(); ++i)
    if (!have[i]) throw Error("ensemble: no record of member " + std::to_string(i));

  std::size_t failed = 0;
  std::set<std::string> hosts;
  for (const MemberRecord& r : records) {
    failed += r.status == "completed" ? 0 : 1;
    if (r.ranNow && !r.host.empty()) hosts.insert(r.host);
  }
  run["members_run"] = ran.size();
  run["members_found_complete"] = scan.complete;
  run["members_found_failed"] = scan.failedKept;
  run["members_failed_retried"] = scan.failedRetried;
  run["hosts"] = std::vector<std::string>(hosts.begin(), hosts.end());
  run["wall_s"] = wallNow() - started;
  run["plots"] = {{"requested", opt.settings.plot}};

  json report = buildEnsembleReport(opt.settings, plan, records, run);
  writeEnsembleOutputs(out, report);
  if (opt.settings.plot) {
    report["run"]["plots"] = runPlot(opt, out);
    if (report["run"]["plots"].contains("note")) std::cout << "note: " << report["run"]["plots"]["note"].get<std::string>() << std::endl;
    writeEnsembleOutputs(out, report);
  }
  const std::string where = opt.settings.out;
  if (!opt.settings.quiet || failed == 0)
    std::cout << "ensemble: " << records.size() - failed << " of " << records.size() << " members completed ("
              << ran.size() << " run now); aggregates in " << (fs::path(where) / "ensemble.json").string() << " and "
              << (fs::path(where) / "aggregate.csv").string() << "; " << std::fixed << std::setprecision(1)
              << run["wall_s"].get<double>() << " s wall" << std::endl;
  if (failed > 0) {
    std::cerr << "error: " << failed << " of " << records.size() << " members failed (errors in "
              << (fs::path(where) / "members.csv").string() << "); the others are aggregated" << std::endl;
    return 1;
  }
  return 0;
}

json runInfo(const EnsembleOptions& opt, const std::string& mode, std::size_t jobs, int ranks) {
  return {{"mode", mode},
          {"jobs_per_process", jobs},
          {"mpi_ranks", ranks},
          {"mpi_built", builtWithMpi()},
          {"out", opt.settings.out},
          {"retry_failed", opt.settings.retryFailed}};
}

void printStart(const EnsemblePlan& plan, const EnsembleSettings& s, const Scan& scan, const std::string& how) {
  if (s.quiet) return;
  std::cout << "ensemble: " << plan.members.size() << " members (" << plan.points.size() << " grid point"
            << (plan.points.size() == 1 ? "" : "s") << " x " << s.seeds << " seed" << (s.seeds == 1 ? "" : "s")
            << ") in " << s.out << ": " << scan.todo.size() << " to run, " << scan.complete << " complete";
  if (scan.failedKept) std::cout << ", " << scan.failedKept << " failed and kept (--retry-failed reruns them)";
  std::cout << "; " << how << std::endl;
}

int runLocally(EnsembleOptions& opt) {
  const double started = wallNow();
  const EnsembleSettings& s = opt.settings;
  const EnsemblePlan plan = planEnsemble(s);
  const fs::path out = fs::absolute(s.out);
  prepareEnsembleDirectory(out);
  Scan scan = scanMembers(plan, out, s.retryFailed);
  const std::size_t jobs = s.jobs > 0 ? s.jobs : coreCount();
  printStart(plan, s, scan, std::to_string(jobs) + " at once");

  installInterruptHandlers();
  MemberProcesses processes(kSelf, s, out, plan, 0, hostName());
  processes.setSlots(jobs);
  Progress progress(plan, scan.todo.size(), s.quiet);
  std::vector<MemberRecord> ran;
  std::size_t next = 0;
  while (next < scan.todo.size() || processes.running() > 0) {
    if (interruptRequested()) {
      processes.terminateAll();
      std::cerr << "error: interrupted after " << ran.size() << " of " << scan.todo.size()
                << " members; run the same command again to resume" << std::endl;
      return kExitInterrupted;
    }
    bool busy = false;
    while (processes.hasFreeSlot() && next < scan.todo.size()) {
      processes.launch(scan.todo[next++]);
      busy = true;
    }
    for (MemberRecord& r : processes.reap()) {
      progress(r);
      ran.push_back(std::move(r));
      busy = true;
    }
    if (!busy) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return finishEnsemble(opt, plan, out, scan, ran, runInfo(opt, "processes", jobs, 0), started);
}

int runUnderMpi(EnsembleOptions& opt) {
  const double started = wallNow();
  const EnsembleSettings& s = opt.settings;
  MpiSession session;
  installInterruptHandlers();
  const bool root = session.rank() == 0;
  auto say = [&](const std::string& message) {
    std::cerr << "error: " << (root ? "" : "rank " + std::to_string(session.rank()) + ": ") << message << std::endl;
  };

  // Every rank builds the same plan from the same arguments; all stop if one cannot.
  EnsemblePlan plan;
  std::string planError;
  try {
    plan = planEnsemble(s);
  } catch (const ConfigError& e) {
    planError = e.what();
  }
  if (session.maxOverRanks(planError.empty() ? 0 : 2) != 0) {
    if (!planError.empty()) say(planError);
    else if (root) say("another rank could not load the configuration (see its message)");
    return 2;
  }

  // Rank 0 alone reads and prepares DIR.
  const fs::path out = fs::absolute(s.out);
  Scan scan;
  int code = 0;
  if (root) {
    try {
      prepareEnsembleDirectory(out);
      scan = scanMembers(plan, out, s.retryFailed);
    } catch (const ConfigError& e) {
      say(e.what());
      code = 2;
    } catch (const std::exception& e) {
      say(e.what());
      code = 1;
    }
  }
  code = session.broadcastFromRoot(code);
  if (code != 0) return code;

  const std::size_t jobs = s.jobs > 0 ? s.jobs : 1;
  if (root) printStart(plan, s, scan, std::to_string(session.size()) + " MPI ranks x " + std::to_string(jobs) + " at once");
  MemberProcesses processes(kSelf, s, out, plan, session.rank(), hostName());
  processes.setSlots(jobs);
  Progress progress(plan, scan.todo.size(), s.quiet);
  std::vector<MemberRecord> ran;
  try {
    ran = runMembersMpi(session, processes, scan.todo, [&](const MemberRecord& r) { progress(r); });
  } catch (const std::exception& e) {
    say(std::string(e.what()) + (interruptRequested() ? "; run the same command again to resume" : ""));
    session.abort(interruptRequested() ? kExitInterrupted : 1);
  }
  if (!root) return session.waitForDone();
  int exitCode = 1;
  try {
    exitCode = finishEnsemble(opt, plan, out, scan, ran, runInfo(opt, "mpi", jobs, session.size()), started);
  } catch (const std::exception& e) {
    say(e.what());
    session.abort(1);
  }
  session.sendDone(exitCode);
  return exitCode;
}

int ensembleCommand(EnsembleOptions& opt) {
  checkOutDirectory(opt.settings.out);  // as `grainpile run --out`: '', /proc/x, a file's sub-path
  for (const std::string& g : opt.gridTexts) opt.settings.grid.push_back(parseGridOption(g));
  const std::int64_t seeds = integerOption("--seeds", opt.seedsText, 1, kMaxEnsembleSeeds);
  const std::int64_t seed0 = integerOption("--seed0", opt.seed0Text, 0, kMaxSeed);
  checkSeedRange(seed0, seeds);
  opt.settings.seeds = std::size_t(seeds);
  opt.settings.seed0 = std::uint64_t(seed0);
  requireParam(std::isfinite(opt.settings.minDisplacement) && opt.settings.minDisplacement > 0, "--min-s",
               opt.settings.minDisplacement, "> 0 m");
  if (startedByMpiLauncher()) {
    if (builtWithMpi()) return runUnderMpi(opt);
    if (launcherWorldSize() > 1)
      throw ConfigError("started by an MPI launcher with " + std::to_string(launcherWorldSize()) +
                        " processes, but this grainpile was built without MPI: each process would run the whole "
                        "ensemble. Rebuild with libopenmpi-dev installed, or run without mpirun (--jobs J)");
  }
  return runLocally(opt);
}

}  // namespace

void addEnsembleCommand(CLI::App& app) {
  auto opt = std::make_shared<EnsembleOptions>();
  EnsembleSettings& s = opt->settings;
  CLI::App* cmd = app.add_subcommand("ensemble", "Run seeds x parameter grids (in parallel or under MPI) and aggregate");
  cmd->add_option("config", s.configFile, "TOML configuration file (overlays the preset)");
  cmd->add_option("--preset", s.preset, "built-in preset: paper-A, paper-A-eta0.5, paper-B, paper-C, paper-A-lattice, paper-B-lattice, quick")->capture_default_str();
  cmd->add_option("--seeds", opt->seedsText, "K: seeds per grid point, in [1, " + std::to_string(kMaxEnsembleSeeds) + "]")->required();
  cmd->add_option("--seed0", opt->seed0Text, "first seed; the seeds --seed0 ... --seed0 + K - 1 in [0, 2^63 - 1]")->capture_default_str();
  cmd->add_flag("--allow-large", s.allowLarge, "run members past the size budget of a run (see grainpile run --allow-large)");
  cmd->add_option("--grid", opt->gridTexts, "one grid axis, key=v1,v2,... (repeatable; every combination is run)")
      ->allow_extra_args(false);
  cmd->add_option("--set", s.sets, "override one key for every member: --set model.eta=0.5 (repeatable)")->allow_extra_args(false);
  cmd->add_option("--out", s.out, "ensemble directory")->required();
  cmd->add_option("--jobs", s.jobs, "members at once (default: the number of cores; under MPI: 1 per rank)")
      ->check(CLI::Range(std::size_t(1), std::size_t(4096)));
  cmd->add_flag("--retry-failed", s.retryFailed, "run members again whose summary.json says failed");
  cmd->add_option("--min-s", s.minDisplacement, "displacements below this are dropped before a tau fit [m]")
      ->capture_default_str();
  cmd->add_flag("--plot", s.plot, "a PNG per grid point in DIR/plots (python3 with matplotlib)");
  CLI::Option* python = cmd->add_option("--python", s.python, "Python interpreter for --plot (default: python3, else /usr/bin/python3)");
  cmd->add_option("--plot-script", opt->plotScript, "plot script for --plot")->capture_default_str();
  cmd->add_flag("--quiet", s.quiet, "no line per member");
  cmd->footer(kHelpFooter);
  cmd->callback([opt, python]() {
    opt->pythonGiven = python->count() > 0;
    setExitCode(ensembleCommand(*opt));
  });
  addEnsembleMemberCommand(app);
}

}  // namespace grainpile::app
