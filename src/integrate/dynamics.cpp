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

#include "grainpile/integrate/system_dynamics.hpp"

namespace grainpile::integrate {

void SystemDynamics::auxTolerances(double atolPosition, double atolVelocity, double* atol) const {
  const model::System& s = engine_.system();
  if (!s.frictional()) return;
  const std::size_t n = s.grainCount();
  const std::vector<double>& r = s.radius();
  // Angles and spins to the same lengths and speeds at the rim; the elongations as positions;
  // the codes (held, never integrated) and the observers' components out of the test.
  for (std::size_t i = 0; i < n; ++i) atol[i] = atolPosition / r[i];
  for (std::size_t i = 0; i < n; ++i) atol[n + i] = atolVelocity / r[i];
  std::fill_n(atol + 2 * n, n * model::System::kSlots, atolPosition);
}

std::pair<std::size_t, std::size_t> SystemDynamics::heldComponents() const {
  const model::System& s = engine_.system();
  if (!s.frictional()) return {0, 0};
  return {s.codeOffset(), s.codeOffset() + s.grainCount() * model::System::kSlots};
}

}  // namespace grainpile::integrate
