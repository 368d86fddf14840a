#pragma once
/**
 * The paper's tilt protocol (docs/physics.md "Tilt", "Events"):
 *   1. settle the prepared pile at Theta_0 under gravity (with the optional settling drag)
 *      until motion is arrested or the settling time runs out; the drag is then switched off;
 *   2. raise Theta by one step at once, reset the integrator, and evolve at fixed Theta for
 *      t_max or until motion is arrested (kinetic energy below (1/2) sum m_i v_arrest^2 after
 *      at least the minimum tilt duration), whichever comes first;
 *   3. repeat up to Theta_max; when the layer-sliding onset fires, record Theta_aval and
 *      t_aval, evolve for the post-onset time (or to t_max), and stop.
 *   Optional quench (protocol.quench_time > 0): a tilt that reached t_max still moving is
 *      followed, at the same Theta, by a drag stage (the settling drag) until motion is
 *      arrested or the quench time runs out, so that the next tilt starts from rest as the
 *      paper's "until motion is arrested" assumes. Part of the protocol (it changes the
 *      dynamics, as the settling drag does); off by default.
 * Times within a tilt are measured from the tilt's start (State::time restarts at 0).
 *
 * Observables per tilt: surface grains and top three layers chosen from the state at the
 * tilt's start; s of the surface grains on the sample grid; W(t) (Eq. 6-7) over the top
 * three layers and the surface width (of the surface grains); energies at every check
 * interval.
 * Events, as root functions of the state:
 *   onset:  q-quantile over the surface grains of the downslope displacement x_i - x_i(t0),
 *           minus the onset distance (default: the median passes one diameter, i.e. more
 *           than half of the surface grains have moved more than sigma downslope); upward.
 *   filtered roughness minima: a filtered roughness z carried as an extra ODE component,
 *           dz/dt = (R(y) - z) / tau_f, R the surface width (or the one-snapshot Eq. 6);
 *           its minima are the upward zero crossings of R(y) - z; the lowest is kept as
 *           t_W,filtered.
 * The roughness minimum t_W: at the tilt's end, analysis::prominentMinimum (the fixed
 * prominence rule, ObserveParams::minimumRule) over the tilt's whole record of the
 * RoughnessObserver's rows, once on W of Eq. 6-7 (t_W, the paper's) and once on the surface
 * width w (t_W,surface).
 * The protocol changes the tilt only between calls to Integrator::advance().
 *
 * Times within a stage (the settling stage or one tilt) that the protocol acts at, each a
 * whole multiple of its own interval counted from the stage's start, plus the stage's end:
 *   check_interval        energies, progress, the blow-up check and stop requests;
 *   arrest_interval       the arrest test (a protocol setting: it decides when a tilt ends);
 *   checkpoint.interval   checkpoints inside the stage (0: none);
 *   ARKODE only, integrator.restart_interval: a new integrator (0: none inside a stage).
 * The integrator advances from one such time to the next, continuing its own solution
 * (Integrator::advance): these times, the observers' sample times and the events' stops do
 * not change its steps. The trajectory depends on the model, the initial state, the
 * integrator's settings and the arrest interval (and, for ARKODE, the restart interval),
 * not on check_interval, checkpoint.interval, the sample grids or the filter time.
 * The integrator restarts (a new one, from the state there) only where the model changes:
 * at the start of settling and of every tilt (the tilt, the settling drag), and for ARKODE
 * at the restart positions. A checkpoint at a time inside a stage carries the integrator's
 * memory (Integrator::save: Verlet's step state and cached accelerations), so resume() from
 * it continues bitwise as the run that wrote it. ARKODE exports no memory: a run resumed
 * from a checkpoint inside a stage starts a new ARKODE there; a checkpoint.interval > 0
 * with ARKODE must therefore be a whole multiple of integrator.restart_interval, so that
 * every checkpoint lies where an uninterrupted run restarts too. A stop requested by the
 * sink (ProtocolSink::stopRequested, asked at every check time) ends the run there with a
 * checkpoint; with ARKODE a run resumed from it has one restart more than an uninterrupted
 * run (with Verlet none).
 * Blow-up check at every check time (besides the System's checks on every force
 * evaluation): the kinetic energy may not exceed kEnergyBudgetFactor times the energy budget
 * of the stage, E_b = K_0 + U_0 - U_min: kinetic plus potential energy at the stage's start,
 * above the lowest potential energy any configuration in the box can have (System). Every
 * force of the models is conservative or dissipative, so the exact dynamics keep K <= E_b; a
 * kinetic energy ten times larger is energy the integrator made.
 */
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "grainpile/analysis/roughness_minimum.hpp"
#include "grainpile/core/params.hpp"
#include "grainpile/core/state.hpp"
#include "grainpile/engine/force_engine.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/integrator.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "grainpile/model/pile.hpp"
#include "grainpile/model/system.hpp"
#include "grainpile/observe/displacement_observer.hpp"
#include "grainpile/observe/pile_description.hpp"
#include "grainpile/observe/roughness_observer.hpp"
#include "grainpile/observe/surface.hpp"
#include "grainpile/observe/trajectory_observer.hpp"
#include "grainpile/protocol/events.hpp"

namespace grainpile::protocol {

enum class IntegratorKind { Verlet, Arkode };

struct IntegratorParams {
  IntegratorKind kind = IntegratorKind::Verlet;
  integrate::VerletParams verlet;
  integrate::ArkodeParams arkode;
  /// ARKODE: a new integrator every this much simulated time inside a stage [s]; 0: none.
  double restartInterval = 0.0;
};

/// Builds the integrator the parameters describe.
std::unique_ptr<integrate::Integrator> makeIntegrator(const IntegratorParams& params);

struct ObserveParams {
  double sampleInterval = 0.0125;  ///< D(s) sample grid spacing, tau0 [s]
  observe::DisplacementMode displacement = observe::DisplacementMode::Net;
  double pathResolution = 0.0;     ///< path length resolution [s]; 0: the sample grid
  /// The surface rule; empty ("auto"): Lattice for an undisturbed lattice pile, Geometric
  /// otherwise (TiltProtocol::surfaceRule() is the rule it resolves to).
  std::optional<observe::SurfaceRule> surface;
  double roughnessWindow = 0.0125;  ///< Delta of Eq. 6-7 [s]
  int roughnessSnapshots = 10;      ///< snapshots per window
  RoughnessSignal roughnessSignal = RoughnessSignal::SurfaceWidth;  ///< R(y) for t_W
  double filterTime = 0.005;        ///< tau_f of the filtered roughness [s]
  double onsetDistance = 1.0;       ///< onset displacement, in units of sigma
  double onsetQuantile = 0.5;       ///< fraction of surface grains that must have moved
  /// Grains whose x, y, vx, vy are recorded in every tilt (observe.trajectory), on the grid
  /// k trajectoryInterval [s] (observe.trajectory_interval); empty: none.
  std::vector<std::size_t> trajectoryGrains;
  double trajectoryInterval = 1e-4;
  /// Commencement speed v_c [m/s]: t_aval is the last time before the onset's detection at
  /// which the surface grains' onset_quantile downslope velocity rose through v_c (about
  /// 0.01 sqrt(g sigma) for the paper's grains).
  double commencementSpeed = 1.4e-3;
  /// The rule that finds t_W in a tilt's roughness record (observe.minimum_skip_time,
  /// observe.minimum_breathing_window, observe.minimum_prominence_factor,
  /// observe.minimum_breathing_count).
  analysis::MinimumRule minimumRule;
  void validate() const;
};

struct ProtocolParams {
  double tiltStartDeg = 0.0;   ///< Theta_0 [deg], in [0, 89)
  double tiltStepDeg = 1.0;    ///< [deg], > 0
  double tiltMaxDeg = 40.0;    ///< [deg], in [Theta_0, 89)
  double tiltDuration = 1.0;   ///< t_max per tilt [s], > 0
  double minTiltDuration = 0.05;  ///< no arrest test before this time in a tilt [s]
  double arrestSpeed = 1e-4;   ///< motion is arrested below KE = (1/2) sum m v_arrest^2 [m/s]
  double postOnsetTime = 0.1;  ///< evolve this long after the onset [s]
  double checkInterval = 1e-3; ///< energies, progress, blow-up checks, stop requests [s]
  double arrestInterval = 1e-3;  ///< the arrest test, every this much stage time [s]
  double settleTime = 0.5;     ///< longest settling stage [s], >= 0 (0: no settling)
  /// Longest quench after a tilt that reached t_max still moving [s], >= 0 (0: none): the
  /// settling drag at the same tilt until the arrest energy or this time.
  double quenchTime = 0.0;
  /// Checkpoint positions inside a stage every this much simulated time [s]: 0 (stage
  /// ends only) or a whole multiple of checkInterval.
  double checkpointInterval = 0.0;
  void validate() const;
};

/// One tilt's outcome.
struct TiltResult {
  double tiltDeg = 0.0;
  double duration = 0.0;         ///< simulated time of this tilt [s]
  bool arrested = false;         ///< ended because motion was arrested
  bool onset = false;            ///< the layer-sliding event fired
  double onsetTime = 0.0;        ///< t_detect: when the onset criterion fired [s] (valid when onset)
  /// t_aval, the commencement [s]: the last upward crossing of the commencement speed before
  /// the detection (docs/physics.md "Events"); 0 when there was none (moving since the tilt
  /// began). Before the onset: the last crossing so far.
  double commencementTime = 0.0;
  bool commencementCrossed = false;  ///< an upward crossing located commencementTime
  std::vector<double> roughnessMinima;  ///< times of the filtered roughness minima [s]
  double roughnessMinimumTime = 0.0;    ///< t_W,filtered: time of the lowest of them [s] (if any)
  double roughnessMinimumValue = 0.0;   ///< filtered roughness there [m]
  bool hasRoughnessMinimum = false;
  /// t_W: the minimum rule (ObserveParams::minimumRule) on the tilt's record of W of Eq. 6-7
  /// (the RoughnessObserver's rows, every Delta / K); found == false when it finds none.
  analysis::ProminentMinimum minimumW;
  /// t_W,surface: the same rule on the surface width w of the same rows.
  analysis::ProminentMinimum minimumSurface;
  std::size_t surfaceGrains = 0, topLayerGrains = 0;
  observe::SurfaceRule surfaceRule = observe::SurfaceRule::Lattice;
  double finalKineticEnergy = 0.0;  ///< [J]
  /// Kinetic energy at the tilt step [J], and whether the tilt started from rest: below the
  /// arrest energy (1/2) sum m v_arrest^2 of protocol.arrest_speed, the energy at which a
  /// tilt counts as arrested (a tilt that follows a capped, still moving one did not).
  double startKineticEnergy = 0.0;
  bool startedFromRest = false;
  /// Simulated time of the quench (drag at the previous tilt) just before this tilt's step
  /// [s]; 0: none (quench off, the first tilt, or the previous tilt was arrested).
  double quenchBefore = 0.0;
  integrate::IntegratorStats work;  ///< during this tilt
  double wallSeconds = 0.0;
};

struct SettleResult {
  double duration = 0.0;    ///< [s]
  bool arrested = false;
  double kineticEnergy = 0.0;  ///< at the end [J]
  integrate::IntegratorStats work;
  double wallSeconds = 0.0;
  observe::PileDescription pile;  ///< the pile at the end of settling
};

struct RunResult {
  SettleResult settle;
  std::vector<TiltResult> tilts;
  bool avalanche = false;
  double avalancheTiltDeg = 0.0;  ///< Theta_aval
  double avalancheTime = 0.0;     ///< t_aval [s]
  integrate::IntegratorStats work;
  double wallSeconds = 0.0;     ///< summed over every session of the run
  bool interrupted = false;     ///< stopped on the sink's request (see stopRequested)
};

/// kinetic energy above this many times the stage's energy budget is a blow-up.
inline constexpr double kEnergyBudgetFactor = 10.0;

/// Where the protocol stands. Stage order: Settle, then BetweenTilts / InTilt for each
/// tilt (InTilt followed by Quench when a quench is due), then Finished.
enum class Stage : std::uint8_t { Settle = 0, BetweenTilts = 1, InTilt = 2, Finished = 3, Quench = 4 };

/// What a tilt in progress has accumulated.
struct TiltProgress {
  State start;                   ///< mechanical state at the tilt's start (time 0)
  observe::SurfaceSets sets;     ///< chosen from start
  double tEnd = 0.0;             ///< planned end of the tilt [s] (shortened by the onset)
  observe::DisplacementProgress displacement;
  observe::RoughnessProgress roughness;
  TiltResult result;             ///< events, minima, work so far
};

/**
 * The complete position of a run: enough to continue it (TiltProtocol::resume) as if it
 * had never stopped. Exported at every checkpoint position.
 */
struct ProtocolState {
  Stage stage = Stage::Settle;
  /// Tilts finished (BetweenTilts, Finished) or finished before the current one (InTilt).
  std::uint64_t completedTilts = 0;
  /// Check times passed in the current stage.
  std::uint64_t chunks = 0;
  std::uint64_t arrestChecks = 0;  ///< arrest times passed in the current stage
  std::uint64_t checkpoints = 0;   ///< checkpoint.interval positions passed in the stage
  std::uint64_t restarts = 0;      ///< ARKODE restart positions passed in the stage
  /// What the integrator needs to continue from state bitwise (inside a stage; Verlet).
  integrate::IntegratorMemory integrator;
  /// The state; time within the stage; with the filtered roughness as aux in a tilt.
  State state;
  double energyBudget = 0.0;     ///< E_b of the current stage [J]
  /// Simulated time of the quench that ended, until the next tilt records it
  /// (TiltResult::quenchBefore) [s]; in the Quench stage, ps.state.time is its time so far.
  double pendingQuench = 0.0;
  TiltProgress tilt;             ///< InTilt only
  RunResult result;              ///< settling result (after Settle), finished tilts, totals
};

/// Receives what the protocol measures. Default implementations ignore everything.
class ProtocolSink {
 public:
  virtual ~ProtocolSink() = default;
  virtual void onSettled(const SettleResult&, const State&) {}
  virtual void onTiltStart(double /*tiltDeg*/, const State&, const observe::SurfaceSets&) {}
  /// s of the surface grains (order of SurfaceSets::surface) at tilt time t. `tag` is
  /// "grid" for the sample grid, "onset" at t_aval, "end" at the tilt's end.
  virtual void onDisplacements(double /*tiltDeg*/, double /*t*/, const std::string& /*tag*/,
                               const std::vector<std::size_t>& /*grains*/,
                               const std::vector<double>& /*s*/) {}
  /// W(t) of Eq. 6-7 and the surface width at tilt time t.
  virtual void onRoughness(double /*tiltDeg*/, double /*t*/, double /*w*/, double /*surfaceWidth*/) {}
  /// x, y, vx, vy of ObserveParams::trajectoryGrains at tilt time t (TrajectorySample layout).
  virtual void onTrajectory(double /*tiltDeg*/, double /*t*/, const std::vector<std::size_t>& /*grains*/,
                            const std::vector<double>& /*values*/) {}
  virtual void onEnergy(double /*tiltDeg*/, double /*t*/, double /*kinetic*/, double /*potential*/,
                        double /*filteredRoughness*/) {}
  virtual void onOnset(double /*tiltDeg*/, const State&) {}
  virtual void onTiltEnd(const TiltResult&, const State&) {}
  /// Called every check interval: tilt, time in the tilt, the tilt's planned duration.
  virtual void onProgress(double /*tiltDeg*/, double /*t*/, double /*tiltDuration*/) {}
  /// A message of the integrator's library (ARKODE's warnings), one line; default: stderr.
  virtual void onMessage(const std::string& line);
  enum class CheckpointReason { StageEnd, Interval, Interrupt };
  /// At every checkpoint position (and where a stop was requested), after every row
  /// before it was delivered.
  virtual void onCheckpoint(const ProtocolState&, CheckpointReason) {}
  /// Asked after every chunk: true ends the run there (RunResult::interrupted).
  virtual bool stopRequested() { return false; }
};

class TiltProtocol {
 public:
  /// @throws ConfigError for invalid parameters (before any work)
  TiltProtocol(const ModelParams& model, const model::Pile& pile, ProtocolParams protocol,
               ObserveParams observe, IntegratorParams integrator);
  ~TiltProtocol();

  /// Runs the whole protocol. @throws NumericalError / IntegrationError on failure.
  RunResult run(ProtocolSink& sink);
  /**
   * Continues a run from a ProtocolState it exported (with the same parameters and pile):
   * the sink receives what the run would have delivered after that position.
   * @throws ConfigError if from does not fit this pile and protocol
   */
  RunResult resume(const ProtocolState& from, ProtocolSink& sink);
  /// The position of a run that has not started.
  ProtocolState initialState() const;

  const model::System& system() const { return *system_; }
  /// The surface rule Auto resolves to for this pile.
  observe::SurfaceRule surfaceRule() const { return rule_; }

 private:
  RunResult execute(ProtocolState& ps, ProtocolSink& sink);
  /// Each returns false when the sink asked to stop (after the checkpoint there).
  bool settle(ProtocolState& ps, ProtocolSink& sink);
  /// The quench after tilt ps.completedTilts, from its start or from where ps stands in it.
  bool quench(ProtocolState& ps, ProtocolSink& sink);
  enum class DragEnd { Arrested, TimeUp, Stopped };
  /// The loop of settle() and quench(): ps.state under the drag to stageEnd or to arrest
  /// (tested at the arrest times after the second), checks and checkpoints on the way.
  DragEnd dragStage(ProtocolState& ps, ProtocolSink& sink, double tiltDeg, double stageEnd,
                    integrate::IntegratorStats& work, const std::function<void()>& beforeCheckpoint);
  /// One tilt, from its start or from where ps stands inside it, to its end.
  bool runTilt(ProtocolState& ps, ProtocolSink& sink);

  /// Which of the stage's times (class comment) the state has reached.
  struct Marks {
    bool check = false, arrest = false, checkpoint = false, restart = false, end = false;
  };
  // The steps of runTilt.
  struct TiltRun;  ///< the roughness ODE, events and observers of the tilt in progress
  /// Theta of tilt number (1, 2, ...) [deg].
  double tiltAngleDeg(std::uint64_t number) const;
  /// Sets Theta of the next tilt and a new integrator; when fresh, also the tilt's surface
  /// sets and an empty result (stage InTilt), reported by onTiltStart.
  void beginTilt(ProtocolState& ps, ProtocolSink& sink, bool fresh);
  /// Fresh tilt: the state with z = R(y(t0)) as aux and the tilt's energy budget.
  void setTiltReferences(const TiltRun& run, ProtocolState& ps) const;
  /// Advances to the next of the stage's times or to the first stopping event before it.
  integrate::AdvanceResult advanceChunk(TiltRun& run, ProtocolState& ps);
  /// Records the events of one advance, dispatched by name: roughness minima; the first
  /// onset (shortens the tilt to the post-onset time, reported with its displacements).
  void handleEvents(TiltRun& run, ProtocolState& ps, ProtocolSink& sink,
                    const std::vector<integrate::Event>& events);
  /// Hands the sink the observers' rows it has not received yet.
  void deliverRows(TiltRun& run, ProtocolSink& sink) const;
  /// At a check time: rows, the blow-up check, energies and progress; returns K [J].
  double reportChunk(TiltRun& run, const ProtocolState& ps, ProtocolSink& sink) const;
  /// The arrest test: no onset, past the minimum tilt duration, K below the arrest energy.
  bool tiltArrested(const TiltRun& run, const ProtocolState& ps, double kinetic) const;
  /// At a checkpoint position inside the tilt or on a stop request (asked at check times):
  /// the observers' progress into ps and the checkpoint; false when the sink asked to stop.
  bool checkpointIfDue(TiltRun& run, ProtocolState& ps, ProtocolSink& sink, const Marks& marks);
  /// Ends the tilt: last rows and onTiltEnd; the tilt into the run's result, the next stage,
  /// and the stage-end checkpoint. False when the sink asked to stop.
  bool finishTilt(TiltRun& run, ProtocolState& ps, ProtocolSink& sink);

  double grainDiameter() const { return 2 * modelParams_.grain.radius; }  ///< sigma [m]
  /// A new integrator, its messages to the sink of the run in progress.
  void restartIntegrator();
  /// Writes a checkpoint inside a stage, with the integrator's memory (ps.result's wall
  /// time brought up to date first); returns false when `stop` (the sink asked to stop).
  bool checkpointInStage(ProtocolState& ps, ProtocolSink& sink, bool stop);
  /// The next of the stage's times after ps.state.time, at most stageEnd [s].
  double nextMark(const ProtocolState& ps, double stageEnd) const;
  /// The times ps.state.time has reached, their counters in ps advanced past them.
  Marks passMarks(ProtocolState& ps, double stageEnd) const;
  /// Zeroes the stage's counters (a new stage).
  static void resetStageCounters(ProtocolState& ps);
  /// A new ARKODE at a restart position that is not the stage's end (landing at stageEnd).
  void restartIfDue(const Marks& marks, double stageEnd);
  std::uint64_t tiltCount() const;
  void checkEnergy(double t, const double* y, double budget) const;

  ModelParams modelParams_;
  model::Pile pile_;
  ProtocolParams protocol_;
  ObserveParams observe_;
  IntegratorParams integratorParams_;
  std::unique_ptr<model::System> system_;
  std::unique_ptr<engine::ForceEngine> engine_;  ///< the forces and energies of system_
  std::unique_ptr<integrate::Integrator> integrator_;
  observe::SurfaceRule rule_;
  double wallBase_ = 0.0;  ///< wall time of earlier sessions of the run [s]
  std::chrono::steady_clock::time_point sessionStart_;
  ProtocolSink* sink_ = nullptr;  ///< of the run in progress, for the integrator's messages
};

}  // namespace grainpile::protocol
