// `grainpile run`: configuration -> validated parameters -> tilt protocol -> output files.
#include "run_command.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <csignal>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "config.hpp"
#include "exit_code.hpp"
#include "grainpile/analysis/histogram.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/model/pile.hpp"
#include "grainpile/protocol/checkpoint.hpp"
#include "grainpile/protocol/tilt_protocol.hpp"
#include "grainpile/version.hpp"
#include "state_io.hpp"

namespace fs = std::filesystem;

namespace grainpile::app {

namespace {

constexpr const char* kMarker = ".grainpile-run";
constexpr const char* kCheckpoint = "checkpoint.bin";
constexpr const char* kPreviousCheckpoint = "checkpoint.prev.bin";
/// The tables a checkpoint records the size of, and that a resumed run appends to.
const std::vector<std::string> kTables = {"displacements.csv", "displacement_events.csv", "dsd.csv",
                                          "roughness.csv", "energies.csv", "tilts.csv"};

std::string versionString() { return std::string(kVersion) + " (" + kGitRevision + ")"; }

/// Where a protocol state stands, in words.
std::string describePosition(const protocol::ProtocolState& ps, const protocol::ProtocolParams& p) {
  std::ostringstream out;
  out << std::setprecision(10);
  switch (ps.stage) {
    case protocol::Stage::Settle: out << "settling, t = " << ps.state.time << " s"; break;
    case protocol::Stage::BetweenTilts:
      if (ps.completedTilts == 0) out << "after settling";
      else out << "after the tilt to " << p.tiltStartDeg + double(ps.completedTilts) * p.tiltStepDeg << " deg";
      break;
    case protocol::Stage::InTilt:
      out << "tilt " << p.tiltStartDeg + double(ps.completedTilts + 1) * p.tiltStepDeg << " deg, t = " << ps.state.time
          << " s";
      break;
    case protocol::Stage::Finished: out << "the end of the run"; break;
  }
  return out.str();
}

/// What the sink needs to write checkpoints.
struct CheckpointContext {
  std::string config;       ///< resolved configuration, JSON text
  std::uint64_t pileHash = 0;
  const volatile std::sig_atomic_t* stopSignal = nullptr;
};

std::string tiltTag(double tiltDeg) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << std::setw(6) << std::setfill('0') << tiltDeg;
  return out.str();
}

/// Writes the protocol's measurements as CSV tables, snapshots and a log.
class OutputSink final : public protocol::ProtocolSink {
 public:
  /// @param append continue the tables of a resumed run (already cut to the checkpoint)
  OutputSink(const fs::path& dir, const RunConfig& config, const model::System& system,
             bool progress, bool append, CheckpointContext checkpoint)
      : dir_(dir), config_(config), system_(system), progress_(progress), append_(append),
        checkpoint_(std::move(checkpoint)) {
    open(displacements_, "displacements.csv", "tilt_deg,time_s,grain,s_m");
    open(displacementEvents_, "displacement_events.csv", "tilt_deg,time_s,tag,grain,s_m");
    open(dsd_, "dsd.csv", "tilt_deg,time_s,tag,bin_lo_m,bin_hi_m,count");
    open(roughness_, "roughness.csv", "tilt_deg,time_s,W_m,top_width_m");
    open(energies_, "energies.csv", "tilt_deg,time_s,kinetic_J,potential_J,filtered_roughness_m");
    open(tilts_, "tilts.csv",
         "tilt_deg,duration_s,arrested,onset,t_aval_s,t_W_s,W_min_m,roughness_minima,n_surface,n_top,"
         "surface_rule,steps,rhs_evaluations,rejected_steps,wall_s");
    log_.open(dir_ / "log.txt", append ? std::ios::app : std::ios::trunc);
    if (config.output.snapshots) fs::create_directories(dir_ / "snapshots");
    started_ = std::chrono::steady_clock::now();
  }

  void log(const std::string& line) {
    log_ << line << "\n";
    log_.flush();
  }

  void onSettled(const protocol::SettleResult& r, const State& s) override {
    std::ostringstream out;
    out << "settled: " << r.duration << " s simulated, arrested " << (r.arrested ? "yes" : "no")
        << ", kinetic energy " << r.kineticEnergy << " J, " << r.work.steps << " steps, "
        << r.wallSeconds << " s wall";
    log(out.str());
    writeSnapshot("settled", s, config_.protocol.tiltStartDeg);
  }
  void onTiltStart(double tiltDeg, const State&, const observe::SurfaceSets& sets) override {
    std::ostringstream out;
    out << "tilt " << tiltDeg << " deg: " << sets.surface.size() << " surface grains, "
        << sets.topLayers.size() << " in the top three layers";
    log(out.str());
  }
  void onDisplacements(double tiltDeg, double t, const std::string& tag,
                       const std::vector<std::size_t>& grains, const std::vector<double>& s) override {
    std::ofstream& table = tag == "grid" ? displacements_ : displacementEvents_;
    for (std::size_t k = 0; k < grains.size(); ++k) {
      table << tiltDeg << ',' << t << ',';
      if (tag != "grid") table << tag << ',';
      table << grains[k] << ',' << s[k] << '\n';
    }
    // D(s): counts in bins of the model's width, from 0 to the largest s (one empty bin
    // when there is no surface grain).
    const double w = config_.binWidth;
    if (s.empty()) {
      dsd_ << tiltDeg << ',' << t << ',' << tag << ',' << 0.0 << ',' << w << ",0\n";
      return;
    }
    const analysis::Histogram h = analysis::Histogram::linear(s, w);
    for (std::size_t b = 0; b < h.binCount(); ++b)
      dsd_ << tiltDeg << ',' << t << ',' << tag << ',' << h.edges()[b] << ',' << h.edges()[b + 1]
           << ',' << h.counts()[b] << '\n';
  }
  void onRoughness(double tiltDeg, double t, double w, double top) override {
    roughness_ << tiltDeg << ',' << t << ',' << w << ',' << top << '\n';
  }
  void onEnergy(double tiltDeg, double t, double kinetic, double potential, double z) override {
    energies_ << tiltDeg << ',' << t << ',' << kinetic << ',' << potential << ',' << z << '\n';
  }
  void onOnset(double tiltDeg, const State& s) override {
    std::ostringstream out;
    out << "onset at tilt " << tiltDeg << " deg, t = " << s.time << " s";
    log(out.str());
    writeSnapshot("onset_" + tiltTag(tiltDeg), s, tiltDeg);
  }
  void onTiltEnd(const protocol::TiltResult& r, const State& s) override {
    std::string minima;
    for (double t : r.roughnessMinima) minima += (minima.empty() ? "" : ";") + toString(t);
    tilts_ << r.tiltDeg << ',' << r.duration << ',' << int(r.arrested) << ',' << int(r.onset) << ','
           << (r.onset ? toString(r.onsetTime) : "") << ','
           << (r.hasRoughnessMinimum ? toString(r.roughnessMinimumTime) : "") << ','
           << (r.hasRoughnessMinimum ? toString(r.roughnessMinimumValue) : "") << ',' << minima << ','
           << r.surfaceGrains << ',' << r.topLayerGrains << ','
           << (r.surfaceRule == observe::SurfaceRule::Lattice ? "lattice" : "geometric") << ','
           << r.work.steps << ',' << r.work.rhsEvaluations << ',' << r.work.rejectedSteps << ','
           << r.wallSeconds << '\n';
    flushAll();
    std::ostringstream out;
    out << "tilt " << r.tiltDeg << " deg done: " << r.duration << " s, arrested "
        << (r.arrested ? "yes" : "no") << ", onset " << (r.onset ? "yes" : "no") << ", "
        << r.work.steps << " steps, " << r.wallSeconds << " s wall";
    log(out.str());
    writeSnapshot("tilt_" + tiltTag(r.tiltDeg), s, r.tiltDeg);
    writeStateCsv(dir_ / ("state_tilt_" + tiltTag(r.tiltDeg) + ".csv"), s, system_);
    if (progress_) std::cerr << "\r\033[K";
  }
  void onProgress(double tiltDeg, double t, double duration) override {
    if (!progress_) return;
    const auto now = std::chrono::steady_clock::now();
    if (now - lastProgress_ < std::chrono::milliseconds(500)) return;
    lastProgress_ = now;
    const double wall = std::chrono::duration<double>(now - started_).count();
    simulated_ = t;
    std::ostringstream line;
    line << "\r\033[Ktilt " << std::fixed << std::setprecision(2) << tiltDeg << " deg  t "
         << std::setprecision(4) << t << " / " << duration << " s  wall " << std::setprecision(0)
         << wall << " s";
    if (tiltWallStart_ < 0 || t < lastT_) tiltWallStart_ = wall, tiltTStart_ = t;
    lastT_ = t;
    const double rate = (t - tiltTStart_) / std::max(1e-9, wall - tiltWallStart_);
    if (rate > 0)
      line << "  rate " << std::setprecision(3) << rate << " sim-s/s  tilt ETA " << std::setprecision(0)
           << (duration - t) / rate << " s";
    std::cerr << line.str() << std::flush;
  }
  void flushAll() {
    for (std::ofstream* f : {&displacements_, &displacementEvents_, &dsd_, &roughness_, &energies_, &tilts_})
      f->flush();
  }
  void onCheckpoint(const protocol::ProtocolState& ps, CheckpointReason reason) override {
    flushAll();
    protocol::Checkpoint c;
    c.version = versionString();
    c.config = checkpoint_.config;
    c.configHash = protocol::fnv1a64(c.config.data(), c.config.size());
    c.pileHash = checkpoint_.pileHash;
    for (const std::string& name : kTables) {
      const fs::path path = dir_ / name;
      // The rows before the checkpoint reach the disk before the checkpoint names them.
      const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
      if (fd < 0 || ::fsync(fd) != 0) {
        if (fd >= 0) ::close(fd);
        throw Error("cannot fsync " + path.string());
      }
      ::close(fd);
      c.outputs.push_back({name, std::uint64_t(fs::file_size(path))});
    }
    c.protocol = ps;
    protocol::writeCheckpointFile(dir_ / kCheckpoint, c, dir_ / kPreviousCheckpoint);
    lastCheckpoint_ = describePosition(ps, config_.protocol);
    if (reason != CheckpointReason::Interval) log("checkpoint: " + lastCheckpoint_);
  }
  bool stopRequested() override { return checkpoint_.stopSignal != nullptr && *checkpoint_.stopSignal != 0; }
  /// Where the last checkpoint of this session was written ("" before the first).
  const std::string& lastCheckpoint() const { return lastCheckpoint_; }

 private:
  static std::string toString(double v) {
    std::ostringstream out;
    out << std::setprecision(10) << v;
    return out.str();
  }
  void open(std::ofstream& f, const std::string& name, const std::string& header) {
    f.open(dir_ / name, append_ ? std::ios::app : std::ios::trunc);
    if (!f) throw Error("cannot write " + (dir_ / name).string());
    f << std::setprecision(12);
    if (!append_)
      f << "# grainpile " << kVersion << " (" << kGitRevision << "), seed " << config_.seed << ", preset "
        << config_.preset << "; configuration in summary.json\n"
        << header << '\n';
  }
  void writeSnapshot(const std::string& name, const State& s, double tiltDeg) {
    if (!config_.output.snapshots) return;
    writeExtendedXyz(dir_ / "snapshots" / (name + ".xyz"), s, system_, tiltDeg);
  }

  fs::path dir_;
  const RunConfig& config_;
  const model::System& system_;
  bool progress_;
  bool append_;
  CheckpointContext checkpoint_;
  std::string lastCheckpoint_;
  std::ofstream displacements_, displacementEvents_, dsd_, roughness_, energies_, tilts_, log_;
  std::chrono::steady_clock::time_point started_, lastProgress_{};
  double simulated_ = 0, tiltWallStart_ = -1, tiltTStart_ = 0, lastT_ = 0;
};

nlohmann::json statsJson(const integrate::IntegratorStats& s) {
  return {{"steps", s.steps}, {"rhs_evaluations", s.rhsEvaluations}, {"rejected_steps", s.rejectedSteps}};
}

void writeJsonAtomically(const fs::path& path, const nlohmann::json& j) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << std::setw(2) << j << '\n';
    if (!out) throw Error("cannot write " + tmp.string());
  }
  fs::rename(tmp, path);
}

void prepareOutputDirectory(const fs::path& dir, bool force) {
  if (fs::exists(dir)) {
    if (!fs::is_directory(dir)) throw ConfigError("--out " + dir.string() + " exists and is not a directory");
    const bool empty = fs::is_empty(dir);
    if (!empty && !force && !fs::exists(dir / kMarker))
      throw ConfigError("--out " + dir.string() +
                        " exists, is not empty and is not a grainpile run directory (use --force to overwrite)");
    if (!empty) {
      for (const auto& entry : fs::directory_iterator(dir)) fs::remove_all(entry.path());
    }
  }
  fs::create_directories(dir);
  std::ofstream(dir / kMarker) << "grainpile run directory\n";
}

struct RunOptions {
  std::optional<std::string> configFile;
  std::string preset = "quick";
  std::vector<std::string> sets;
  std::string out = "grainpile-out";
  std::optional<std::string> resume;
  bool quiet = false;
  bool force = false;
  CLI::Option* presetOption = nullptr;
  CLI::Option* outOption = nullptr;
};

model::Pile buildRunPile(const RunConfig& config, const std::optional<fs::path>& initialStateOverride = {}) {
  if (config.initialState.empty()) return model::buildPile(config.pile, config.model.grain);
  return readStateCsv(initialStateOverride ? *initialStateOverride : fs::path(config.initialState), config.model.grain,
                      config.pile.maxInitialOverlap);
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
  summary["surface_rule"] = protocol.surfaceRule() == observe::SurfaceRule::Lattice ? "lattice" : "geometric";
  summary["onset_criterion"] = "quantile " + std::to_string(config.observe.onsetQuantile) +
                               " of the surface grains' downslope displacement exceeds " +
                               std::to_string(config.observe.onsetDistance) + " sigma";
  if (config.model.type == ModelType::B) {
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
                            {"restart_rule", "a new integrator at the end of settling, at every tilt's start and every "
                                             "checkpoint.interval inside a stage"}};
  summary["status"] = "running";
  return summary;
}

/// The results so far (all of them once the run has completed).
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
                        {"final_kinetic_energy_J", t.finalKineticEnergy},
                        {"work", statsJson(t.work)},
                        {"wall_s", t.wallSeconds}};
    j["t_aval_s"] = t.onset ? nlohmann::json(t.onsetTime) : nlohmann::json(nullptr);
    j["t_W_s"] = t.hasRoughnessMinimum ? nlohmann::json(t.roughnessMinimumTime) : nlohmann::json(nullptr);
    tilts.push_back(j);
  }
  summary["settle"] = {{"duration_s", result.settle.duration},
                       {"arrested", result.settle.arrested},
                       {"kinetic_energy_J", result.settle.kineticEnergy},
                       {"work", statsJson(result.settle.work)},
                       {"wall_s", result.settle.wallSeconds}};
  summary["tilts"] = tilts;
  summary["avalanche"] = result.avalanche;
  summary["theta_aval_deg"] = result.avalanche ? nlohmann::json(result.avalancheTiltDeg) : nlohmann::json(nullptr);
  summary["t_aval_s"] = result.avalanche ? nlohmann::json(result.avalancheTime) : nlohmann::json(nullptr);
  const auto& last = result.tilts.empty() ? protocol::TiltResult{} : result.tilts.back();
  summary["t_W_at_aval_s"] = result.avalanche && last.hasRoughnessMinimum
                                 ? nlohmann::json(last.roughnessMinimumTime) : nlohmann::json(nullptr);
  summary["work"] = statsJson(result.work);
  summary["wall_s"] = result.wallSeconds;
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
      writeJsonAtomically(dir / "summary.json", summary);
      out << "interrupted by " << signalName(sig) << "; checkpoint written (" << sink.lastCheckpoint()
          << "); resume with: grainpile run --resume " << dir.string();
      sink.log(out.str());
      if (progress) std::cerr << "\r\033[K";
      throw RunInterrupted(out.str(), sig);
    }
    summary["status"] = "completed";
    summary.erase("last_checkpoint");
    sink.flushAll();
    writeJsonAtomically(dir / "summary.json", summary);
    if (result.avalanche)
      out << "avalanche at " << result.avalancheTiltDeg << " deg, t_aval = " << result.avalancheTime << " s";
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
  } catch (const Error& e) {
    sink.flushAll();
    summary["status"] = "failed";
    summary["error"] = e.what();
    summary["last_checkpoint"] = lastCheckpoint();
    summary["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    writeJsonAtomically(dir / "summary.json", summary);
    sink.log(std::string("failed: ") + e.what() +
             (fs::exists(dir / kCheckpoint) ? "; the last checkpoint is kept in " + (dir / kCheckpoint).string() : ""));
    if (progress) std::cerr << "\r\033[K";
    throw;
  }
}

}  // namespace

nlohmann::json runToDirectory(const RunConfig& config, const fs::path& dir, const RunDirectoryOptions& opt) {
  // Everything that can be wrong with the input is found before the directory is touched.
  const model::Pile pile = buildRunPile(config);
  protocol::TiltProtocol protocol(config.model, pile, config.protocol, config.observe, config.integrator);

  prepareOutputDirectory(dir, opt.force);
  OutputSink sink(dir, config, protocol.system(), opt.progress, false,
                  {config.resolved.dump(), protocol::pileHash(pile), opt.stopSignal});
  writeStateCsv(dir / "state_initial.csv", pile.initial, protocol.system());
  nlohmann::json summary = headerSummary(config, pile, protocol);
  writeJsonAtomically(dir / "summary.json", summary);
  return driveRun(config, dir, opt, protocol, sink, std::move(summary), nullptr);
}

nlohmann::json resumeDirectory(const fs::path& dir, const RunDirectoryOptions& opt) {
  const std::string where = "--resume " + dir.string();
  if (!fs::is_directory(dir)) throw ConfigError(where + ": no such directory");
  if (!fs::exists(dir / kMarker) || !fs::exists(dir / "summary.json"))
    throw ConfigError(where + ": not a grainpile run directory (no " + kMarker + " or summary.json)");
  nlohmann::json summary;
  try {
    std::ifstream in(dir / "summary.json");
    summary = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw ConfigError(where + ": summary.json cannot be read (" + e.what() + ")");
  }
  if (!summary.is_object() || !summary.contains("config"))
    throw ConfigError(where + ": summary.json has no configuration");
  if (summary.value("status", "") == "completed") {
    summary["result_line"] = "nothing to resume: the run in " + dir.string() + " has completed";
    return summary;
  }
  const fs::path checkpointPath = dir / kCheckpoint;
  if (!fs::exists(checkpointPath)) {
    const RunConfig config = configFromResolved(summary["config"]);
    std::cerr << "grainpile: " << dir.string() << " has no checkpoint yet: starting the run over" << std::endl;
    RunDirectoryOptions fresh = opt;
    fresh.force = false;
    return runToDirectory(config, dir, fresh);
  }
  protocol::Checkpoint checkpoint;
  try {
    checkpoint = protocol::readCheckpointFile(checkpointPath, versionString());
  } catch (const ConfigError& e) {
    std::string hint;
    if (fs::exists(dir / kPreviousCheckpoint)) {
      try {
        const auto previous = protocol::readCheckpointFile(dir / kPreviousCheckpoint, versionString());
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
                      " belongs to another configuration than " + (dir / "summary.json").string() +
                      " (the directory was reused or edited): refusing to resume");
  const RunConfig config = configFromResolved(saved);
  // A pile from a state file is rebuilt from the copy the run wrote into its directory.
  const model::Pile pile = buildRunPile(config, dir / "state_initial.csv");
  if (protocol::pileHash(pile) != checkpoint.pileHash)
    throw ConfigError("checkpoint " + checkpointPath.string() +
                      ": the pile rebuilt from the configuration differs from the one the run started with");
  protocol::TiltProtocol protocol(config.model, pile, config.protocol, config.observe, config.integrator);
  for (const std::string& name : kTables) {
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
  for (const auto& f : checkpoint.outputs) fs::resize_file(dir / f.name, f.bytes);

  OutputSink sink(dir, config, protocol.system(), opt.progress, true,
                  {checkpoint.config, checkpoint.pileHash, opt.stopSignal});
  const std::string position = describePosition(checkpoint.protocol, config.protocol);
  sink.log("resumed from the checkpoint at " + position);
  std::cerr << "grainpile: resuming " << dir.string() << " from its checkpoint (" << position << ")" << std::endl;
  nlohmann::json header = headerSummary(config, pile, protocol);
  header["status"] = "running";
  writeJsonAtomically(dir / "summary.json", header);
  return driveRun(config, dir, opt, protocol, sink, std::move(header), &checkpoint.protocol);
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
  if (opt.resume) {
    if (!opt.sets.empty())
      throw ConfigError("--set cannot be combined with --resume: a resumed run keeps the configuration of its checkpoint");
    if (opt.configFile)
      throw ConfigError("a configuration file cannot be combined with --resume: a resumed run keeps the configuration of its checkpoint");
    if (opt.presetOption != nullptr && opt.presetOption->count() > 0)
      throw ConfigError("--preset cannot be combined with --resume: a resumed run keeps the configuration of its checkpoint");
    if (opt.outOption != nullptr && opt.outOption->count() > 0 && fs::path(opt.out) != fs::path(*opt.resume))
      throw ConfigError("--out cannot differ from --resume: a run continues in its own directory");
    if (opt.force) throw ConfigError("--force cannot be combined with --resume");
  }
  // Bad input is refused before the signal handlers go in.
  std::optional<RunConfig> config;
  if (!opt.resume) config = loadConfig(opt.preset, opt.configFile, opt.sets);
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
  opt->presetOption = run->add_option("--preset", opt->preset, "built-in preset: paper-A, paper-A-eta0.5, paper-B, quick")
      ->capture_default_str();
  run->add_option("--set", opt->sets, "override one key: --set model.eta=0.5 (repeatable)");
  opt->outOption = run->add_option("--out", opt->out, "output directory")->capture_default_str();
  run->add_option("--resume", opt->resume,
                  "continue the stopped run in this directory from its last checkpoint (configuration from the checkpoint)");
  run->add_flag("--quiet", opt->quiet, "no progress line");
  run->add_flag("--force", opt->force, "overwrite a non-empty directory that is not a grainpile run");
  run->callback([opt]() { setExitCode(runCommand(*opt)); });

}

}  // namespace grainpile::app
