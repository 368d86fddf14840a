#pragma once
/**
 * A run directory as `grainpile run` writes it, read back: the names of its files,
 * summary.json (the resolved configuration under "config", the status, the results), the
 * displacement tables, and the D(s) bin width the run used. `fit`, `ensemble` and
 * `run --resume` read runs through this; the run writes its summary.json through it, and
 * its tables (OutputSink) under the names given here.
 *
 * Files: a marker (.grainpile-run), summary.json, the tables (displacements.csv
 * tilt_deg,time_s,grain,s_m; displacement_events.csv tilt_deg,time_s,tag,grain,s_m; dsd.csv;
 * roughness.csv; energies.csv; tilts.csv; trajectory.csv tilt_deg,time_s,grain,x_m,y_m,vx_m_s,vy_m_s),
 * state_initial.csv, checkpoint.bin and
 * checkpoint.prev.bin; run.lock while (and after) a process writes the directory (RunLock).
 */
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "csv_table.hpp"

namespace grainpile::app {

namespace run_files {
inline constexpr const char* kMarker = ".grainpile-run";
inline constexpr const char* kSummary = "summary.json";
inline constexpr const char* kCheckpoint = "checkpoint.bin";
inline constexpr const char* kPreviousCheckpoint = "checkpoint.prev.bin";
inline constexpr const char* kInitialState = "state_initial.csv";
inline constexpr const char* kDisplacements = "displacements.csv";
inline constexpr const char* kDisplacementEvents = "displacement_events.csv";
inline constexpr const char* kDsd = "dsd.csv";
inline constexpr const char* kRoughness = "roughness.csv";
inline constexpr const char* kEnergies = "energies.csv";
inline constexpr const char* kTilts = "tilts.csv";
inline constexpr const char* kTrajectory = "trajectory.csv";
/// The run's log. A checkpoint records its size too (after the checkpoint's own line), so
/// that a resumed run can drop the lines it writes again (trimLogForResume).
inline constexpr const char* kLog = "log.txt";
/// The advisory lock of the writer (RunLock); not an output.
inline constexpr const char* kLock = "run.lock";
/// The tables a checkpoint records the size of, and that a resumed run appends to.
const std::vector<std::string>& checkpointedTables();
}  // namespace run_files

/// Rows of displacements.csv (tag empty) or displacement_events.csv, one entry per row.
struct DisplacementRows {
  std::vector<double> tiltDeg;  ///< [deg]
  std::vector<double> time;     ///< [s]
  std::vector<std::string> tag; ///< event tag ("end", ...); empty strings for the grid table
  std::vector<double> s;        ///< [m]
};

/// The D(s) bin width of a run and, in words, where it came from.
struct RunBinWidth {
  double width = 0.0;  ///< [m]
  std::string source;
};

class RunDirectory {
 public:
  explicit RunDirectory(std::filesystem::path dir) : dir_(std::move(dir)) {}

  const std::filesystem::path& path() const { return dir_; }
  std::filesystem::path file(std::string_view name) const { return dir_ / name; }
  /// Whether the directory carries the marker that `grainpile run` writes first.
  bool hasMarker() const;
  bool hasSummary() const;

  /// summary.json, parsed.
  /// @throws ConfigError "cannot open '<path>'" or "<path>: not valid JSON (<reason>)"
  nlohmann::json readSummary() const;
  /// Writes summary.json as a checkpoint is written (writeFileAtomically: a temporary file,
  /// fsync, rename, fsync of the directory): a failure leaves the previous summary.json intact.
  /// @throws Error naming the file and the error when it cannot be written
  void writeSummary(const nlohmann::json& summary) const;
  /// The "status" of summary.json ("running", "completed", "failed", "interrupted"); "" when
  /// there is no readable summary.json.
  std::string status() const;

  /// A table of the run. @throws ConfigError as CsvTable::read
  CsvTable readTable(std::string_view name) const;
  /// displacements.csv. @throws ConfigError for a missing column or a malformed row
  DisplacementRows readDisplacements() const;
  /// displacement_events.csv. @throws ConfigError as readDisplacements
  DisplacementRows readDisplacementEvents() const;

 private:
  DisplacementRows readDisplacementTable(std::string_view name, bool tagged) const;

  std::filesystem::path dir_;
};

/**
 * The advisory lock of a run directory: an exclusive flock on DIR/run.lock, which records the
 * holder's PID. Held by `grainpile run`, `run --resume` and an ensemble member for the whole
 * run; released when the object goes (or the process dies). The file stays behind.
 */
class RunLock {
 public:
  /// Takes the lock of the existing directory dir.
  /// @throws ConfigError "DIR is in use by grainpile process PID (run.lock)" when another
  ///         process holds it; Error when run.lock cannot be created
  explicit RunLock(const std::filesystem::path& dir);
  /// The PID (as written in run.lock) of the process that holds the lock of dir, or "?" when
  /// it has not written it yet; nullopt when nobody holds it. Creates nothing.
  static std::optional<std::string> holder(const std::filesystem::path& dir);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

 private:
  int fd_ = -1;
};

/**
 * The D(s) bin width recorded in a run's summary: config.observe.bin_width when present;
 * else 1.6 r for model A and 2 r for model B (kBinWidthRadiiModelA/B), with config.model.type
 * (default "A") and config.grain.radius r (default 1e-3 m).
 * @param name the summary's file name, for messages
 * @throws ConfigError for a model type other than "A" or "B", or a radius or bin width <= 0
 */
RunBinWidth binWidthFromSummary(const nlohmann::json& summary, const std::string& name);

/// The bin width when a run has no summary.json: 1.6 r (model A) with r = 1e-3 m.
RunBinWidth defaultBinWidth();

}  // namespace grainpile::app
