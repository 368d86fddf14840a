#pragma once
/**
 * Velocity Verlet with a fixed step dt.
 *
 *   x_{n+1}   = x_n + dt v_n + dt^2/2 a_n
 *   v_{n+1/2} = v_n + dt/2 a_n
 *   a_{n+1}   = a(t_{n+1}, x_{n+1}, v~_{n+1}),  v~_{n+1} = v_{n+1/2} + dt/2 a_n
 *   v_{n+1}   = v_{n+1/2} + dt/2 a_{n+1}
 *
 * One force evaluation per step. Second order. For position-only forces (no dashpot) it is
 * symplectic and time-reversible: the energy error oscillates, bounded, with amplitude
 * O(dt^2), and does not drift. With velocity-dependent forces the predictor v~ (error
 * O(dt^2)) keeps the method second order, but it is no longer symplectic.
 * Auxiliary components are advanced by Heun's method (explicit trapezoid), second order,
 * with one auxRates() call per step.
 * Steps are never shortened: the step ends are t_0 + k dt, with t_0 the time of the state
 * the integrator started from (a fresh advance(), see Integrator::advance, or reset()). An
 * advance() steps until its last step ends at or past tEnd and returns the interpolant at
 * tEnd (or at a stopping event, below); its own step state (the last step end, the step
 * before it, the accelerations there, the grid index) goes on untouched, and the next
 * advance() from the returned state continues it. So splitting an advance anywhere, and any
 * observer or root function, gives bitwise the same steps. save() exports that step state
 * (the accelerations computed with the predicted velocities included) and restore() takes
 * it back, so a checkpointed run continues bitwise.
 * Observers and root functions between step ends see the cubic Hermite interpolant of the
 * positions (from x and v at both step ends), with velocities and aux components linear in t.
 * A crossing is located by 10 bisections of the step on that interpolant and a linear
 * interpolation of g in the last bracket (dt/1024 wide).
 * If the dynamics throw, state is left at the last completed step; a NumericalError is
 * rethrown with the hint kBlowUpHint.
 * With threads = 2 a second thread, owned by the integrator, shares each step: the grains
 * are split into the two parts of Dynamics::split(), and each thread drifts its grains,
 * evaluates their pair forces and accelerations (the range phases of Dynamics) and kicks
 * them, so that a grain's data stay in one core's cache through the step. The results are
 * bitwise those of one thread. Every 16384 steps the integrator times 64 steps on two
 * threads and 64 on one (the time between steps) and keeps the faster for the rest of the
 * period: on a virtual machine the second core does not always pay.
 * Dynamics::betweenSteps() runs on the integrator's own solution at its start and after every
 * step (after the aux components' update); the held components are handed out at the step
 * end's values, never interpolated.
 * A stopping event returns the interpolant at the crossing without moving the step state;
 * the crossings of the current step that lie later are reported by the next advance().
 */
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "grainpile/integrate/integrator.hpp"

namespace grainpile::integrate {

struct VerletParams {
  double timeStep = 1e-7;  ///< dt [s], > 0
  int threads = 1;         ///< threads of a step, 1 or 2 (integrator.threads)
};

class VerletIntegrator final : public Integrator {
 public:
  /// What a NumericalError from the dynamics is rethrown with.
  static constexpr const char* kBlowUpHint = "try a smaller integrator.dt";

  /// @throws ConfigError (naming integrator.dt, integrator.threads) for a timeStep not > 0 and
  ///   finite, or threads not 1 or 2
  explicit VerletIntegrator(VerletParams params);
  ~VerletIntegrator() override;

  AdvanceResult advance(const Dynamics& dynamics, State& state, double tEnd,
                        const EventDetector* events, observe::Observer* observer) override;
  void reset() override;
  IntegratorMemory save(const State& output) const override;
  void restore(const IntegratorMemory& memory, const State& output) override;
  IntegratorStats stats() const override { return stats_; }
  std::string describe() const override;
  const VerletParams& params() const { return params_; }

 private:
  /// A sign change of one root function inside the current step.
  struct Crossing {
    double time;
    std::size_t index;
    int direction;
  };

  /// The helper thread, the choice between one and two threads, the parts of the grains.
  struct TwoThreads;

  /// Starts afresh from state: the grid anchored at state.time, the accelerations there.
  void start(const Dynamics& dynamics, const State& state, AdvanceResult& result);
  /// Sizes the work space for the layout of state.
  void size(const State& state);
  /// One step of size h from cur_ to tNew; on a throw from the dynamics cur_ is restored.
  void step(const Dynamics& dynamics, State& state, double h, double tNew);
  /// The drift, the force evaluation and the kick of step() on two threads.
  void stepTwoThreads(const Dynamics& dynamics, State& state, double h, double tNew);
  /// Fills out (values and time) with the interpolant at t of the last step
  /// [prevTime_, cur_.time]; the step end itself at t = cur_.time.
  void interpolate(double t, State& out) const;
  /// Time of the crossing of f inside the last step: bisection on the interpolant, then
  /// linear interpolation of g.
  double locateCrossing(const EventFunction& f, double gStart, double gEnd);
  /// The crossings of the step just taken into pending_, in time order; g at its end into
  /// gCur_.
  void findCrossings(const EventDetector& events);
  /// Remembers the state an advance() returned, to recognise a continuation.
  void rememberOutput(const State& state, const Dynamics* dynamics);

  VerletParams params_;
  IntegratorStats stats_;
  // The integrator's own solution (valid when running_): the last step end cur_, the start
  // of that step in stepStart_ (at prevTime_), the accelerations and aux rates at cur_, and
  // the grid t_k = anchor_ + k dt with cur_.time = t_index_.
  bool running_ = false;
  State cur_;
  std::vector<double> stepStart_;
  double prevTime_ = 0.0;
  double anchor_ = 0.0;
  std::uint64_t index_ = 0;
  std::vector<double> acc_, auxRate_, scratch_;
  // Crossings located in the last step and not reported yet (time order), g at cur_ for the
  // detector eventsSeen_ (eventsKnown_: gCur_ belongs to it).
  std::vector<Crossing> pending_;
  std::vector<double> gCur_, gNew_;
  const EventDetector* eventsSeen_ = nullptr;
  bool eventsKnown_ = false;
  // The state the last advance() returned, to recognise a continuation; after restore() any
  // Dynamics is accepted once.
  const double* outData_ = nullptr;
  double outTime_ = 0.0;
  std::vector<double> outValues_;
  const Dynamics* outDynamics_ = nullptr;
  bool anyDynamics_ = false;
  std::vector<Crossing> crossings_;  ///< work space of findCrossings
  mutable State sample_;  ///< interpolated state for observers and root functions
  std::pair<std::size_t, std::size_t> held_{0, 0};  ///< Dynamics::heldComponents() of the start
  bool betweenSteps_ = false;                       ///< Dynamics::updatesBetweenSteps() of the start
  std::unique_ptr<TwoThreads> threads_;  ///< with threads = 2
};

}  // namespace grainpile::integrate
