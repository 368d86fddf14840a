#pragma once
// One ensemble member: running it as a child process of the grainpile binary, and reading
// back from its directory what the ensemble aggregates.
//
// Why child processes and not threads: a member is `runToDirectory` in a process of its
// own (the hidden `grainpile ensemble-member` subcommand), so what is process-global in a
// run (GSL's error handler, stdout and stderr, a crash or abort in one member) cannot reach
// another member or the ensemble itself. posix_spawn (no fork of a large or MPI-initialised
// parent; no atfork handlers) starts it; its stdout and stderr go to
// members/<label>/seed-<s>.log next to its directory.
#include <sys/types.h>

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "ensemble_plan.hpp"

namespace grainpile::app {

/// What the ensemble keeps of one member: its results and the samples tau is fitted to.
struct MemberRecord {
  std::size_t index = 0;
  std::string status;  ///< "completed" or "failed"
  std::string error;   ///< why it failed
  std::optional<double> thetaAvalDeg;  ///< summary.json theta_aval_deg [deg]
  std::optional<double> tAval;         ///< summary.json t_aval_s [s]
  std::optional<double> tW;            ///< summary.json t_W_at_aval_s [s]
  /// Below onset: the highest tilt without onset, its last grid sample time, s of the
  /// surface grains there (displacements.csv).
  std::optional<double> tiltBelowDeg, timeBelow;
  std::vector<double> sBelow;  ///< [m]
  /// After onset: the "end" rows of displacement_events.csv at Theta_aval.
  std::optional<double> timeAfter;
  std::vector<double> sAfter;  ///< [m]
  // How it ran (not a result: differs between invocations).
  bool ranNow = false;         ///< run by this invocation (false: found complete or failed)
  double wallSeconds = 0.0;    ///< from launch to exit, or summary.json wall_s when found
  int rank = 0;                ///< MPI rank that ran it
  std::string host;
};

/// The record as JSON, every field (the form sent from an MPI rank to rank 0).
nlohmann::json recordToJson(const MemberRecord& record);
MemberRecord recordFromJson(const nlohmann::json& j);

/// The status in dir/summary.json ("completed", "failed", "running", ...); "" when there is
/// no readable summary.json.
std::string memberStatus(const std::filesystem::path& dir);
/// A completed member's tables exist and have exactly the sizes its summary.json records
/// ("table_bytes", written at completion); for a summary without them (an earlier version),
/// are no shorter than its last checkpoint recorded.
/// @throws Error naming the table otherwise
void requireCompleteTables(const std::filesystem::path& dir, const nlohmann::json& summary);

/**
 * Reads a member directory whose summary.json says "completed" or "failed".
 * Rules: see MemberRecord; tilts are matched within 1e-6 deg.
 * @throws Error when a file is missing or malformed
 */
MemberRecord readMemberRecord(const std::filesystem::path& dir, std::size_t index);

/// Whether SIGINT, SIGTERM or SIGHUP arrived since installInterruptHandlers().
bool interruptRequested();
/// Makes those signals set interruptRequested() instead of ending the process.
void installInterruptHandlers();

/// Members running as child processes, at most `slots` at once.
class MemberProcesses {
 public:
  /**
   * @param self the executable to start (/proc/self/exe: this very binary)
   * @param outDir DIR; members write to outDir / member.directory
   */
  MemberProcesses(std::filesystem::path self, const EnsembleSettings& settings,
                  std::filesystem::path outDir, const EnsemblePlan& plan, int rank, std::string host);

  std::size_t running() const { return children_.size(); }
  bool hasFreeSlot() const { return children_.size() < slots_; }
  void setSlots(std::size_t slots) { slots_ = slots; }

  /// Starts member index: removes its stale summary.json and starts the child.
  /// @throws Error when the child cannot be started
  void launch(std::size_t index);

  /// Records of the children that have exited since the last call (does not block).
  std::vector<MemberRecord> reap();

  /// Sends SIGTERM to every child and waits for them.
  void terminateAll();

 private:
  struct Child {
    pid_t pid;
    std::size_t index;
    double started;
  };
  MemberRecord finish(std::size_t index, int waitStatus, double wallSeconds) const;

  std::filesystem::path self_, outDir_;
  const EnsembleSettings& settings_;
  const EnsemblePlan& plan_;
  std::size_t slots_ = 1;
  int rank_ = 0;
  std::string host_;
  std::vector<Child> children_;
};

/// Registers the hidden `grainpile ensemble-member` subcommand (one member, quiet).
void addEnsembleMemberCommand(CLI::App& app);

}  // namespace grainpile::app
