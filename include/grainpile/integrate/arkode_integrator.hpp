#pragma once
/**
 * SUNDIALS ARKODE (ERKStep): explicit embedded Runge-Kutta with local error control.
 *
 * The table is chosen by name among those this SUNDIALS ships (see availableTables()):
 * e.g. BOGACKI_SHAMPINE_4_2_3 (order 3), DORMAND_PRINCE_7_4_5 (5), VERNER_8_5_6 (6),
 * FEHLBERG_13_7_8 (8); the "ARKODE_" prefix is optional.
 * What the tolerances do NOT mean: rtol/atol bound an estimate of the LOCAL error of each
 * step, weighted per component (w_i = 1 / (rtol |y_i| + atol_i)); they are not a bound on the
 * global error of the trajectory, which for a chaotic pile grows without bound. Positions are
 * measured from the box corner, so rtol acts on |x| ~ box length, not on contact overlaps.
 * Explicit RK is not symplectic: with dissipation off the energy drifts secularly.
 * A force that jumps (constant dashpot at first contact) or has a kink costs rejected steps
 * and lowers the observed order locally.
 * Observers are fed from ARKODE's dense output (ERKStepGetDky); events use ARKODE's
 * rootfinding on the functions of the EventDetector.
 * SUNDIALS 6.4 ERKStep wrongly treats every table with c_s = 1 as "first same as last"
 * (llnl/sundials#311), which drops VERNER_8_5_6 to order 3 and several others (HEUN_EULER,
 * SAYFY_ABURUB, the ARK*_ERK tables) by one or two orders. Such tables are handed to ARKODE
 * with one appended stage (c = 1, A row = b, zero weights) that makes the reuse exact, at
 * the s force evaluations per step a correct implementation spends on them.
 * When a call fails inside a step (the dynamics throw, error-test or RHS failure), state
 * returns to where that ERKStepEvolve call started (the start, the last sample or event);
 * when it runs out of steps (ARK_TOO_MUCH_WORK) state holds ARKODE's last accepted step.
 * A NumericalError from the dynamics is rethrown with the hint kBlowUpHint.
 * The integrator wraps State::values with N_VMake_Serial (no copy). A different State object
 * or buffer, a state whose time or values were changed since the last advance(), a different
 * Dynamics or EventDetector (or one with a different number of functions), a failed previous
 * advance() or a reset() makes the next advance() re-initialise ARKODE at the given state
 * (ERKStepReset; a new ERKStep memory when the size or layout changes). Otherwise ARKODE
 * continues from its own internal step, which may lie past state.time, also after a root
 * return (it looks for the step's remaining roots).
 * Output is interpolated: ARK_NORMAL toward each sample time and tEnd, with no stop time, so
 * the output times do not change the steps. After a (re-)initialisation the first step is
 * taken in ARK_ONE_STEP mode toward state.time + maxStep (ARKODE bounds its first-step
 * estimate by a tenth of the distance to the output time it is given). landAt(t) sets t as
 * ARKODE's stop time, for a known end (a stage's); ERKStepReset clears it and the next
 * advance() sets it again while it lies ahead.
 * ERKStepReset starts from the last step size rather than estimating a first step afresh;
 * the error test rejects it if it is too large for the new state.
 * ARKODE cannot start (ARK_TOO_CLOSE) toward an output time within a few ulps of the start:
 * with initialStep or fixedStep set (no one-step start), right after a (re-)initialisation
 * an observer sample due within 4 ulps of state.time is taken from the given state, and a
 * tEnd that close counts as reached (state.time = tEnd).
 * The error weights are w_i = 1 / (rtol |y_i| + atol_i) for positions and velocities and 0
 * for the auxiliary components the Dynamics gives no tolerance: what is integrated along for observation (the filtered
 * roughness) never steers the steps. ARKODE's warnings go to the MessageSink
 * (setMessageSink), to stderr until one is set.
 * A Dynamics that updates between steps (model C's contact table) gets
 * Dynamics::betweenSteps() at every (re)start and, through ERKStepSetPostprocessStepFn, at
 * every step end; ARKODE then evaluates the right-hand side afresh at each step end instead of
 * reusing the last stage's (one evaluation more per step for a "first same as last" table).
 * Its held components are handed out at the last step end's values, never interpolated, and
 * the auxiliary components it gives tolerances for (Dynamics::auxTolerances) enter the
 * error test.
 * With fixedStep > 0 the error control is off and every step has that size (except one cut
 * short by a landAt() time); that mode exists to measure the order of a table.
 */
#include <memory>
#include <string>
#include <vector>

#include "grainpile/integrate/integrator.hpp"

namespace grainpile::integrate {

struct ArkodeParams {
  std::string table = "DORMAND_PRINCE_7_4_5";  ///< Butcher table name
  double relativeTolerance = 1e-6;             ///< rtol, in (0, 1)
  double absoluteTolerancePosition = 1e-9;     ///< atol for positions [m], > 0
  double absoluteToleranceVelocity = 1e-6;     ///< atol for velocities [m/s], > 0
  double absoluteToleranceAux = 1e-9;          ///< atol for auxiliary components, > 0 (their
                                               ///< error weight is 0: it enters no test)
  double maxStep = 1e-4;         ///< cap on the step [s], > 0 (0.1 x shortest contact time)
  double initialStep = 0.0;      ///< first step [s]; 0 lets ARKODE estimate it
  long maxStepsPerCall = 100000000;  ///< ARKODE's mxstep per ERKStepEvolve call, > 0
  /// Fixed step [s] with error control off, in [0, maxStep]; 0 (default) means adaptive.
  double fixedStep = 0.0;
  /// Vector operations (linear sums and combinations, weights, norms) compiled with the
  /// project's flags (true) or SUNDIALS' own serial ones (false; Debian builds them without
  /// optimisation, several force evaluations' worth per step). Element-wise operations round the same; the
  /// project's norms differ from the stock ones in the last bits (partial sums), so
  /// adaptive runs agree with stock ones to the tolerance, fixed-step runs bitwise. The error
  /// weights are the project's either way (zero for auxiliary components).
  bool projectVectorOps = true;
};

class ArkodeIntegrator final : public Integrator {
 public:
  /// What a NumericalError from the dynamics is rethrown with.
  static constexpr const char* kBlowUpHint = "try a tighter integrator.rtol";

  /// @throws ConfigError naming the configuration key (integrator.rtol,
  ///   integrator.atol_position, integrator.atol_velocity, integrator.max_step,
  ///   integrator.fixed_step, integrator.table) or, for the members no key sets, the member
  ///   (ArkodeParams::absoluteToleranceAux, ::initialStep, ::maxStepsPerCall) when a value is
  ///   out of range or the table name is unknown (the message lists the available ones)
  explicit ArkodeIntegrator(ArkodeParams params);
  ~ArkodeIntegrator() override;
  ArkodeIntegrator(const ArkodeIntegrator&) = delete;
  ArkodeIntegrator& operator=(const ArkodeIntegrator&) = delete;

  AdvanceResult advance(const Dynamics& dynamics, State& state, double tEnd,
                        const EventDetector* events, observe::Observer* observer) override;
  void reset() override;
  void setMessageSink(MessageSink sink) override;
  /// ARKODE's stop time (ERKStepSetStopTime), set while it lies ahead of ARKODE's own time.
  void landAt(double t) override;
  IntegratorStats stats() const override;
  std::string describe() const override;
  const ArkodeParams& params() const { return params_; }

  /// Order of the chosen table's main method (q).
  int order() const;
  /// Names of the explicit tables this SUNDIALS provides, with the ARKODE_ prefix.
  static std::vector<std::string> availableTables();

 private:
  struct Impl;
  ArkodeParams params_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace grainpile::integrate
