// `grainpile run` and `grainpile keys`: the command line (the run itself: runToDirectory, resumeDirectory).
#include "run_command.hpp"

#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>

#include "config.hpp"
#include "config_schema.hpp"
#include "exit_code.hpp"
#include "grainpile/core/error.hpp"
#include "run_session.hpp"

namespace fs = std::filesystem;

namespace grainpile::app {

void checkResumeOptions(const RunOptions& opt) {
  if (!opt.resume) return;
  if (!opt.sets.empty())
    throw ConfigError("--set cannot be combined with --resume: a resumed run keeps the configuration of its checkpoint");
  if (opt.configFile)
    throw ConfigError("a configuration file cannot be combined with --resume: a resumed run keeps the configuration of its checkpoint");
  if (opt.presetGiven)
    throw ConfigError("--preset cannot be combined with --resume: a resumed run keeps the configuration of its checkpoint");
  if (opt.outGiven && fs::path(opt.out) != fs::path(*opt.resume))
    throw ConfigError("--out cannot differ from --resume: a run continues in its own directory");
  if (opt.force) throw ConfigError("--force cannot be combined with --resume");
}

void checkOutDirectory(const std::string& out) {
  if (out.empty()) throw ConfigError("--out must name a directory (got \"\")");
  const fs::path dir(out);
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir, ec)) throw ConfigError("--out " + out + " exists and is not a directory");
    return;
  }
  // The topmost part of the path that is not there: made and removed again.
  fs::path top = dir;
  for (fs::path p = dir; !p.empty() && p != p.parent_path() && !fs::exists(p, ec); p = p.parent_path()) top = p;
  for (fs::path p = dir.parent_path(); !p.empty(); p = p.parent_path()) {
    if (fs::exists(p, ec)) {
      if (!fs::is_directory(p, ec)) throw ConfigError("--out " + out + " cannot be created: " + p.string() + " is not a directory");
      break;
    }
    if (p == p.parent_path()) break;
  }
  fs::create_directories(dir, ec);
  if (ec) throw ConfigError("--out " + out + " cannot be created: " + ec.message());
  fs::remove_all(top, ec);
}

namespace {

volatile std::sig_atomic_t gStopSignal = 0;

extern "C" void onStopSignal(int sig) { gStopSignal = sig; }

/// SIGINT and SIGTERM ask the run to stop at a checkpoint while alive; a second one of the
/// same kind acts as usual (SA_RESETHAND).
class StopSignals {
 public:
  StopSignals() {
    gStopSignal = 0;
    struct sigaction action {};
    action.sa_handler = onStopSignal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &action, &oldInt_);
    sigaction(SIGTERM, &action, &oldTerm_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &oldInt_, nullptr);
    sigaction(SIGTERM, &oldTerm_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction oldInt_ {}, oldTerm_ {};
};

int runCommand(const RunOptions& opt) {
  checkResumeOptions(opt);
  // Bad input is refused before the signal handlers go in.
  std::optional<RunConfig> config;
  if (!opt.resume) {
    config = loadConfig(opt.preset, opt.configFile, opt.sets);
    if (!opt.allowLarge) checkBudget(*config, "--allow-large");
    checkOutDirectory(opt.out);
  }
  RunDirectoryOptions dirOptions;
  dirOptions.progress = !opt.quiet && isatty(STDERR_FILENO);
  dirOptions.force = opt.force;
  dirOptions.stopSignal = &gStopSignal;
  StopSignals signals;
  try {
    const nlohmann::json summary = opt.resume ? resumeDirectory(fs::path(*opt.resume), dirOptions)
                                              : runToDirectory(*config, fs::path(opt.out), dirOptions);
    std::cout << summary["result_line"].get<std::string>() << std::endl;
    return 0;
  } catch (const RunInterrupted& e) {
    std::cerr << "grainpile: " << e.what() << std::endl;
    return 128 + e.signal();
  }
}

}  // namespace

void addRunCommand(CLI::App& app) {
  auto opt = std::make_shared<RunOptions>();
  CLI::App* run = app.add_subcommand("run", "Run the tilt protocol to the avalanche");
  run->add_option("config", opt->configFile, "TOML configuration file (overlays the preset)");
  CLI::Option* presetOption = run->add_option("--preset", opt->preset, "built-in preset: paper-A, paper-A-eta0.5, paper-B, paper-C, paper-A-lattice, paper-B-lattice, quick")
      ->capture_default_str();
  run->add_option("--set", opt->sets, "override one key: --set model.eta=0.5 (repeatable)");
  CLI::Option* outOption = run->add_option("--out", opt->out, "output directory")->capture_default_str();
  run->add_option("--resume", opt->resume,
                  "continue the stopped run in this directory from its last checkpoint (configuration from the checkpoint)");
  run->add_flag("--quiet", opt->quiet, "no progress line");
  run->add_flag("--force", opt->force, "overwrite a non-empty directory that is not a grainpile run");
  run->add_flag("--allow-large", opt->allowLarge,
                "run a configuration past the size budget (grains, tilts, energy rows, D(s) samples; see docs/keys.md)");
  run->callback([opt, presetOption, outOption]() {
    opt->presetGiven = presetOption->count() > 0;
    opt->outGiven = outOption->count() > 0;
    setExitCode(runCommand(*opt));
  });

}

}  // namespace grainpile::app
