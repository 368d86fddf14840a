#include "grainpile/protocol/tilt_protocol.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <sstream>

#include "grainpile/core/error.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "grainpile/observe/composite_observer.hpp"
#include "grainpile/observe/displacement_observer.hpp"
#include "grainpile/observe/observer.hpp"
#include "grainpile/observe/roughness_observer.hpp"
#include "grainpile/protocol/events.hpp"

namespace grainpile::protocol {

namespace {

constexpr double kDeg = M_PI / 180.0;

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

void addWork(integrate::IntegratorStats& total, const integrate::IntegratorStats& part) {
  total.steps += part.steps;
  total.rhsEvaluations += part.rhsEvaluations;
  total.rejectedSteps += part.rejectedSteps;
}

/// A copy of the mechanical state (and the model's components, mech.auxCount of them) with
/// room for the filtered roughness z after them.
State withAux(const State& mech, double z) {
  State s(mech.grainCount, mech.auxCount + 1);
  std::copy(mech.values.begin(), mech.values.end(), s.values.begin());
  s.time = 0.0;
  s.aux()[mech.auxCount] = z;
  return s;
}

/// The state without z (the last component).
State withoutAux(const State& full) {
  State s(full.grainCount, full.auxCount - 1);
  std::copy(full.values.begin(), full.values.end() - 1, s.values.begin());
  s.time = full.time;
  return s;
}

}  // namespace

TiltProtocol::TiltProtocol(const ModelParams& model, const model::Pile& pile, ProtocolParams protocol,
                           ObserveParams observe, IntegratorParams integrator)
    : modelParams_(model),
      pile_(pile),
      protocol_(protocol),
      observe_(observe),
      integratorParams_(integrator) {
  protocol_.validate();
  observe_.validate();
  system_ = std::make_unique<model::System>(modelParams_, pile_);
  engine_ = std::make_unique<engine::ForceEngine>(*system_);
  if (system_->frictional() && integratorParams_.kind == IntegratorKind::Verlet && integratorParams_.verlet.threads != 1)
    throw ConfigError("integrator.threads = " + std::to_string(integratorParams_.verlet.threads) +
                      " with model.type = \"C\": model C evaluates its forces on one thread (allowed: 1)");
  if (protocol_.quenchTime > 0 && !(modelParams_.settlingDragRate > 0))
    throw ConfigError("protocol.quench_time > 0 needs model.settling_drag_rate > 0 (the quench is the settling drag "
                      "at the tilt that ended moving; without it nothing arrests the motion)");
  if (integratorParams_.kind == IntegratorKind::Arkode && protocol_.checkpointInterval > 0) {
    const double ratio = protocol_.checkpointInterval / integratorParams_.restartInterval;
    const double whole = std::round(ratio);
    if (!(integratorParams_.restartInterval > 0 && whole >= 1 && whole < 1e15 && std::abs(ratio - whole) <= 1e-9 * whole)) {
      std::ostringstream out;
      out.precision(10);
      out << "checkpoint.interval = " << protocol_.checkpointInterval << " s with integrator.method = \"arkode\" must be a whole "
          << "multiple of integrator.restart_interval = " << integratorParams_.restartInterval
          << " s (> 0): ARKODE cannot save its step state, so a resumed run restarts it at the checkpoint, and an "
             "uninterrupted run must restart there too";
      throw ConfigError(out.str());
    }
  }
  observe::TrajectoryObserver(observe_.trajectoryGrains, observe_.trajectoryInterval, protocol_.tiltDuration,
                              system_->grainCount());  // refuses a grain not in the pile
  integrator_ = makeIntegrator(integratorParams_);
  rule_ = observe_.surface.value_or(pile_.perfectLattice ? observe::SurfaceRule::Lattice
                                                         : observe::SurfaceRule::Geometric);
  if (rule_ == observe::SurfaceRule::Lattice &&
      std::any_of(pile_.layer.begin(), pile_.layer.end(), [](int l) { return l < 0; }))
    throw ConfigError("observe.surface = \"lattice\" needs a pile built as a lattice (an initial-state file has no layers); use \"geometric\"");
}

TiltProtocol::~TiltProtocol() = default;

void ProtocolSink::onMessage(const std::string& line) { std::cerr << line << '\n'; }

void TiltProtocol::restartIntegrator() {
  integrator_ = makeIntegrator(integratorParams_);
  integrator_->setMessageSink([this](const std::string& line) {
    if (sink_ != nullptr) sink_->onMessage(line);
  });
}

bool TiltProtocol::checkpointInStage(ProtocolState& ps, ProtocolSink& sink, bool stop) {
  ps.result.wallSeconds = wallBase_ + seconds(sessionStart_);
  ps.integrator = integrator_->save(ps.state);
  sink.onCheckpoint(ps, stop ? ProtocolSink::CheckpointReason::Interrupt
                             : ProtocolSink::CheckpointReason::Interval);
  ps.integrator = {};
  return !stop;
}

namespace {
/// The k-th time of a cadence [s], +infinity for an interval of 0.
double cadence(double interval, std::uint64_t k) {
  return interval > 0 ? double(k) * interval : std::numeric_limits<double>::infinity();
}
}  // namespace

double TiltProtocol::nextMark(const ProtocolState& ps, double stageEnd) const {
  const double restart = integratorParams_.kind == IntegratorKind::Arkode ? integratorParams_.restartInterval : 0.0;
  return std::min({stageEnd, cadence(protocol_.checkInterval, ps.chunks + 1),
                   cadence(protocol_.arrestInterval, ps.arrestChecks + 1),
                   cadence(protocol_.checkpointInterval, ps.checkpoints + 1), cadence(restart, ps.restarts + 1)});
}

TiltProtocol::Marks TiltProtocol::passMarks(ProtocolState& ps, double stageEnd) const {
  const double t = ps.state.time;
  const double restart = integratorParams_.kind == IntegratorKind::Arkode ? integratorParams_.restartInterval : 0.0;
  const auto pass = [t](double interval, std::uint64_t& count) {
    if (!(t >= cadence(interval, count + 1))) return false;
    ++count;
    return true;
  };
  Marks m;
  m.end = t >= stageEnd;
  m.check = pass(protocol_.checkInterval, ps.chunks) || m.end;
  m.arrest = pass(protocol_.arrestInterval, ps.arrestChecks) || m.end;
  m.checkpoint = pass(protocol_.checkpointInterval, ps.checkpoints) && !m.end;
  m.restart = pass(restart, ps.restarts) && !m.end;
  return m;
}

void TiltProtocol::resetStageCounters(ProtocolState& ps) {
  ps.chunks = ps.arrestChecks = ps.checkpoints = ps.restarts = 0;
  ps.integrator = {};
}

void TiltProtocol::restartIfDue(const Marks& marks, double stageEnd) {
  if (!marks.restart) return;
  restartIntegrator();
  integrator_->landAt(stageEnd);
}

std::uint64_t TiltProtocol::tiltCount() const {
  return std::uint64_t(std::floor((protocol_.tiltMaxDeg - protocol_.tiltStartDeg) / protocol_.tiltStepDeg + 1e-9));
}

void TiltProtocol::checkEnergy(double t, const double* y, double budget) const {
  try {
    system_->checkKineticEnergy(t, y, kEnergyBudgetFactor * budget);
  } catch (const NumericalError& e) {
    throw NumericalError(e.cause(), e.time(), e.grain(),
                         integratorParams_.kind == IntegratorKind::Verlet
                             ? integrate::VerletIntegrator::kBlowUpHint
                             : integrate::ArkodeIntegrator::kBlowUpHint);
  }
}

namespace {

/// E_b = K + U - U_min at the stage's start, at least N m g sigma (never 0).
double energyBudget(engine::ForceEngine& engine, const double* y, double sigma) {
  const model::System& system = engine.system();
  double floor = 0.0;
  for (double m : system.mass()) floor += m * system.params().gravity * sigma;
  const double budget = system.kineticEnergy(y) + engine.potentialEnergy(y) - system.lowestPotentialEnergy();
  return std::max(budget, floor);
}

/// Kinetic energy below which motion counts as arrested: (1/2) sum m v^2 at the arrest speed.
double arrestEnergy(const model::System& system, double arrestSpeed) {
  double e = 0.0;
  for (double m : system.mass()) e += 0.5 * m * arrestSpeed * arrestSpeed;
  return e;
}

}  // namespace

ProtocolState TiltProtocol::initialState() const {
  ProtocolState ps;
  ps.stage = Stage::Settle;
  ps.state = pile_.initial;
  ps.state.time = 0.0;
  ps.state = system_->withModelComponents(ps.state);  // model C: no spin, no contact recorded yet
  return ps;
}

TiltProtocol::DragEnd TiltProtocol::dragStage(ProtocolState& ps, ProtocolSink& sink, double tiltDeg,
                                              double stageEnd, integrate::IntegratorStats& work,
                                              const std::function<void()>& beforeCheckpoint) {
  system_->setTilt(tiltDeg * kDeg);
  system_->setDragRate(modelParams_.settlingDragRate);
  integrate::SystemDynamics dynamics(*engine_);
  restartIntegrator();
  const bool resumed = ps.chunks + ps.arrestChecks + ps.checkpoints + ps.restarts > 0;
  if (resumed) integrator_->restore(ps.integrator, ps.state);
  ps.integrator = {};
  integrator_->landAt(stageEnd);
  if (!resumed) ps.energyBudget = energyBudget(*engine_, ps.state.data(), grainDiameter());
  const double arrestKinetic = arrestEnergy(*system_, protocol_.arrestSpeed);
  State& state = ps.state;
  DragEnd end = DragEnd::TimeUp;
  while (state.time < stageEnd) {
    const double tNext = nextMark(ps, stageEnd);
    const auto r = integrator_->advance(dynamics, state, tNext, nullptr, nullptr);
    addWork(work, r.work);
    const Marks marks = passMarks(ps, stageEnd);
    bool stop = false;
    if (marks.check) {
      checkEnergy(state.time, state.data(), ps.energyBudget);
      sink.onProgress(tiltDeg, state.time, stageEnd);
      stop = sink.stopRequested();
    }
    if (marks.arrest && state.time >= 2 * protocol_.arrestInterval &&
        system_->kineticEnergy(state.data()) < arrestKinetic) {
      end = DragEnd::Arrested;
      break;
    }
    if (stop || marks.checkpoint) {
      if (beforeCheckpoint) beforeCheckpoint();
      if (!checkpointInStage(ps, sink, stop)) return DragEnd::Stopped;
    }
    restartIfDue(marks, stageEnd);
  }
  system_->setDragRate(0.0);
  return end;
}

bool TiltProtocol::settle(ProtocolState& ps, ProtocolSink& sink) {
  SettleResult& result = ps.result.settle;
  const auto start = std::chrono::steady_clock::now();
  const double wallBase = result.wallSeconds;
  const DragEnd end = dragStage(ps, sink, protocol_.tiltStartDeg, protocol_.settleTime, result.work,
                                [&] { result.wallSeconds = wallBase + seconds(start); });
  if (end == DragEnd::Stopped) return false;
  result.arrested = end == DragEnd::Arrested || protocol_.settleTime == 0;
  State& state = ps.state;
  result.duration = state.time;
  result.kineticEnergy = system_->kineticEnergy(state.data());
  result.pile = observe::describePile(state, system_->radius(), system_->boxWidth(), grainDiameter());
  result.wallSeconds = wallBase + seconds(start);
  sink.onSettled(result, state);
  addWork(ps.result.work, result.work);
  ps.stage = tiltCount() == 0 ? Stage::Finished : Stage::BetweenTilts;
  resetStageCounters(ps);
  ps.result.wallSeconds = wallBase_ + seconds(sessionStart_);
  sink.onCheckpoint(ps, ProtocolSink::CheckpointReason::StageEnd);
  return !sink.stopRequested();
}

bool TiltProtocol::quench(ProtocolState& ps, ProtocolSink& sink) {
  const DragEnd end = dragStage(ps, sink, tiltAngleDeg(ps.completedTilts), protocol_.quenchTime, ps.result.work, {});
  if (end == DragEnd::Stopped) return false;
  ps.pendingQuench = ps.state.time;
  ps.state.time = 0.0;
  ps.stage = Stage::BetweenTilts;
  resetStageCounters(ps);
  ps.result.wallSeconds = wallBase_ + seconds(sessionStart_);
  sink.onCheckpoint(ps, ProtocolSink::CheckpointReason::StageEnd);
  return !sink.stopRequested();
}

/// The machinery of the tilt in progress, built from its TiltProgress (sets, start state):
/// the filtered roughness and its ODE, the two events, the observers, and what of their rows
/// the sink has received.
struct TiltProtocol::TiltRun {
  TiltRun(const TiltProtocol& protocol, const TiltProgress& tp, double tiltAngle,
          std::chrono::steady_clock::time_point started);
  TiltRun(const TiltRun&) = delete;
  TiltRun& operator=(const TiltRun&) = delete;

  double tiltDeg;
  std::chrono::steady_clock::time_point start;  ///< of this session's part of the tilt
  double wallBase;                              ///< wall time of the tilt's earlier sessions [s]
  FilteredRoughness filtered;
  integrate::SystemDynamics dynamics;  ///< the System plus dz/dt of the filtered roughness
  OnsetCriterion onset;
  CommencementCriterion commencement;
  integrate::EventDetector events;
  EventRoutes routes;
  observe::DisplacementObserver displacement;
  observe::RoughnessObserver roughness;
  observe::TrajectoryObserver trajectory;
  observe::CompositeObserver observers;
  double arrestKinetic;  ///< kinetic energy of arrest [J]
  std::size_t deliveredDisplacements = 0, deliveredRoughness = 0;
};

namespace {

observe::DisplacementSettings displacementSettings(const ObserveParams& observe, double lastTime) {
  observe::DisplacementSettings settings;
  settings.interval = observe.sampleInterval;
  settings.lastTime = lastTime;
  settings.mode = observe.displacement;
  settings.pathResolution = observe.pathResolution;
  return settings;
}

observe::RoughnessSettings roughnessSettings(const ObserveParams& observe, double lastTime) {
  observe::RoughnessSettings settings;
  settings.snapshotCount = std::size_t(observe.roughnessSnapshots);
  settings.window = observe.roughnessWindow;
  settings.lastTime = lastTime;
  return settings;
}

}  // namespace

TiltProtocol::TiltRun::TiltRun(const TiltProtocol& protocol, const TiltProgress& tp, double tiltAngle,
                               std::chrono::steady_clock::time_point started)
    : tiltDeg(tiltAngle),
      start(started),
      wallBase(tp.result.wallSeconds),
      filtered(tp.sets, protocol.system_->grainCount(), protocol.observe_.roughnessSignal,
               protocol.observe_.filterTime, protocol.system_->modelAuxCount()),
      dynamics(*protocol.engine_, 1, [this](double, const double* y, double* zDot) { zDot[0] = filtered.rate(y); }),
      onset(tp.sets.surface, tp.start, protocol.observe_.onsetDistance * protocol.grainDiameter(),
            protocol.observe_.onsetQuantile),
      commencement(tp.sets.surface, protocol.system_->grainCount(), protocol.observe_.commencementSpeed,
                   protocol.observe_.onsetQuantile),
      events(tiltEvents(onset, filtered, commencement)),
      routes(events),
      displacement(tp.sets.surface, tp.start, displacementSettings(protocol.observe_, protocol.protocol_.tiltDuration)),
      roughness(tp.sets, tp.start, roughnessSettings(protocol.observe_, protocol.protocol_.tiltDuration)),
      trajectory(protocol.observe_.trajectoryGrains, protocol.observe_.trajectoryInterval,
                 protocol.protocol_.tiltDuration, protocol.system_->grainCount()),
      observers({&displacement, &roughness, &trajectory}),
      arrestKinetic(arrestEnergy(*protocol.system_, protocol.protocol_.arrestSpeed)) {}

bool TiltProtocol::runTilt(ProtocolState& ps, ProtocolSink& sink) {
  const auto start = std::chrono::steady_clock::now();
  const bool fresh = ps.stage == Stage::BetweenTilts;
  beginTilt(ps, sink, fresh);
  TiltRun run(*this, ps.tilt, tiltAngleDeg(ps.completedTilts + 1), start);
  if (fresh) {
    setTiltReferences(run, ps);
  } else {
    run.displacement.restore(ps.tilt.displacement);
    run.roughness.restore(ps.tilt.roughness);
    run.deliveredRoughness = run.roughness.samples().size();  // delivered before the checkpoint
    integrator_->restore(ps.integrator, ps.state);
    run.trajectory.skipThrough(ps.state.time);  // its rows up to the checkpoint were delivered
  }
  ps.integrator = {};
  integrator_->landAt(ps.tilt.tEnd);
  while (ps.state.time < ps.tilt.tEnd) {
    const integrate::AdvanceResult r = advanceChunk(run, ps);
    handleEvents(run, ps, sink, r.events);
    if (r.reason == integrate::StopReason::Event) continue;  // on to the same time
    const Marks marks = passMarks(ps, ps.tilt.tEnd);
    if (marks.check) {
      const double kinetic = reportChunk(run, ps, sink);
      if (marks.arrest && tiltArrested(run, ps, kinetic)) {
        ps.tilt.result.arrested = true;
        break;
      }
    } else if (marks.arrest && tiltArrested(run, ps, system_->kineticEnergy(ps.state.data()))) {
      ps.tilt.result.arrested = true;
      break;
    }
    if (!checkpointIfDue(run, ps, sink, marks)) return false;
    restartIfDue(marks, ps.tilt.tEnd);
  }
  return finishTilt(run, ps, sink);
}

double TiltProtocol::tiltAngleDeg(std::uint64_t number) const {
  return protocol_.tiltStartDeg + double(number) * protocol_.tiltStepDeg;
}

void TiltProtocol::beginTilt(ProtocolState& ps, ProtocolSink& sink, bool fresh) {
  const double tiltDeg = tiltAngleDeg(ps.completedTilts + 1);
  system_->setTilt(tiltDeg * kDeg);
  system_->setDragRate(0.0);
  restartIntegrator();
  if (!fresh) return;
  TiltProgress& tp = ps.tilt;
  tp = TiltProgress{};
  tp.start = ps.state;
  tp.start.time = 0.0;
  tp.sets = observe::selectSurface(tp.start, pile_.layer, grainDiameter(), rule_);
  tp.tEnd = protocol_.tiltDuration;
  tp.result.tiltDeg = tiltDeg;
  tp.result.surfaceRule = rule_;
  tp.result.surfaceGrains = tp.sets.surface.size();
  tp.result.topLayerGrains = tp.sets.topLayers.size();
  tp.result.startKineticEnergy = system_->kineticEnergy(tp.start.data());
  tp.result.startedFromRest = tp.result.startKineticEnergy < arrestEnergy(*system_, protocol_.arrestSpeed);
  tp.result.quenchBefore = ps.pendingQuench;
  ps.pendingQuench = 0.0;
  ps.stage = Stage::InTilt;
  resetStageCounters(ps);
  sink.onTiltStart(tiltDeg, tp.start, tp.sets);
}

void TiltProtocol::setTiltReferences(const TiltRun& run, ProtocolState& ps) const {
  ps.state = withAux(ps.tilt.start, run.filtered.signal(ps.tilt.start.data()));
  ps.energyBudget = energyBudget(*engine_, ps.state.data(), grainDiameter());
}

integrate::AdvanceResult TiltProtocol::advanceChunk(TiltRun& run, ProtocolState& ps) {
  const double tNext = nextMark(ps, ps.tilt.tEnd);
  integrate::AdvanceResult r = integrator_->advance(run.dynamics, ps.state, tNext, &run.events, &run.observers);
  addWork(ps.tilt.result.work, r.work);
  return r;
}

void TiltProtocol::handleEvents(TiltRun& run, ProtocolState& ps, ProtocolSink& sink,
                                const std::vector<integrate::Event>& events) {
  TiltResult& result = ps.tilt.result;
  for (const integrate::Event& e : events) {
    switch (run.routes(e)) {
      case TiltEvent::RoughnessMinimum: {
        // Stopping events leave the state at the crossing: z there is the minimum's value.
        result.roughnessMinima.push_back(e.time);
        const double z = ps.state.aux()[system_->modelAuxCount()];
        if (!result.hasRoughnessMinimum || z < result.roughnessMinimumValue) {
          result.hasRoughnessMinimum = true;
          result.roughnessMinimumTime = e.time;
          result.roughnessMinimumValue = z;
        }
        break;
      }
      case TiltEvent::Commencement:
        // The last upward crossing before the detection is t_aval; later ones do not count.
        if (result.onset) break;
        result.commencementTime = e.time;
        result.commencementCrossed = true;
        break;
      case TiltEvent::Onset:
        if (result.onset) break;  // the first onset counts
        result.onset = true;
        result.onsetTime = e.time;
        if (!result.commencementCrossed) result.commencementTime = 0.0;  // moving since the tilt began
        ps.tilt.tEnd = std::min(protocol_.tiltDuration, e.time + protocol_.postOnsetTime);
        integrator_->landAt(ps.tilt.tEnd);
        sink.onDisplacements(run.tiltDeg, e.time, "onset", ps.tilt.sets.surface, run.displacement.current(ps.state));
        sink.onOnset(run.tiltDeg, ps.state);
        break;
    }
  }
}

void TiltProtocol::deliverRows(TiltRun& run, ProtocolSink& sink) const {
  const auto& samples = run.displacement.samples();
  for (; run.deliveredDisplacements < samples.size(); ++run.deliveredDisplacements) {
    const observe::DisplacementSample& row = samples[run.deliveredDisplacements];
    sink.onDisplacements(run.tiltDeg, row.time, "grid", run.displacement.tracked(), row.s);
  }
  const auto& rows = run.roughness.samples();
  for (; run.deliveredRoughness < rows.size(); ++run.deliveredRoughness) {
    const observe::RoughnessSample& row = rows[run.deliveredRoughness];
    sink.onRoughness(run.tiltDeg, row.time, row.roughness, row.surfaceWidth);
  }
  for (const observe::TrajectorySample& row : run.trajectory.samples())
    sink.onTrajectory(run.tiltDeg, row.time, run.trajectory.grains(), row.values);
  run.trajectory.clearSamples();  // delivered: a long tilt holds one chunk's rows at most
}

double TiltProtocol::reportChunk(TiltRun& run, const ProtocolState& ps, ProtocolSink& sink) const {
  const State& state = ps.state;
  deliverRows(run, sink);
  checkEnergy(state.time, state.data(), ps.energyBudget);
  const double kinetic = system_->kineticEnergy(state.data());
  sink.onEnergy(run.tiltDeg, state.time, kinetic, engine_->potentialEnergy(state.data()), state.aux()[system_->modelAuxCount()]);
  sink.onProgress(run.tiltDeg, state.time, ps.tilt.tEnd);
  return kinetic;
}

bool TiltProtocol::tiltArrested(const TiltRun& run, const ProtocolState& ps, double kinetic) const {
  return !ps.tilt.result.onset && ps.state.time >= protocol_.minTiltDuration && kinetic < run.arrestKinetic;
}

bool TiltProtocol::checkpointIfDue(TiltRun& run, ProtocolState& ps, ProtocolSink& sink, const Marks& marks) {
  const bool stop = marks.check && sink.stopRequested();
  if (!stop && !marks.checkpoint) return true;
  ps.tilt.displacement = run.displacement.progress();
  ps.tilt.roughness = run.roughness.progress();
  ps.tilt.result.wallSeconds = run.wallBase + seconds(run.start);
  return checkpointInStage(ps, sink, stop);
}

bool TiltProtocol::finishTilt(TiltRun& run, ProtocolState& ps, ProtocolSink& sink) {
  TiltResult& result = ps.tilt.result;
  deliverRows(run, sink);
  result.duration = ps.state.time;
  const auto& rows = run.roughness.samples();
  std::vector<double> times(rows.size()), eq67(rows.size()), width(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    times[k] = rows[k].time;
    eq67[k] = rows[k].roughness;
    width[k] = rows[k].surfaceWidth;
  }
  result.minimumW = analysis::prominentMinimum(times, eq67, observe_.minimumRule);
  result.minimumSurface = analysis::prominentMinimum(times, width, observe_.minimumRule);
  sink.onDisplacements(run.tiltDeg, ps.state.time, "end", ps.tilt.sets.surface, run.displacement.current(ps.state));
  result.finalKineticEnergy = system_->kineticEnergy(ps.state.data());
  ps.state = withoutAux(ps.state);
  result.wallSeconds = run.wallBase + seconds(run.start);
  sink.onTiltEnd(result, ps.state);

  const std::uint64_t number = ps.completedTilts + 1;
  ps.result.tilts.push_back(result);
  addWork(ps.result.work, result.work);
  ps.completedTilts = number;
  if (result.onset) {
    ps.result.avalanche = true;
    ps.result.avalancheTiltDeg = run.tiltDeg;
    ps.result.avalancheTime = result.commencementTime;
  }
  ps.stage = result.onset || number >= tiltCount() ? Stage::Finished
             : protocol_.quenchTime > 0 && !result.arrested ? Stage::Quench
                                                             : Stage::BetweenTilts;
  resetStageCounters(ps);
  if (ps.stage == Stage::Quench) ps.state.time = 0.0;  // the quench's own clock
  ps.tilt = TiltProgress{};
  ps.result.wallSeconds = wallBase_ + seconds(sessionStart_);
  sink.onCheckpoint(ps, ProtocolSink::CheckpointReason::StageEnd);
  return !sink.stopRequested();
}

RunResult TiltProtocol::execute(ProtocolState& ps, ProtocolSink& sink) {
  sessionStart_ = std::chrono::steady_clock::now();
  sink_ = &sink;
  struct Forget {
    ProtocolSink*& sink;
    ~Forget() { sink = nullptr; }
  } forget{sink_};
  wallBase_ = ps.result.wallSeconds;
  bool going = true;
  if (ps.stage == Stage::Settle) going = settle(ps, sink);
  while (going && ps.stage != Stage::Finished) going = ps.stage == Stage::Quench ? quench(ps, sink) : runTilt(ps, sink);
  ps.result.wallSeconds = wallBase_ + seconds(sessionStart_);
  RunResult result = ps.result;
  result.interrupted = !going;
  return result;
}

RunResult TiltProtocol::run(ProtocolSink& sink) {
  ProtocolState ps = initialState();
  return execute(ps, sink);
}

RunResult TiltProtocol::resume(const ProtocolState& from, ProtocolSink& sink) {
  const std::size_t n = system_->grainCount();
  auto refuse = [](const std::string& what) {
    throw ConfigError("the checkpoint does not fit this run: " + what);
  };
  const std::size_t modelAux = system_->modelAuxCount();
  const std::size_t aux = modelAux + (from.stage == Stage::InTilt ? 1 : 0);
  if (from.state.grainCount != n || from.state.auxCount != aux || from.state.size() != 4 * n + aux)
    refuse("its state has " + std::to_string(from.state.grainCount) + " grains and " +
           std::to_string(from.state.auxCount) + " aux components (expected " + std::to_string(n) + " and " +
           std::to_string(aux) + ")");
  if (from.stage > Stage::Quench) refuse("unknown stage");
  if (from.stage == Stage::Quench && (from.completedTilts == 0 || !(protocol_.quenchTime > 0)))
    refuse("it stands in a quench, and this run has " +
           std::string(protocol_.quenchTime > 0 ? "no finished tilt before it" : "protocol.quench_time = 0"));
  if (from.completedTilts > tiltCount() || from.result.tilts.size() != from.completedTilts)
    refuse("it has " + std::to_string(from.completedTilts) + " finished tilts of " + std::to_string(tiltCount()));
  if (from.stage == Stage::InTilt) {
    if (from.completedTilts >= tiltCount()) refuse("its tilt is past protocol.tilt_max");
    if (from.tilt.start.grainCount != n || from.tilt.start.size() != 4 * n + modelAux) refuse("its tilt start state does not match the pile");
    for (const auto* set : {&from.tilt.sets.surface, &from.tilt.sets.topLayers})
      for (std::size_t i : *set)
        if (i >= n) refuse("a surface grain index is out of range");
    if (from.tilt.sets.surface.empty() || from.tilt.sets.topLayers.empty()) refuse("its surface sets are empty");
  }
  ProtocolState ps = from;
  return execute(ps, sink);
}

}  // namespace grainpile::protocol
