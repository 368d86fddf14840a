#pragma once
/**
 * One run of the tilt protocol into a run directory (RunDirectory): a new run from a
 * validated configuration, or the continuation of a stopped one from its checkpoint. The
 * outputs are written by OutputSink; summary.json is written here, atomically, at the start
 * ("running") and at the end ("completed", "failed" or "interrupted").
 */
#include <csignal>
#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

#include "config.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/model/pile.hpp"

namespace grainpile::app {

struct RunDirectoryOptions {
  bool progress = false;  ///< progress line on stderr
  bool force = false;     ///< overwrite a non-empty directory that is not a grainpile run
  /// Read between chunks of simulated time: non-zero (a signal number, set e.g. by a signal
  /// handler) stops the run there with a checkpoint and RunInterrupted. Null: never.
  const volatile std::sig_atomic_t* stopSignal = nullptr;
};

/// The run stopped on request, after writing a checkpoint and a summary with status
/// "interrupted"; the message says how to resume.
class RunInterrupted : public Error {
 public:
  RunInterrupted(const std::string& message, int signal) : Error(message), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

/**
 * Runs the tilt protocol for one validated configuration and writes every output into dir.
 * The pile and the protocol are built (and so validated) before dir is created or emptied.
 * Checkpoints (checkpoint.bin, the previous one in checkpoint.prev.bin) are written at the
 * end of settling and of every tilt, and every checkpoint.interval inside a stage.
 * @return the summary written to dir/summary.json (status "completed"), with "result_line"
 * @throws ConfigError before touching dir; Error after writing a "failed" summary;
 *   RunInterrupted after writing an "interrupted" summary (only with options.stopSignal)
 */
nlohmann::json runToDirectory(const RunConfig& config, const std::filesystem::path& dir,
                              const RunDirectoryOptions& options);

/**
 * Continues the run in dir from its last checkpoint, with the configuration the checkpoint
 * holds: the tables are cut back to their sizes at the checkpoint and continued. A run
 * directory without a checkpoint starts over (saying so on stderr); a completed one is left
 * alone (result_line says so).
 * @throws ConfigError (nothing in dir changed) for a directory that is not a run, a checkpoint
 *   of another version, a corrupted or truncated one, or one whose configuration differs
 *   from summary.json's; otherwise as runToDirectory
 */
nlohmann::json resumeDirectory(const std::filesystem::path& dir, const RunDirectoryOptions& options);

/// The results of a run as summary.json records them (settle, tilts, avalanche, t_aval, work,
/// wall time), set into summary; the Python module's in-memory run returns the same.
void fillResults(nlohmann::json& summary, const protocol::RunResult& result);

/**
 * The pile a run starts from: the lattice of config.pile, or the state file
 * (pile.initial_state, or initialStateOverride when given: a resumed run reads the copy in
 * its directory).
 * @throws ConfigError as readStateCsv
 */
model::Pile buildRunPile(const RunConfig& config, const std::optional<std::filesystem::path>& initialStateOverride = {});

}  // namespace grainpile::app
