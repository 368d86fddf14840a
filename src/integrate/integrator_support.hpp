#pragma once
/// Checks and bookkeeping shared by the integrators (internal to the library).
#include "grainpile/core/state.hpp"
#include "grainpile/integrate/dynamics.hpp"
#include "grainpile/integrate/integrator.hpp"
#include "grainpile/observe/observer.hpp"

namespace grainpile::integrate::detail {

/**
 * @throws ConfigError unless state has the layout of dynamics (4 N + A values) and tEnd is a
 *   finite time >= the finite state.time
 */
void checkAdvanceArguments(const Dynamics& dynamics, const State& state, double tEnd);

/**
 * The observer's next sample time [s], +infinity without an observer.
 * @param bound the time the sample may not precede (strictly follow, if strictlyAfter)
 * @throws IntegrationError (at time bound) for NaN or a sample time out of order
 */
double nextSample(const observe::Observer* observer, double bound, bool strictlyAfter);

/// total += work, counter by counter.
void addWork(IntegratorStats& total, const IntegratorStats& work);

/// Rethrows the exception being handled; a NumericalError as a NumericalError with the same
/// cause, time and grain and the given hint (what to change in the integrator's settings).
[[noreturn]] void rethrowWithHint(const char* hint);

}  // namespace grainpile::integrate::detail
