#include "grainpile/model/system.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "grainpile/core/error.hpp"

namespace grainpile::model {

System::System(const ModelParams& params, const Pile& pile)
    : params_(params),
      bottomLayerHeight_(pile.bottomLayerHeight),
      sigma_(2 * params.grain.radius),
      radius_(pile.radius),
      mass_(pile.mass),
      walls_(pile.boxWidth, params.wallEta, params.wallSwitchSpeed),
      baseRow_(pile.baseX, params.grain.radius),
      cosine_(params.base.cosineAmplitude, 2 * params.grain.radius, pile.bottomLayerHeight,
              params.grain.radius) {
  params_.validate();
  if (radius_.empty()) throw ConfigError("pile: at least 1 grain is needed");
  if (params_.type == ModelType::C && pile.radius.size() >= (std::size_t(1) << 40))
    throw ConfigError("model C: too many grains for the contact codes");
  invMass_.resize(mass_.size());
  for (std::size_t i = 0; i < mass_.size(); ++i) invMass_[i] = 1.0 / mass_[i];
  inertia_.resize(mass_.size());
  for (std::size_t i = 0; i < mass_.size(); ++i) inertia_[i] = 0.5 * mass_[i] * radius_[i] * radius_[i];
  if (params_.type == ModelType::A) {
    exp6_ = std::make_unique<Exp6Law>(params_.exp6.epsilon, params_.exp6.alpha);
  } else {
    const HertzParams& h = params_.hertz;
    const double meff = 0.5 * params_.grain.mass;
    // validate() requires model.reference_speed > 0 with zero gravity (and a calibration).
    const double vRef = h.referenceSpeed > 0 ? h.referenceSpeed : std::sqrt(params_.gravity * sigma_);
    const double gamma = h.tsujiDamping ? 0.0
                                        : calibrateHertzDampingRate(h.normalStiffness, meff, vRef,
                                                                    h.restitution);
    const double a = h.tsujiDamping ? calibrateTsujiCoefficient(h.restitution) : 0.0;
    hertz_ = std::make_unique<HertzLaw>(h.normalStiffness, gamma, h.tsujiDamping, a);
  }
  largestContact_ = 2 * *std::max_element(radius_.begin(), radius_.end());
  minFraction_ = std::max(1.0 - params_.maxOverlapFraction, exp6_ ? exp6_->coreFraction() : 0.0);
  if (exp6_ && params_.exp6.evaluation == PairEvaluation::Table)
    exp6_ = std::make_unique<Exp6Law>(params_.exp6.epsilon, params_.exp6.alpha, minFraction_);
  monodisperse_ =
      std::all_of(radius_.begin(), radius_.end(), [&](double r) { return r == radius_[0]; }) &&
      std::all_of(mass_.begin(), mass_.end(), [&](double m) { return m == mass_[0]; });
  setTilt(0.0);
  setDragRate(params_.settlingDragRate);
}

void System::setTilt(double theta) {
  if (!(std::isfinite(theta) && std::fabs(theta) < 0.5 * M_PI)) {
    std::ostringstream out;
    out.precision(10);
    out << "tilt must be in (-90, 90) deg (got " << theta * 180.0 / M_PI << " deg)";
    throw ConfigError(out.str());
  }
  tilt_ = theta;
  gx_ = params_.gravity * std::sin(theta);
  gy_ = -params_.gravity * std::cos(theta);
}

void System::setDragRate(double rate) {
  requireParam(std::isfinite(rate) && rate >= 0, "model.settling_drag_rate", rate, ">= 0 1/s");
  drag_ = rate;
}

double System::dampingRate() const { return hertz_ ? hertz_->dampingRate() : 0.0; }
double System::tsujiCoefficient() const { return hertz_ ? hertz_->tsujiCoefficient() : 0.0; }

bool System::velocityDependent() const {
  return hertz_ != nullptr || params_.wallEta > 0 || drag_ > 0;
}

double System::kineticEnergy(const double* y) const {
  const std::size_t n = grainCount();
  double e = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double vx = y[2 * n + i], vy = y[3 * n + i];
    e += 0.5 * mass_[i] * (vx * vx + vy * vy);
  }
  if (frictional()) {
    const double* omega = y + spinOffset();
    for (std::size_t i = 0; i < n; ++i) e += 0.5 * inertia_[i] * omega[i] * omega[i];
  }
  return e;
}

State System::withModelComponents(const State& mech) const {
  const std::size_t n = grainCount(), m = modelAuxCount();
  if (mech.grainCount != n)
    throw ConfigError("the state has " + std::to_string(mech.grainCount) + " grains, the system " + std::to_string(n));
  if (mech.auxCount >= m) return mech;
  State s(n, m);
  std::copy(mech.values.begin(), mech.values.begin() + long(4 * n), s.values.begin());
  const std::vector<double> aux = initialModelAux();
  std::copy(aux.begin(), aux.end(), s.values.begin() + long(4 * n));
  s.time = mech.time;
  return s;
}

std::vector<double> System::initialModelAux() const {
  const std::size_t n = grainCount();
  std::vector<double> aux(modelAuxCount(), 0.0);
  if (frictional())
    std::fill(aux.begin() + long((2 + kSlots) * n), aux.end(), ContactCode::kEmpty);
  return aux;
}

double System::lowestPotentialEnergy() const {
  // -m (gx x + gy y) over x in [-sigma, L + sigma], y >= -sigma (gy <= 0 for |tilt| < 90 deg).
  const double lowX = std::min(gx_ * sigma_, -gx_ * (boxWidth() + sigma_));
  const double lowY = gy_ <= 0 ? gy_ * sigma_ : -std::numeric_limits<double>::infinity();
  double total = 0.0;
  for (double m : mass_) total += m * (lowX + lowY);
  return total;
}

void System::checkKineticEnergy(double t, const double* y, double limit) const {
  const double kinetic = kineticEnergy(y);
  if (!(kinetic > limit)) return;
  const std::size_t n = grainCount();
  std::size_t fastest = 0;
  double largest = -1.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double vx = y[2 * n + i], vy = y[3 * n + i];
    const double e = 0.5 * mass_[i] * (vx * vx + vy * vy);
    if (!(e <= largest)) largest = e, fastest = i;
  }
  std::ostringstream out;
  out.precision(6);
  out << "kinetic energy " << kinetic << " J exceeds the limit " << limit
      << " J (10 x the stage's energy budget: kinetic plus potential energy at its start above "
         "the lowest potential energy in the box; energy conservation allows at most 1 x); "
         "the grain named is the fastest";
  throw NumericalError(out.str(), t, fastest);
}

}  // namespace grainpile::model
