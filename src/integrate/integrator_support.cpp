#include "integrator_support.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "grainpile/core/error.hpp"

namespace grainpile::integrate::detail {

void checkAdvanceArguments(const Dynamics& dynamics, const State& state, double tEnd) {
  const std::size_t grains = dynamics.grainCount();
  const std::size_t aux = dynamics.auxCount();
  if (state.grainCount != grains || state.auxCount != aux || state.size() != 4 * grains + aux) {
    std::ostringstream out;
    out << "state layout (" << state.grainCount << " grains, " << state.auxCount << " aux, "
        << state.size() << " values) does not match the dynamics (" << grains << " grains, "
        << aux << " aux, " << 4 * grains + aux << " values)";
    throw ConfigError(out.str());
  }
  if (!std::isfinite(state.time)) {
    requireParam(false, "state.time", state.time, "finite [s]");
  }
  if (!std::isfinite(tEnd) || tEnd < state.time) {
    std::ostringstream range;
    range.precision(17);
    range << "finite and >= state.time = " << state.time << " s";
    requireParam(false, "tEnd", tEnd, range.str());
  }
}

double nextSample(const observe::Observer* observer, double bound, bool strictlyAfter) {
  if (observer == nullptr) return std::numeric_limits<double>::infinity();
  const double t = observer->nextSampleTime();
  const bool ok = strictlyAfter ? t > bound : t >= bound;  // false for NaN
  if (!ok) {
    std::ostringstream out;
    out.precision(17);
    out << "observer sample time " << t << " s is "
        << (strictlyAfter ? "not after the sample just taken at " : "before the current time ")
        << bound << " s";
    throw IntegrationError(out.str(), bound);
  }
  return t;
}

void addWork(IntegratorStats& total, const IntegratorStats& work) {
  total.steps += work.steps;
  total.rhsEvaluations += work.rhsEvaluations;
  total.rejectedSteps += work.rejectedSteps;
}

void rethrowWithHint(const char* hint) {
  try {
    throw;
  } catch (const NumericalError& e) {
    throw NumericalError(e.cause(), e.time(), e.grain(), hint);
  }
}

}  // namespace grainpile::integrate::detail
