#include "plot_command.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "exit_code.hpp"
#include "plot_script.hpp"
#include "grainpile/core/error.hpp"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using grainpile::ConfigError;

struct PlotArguments {
  std::string runDir;
  std::string out;
  std::optional<double> tilt;
  std::vector<double> roughnessTilts;
  std::vector<double> times;
  std::optional<double> minS;
  bool fig3 = false;
};

const char* const kHelpFooter = R"(Figures (one PNG each, in --out, default RUNDIR/plots):
  fig1a.png  D(s) vs s (units of the bin width) at several times (units of tau0) at one tilt
  fig1b.png  the same, log-log, with the MLE power law of `grainpile fit` and tau +- stderr
  fig1c.png  D(s) at Theta_aval before and after the layer-sliding onset, with tau of each
  fig2.png   W(t) (Eq. 6-7) and the top-layer width at several tilts; t_W and t_aval marked
  fig3.png   model B (or --fig3): D(s) at the tilt below Theta_aval, at Theta_aval, and W(t)
The script prints one line per figure and writes plot_summary.json (the figures, the
selections and every tau drawn) next to the PNGs.
Environment: GRAINPILE_PLOT_SCRIPT (path of plot_run.py; default: share/grainpile/ of the
installed prefix beside this binary, else the source tree), GRAINPILE_PYTHON (interpreter).
Exit codes: the script's: 0 success, 2 input error, 1 failure; 2 also when the run directory,
the script or a python3 with matplotlib is missing.)";

/// Runs argv (argv[0] looked up on PATH) and returns its exit status; -1 if it cannot start.
/// With quiet, its stdout and stderr go to /dev/null.
int runProcess(const std::vector<std::string>& args, bool quiet) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  }
  std::cout.flush();
  std::cerr.flush();
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

/// The plot script: GRAINPILE_PLOT_SCRIPT, else the first plot_run.py of scriptCandidates().
std::string findPlotScript() {
  if (const char* env = std::getenv("GRAINPILE_PLOT_SCRIPT"); env && *env) {
    if (!fs::is_regular_file(env))
      throw ConfigError(std::string("GRAINPILE_PLOT_SCRIPT = '") + env + "' is not a file");
    return env;
  }
  if (const auto found = grainpile::app::findScript("plot_run.py")) return found->string();
  throw ConfigError("cannot find plot_run.py (looked at " +
                    grainpile::app::candidateList(grainpile::app::scriptCandidates("plot_run.py")) +
                    "); set GRAINPILE_PLOT_SCRIPT to its path");
}

/// One line for --help: the script a plot would run now, or where it was looked for.
std::string scriptHelpLine() {
  if (const char* env = std::getenv("GRAINPILE_PLOT_SCRIPT"); env && *env)
    return std::string("Plot script: ") + env + " (GRAINPILE_PLOT_SCRIPT)";
  if (const auto found = grainpile::app::findScript("plot_run.py"))
    return "Plot script: " + found->string();
  return "Plot script: none found (looked at " +
         grainpile::app::candidateList(grainpile::app::scriptCandidates("plot_run.py")) + ")";
}

std::string findPython() {
  const std::string probe = "import matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot";
  if (const char* env = std::getenv("GRAINPILE_PYTHON"); env && *env) {
    const int rc = runProcess({env, "-c", probe}, true);
    if (rc == -1) throw ConfigError(std::string("GRAINPILE_PYTHON = '") + env + "' cannot be run");
    if (rc != 0)
      throw ConfigError(std::string("GRAINPILE_PYTHON = '") + env +
                        "' cannot import matplotlib (install python3-matplotlib)");
    return env;
  }
  bool anyPython = false;
  for (const std::string candidate : {"python3", "/usr/bin/python3"}) {
    const int rc = runProcess({candidate, "-c", probe}, true);
    if (rc == -1) continue;
    anyPython = true;
    if (rc == 0) return candidate;
  }
  if (!anyPython) throw ConfigError("python3 not found (needed by grainpile plot)");
  throw ConfigError(
      "no python3 with matplotlib found (tried python3 on PATH and /usr/bin/python3; install "
      "python3-matplotlib or set GRAINPILE_PYTHON)");
}

std::string number(double v) {
  std::ostringstream out;
  out.precision(12);
  out << v;
  return out.str();
}

std::string numberList(const std::vector<double>& values) {
  std::string list;
  for (const double v : values) list += (list.empty() ? "" : ",") + number(v);
  return list;
}

int runPlot(const PlotArguments& args) {
  if (!fs::exists(args.runDir)) throw ConfigError("run directory '" + args.runDir + "' does not exist");
  if (!fs::is_directory(args.runDir)) throw ConfigError("'" + args.runDir + "' is not a directory");
  if (!fs::exists(fs::path(args.runDir) / "summary.json"))
    throw ConfigError("'" + args.runDir + "' is not a grainpile run directory (no summary.json)");
  const std::string script = findPlotScript();
  const std::string python = findPython();
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw grainpile::Error("cannot find the path of the grainpile binary (/proc/self/exe)");

  std::vector<std::string> command = {python, script, args.runDir, "--grainpile", self.string()};
  if (!args.out.empty()) command.insert(command.end(), {"--out", args.out});
  if (args.tilt) command.insert(command.end(), {"--tilt", number(*args.tilt)});
  if (!args.roughnessTilts.empty())
    command.insert(command.end(), {"--w-tilts", numberList(args.roughnessTilts)});
  if (!args.times.empty()) command.insert(command.end(), {"--times", numberList(args.times)});
  if (args.minS) command.insert(command.end(), {"--min-s", number(*args.minS)});
  if (args.fig3) command.push_back("--fig3");
  const int rc = runProcess(command, false);
  if (rc == -1) throw grainpile::Error("cannot start " + python);
  return rc;
}

}  // namespace

void addPlotCommand(CLI::App& app) {
  auto args = std::make_shared<PlotArguments>();
  CLI::App* plot = app.add_subcommand(
      "plot", "Draw the paper's figures (D(s), tau, W(t)) as PNG files from a run directory");
  plot->add_option("rundir", args->runDir, "run directory written by `grainpile run`")->required();
  plot->add_option("--out", args->out, "output directory for the PNGs (default: RUNDIR/plots)");
  plot->add_option("--tilt", args->tilt,
                   "tilt of Fig. 1a/1b [deg] (default: the largest tilt below Theta_aval, or the "
                   "last tilt)");
  plot->add_option("--w-tilts", args->roughnessTilts,
                   "tilts of Fig. 2 [deg] (default: those nearest 8 and 14 deg, and Theta_aval "
                   "or the last tilt)")
      ->delimiter(',');
  plot->add_option("--times", args->times,
                   "sample times of Fig. 1a/1b [units of tau0 = 0.0125 s] (default: 1, 2, 4, ... "
                   "and the last)")
      ->delimiter(',');
  plot->add_option("--min-s", args->minS,
                   "movement threshold [m]: grains with smaller s are not in D(s); passed to "
                   "`grainpile fit` (default: its default, 2e-6)");
  plot->add_flag("--fig3", args->fig3, "draw Fig. 3 for a model A run too");
  plot->footer(std::string(kHelpFooter) + "\n" + scriptHelpLine());
  plot->callback([args] { grainpile::app::setExitCode(runPlot(*args)); });
}
