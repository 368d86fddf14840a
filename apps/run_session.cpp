// One run of the tilt protocol into a run directory, new or resumed.
#include "run_session.hpp"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>
#include <memory>
#include <sstream>
#include <tuple>

#include "grainpile/core/output_file.hpp"
#include "grainpile/protocol/checkpoint.hpp"
#include "grainpile/protocol/tilt_protocol.hpp"
#include "grainpile/version.hpp"
#include "run_directory.hpp"
#include "run_output_sink.hpp"
#include "state_io.hpp"

namespace fs = std::filesystem;

namespace grainpile::app {

namespace {

using run_files::kCheckpoint;
using run_files::kMarker;
using run_files::kPreviousCheckpoint;

nlohmann::json statsJson(const integrate::IntegratorStats& s) {
  return {{"steps", s.steps}, {"rhs_evaluations", s.rhsEvaluations}, {"rejected_steps", s.rejectedSteps}};
}

/// Whether dir holds anything besides run.lock.
bool holdsFiles(const fs::path& dir) {
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().filename() != run_files::kLock) return true;
  return false;
}

/// Refuses (ConfigError) to replace the existing, non-empty directory dir: it is in use by
/// another process (checkHolder), resumable, a run directory, or something else.
void refuseExisting(const fs::path& dir, bool checkHolder) {
  if (!holdsFiles(dir)) return;
  const std::string out = "--out " + dir.string();
  if (checkHolder) {
    if (const auto pid = RunLock::holder(dir))
      throw ConfigError(dir.string() + " is in use by grainpile process " + *pid + " (" + run_files::kLock + ")");
  }
  if (!fs::exists(dir / kMarker))
    throw ConfigError(out + " exists, is not empty and is not a grainpile run directory (use --force to overwrite)");
  const std::string status = RunDirectory(dir).status();
  if (status != "completed" && fs::exists(dir / kCheckpoint))
    throw ConfigError(out + " holds a run that can be resumed (status \"" + status +
                      "\"): continue it with `grainpile run --resume " + dir.string() +
                      "`, or use --force to replace it");
  throw ConfigError(out + " already holds a grainpile run" +
                    (status.empty() ? std::string() : " (status \"" + status + "\")") +
                    ": use --force to replace it, or another --out");
}

/// Makes dir an empty run directory (its marker only) and locks it. Without force an existing
/// non-empty directory is refused before anything is touched. lockHeld: the caller holds the
/// lock and replaces the run it found (a resume that starts over); returns null then.
std::unique_ptr<RunLock> prepareOutputDirectory(const fs::path& dir, bool force, bool lockHeld) {
  std::unique_ptr<RunLock> lock;
  if (!lockHeld) {
    if (fs::exists(dir)) {
      if (!fs::is_directory(dir)) throw ConfigError("--out " + dir.string() + " exists and is not a directory");
      if (!force) refuseExisting(dir, true);
    }
    fs::create_directories(dir);
    lock = std::make_unique<RunLock>(dir);
    // Another run may have filled the directory between the check and the lock.
    if (!force) refuseExisting(dir, false);
  }
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.path().filename() != run_files::kLock) fs::remove_all(entry.path());
  writeFileAtomically(dir / kMarker, [](std::ostream& out) { out << "grainpile run directory\n"; });
  return lock;
}

nlohmann::json headerSummary(const RunConfig& config, const model::Pile& pile, const protocol::TiltProtocol& protocol) {
  nlohmann::json summary;
  summary["grainpile_version"] = kVersion;
  summary["git_revision"] = kGitRevision;
  summary["seed"] = config.seed;
  summary["preset"] = config.preset;
  summary["config"] = config.resolved;
  summary["grains"] = pile.grainCount();
  summary["box_width_m"] = pile.boxWidth;
  summary["box_width_sigma"] = pile.boxWidth / (2 * config.model.grain.radius);
  // Grains each lattice layer was built with (null for a pile from a state file).
  summary["layer_grains"] = pile.layerGrains.empty() ? nlohmann::json(nullptr) : nlohmann::json(pile.layerGrains);
  summary["surface_rule"] = protocol.surfaceRule() == observe::SurfaceRule::Lattice ? "lattice" : "geometric";
  summary["onset_criterion"] = "quantile " + std::to_string(config.observe.onsetQuantile) +
                               " of the surface grains' downslope displacement exceeds " +
                               std::to_string(config.observe.onsetDistance) + " sigma";
  summary["commencement_rule"] = "t_aval: the last time before the detection that the quantile " +
                                 std::to_string(config.observe.onsetQuantile) +
                                 " of the surface grains' downslope velocity rose through " +
                                 std::to_string(config.observe.commencementSpeed) + " m/s (0 if none: moving since the tilt began)";
  if (hertzian(config.model.type)) {
    summary["model_b"] = {{"damping_rate_per_s", protocol.system().dampingRate()},
                          {"tsuji_coefficient", protocol.system().tsujiCoefficient()}};
  }
  {
    auto integrator = protocol::makeIntegrator(config.integrator);
    summary["integrator"] = integrator->describe();
  }
  summary["checkpoints"] = {{"file", kCheckpoint},
                            {"previous", kPreviousCheckpoint},
                            {"interval_s", config.protocol.checkpointInterval},
                            {"restart_rule", config.integrator.kind == protocol::IntegratorKind::Arkode
                                                 ? "a new integrator at the start of settling and of every tilt, and every "
                                                   "integrator.restart_interval inside a stage; a run resumed from a "
                                                   "checkpoint inside a stage restarts ARKODE there"
                                                 : "a new integrator at the start of settling and of every tilt only; a "
                                                   "checkpoint carries the integrator's step state, so a resumed run "
                                                   "continues bitwise"}};
  summary["status"] = "running";
  return summary;
}

/// Records a failure in summary.json; when summary.json itself cannot be written, says so on
/// stderr (the previous summary.json is kept).
void writeFailedSummary(const fs::path& dir, nlohmann::json& summary, const std::string& error) {
  summary["status"] = "failed";
  summary["error"] = error;
  try {
    RunDirectory(dir).writeSummary(summary);
  } catch (const Error& e) {
    std::cerr << "grainpile: " << e.what() << " (" << (dir / run_files::kSummary).string()
              << " is left as it was)" << std::endl;
  }
}

std::string signalName(int sig) { return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "signal " + std::to_string(sig); }

/// Runs (or continues, from != null) the protocol with the sink and writes summary.json.
nlohmann::json driveRun(const RunConfig& config, const fs::path& dir, const RunDirectoryOptions& opt,
                        protocol::TiltProtocol& protocol, OutputSink& sink, nlohmann::json summary,
                        const protocol::ProtocolState* from) {
  const auto start = std::chrono::steady_clock::now();
  const bool progress = opt.progress;
  auto lastCheckpoint = [&]() -> nlohmann::json {
    if (!fs::exists(dir / kCheckpoint)) return nullptr;
    return {{"file", kCheckpoint}, {"position", sink.lastCheckpoint().empty() ? "before this session" : sink.lastCheckpoint()}};
  };
  try {
    const protocol::RunResult result = from ? protocol.resume(*from, sink) : protocol.run(sink);
    fillResults(summary, result);
    std::ostringstream out;
    if (result.interrupted) {
      const int sig = opt.stopSignal ? int(*opt.stopSignal) : 0;
      summary["status"] = "interrupted";
      summary["interrupted_by"] = signalName(sig);
      summary["last_checkpoint"] = lastCheckpoint();
      summary["resume_with"] = "grainpile run --resume " + dir.string();
      sink.flushAll();
      RunDirectory(dir).writeSummary(summary);
      out << "interrupted by " << signalName(sig) << "; checkpoint written (" << sink.lastCheckpoint()
          << "); resume with: grainpile run --resume " << dir.string();
      sink.log(out.str());
      if (progress) std::cerr << "\r\033[K";
      throw RunInterrupted(out.str(), sig);
    }
    summary["status"] = "completed";
    summary.erase("last_checkpoint");
    sink.flushAll();
    // The tables' sizes as completed: an ensemble takes a member as completed only when its
    // tables still have exactly these (requireCompleteTables).
    nlohmann::json tableBytes = nlohmann::json::object();
    for (const std::string& name : run_files::checkpointedTables()) tableBytes[name] = fs::file_size(dir / name);
    summary["table_bytes"] = tableBytes;
    RunDirectory(dir).writeSummary(summary);
    if (result.avalanche)
      out << "avalanche at " << result.avalancheTiltDeg << " deg, t_aval = " << result.avalancheTime
          << " s (detected at " << result.tilts.back().onsetTime << " s)";
    else
      out << "no avalanche up to " << config.protocol.tiltMaxDeg << " deg";
    out << "; " << result.work.steps << " steps, " << result.wallSeconds << " s wall; outputs in "
        << dir.string();
    sink.log(out.str());
    if (progress) std::cerr << "\r\033[K";
    summary["result_line"] = out.str();
    return summary;
  } catch (const RunInterrupted&) {
    throw;
  } catch (const std::exception& e) {  // an Error, and also std::bad_alloc or any other
    // Nothing here may throw in place of e: a file that cannot be written is reported, not fatal twice.
    sink.closeAfterFailure(std::string("failed: ") + e.what() +
                           (fs::exists(dir / kCheckpoint) ? "; the last checkpoint is kept in " + (dir / kCheckpoint).string() : ""));
    summary["last_checkpoint"] = lastCheckpoint();
    summary["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    writeFailedSummary(dir, summary, e.what());
    if (progress) std::cerr << "\r\033[K";
    throw;
  }
}

/// A checkpoint file of a run directory that reads as valid.
struct CheckpointChoice {
  std::string name;  ///< kCheckpoint, kCheckpoint + ".tmp" or kPreviousCheckpoint
  protocol::Checkpoint checkpoint;
};

/// How far a protocol state is into the run: later tilts, then later stages, then more chunks.
/// With the same tilts finished, the stages follow in the order Settle (before the first
/// tilt only), Quench (after the last finished tilt), BetweenTilts, InTilt, Finished.
std::tuple<std::uint64_t, int, std::uint64_t> progressKey(const protocol::ProtocolState& ps) {
  using protocol::Stage;
  int rank = 0;
  switch (ps.stage) {
    case Stage::Settle: rank = 0; break;
    case Stage::Quench: rank = 1; break;
    case Stage::BetweenTilts: rank = 2; break;
    case Stage::InTilt: rank = 3; break;
    case Stage::Finished: rank = 4; break;
  }
  return {ps.completedTilts, rank, ps.chunks};
}

/**
 * The newest valid checkpoint among checkpoint.bin, checkpoint.bin.tmp and
 * checkpoint.prev.bin (valid: readCheckpointFile accepts it; newest: progressKey, ties going
 * to that order). A crash between writeCheckpointFile's two renames leaves the newest one in
 * checkpoint.bin.tmp and the one before it in checkpoint.prev.bin.
 */
std::optional<CheckpointChoice> newestValidCheckpoint(const fs::path& dir) {
  std::optional<CheckpointChoice> best;
  for (const std::string& name : {std::string(kCheckpoint), std::string(kCheckpoint) + ".tmp", std::string(kPreviousCheckpoint)}) {
    if (!fs::is_regular_file(dir / name)) continue;
    try {
      protocol::Checkpoint c = protocol::readCheckpointFile(dir / name, runVersionString());
      if (!best || progressKey(c.protocol) > progressKey(best->checkpoint.protocol)) best = CheckpointChoice{name, std::move(c)};
    } catch (const Error&) {
      // not valid: not a candidate
    }
  }
  return best;
}

/// Puts the chosen checkpoint in place as checkpoint.bin, as writeCheckpointFile would have.
void restoreCheckpoint(const fs::path& dir, const CheckpointChoice& choice) {
  if (choice.name == kCheckpoint) return;
  const fs::path target = dir / kCheckpoint;
  if (choice.name == kPreviousCheckpoint) {
    // Keep checkpoint.prev.bin; checkpoint.bin gets a copy (the encoding is deterministic).
    protocol::writeCheckpointFile(target, choice.checkpoint);
    return;
  }
  // The interrupted rename sequence, finished: checkpoint.bin (older) -> prev, tmp -> checkpoint.bin.
  if (fs::exists(target)) fs::rename(target, dir / kPreviousCheckpoint);
  fs::rename(dir / choice.name, target);
  fsyncDirectory(dir);
}

/// Whether a line of log.txt is one of a run's progress lines (OutputSink, driveRun), which a
/// run resumed from a checkpoint writes again for everything after the checkpoint.
bool isProgressLine(const std::string& line) {
  for (const char* prefix : {"settled: ", "tilt ", "onset at tilt ", "checkpoint: ", "avalanche at ", "no avalanche up to "})
    if (line.rfind(prefix, 0) == 0) return true;
  return false;
}

/// Cuts log.txt back to its size at the checkpoint (when the checkpoint records it), keeping
/// those lines after it that the resumed run does not write again: an interruption, a
/// failure, an earlier resume. Without this a run killed inside a tilt and resumed from the
/// checkpoint before it said "tilt N deg: ..." twice.
void trimLogForResume(const fs::path& dir, const protocol::Checkpoint& checkpoint) {
  const auto it = std::find_if(checkpoint.outputs.begin(), checkpoint.outputs.end(),
                               [](const protocol::OutputFileSize& f) { return f.name == run_files::kLog; });
  const fs::path path = dir / run_files::kLog;
  if (it == checkpoint.outputs.end() || !fs::is_regular_file(path)) return;
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Unreadable, shorter than recorded, or not cut at a line's end: edited; left as it is.
  if (!in || text.size() != fs::file_size(path) || text.size() < it->bytes || (it->bytes > 0 && text[it->bytes - 1] != '\n')) return;
  std::string kept;
  std::istringstream tail(text.substr(it->bytes));
  for (std::string line; std::getline(tail, line);)
    if (!line.empty() && !isProgressLine(line)) kept += line + "\n";
  if (kept == text.substr(it->bytes)) return;
  const std::string head = text.substr(0, it->bytes);
  writeFileAtomically(path, [&](std::ostream& out) { out << head << kept; });
}

/// prefix_s, prefix_prominence_m, prefix_breathing_m of a prominent minimum (null: none found).
void addMinimum(nlohmann::json& j, const std::string& prefix, const analysis::ProminentMinimum& m) {
  auto value = [&](double v) { return m.found ? nlohmann::json(v) : nlohmann::json(nullptr); };
  j[prefix + "_s"] = value(m.time);
  j[prefix + "_prominence_m"] = value(m.prominence);
  j[prefix + "_breathing_m"] = value(m.breathing);
}

}  // namespace

void fillResults(nlohmann::json& summary, const protocol::RunResult& result) {
  nlohmann::json tilts = nlohmann::json::array();
  for (const auto& t : result.tilts) {
    nlohmann::json j = {{"tilt_deg", t.tiltDeg},
                        {"duration_s", t.duration},
                        {"arrested", t.arrested},
                        {"onset", t.onset},
                        {"surface_grains", t.surfaceGrains},
                        {"top_layer_grains", t.topLayerGrains},
                        {"roughness_minima_s", t.roughnessMinima},
                        {"start_kinetic_energy_J", t.startKineticEnergy},
                        {"started_from_rest", t.startedFromRest},
                        {"quench_before_s", t.quenchBefore},
                        {"final_kinetic_energy_J", t.finalKineticEnergy},
                        {"work", statsJson(t.work)},
                        {"wall_s", t.wallSeconds}};
    j["t_aval_s"] = t.onset ? nlohmann::json(t.commencementTime) : nlohmann::json(nullptr);
    j["t_detect_s"] = t.onset ? nlohmann::json(t.onsetTime) : nlohmann::json(nullptr);
    addMinimum(j, "t_W", t.minimumW);
    addMinimum(j, "t_W_surface", t.minimumSurface);
    j["t_W_filtered_s"] = t.hasRoughnessMinimum ? nlohmann::json(t.roughnessMinimumTime) : nlohmann::json(nullptr);
    j["W_min_m"] = t.hasRoughnessMinimum ? nlohmann::json(t.roughnessMinimumValue) : nlohmann::json(nullptr);
    tilts.push_back(j);
  }
  summary["settle"] = {{"duration_s", result.settle.duration},
                       {"arrested", result.settle.arrested},
                       {"kinetic_energy_J", result.settle.kineticEnergy},
                       {"work", statsJson(result.settle.work)},
                       {"wall_s", result.settle.wallSeconds}};
  // The settled pile (docs/physics.md "The settled pile"); null until settling has ended.
  const observe::PileDescription& p = result.settle.pile;
  summary["settled_pile"] = p.grains == 0 ? nlohmann::json(nullptr)
                                          : nlohmann::json{{"grains", p.grains},
                                                           {"box_width_sigma", p.boxWidthSigma},
                                                           {"layers", p.layers},
                                                           {"top_layer_grains", p.topLayerGrains},
                                                           {"top_layer_occupancy", p.topLayerOccupancy},
                                                           {"packing_fraction", p.packingFraction}};
  summary["tilts"] = tilts;
  summary["avalanche"] = result.avalanche;
  summary["theta_aval_deg"] = result.avalanche ? nlohmann::json(result.avalancheTiltDeg) : nlohmann::json(nullptr);
  summary["t_aval_s"] = result.avalanche ? nlohmann::json(result.avalancheTime) : nlohmann::json(nullptr);
  summary["t_detect_s"] = result.avalanche && !result.tilts.empty() ? nlohmann::json(result.tilts.back().onsetTime)
                                                                    : nlohmann::json(nullptr);
  const auto& last = result.tilts.empty() ? protocol::TiltResult{} : result.tilts.back();
  summary["t_W_at_aval_s"] = result.avalanche && last.minimumW.found ? nlohmann::json(last.minimumW.time)
                                                                    : nlohmann::json(nullptr);
  summary["work"] = statsJson(result.work);
  summary["wall_s"] = result.wallSeconds;
}

model::Pile buildRunPile(const RunConfig& config, const std::optional<fs::path>& initialStateOverride) {
  if (config.initialState.empty()) return model::buildPile(config.pile, config.model.grain);
  return readStateCsv(initialStateOverride ? *initialStateOverride : fs::path(config.initialState), config.model.grain,
                      config.pile.maxInitialOverlap);
}

namespace {

/// A new run into dir; lockHeld as prepareOutputDirectory.
nlohmann::json runNew(const RunConfig& config, const fs::path& dir, const RunDirectoryOptions& opt, bool lockHeld) {
  // Everything that can be wrong with the input is found before the directory is touched.
  const model::Pile pile = buildRunPile(config);
  protocol::TiltProtocol protocol(config.model, pile, config.protocol, config.observe, config.integrator);

  const std::unique_ptr<RunLock> lock = prepareOutputDirectory(dir, opt.force, lockHeld);
  nlohmann::json summary = headerSummary(config, pile, protocol);
  std::optional<OutputSink> sink;
  try {
    sink.emplace(dir, config, protocol.system(), opt.progress, false,
                 CheckpointContext{config.resolved.dump(), protocol::pileHash(pile), opt.stopSignal});
    writeStateCsv(dir / run_files::kInitialState, pile.initial, protocol.system());
    RunDirectory(dir).writeSummary(summary);
  } catch (const Error& e) {
    if (sink) sink->closeAfterFailure(std::string("failed: ") + e.what());
    writeFailedSummary(dir, summary, e.what());
    throw;
  }
  return driveRun(config, dir, opt, protocol, *sink, std::move(summary), nullptr);
}

}  // namespace

nlohmann::json runToDirectory(const RunConfig& config, const fs::path& dir, const RunDirectoryOptions& opt) {
  return runNew(config, dir, opt, false);
}

nlohmann::json resumeDirectory(const fs::path& dir, const RunDirectoryOptions& opt) {
  const std::string where = "--resume " + dir.string();
  if (!fs::is_directory(dir)) throw ConfigError(where + ": no such directory");
  if (!fs::exists(dir / kMarker))
    throw ConfigError(where + ": not a grainpile run directory (no " + kMarker + ")");
  // The marker is written first, summary.json (with the configuration) once the pile is built
  // and the tables are open: a run stopped in between left nothing to continue.
  if (!fs::exists(dir / run_files::kSummary))
    throw ConfigError(where + ": the run was stopped before it wrote summary.json, so its configuration is not "
                      "known and there is nothing to resume; start it again with `grainpile run ... --out " +
                      dir.string() + " --force`");
  // Held until the resumed run ends: a second writer is refused.
  const RunLock lock(dir);
  nlohmann::json summary;
  try {
    summary = RunDirectory(dir).readSummary();
  } catch (const ConfigError& e) {
    throw ConfigError(where + ": summary.json cannot be read (" + e.what() + ")");
  }
  if (!summary.is_object() || !summary.contains("config"))
    throw ConfigError(where + ": summary.json has no configuration");
  if (summary.value("status", "") == "completed") {
    summary["result_line"] = "nothing to resume: the run in " + dir.string() + " has completed";
    return summary;
  }
  const fs::path checkpointPath = dir / kCheckpoint;
  const std::optional<CheckpointChoice> choice =
      fs::exists(checkpointPath) ? std::nullopt : newestValidCheckpoint(dir);
  if (!fs::exists(checkpointPath) && !choice) {
    const RunConfig config = configFromResolved(summary["config"]);
    std::cerr << "grainpile: " << dir.string() << " has no checkpoint yet: starting the run over" << std::endl;
    return runNew(config, dir, opt, true);
  }
  protocol::Checkpoint checkpoint;
  std::string chosenFrom;  // the file the checkpoint came from, when not checkpoint.bin
  if (choice) {
    checkpoint = choice->checkpoint;
    chosenFrom = choice->name;
    restoreCheckpoint(dir, *choice);
  } else try {
    checkpoint = protocol::readCheckpointFile(checkpointPath, runVersionString());
    // A crash after checkpoint.bin.tmp was written but before it was renamed leaves a newer one.
    if (const auto newer = newestValidCheckpoint(dir); newer && newer->name != kCheckpoint) {
      checkpoint = newer->checkpoint;
      chosenFrom = newer->name;
      restoreCheckpoint(dir, *newer);
    }
  } catch (const ConfigError& e) {
    std::string hint;
    if (fs::exists(dir / kPreviousCheckpoint)) {
      try {
        const auto previous = protocol::readCheckpointFile(dir / kPreviousCheckpoint, runVersionString());
        hint = "; the previous checkpoint " + (dir / kPreviousCheckpoint).string() + " (" +
               describePosition(previous.protocol, configFromResolved(nlohmann::json::parse(previous.config)).protocol) +
               ") is intact: move it to " + checkpointPath.string() + " to resume from there";
      } catch (const std::exception&) {
        hint = "; the previous checkpoint " + (dir / kPreviousCheckpoint).string() + " is not usable either";
      }
    }
    throw ConfigError(std::string(e.what()) + hint);
  }
  nlohmann::json saved;
  try {
    saved = nlohmann::json::parse(checkpoint.config);
  } catch (const std::exception& e) {
    throw ConfigError("checkpoint " + checkpointPath.string() + ": its configuration is not JSON (" + e.what() + ")");
  }
  if (saved != summary["config"])
    throw ConfigError("checkpoint " + checkpointPath.string() +
                      " belongs to another configuration than " + (dir / run_files::kSummary).string() +
                      " (the directory was reused or edited): refusing to resume");
  const RunConfig config = configFromResolved(saved);
  // A pile from a state file is rebuilt from the copy the run wrote into its directory.
  const model::Pile pile = buildRunPile(config, dir / run_files::kInitialState);
  if (protocol::pileHash(pile) != checkpoint.pileHash)
    throw ConfigError("checkpoint " + checkpointPath.string() +
                      ": the pile rebuilt from the configuration differs from the one the run started with");
  protocol::TiltProtocol protocol(config.model, pile, config.protocol, config.observe, config.integrator);
  for (const std::string& name : run_files::checkpointedTables()) {
    const auto it = std::find_if(checkpoint.outputs.begin(), checkpoint.outputs.end(),
                                 [&](const protocol::OutputFileSize& f) { return f.name == name; });
    if (it == checkpoint.outputs.end())
      throw ConfigError("checkpoint " + checkpointPath.string() + " does not record the size of " + name);
    const fs::path path = dir / name;
    if (!fs::exists(path) || fs::file_size(path) < it->bytes)
      throw ConfigError(where + ": " + name + " is shorter than when the checkpoint was written (" +
                        std::to_string(it->bytes) + " bytes): cannot continue it");
  }
  // Cut every table back to the checkpoint: rows written after it are written again.
  for (const auto& f : checkpoint.outputs)
    if (f.name != run_files::kLog) fs::resize_file(dir / f.name, f.bytes);
  trimLogForResume(dir, checkpoint);

  OutputSink sink(dir, config, protocol.system(), opt.progress, true,
                  {checkpoint.config, checkpoint.pileHash, opt.stopSignal});
  const std::string position = describePosition(checkpoint.protocol, config.protocol);
  sink.log("resumed from the checkpoint at " + position);
  if (chosenFrom.empty())
    std::cerr << "grainpile: resuming " << dir.string() << " from its checkpoint (" << position << ")" << std::endl;
  else
    std::cerr << "grainpile: resuming " << dir.string() << " from " << chosenFrom << ", the newest valid checkpoint ("
              << position << "), now " << kCheckpoint << std::endl;
  nlohmann::json header = headerSummary(config, pile, protocol);
  header["status"] = "running";
  RunDirectory(dir).writeSummary(header);
  return driveRun(config, dir, opt, protocol, sink, std::move(header), &checkpoint.protocol);
}

}  // namespace grainpile::app
