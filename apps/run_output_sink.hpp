#pragma once
/**
 * Where `grainpile run` writes what the tilt protocol measures: the CSV tables of a run
 * directory (run_files names them), the snapshots, the state after each tilt, the
 * log, the progress line, and the checkpoints. It only writes; the protocol drives it.
 */
#include <chrono>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "config.hpp"
#include "grainpile/core/output_file.hpp"
#include "grainpile/model/system.hpp"
#include "grainpile/protocol/tilt_protocol.hpp"

namespace grainpile::app {

/// "<version> (<git revision>)", as checkpoints record it.
std::string runVersionString();

/// Where a protocol state stands, in words ("after the tilt to 14 deg", ...).
std::string describePosition(const protocol::ProtocolState& state, const protocol::ProtocolParams& params);

/// What the sink needs to write checkpoints.
struct CheckpointContext {
  std::string config;  ///< resolved configuration, JSON text
  std::uint64_t pileHash = 0;
  const volatile std::sig_atomic_t* stopSignal = nullptr;
};

/// Writes the protocol's measurements as CSV tables, snapshots and a log.
class OutputSink final : public protocol::ProtocolSink {
 public:
  /**
   * Opens every table (a new one starts with the version stamp and its header).
   * @param append continue the tables of a resumed run (already cut to the checkpoint)
   * @throws Error when a table cannot be opened
   */
  OutputSink(const std::filesystem::path& dir, const RunConfig& config, const model::System& system, bool progress,
             bool append, CheckpointContext checkpoint);

  /// One line of log.txt, flushed. @throws Error when it cannot be written
  void log(const std::string& line);
  /// Writes out what the tables hold. @throws Error naming the table that cannot be written
  void flushAll();
  /// After a failure: flushes what can be flushed, logs line if it can, never throws.
  void closeAfterFailure(const std::string& line) noexcept;
  /// Where the last checkpoint of this session was written ("" before the first).
  const std::string& lastCheckpoint() const { return lastCheckpoint_; }

  void onSettled(const protocol::SettleResult& r, const State& s) override;
  void onTiltStart(double tiltDeg, const State& s, const observe::SurfaceSets& sets) override;
  void onDisplacements(double tiltDeg, double t, const std::string& tag, const std::vector<std::size_t>& grains,
                       const std::vector<double>& s) override;
  void onRoughness(double tiltDeg, double t, double w, double top) override;
  void onTrajectory(double tiltDeg, double t, const std::vector<std::size_t>& grains,
                    const std::vector<double>& values) override;
  void onEnergy(double tiltDeg, double t, double kinetic, double potential, double z) override;
  void onOnset(double tiltDeg, const State& s) override;
  void onTiltEnd(const protocol::TiltResult& r, const State& s) override;
  void onProgress(double tiltDeg, double t, double duration) override;
  /// A library message (ARKODE warning): into log.txt, never the terminal.
  void onMessage(const std::string& line) override;
  /// Flushes and fsyncs the tables, then writes checkpoint.bin (keeping the previous one).
  void onCheckpoint(const protocol::ProtocolState& ps, CheckpointReason reason) override;
  bool stopRequested() override;

 private:
  void open(OutputFile& f, const std::string& name, const std::string& header);
  void writeSnapshot(const std::string& name, const State& s, double tiltDeg);

  std::filesystem::path dir_;
  const RunConfig& config_;
  const model::System& system_;
  bool progress_;
  bool append_;
  CheckpointContext checkpoint_;
  std::string lastCheckpoint_;
  OutputFile displacements_, displacementEvents_, dsd_, roughness_, energies_, tilts_, trajectory_, log_;
  std::chrono::steady_clock::time_point started_, lastProgress_{};
  double simulated_ = 0, tiltWallStart_ = -1, tiltTStart_ = 0, lastT_ = 0;
};

}  // namespace grainpile::app
