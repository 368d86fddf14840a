#include "grainpile/integrate/dynamics.hpp"

#include <algorithm>

namespace grainpile::integrate {

void Dynamics::accelerations(double t, const double* y, double* acc) const {
  const std::size_t n = grainCount();
  prepare(t, y, needsCheck(y, 0, n));
  raiseFaults(t, y, acc, pairForces(y, 0, n));
  raiseFaults(t, y, acc, rangeAccelerations(t, y, 0, n, acc));
}

void Dynamics::split(std::vector<GrainRange> (&parts)[2]) const {
  const std::size_t n = grainCount();
  parts[0].assign(1, GrainRange{0, n / 2});
  parts[1].assign(1, GrainRange{n / 2, n});
}

void Dynamics::rhs(double t, const double* y, double* ydot) const {
  const std::size_t n = grainCount();
  std::copy(y + 2 * n, y + 4 * n, ydot);
  accelerations(t, y, ydot + 2 * n);
  if (auxCount() > 0) auxRates(t, y, ydot + 4 * n);
}

}  // namespace grainpile::integrate
