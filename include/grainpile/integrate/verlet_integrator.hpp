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
 * The last step of an advance() is shortened to land exactly on tEnd (a remainder within
 * 1e-9 dt of dt is taken as one full step of dt, so that splitting an advance at times on the
 * step grid reproduces one advance bitwise).
 * Step ends are t_0 + k dt, with t_0 the state.time an advance() starts from.
 * The accelerations of the last step end are kept and reused by the next advance() when it
 * is handed the same state buffer, at the same time, unchanged, with the same Dynamics;
 * otherwise (or after reset()) they are recomputed, one extra force evaluation.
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
 * After an advance() stopped at an event, the functions that stopped it are treated as zero
 * at the start of the next advance() if it resumes from that state, so the same crossing is
 * not reported twice.
 */
#include <cstddef>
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

  /// One step of size h ending at tNew; on a throw from the dynamics state is restored.
  void step(const Dynamics& dynamics, State& state, double h, double tNew);
  /// The drift, the force evaluation and the kick of step() on two threads.
  void stepTwoThreads(const Dynamics& dynamics, State& state, double h, double tNew);
  /// Fills sample_ with the interpolant at t of the step [tStart, tStart + h] ending in end.
  void interpolate(const State& end, double tStart, double h, double t);
  /// Time of the crossing of f inside the step: bisection on the interpolant, then linear
  /// interpolation of g in the last bracket.
  double locateCrossing(const EventFunction& f, const State& end, double tStart, double h,
                        double tEnd, double gStart, double gEnd);

  VerletParams params_;
  IntegratorStats stats_;
  // Accelerations and aux rates at the current state, valid when cacheValid_ and the state
  // handed to advance() is the one left by the previous call (same time, same buffer).
  std::vector<double> acc_, auxRate_, scratch_;
  bool cacheValid_ = false;
  double cacheTime_ = 0.0;
  const double* cacheData_ = nullptr;
  // The state the previous advance() left (valid when haveLeft_), to recognise a resume.
  bool haveLeft_ = false;
  std::vector<double> cacheValues_;
  const Dynamics* cacheDynamics_ = nullptr;
  // Functions that stopped the previous advance(), zero at a resume from that state.
  std::vector<std::size_t> firedAtStop_;
  // Per-step work space, sized once per advance().
  std::vector<double> stepStart_;  ///< y at the start of the current step
  std::vector<double> gStart_, gEnd_;
  std::vector<Crossing> crossings_;
  State sample_;  ///< interpolated state for observers and root functions
  std::unique_ptr<TwoThreads> threads_;  ///< with threads = 2
};

}  // namespace grainpile::integrate
