#pragma once
/**
 * What an integrator integrates: Newton's equations for N point masses plus A auxiliary
 * first-order variables, in the layout of State:
 *   d(pos)/dt = vel,  d(vel)/dt = a(t, pos, vel),  d(aux)/dt = b(t, y).
 * The grain model implements it (SystemDynamics); tests implement it with problems of known
 * solution. Implementations must accept ANY y an integrator hands them (trial stage states
 * included) and must not keep pointers into y.
 *
 * The accelerations are evaluated in phases over ranges of grains, so that an integrator may
 * share the grains out to threads; accelerations() runs them all over [0, N) on one thread.
 * Each range phase is called for ranges that cover [0, N) exactly once, and every call of a
 * phase returns before the next phase starts:
 *   1. needsCheck(y, lo, hi)                     may the evaluation skip prepare()'s check?
 *   2. prepare(t, y, check)                      once, on one thread
 *   3. pairForces(y, lo, hi)                     returns fault bits
 *   4. rangeAccelerations(t, y, lo, hi, acc)     the accelerations of grains [lo, hi)
 *   5. raiseFaults(t, y, acc, faults)            once after 3 and once after 4 (or once
 *                                                after both): throws for the faults
 * Calls of phases 1, 3 and 4 for disjoint ranges may run concurrently; the implementation
 * makes the result independent of the ranges, bit for bit. Only rangeAccelerations() must be
 * implemented.
 */
#include <cstddef>
#include <utility>
#include <vector>

#include "grainpile/core/grain_range.hpp"

namespace grainpile::integrate {

class Dynamics {
 public:
  virtual ~Dynamics() = default;

  /// Number of point masses N.
  virtual std::size_t grainCount() const = 0;
  /// Number of auxiliary components A appended after the 4N mechanical ones.
  virtual std::size_t auxCount() const { return 0; }

  /**
   * The accelerations at time t for the state y (4N + A values, State layout): all phases
   * over [0, N) on the calling thread.
   * @param acc output, 2N values: ax_0..ax_{N-1}, ay_0..ay_{N-1} [m/s^2]
   * @throws NumericalError when the state is unphysical
   */
  void accelerations(double t, const double* y, double* acc) const;

  /// Phase 1 (reads only): whether grains [lo, hi) need prepare()'s full check. Default: no.
  virtual bool needsCheck(const double* /*y*/, std::size_t /*lo*/, std::size_t /*hi*/) const {
    return false;
  }
  /// Phase 2: what the ranges share (e.g. a neighbour list), with the full state check if
  /// any range needed it. @throws NumericalError when the state is unphysical
  virtual void prepare(double /*t*/, const double* /*y*/, bool /*check*/) const {}
  /// Phase 3: the interactions the range's grains take part in; returns fault bits.
  virtual unsigned pairForces(const double* /*y*/, std::size_t /*lo*/, std::size_t /*hi*/) const {
    return 0;
  }
  /// Phase 4: the accelerations of grains [lo, hi) into acc[lo, hi) and acc[N + lo, N + hi);
  /// returns fault bits (no throw: raiseFaults() throws).
  virtual unsigned rangeAccelerations(double t, const double* y, std::size_t lo, std::size_t hi,
                                      double* acc) const = 0;
  /// Phase 5: throws for faults (NumericalError with the time and the grain); returns if
  /// faults is 0.
  virtual void raiseFaults(double /*t*/, const double* /*y*/, const double* /*acc*/,
                           unsigned /*faults*/) const {}
  /**
   * A split of the grains into two parts for two threads, each as runs of consecutive
   * grains, together covering [0, N) once. Default: [0, N/2) and [N/2, N). Valid until the
   * next prepare().
   */
  virtual void split(std::vector<GrainRange> (&parts)[2]) const;

  /// Time derivatives of the auxiliary components (A values). Default: none.
  virtual void auxRates(double /*t*/, const double* /*y*/, double* /*auxDot*/) const {}

  /// The first-order right-hand side dy/dt = f(t, y); ydot has 4N + A values.
  void rhs(double t, const double* y, double* ydot) const;

  /// Whether the accelerations depend on the velocities (dashpots); integrators may use it.
  virtual bool velocityDependent() const { return true; }

  /**
   * Absolute tolerances of the auxiliary components for an error-controlled integrator, into
   * atol (A values; 0, the default, keeps a component out of the error test), from those of
   * the positions [m] and velocities [m/s].
   */
  virtual void auxTolerances(double /*atolPosition*/, double /*atolVelocity*/, double* /*atol*/) const {}

  /// Whether betweenSteps() does anything (integrators skip calling it otherwise).
  virtual bool updatesBetweenSteps() const { return false; }
  /**
   * What the model changes between steps, in place on the state y at time t (the contact
   * table of model C): integrators call it on their own solution at their start and at
   * every step end, never on an interpolated state, and must not let it depend on output
   * times. It may change only components no acceleration or rate depends on at y (so that
   * the rates at y stay valid), apart from what the implementation documents.
   * @throws NumericalError when the state is unphysical
   */
  virtual void betweenSteps(double /*t*/, double* /*y*/) const {}
  /// Components [first, second) of y (absolute indices) that are constant between step ends
  /// (zero rate, changed only by betweenSteps()): an integrator hands out their values at
  /// its last step end instead of interpolating them. Default: none.
  virtual std::pair<std::size_t, std::size_t> heldComponents() const { return {0, 0}; }
};

}  // namespace grainpile::integrate
