#pragma once
/**
 * `grainpile run` (a new run into --out, or --resume DIR) and `grainpile keys`: the command
 * line. The run itself is runToDirectory / resumeDirectory; what it writes, OutputSink.
 */
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "run_session.hpp"

namespace grainpile::app {

/// The command line of `grainpile run`.
struct RunOptions {
  std::optional<std::string> configFile;  ///< TOML file overlaid on the preset
  std::string preset = "quick";
  bool presetGiven = false;               ///< --preset was on the command line
  std::vector<std::string> sets;          ///< --set key=value, in order
  std::string out = "grainpile-out";
  bool outGiven = false;                  ///< --out was on the command line
  std::optional<std::string> resume;      ///< --resume DIR
  bool quiet = false;
  bool force = false;
  bool allowLarge = false;                ///< --allow-large: run past the budget of checkBudget
};

/**
 * What --resume refuses: a resumed run keeps the configuration of its checkpoint and
 * continues in its own directory. Nothing to refuse without --resume.
 * @throws ConfigError naming the option, for --set, a configuration file, --preset, --force,
 *   or an --out other than the --resume directory
 */
void checkResumeOptions(const RunOptions& options);

/**
 * That --out names a directory that is there or can be made: not empty, and every part of
 * its path that exists a directory in which the rest can be created (tried, then removed).
 * @throws ConfigError naming --out and the reason
 */
void checkOutDirectory(const std::string& out);

/// Registers `grainpile run` and `grainpile keys`.
void addRunCommand(CLI::App& app);

}  // namespace grainpile::app
