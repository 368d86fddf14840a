#pragma once
/**
 * One interface for every time integrator: advance a State under a Dynamics to a time,
 * watching events and feeding an observer, and report what it cost.
 */
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "grainpile/core/error.hpp"
#include "grainpile/core/state.hpp"
#include "grainpile/integrate/dynamics.hpp"
#include "grainpile/integrate/event_detector.hpp"
#include "grainpile/observe/observer.hpp"

namespace grainpile::integrate {

/// Work counters, cumulative since construction.
struct IntegratorStats {
  std::size_t steps = 0;            ///< accepted steps
  std::size_t rhsEvaluations = 0;   ///< force (right-hand side) evaluations
  std::size_t rejectedSteps = 0;    ///< error-test failures (always 0 for fixed step)
};

enum class StopReason { ReachedEnd, Event };

/// What one advance() did.
struct AdvanceResult {
  StopReason reason = StopReason::ReachedEnd;
  std::vector<Event> events;  ///< crossings located during this call, in time order
  IntegratorStats work;       ///< work done during this call
};

/**
 * What an integrator carries between advance() calls besides the state it returned (its own
 * step state), for a checkpoint: opaque outside the integrator that wrote it. Empty for an
 * integrator that cannot export it (the next advance() after a restore then starts afresh
 * from the state).
 */
struct IntegratorMemory {
  std::vector<std::uint64_t> integers;
  std::vector<double> reals;
  bool empty() const { return integers.empty() && reals.empty(); }
};

/// Receives the messages (warnings) of a numerical library, one line each.
using MessageSink = std::function<void(const std::string& line)>;

class Integrator {
 public:
  virtual ~Integrator() = default;

  /**
   * Advances state from state.time to tEnd (or to the first event of a function with
   * stopsAdvance). On return state.time is the time reached and state holds the solution
   * there. The integrator keeps its own solution, which may lie past the time reached (the
   * state returned comes from its dense output); an advance() from the state the previous
   * one returned (same object, unchanged, same Dynamics) continues that solution, so how a
   * time span is split into advance() calls, where events stop them, and which observers
   * and root functions watch, do not change the steps. Any other state starts afresh.
   * @param events root functions to watch, may be null
   * @param observer sampled at its output times in (state.time, time reached], may be null;
   *   a sample due at exactly state.time when advance() starts is taken from the given state
   *   (so an observer whose grid starts at the initial time gets that sample once); a sample
   *   time before state.time, NaN, or one that does not increase after observe() throws
   *   IntegrationError
   * @pre tEnd >= state.time; state.size() == 4 N + A of dynamics
   * @throws ConfigError if state does not match dynamics or tEnd is not a finite time
   *   >= state.time
   * @throws IntegrationError with the time when the method fails
   * @throws NumericalError propagated from the dynamics (any exception from the dynamics,
   *   a root function or the observer propagates unchanged)
   * After a throw state holds a consistent solution at a time at or before the failure
   * (state.time matches the values); which one depends on the integrator.
   */
  virtual AdvanceResult advance(const Dynamics& dynamics, State& state, double tEnd,
                                const EventDetector* events, observe::Observer* observer) = 0;

  /// Forgets all history: the next advance() starts afresh from the state it is given.
  /// Call it when the dynamics change discontinuously (a tilt step).
  virtual void reset() = 0;

  /**
   * The memory that lets a restored integrator continue, from the state `output` the last
   * advance() returned, bitwise as this one does. Default: empty (not supported).
   */
  virtual IntegratorMemory save(const State& /*output*/) const { return {}; }
  /**
   * Makes the next advance() from `output` (this object, unchanged) continue from memory as
   * the integrator that saved it would; an empty memory is a reset().
   * @throws ConfigError if memory does not fit output or this integrator
   */
  virtual void restore(const IntegratorMemory& memory, const State& /*output*/) {
    if (!memory.empty()) throw ConfigError("this integrator cannot continue from a saved memory");
    reset();
  }

  /**
   * Declares t the end of what this integrator will integrate (a stage's end, where the
   * dynamics change or the run stops): an integrator that interpolates its output may land a
   * step there instead, for the integrator's own accuracy at the end. A known time, so the
   * steps still do not depend on any output time. Default: nothing (Verlet interpolates).
   */
  virtual void landAt(double /*t*/) {}

  /// Where the integrator's library messages go (ARKODE's warnings); default: ignored, as
  /// integrators without a library have none. ArkodeIntegrator writes to stderr until set.
  virtual void setMessageSink(MessageSink /*sink*/) {}

  virtual IntegratorStats stats() const = 0;
  /// Short description for logs and outputs, e.g. "verlet dt=1e-07".
  virtual std::string describe() const = 0;
};

}  // namespace grainpile::integrate
