#include "grainpile/model/walls.hpp"

namespace grainpile::model {

double wallKeptFraction(double eta, double switchSpeed, double speed) {
  const double keep = 1.0 - eta;
  if (eta == 0.0 || switchSpeed == 0.0) return keep;
  // The ramp u in [0, u_s]: d(m u^2 / 2) = k F dx, so it returns (k - keep) F dx =
  // (1 - keep / k) m u du more than the factor 1 - eta would: 2 (u_s / v)^2 I(eta) of the
  // kinetic energy m v^2 / 2.
  const Walls walls(1.0, eta, 1.0);
  auto integrand = [&](double s) {
    const double k = walls.factor(s);
    return k > 0.0 ? (1.0 - keep / k) * s : s;  // eta = 1: keep = 0
  };
  constexpr int kIntervals = 2000;
  const double h = 1.0 / kIntervals;
  double sum = integrand(0.0) + integrand(1.0 - 1e-15);
  for (int i = 1; i < kIntervals; ++i) sum += (i % 2 ? 4.0 : 2.0) * integrand(i * h);
  const double integral = sum * h / 3.0;
  const double ratio = switchSpeed / speed;
  return keep + 2.0 * ratio * ratio * integral;
}

}  // namespace grainpile::model
