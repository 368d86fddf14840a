#pragma once
/**
 * What an integrator integrates: Newton's equations for N point masses plus A auxiliary
 * first-order variables, in the layout of State:
 *   d(pos)/dt = vel,  d(vel)/dt = a(t, pos, vel),  d(aux)/dt = b(t, y).
 * The grain model implements it; tests implement it with problems of known solution.
 * Implementations must accept ANY y an integrator hands them (trial stage states included)
 * and must not keep pointers into y.
 */
#include <cstddef>

#include "grainpile/core/grain_work.hpp"

namespace grainpile::integrate {

class Dynamics {
 public:
  virtual ~Dynamics() = default;

  /// Number of point masses N.
  virtual std::size_t grainCount() const = 0;
  /// Number of auxiliary components A appended after the 4N mechanical ones.
  virtual std::size_t auxCount() const { return 0; }

  /**
   * Accelerations at time t for the state y (4N + A values, State layout).
   * @param acc output, 2N values: ax_0..ax_{N-1}, ay_0..ay_{N-1} [m/s^2]
   * @throws NumericalError when the state is unphysical
   */
  virtual void accelerations(double t, const double* y, double* acc) const = 0;

  /**
   * accelerations() with per-grain work around it, if the implementation splits the grains
   * over threads: every grain goes through work.before() before its forces are computed and
   * through work.after() once its acceleration is final, on the thread that evaluates it.
   * Returns false, having done nothing, if it does not split them (the default); the caller
   * then does the work itself around accelerations(). work.serial() runs once, on the
   * calling thread, between the last before() and the first after(). Throws (as
   * accelerations() does, or what work.serial() throws) only after every grain's before().
   */
  virtual bool accelerationsSplit(double /*t*/, double* /*y*/, double* /*acc*/,
                                  const GrainWork& /*work*/) const {
    return false;
  }

  /// Time derivatives of the auxiliary components (A values). Default: none.
  virtual void auxRates(double /*t*/, const double* /*y*/, double* /*auxDot*/) const {}

  /// The first-order right-hand side dy/dt = f(t, y); ydot has 4N + A values.
  void rhs(double t, const double* y, double* ydot) const;

  /// Whether the accelerations depend on the velocities (dashpots); integrators may use it.
  virtual bool velocityDependent() const { return true; }
};

}  // namespace grainpile::integrate
