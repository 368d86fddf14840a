#include "run_output_sink.hpp"

#include <iomanip>
#include <iostream>
#include <sstream>

#include "grainpile/analysis/histogram.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/protocol/checkpoint.hpp"
#include "grainpile/version.hpp"
#include "run_directory.hpp"
#include "state_io.hpp"

namespace fs = std::filesystem;

namespace grainpile::app {

namespace {

std::string tiltTag(double tiltDeg) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(2) << std::setw(6) << std::setfill('0') << tiltDeg;
  return out.str();
}


std::string toString(double v) {
  std::ostringstream out;
  out << std::setprecision(10) << v;
  return out.str();
}

/// The time, prominence and breathing columns of a prominent minimum; empty when none.
std::string minimumColumns(const analysis::ProminentMinimum& m) {
  if (!m.found) return ",,";
  return toString(m.time) + ',' + toString(m.prominence) + ',' + toString(m.breathing);
}

}  // namespace

std::string runVersionString() { return std::string(kVersion) + " (" + kGitRevision + ")"; }

std::string describePosition(const protocol::ProtocolState& ps, const protocol::ProtocolParams& p) {
  std::ostringstream out;
  out << std::setprecision(10);
  switch (ps.stage) {
    case protocol::Stage::Settle: out << "settling, t = " << ps.state.time << " s"; break;
    case protocol::Stage::BetweenTilts:
      if (ps.completedTilts == 0) out << "after settling";
      else out << "after the tilt to " << p.tiltStartDeg + double(ps.completedTilts) * p.tiltStepDeg << " deg";
      break;
    case protocol::Stage::Quench:
      out << "quench after the tilt to " << p.tiltStartDeg + double(ps.completedTilts) * p.tiltStepDeg
          << " deg, t = " << ps.state.time << " s";
      break;
    case protocol::Stage::InTilt:
      out << "tilt " << p.tiltStartDeg + double(ps.completedTilts + 1) * p.tiltStepDeg << " deg, t = " << ps.state.time
          << " s";
      break;
    case protocol::Stage::Finished: out << "the end of the run"; break;
  }
  return out.str();
}

OutputSink::OutputSink(const fs::path& dir, const RunConfig& config, const model::System& system, bool progress,
                       bool append, CheckpointContext checkpoint)
    : dir_(dir), config_(config), system_(system), progress_(progress), append_(append),
      checkpoint_(std::move(checkpoint)) {
  open(displacements_, run_files::kDisplacements, "tilt_deg,time_s,grain,s_m");
  open(displacementEvents_, run_files::kDisplacementEvents, "tilt_deg,time_s,tag,grain,s_m");
  open(dsd_, run_files::kDsd, "tilt_deg,time_s,tag,bin_lo_m,bin_hi_m,count");
  open(roughness_, run_files::kRoughness, "tilt_deg,time_s,W_m,top_width_m");
  open(energies_, run_files::kEnergies, "tilt_deg,time_s,kinetic_J,potential_J,filtered_roughness_m");
  open(tilts_, run_files::kTilts,
       "tilt_deg,duration_s,arrested,onset,t_aval_s,t_detect_s,t_W_s,t_W_prominence_m,t_W_breathing_m,t_W_surface_s,"
       "t_W_surface_prominence_m,t_W_surface_breathing_m,t_W_filtered_s,W_min_m,roughness_minima,n_surface,n_top,"
       "surface_rule,steps,rhs_evaluations,rejected_steps,wall_s");
  open(trajectory_, run_files::kTrajectory, "tilt_deg,time_s,grain,x_m,y_m,vx_m_s,vy_m_s");
  log_.open(dir_ / run_files::kLog, append);
  if (config.output.snapshots) fs::create_directories(dir_ / "snapshots");
  started_ = std::chrono::steady_clock::now();
}

void OutputSink::log(const std::string& line) {
  log_ << line << "\n";
  log_.flush();
}

void OutputSink::onMessage(const std::string& line) { log(line); }

void OutputSink::onSettled(const protocol::SettleResult& r, const State& s) {
  std::ostringstream out;
  out << "settled: " << r.duration << " s simulated, arrested " << (r.arrested ? "yes" : "no")
      << ", kinetic energy " << r.kineticEnergy << " J, " << r.work.steps << " steps, "
      << r.wallSeconds << " s wall; " << r.pile.grains << " grains in a box of " << r.pile.boxWidthSigma
      << " sigma, " << r.pile.layers << " layers, top layer " << r.pile.topLayerGrains << " grains ("
      << 100.0 * r.pile.topLayerOccupancy << " % of a row), packing fraction " << r.pile.packingFraction;
  log(out.str());
  writeSnapshot("settled", s, config_.protocol.tiltStartDeg);
}

void OutputSink::onTiltStart(double tiltDeg, const State& start, const observe::SurfaceSets& sets) {
  if (!config_.observe.trajectoryGrains.empty()) {  // the trajectory's row at t = 0
    std::vector<double> values;
    for (std::size_t i : config_.observe.trajectoryGrains)
      for (double v : {start.posX()[long(i)], start.posY()[long(i)], start.velX()[long(i)], start.velY()[long(i)]})
        values.push_back(v);
    onTrajectory(tiltDeg, 0.0, config_.observe.trajectoryGrains, values);
  }
  std::ostringstream out;
  out << "tilt " << tiltDeg << " deg: " << sets.surface.size() << " surface grains, "
      << sets.topLayers.size() << " in the top three layers";
  log(out.str());
}

void OutputSink::onDisplacements(double tiltDeg, double t, const std::string& tag,
                                 const std::vector<std::size_t>& grains, const std::vector<double>& s) {
  OutputFile& table = tag == "grid" ? displacements_ : displacementEvents_;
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

void OutputSink::onRoughness(double tiltDeg, double t, double w, double top) {
  roughness_ << tiltDeg << ',' << t << ',' << w << ',' << top << '\n';
}

void OutputSink::onTrajectory(double tiltDeg, double t, const std::vector<std::size_t>& grains,
                              const std::vector<double>& values) {
  for (std::size_t k = 0; k < grains.size(); ++k)
    trajectory_ << tiltDeg << ',' << t << ',' << grains[k] << ',' << values[4 * k] << ',' << values[4 * k + 1] << ','
                << values[4 * k + 2] << ',' << values[4 * k + 3] << '\n';
}

void OutputSink::onEnergy(double tiltDeg, double t, double kinetic, double potential, double z) {
  energies_ << tiltDeg << ',' << t << ',' << kinetic << ',' << potential << ',' << z << '\n';
}

void OutputSink::onOnset(double tiltDeg, const State& s) {
  std::ostringstream out;
  out << "onset detected at tilt " << tiltDeg << " deg, t = " << s.time << " s";
  log(out.str());
  writeSnapshot("onset_" + tiltTag(tiltDeg), s, tiltDeg);
}

void OutputSink::onTiltEnd(const protocol::TiltResult& r, const State& s) {
  std::string minima;
  for (double t : r.roughnessMinima) {
    if (!minima.empty()) minima += ';';
    minima += toString(t);
  }
  tilts_ << r.tiltDeg << ',' << r.duration << ',' << int(r.arrested) << ',' << int(r.onset) << ','
         << (r.onset ? toString(r.commencementTime) : "") << ','
         << (r.onset ? toString(r.onsetTime) : "") << ','
         << minimumColumns(r.minimumW) << ',' << minimumColumns(r.minimumSurface) << ','
         << (r.hasRoughnessMinimum ? toString(r.roughnessMinimumTime) : "") << ','
         << (r.hasRoughnessMinimum ? toString(r.roughnessMinimumValue) : "") << ',' << minima << ','
         << r.surfaceGrains << ',' << r.topLayerGrains << ','
         << (r.surfaceRule == observe::SurfaceRule::Lattice ? "lattice" : "geometric") << ','
         << r.work.steps << ',' << r.work.rhsEvaluations << ',' << r.work.rejectedSteps << ','
         << r.wallSeconds << '\n';
  flushAll();
  std::ostringstream out;
  out << "tilt " << r.tiltDeg << " deg done: " << r.duration << " s, arrested "
      << (r.arrested ? "yes" : "no") << ", onset " << (r.onset ? "yes" : "no") << ", started from rest "
      << (r.startedFromRest ? "yes" : "no") << " (kinetic energy " << r.startKineticEnergy << " J";
  if (r.quenchBefore > 0) out << ", after a quench of " << r.quenchBefore << " s";
  out << "), " << r.work.steps << " steps, " << r.wallSeconds << " s wall";
  log(out.str());
  writeSnapshot("tilt_" + tiltTag(r.tiltDeg), s, r.tiltDeg);
  writeStateCsv(dir_ / ("state_tilt_" + tiltTag(r.tiltDeg) + ".csv"), s, system_);
  if (progress_) std::cerr << "\r\033[K";
}

void OutputSink::onProgress(double tiltDeg, double t, double duration) {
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

void OutputSink::flushAll() {
  for (OutputFile* f : {&displacements_, &displacementEvents_, &dsd_, &roughness_, &energies_, &tilts_, &trajectory_})
    f->flush();
}

void OutputSink::closeAfterFailure(const std::string& line) noexcept {
  for (OutputFile* f : {&displacements_, &displacementEvents_, &dsd_, &roughness_, &energies_, &tilts_, &trajectory_}) {
    try {
      f->flush();
    } catch (...) {
      f->abandon();
    }
  }
  try {
    log(line);
  } catch (...) {
    log_.abandon();
  }
}

void OutputSink::onCheckpoint(const protocol::ProtocolState& ps, CheckpointReason reason) {
  protocol::Checkpoint c;
  c.version = runVersionString();
  c.config = checkpoint_.config;
  c.configHash = protocol::fnv1a64(c.config.data(), c.config.size());
  c.pileHash = checkpoint_.pileHash;
  // The rows before the checkpoint reach the disk before the checkpoint names them.
  for (OutputFile* f : {&displacements_, &displacementEvents_, &dsd_, &roughness_, &energies_, &tilts_, &trajectory_}) f->sync();
  for (const std::string& name : run_files::checkpointedTables())
    c.outputs.push_back({name, std::uint64_t(fs::file_size(dir_ / name))});
  // The log as it will be once this checkpoint's own line is written: a run resumed from here
  // writes again every progress line after it (trimLogForResume).
  const std::string position = describePosition(ps, config_.protocol);
  const std::string line = reason != CheckpointReason::Interval ? "checkpoint: " + position : "";
  c.outputs.push_back({run_files::kLog, std::uint64_t(fs::file_size(dir_ / run_files::kLog)) + (line.empty() ? 0 : line.size() + 1)});
  c.protocol = ps;
  protocol::writeCheckpointFile(dir_ / run_files::kCheckpoint, c, dir_ / run_files::kPreviousCheckpoint);
  lastCheckpoint_ = position;
  if (!line.empty()) log(line);
}

bool OutputSink::stopRequested() { return checkpoint_.stopSignal != nullptr && *checkpoint_.stopSignal != 0; }

void OutputSink::open(OutputFile& f, const std::string& name, const std::string& header) {
  f.open(dir_ / name, append_);
  f << std::setprecision(12);
  if (!append_)
    f << "# grainpile " << kVersion << " (" << kGitRevision << "), seed " << config_.seed << ", preset "
      << config_.preset << "; configuration in summary.json\n"
      << header << '\n';
}

void OutputSink::writeSnapshot(const std::string& name, const State& s, double tiltDeg) {
  if (!config_.output.snapshots) return;
  writeExtendedXyz(dir_ / "snapshots" / (name + ".xyz"), s, system_, tiltDeg);
}

}  // namespace grainpile::app
