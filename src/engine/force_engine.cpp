#include "grainpile/engine/force_engine.hpp"

#include <cmath>
#include <string>
#include <type_traits>

#include "grainpile/core/error.hpp"
#include "contact_lists.hpp"
#include "friction.hpp"
#include "kernels.hpp"

namespace grainpile::engine {

namespace {

/// A force (x, y) as one 16-byte vector (GCC vector extension): the sums onto grains move
/// both components with one instruction. May alias double (read and written as both).
typedef double Vec2 __attribute__((vector_size(16), __may_alias__));

/// kernels::pairForces, then the pairs beyond a tabulated law's near-contact polynomial
/// (marked NaN) recomputed from its segments, and those beyond the segments exactly, each on
/// its own (the same bits whatever the range). True if a pair overlaps past the safe core.
template <class Law>
bool pairsThen(const Law& law, const kernels::LoopData& d, bool uniform, bool base) {
  if (d.count == 0) return false;
  const int r = kernels::pairForces(law, d, uniform, base);
  if constexpr (std::is_same_v<Law, model::Exp6Law>) {
    if ((r & kernels::kBelowFit) != 0) {
      for (std::size_t p = 0; p < d.count; ++p) {
        if (!std::isnan(d.out[2 * p])) continue;
        kernels::LoopData one = d;
        one.first += p;
        one.second += p;
        one.count = 1;
        one.out += 2 * p;
        if ((kernels::tablePairForces(law, one, uniform, base) & kernels::kBelowFit) != 0)
          kernels::exactPairForces(law, one, uniform, base);
      }
    }
  }
  return (r & kernels::kOverlap) != 0;
}

}  // namespace

ForceEngine::ForceEngine(const model::System& system)
    : system_(system),
      skin_(system.params().neighbourSkin * system.sigma()),
      // Model C lists every pair within the slot margin of touching (friction.hpp).
      neighbours_(system.largestContact() + (system.frictional() ? system.slotMargin() : 0.0), skin_),
      lists_(std::make_unique<detail::ContactLists>()) {
  if (system.frictional()) {
    friction_ = std::make_unique<detail::Friction>(system);
    torque_.assign(system.grainCount(), 0.0);
    slotRate_.assign(system.grainCount() * model::System::kSlots, 0.0);
  }
}

ForceEngine::~ForceEngine() = default;

void ForceEngine::modelRates(double t, const double* y, double* out) {
  if (!friction_) return;
  const std::size_t n = grainCount();
  if (ratesOf_ != y) {
    std::vector<double> acc(2 * n);
    accelerations(t, y, acc.data());
  }
  const double* omega = y + system_.spinOffset();
  const std::vector<double>& inertia = system_.inertia();
  const std::size_t slots = n * model::System::kSlots;
  for (std::size_t i = 0; i < n; ++i) out[i] = omega[i];
  for (std::size_t i = 0; i < n; ++i) out[n + i] = torque_[i] / inertia[i];
  std::copy(slotRate_.begin(), slotRate_.end(), out + 2 * n);
  std::fill(out + 2 * n + slots, out + 2 * n + 2 * slots, 0.0);
}

void ForceEngine::updateContacts(double t, double* y) {
  if (!friction_) return;
  prepare(t, y, needsCheck(y, 0, grainCount()));
  lateContacts_ += friction_->updateSlots(t, y, neighbours_, *lists_);
  ratesOf_ = nullptr;
}

void ForceEngine::accelerations(double t, const double* y, double* acc) {
  const std::size_t n = grainCount();
  prepare(t, y, needsCheck(y, 0, n));
  raise(t, y, acc, pairForces(y, 0, n));
  raise(t, y, acc, accelerations(y, 0, n, acc));
}

bool ForceEngine::needsCheck(const double* y, std::size_t lo, std::size_t hi) const {
  const std::size_t n = grainCount();
  const double* x = y;
  const double* h = y + n;
  const double sigma = system_.sigma();
  return kernels::stateFlags(x + lo, h + lo, y + 2 * n + lo, y + 3 * n + lo, hi - lo, -sigma,
                             system_.boxWidth() + sigma) != 0 ||
         !neighbours_.valid(n) || neighbours_.movedBeyond(x, h, lo, hi);
}

void ForceEngine::checkState(double t, const double* y) const {
  const std::size_t n = grainCount();
  const double* x = y;
  const double* h = y + n;
  const double* vx = y + 2 * n;
  const double* vy = y + 3 * n;
  const double sigma = system_.sigma();
  const double right = system_.boxWidth() + sigma;
  // One branch-free pass for the common case; the slow loop below names the grain.
  if (kernels::stateFlags(x, h, vx, vy, n, -sigma, right) == 0) return;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(h[i]) || !std::isfinite(vx[i]) || !std::isfinite(vy[i]))
      throw NumericalError("non-finite position or velocity", t, i);
    if (x[i] < -sigma || x[i] > right || h[i] < -sigma)
      throw NumericalError("grain left the box", t, i);
  }
}

void ForceEngine::prepare(double t, const double* y, bool check) {
  if (check) {
    const std::size_t n = grainCount();
    checkState(t, y);
    neighbours_.update(y, y + n, n);
  }
  syncLists();
}

void ForceEngine::syncLists() {
  // The list may also have been rebuilt by potentialEnergy().
  if (neighbours_.valid(grainCount()) && lists_->builtAt != neighbours_.rebuilds())
    lists_->refresh(system_, neighbours_, skin_);
}

const std::vector<GrainRange>& ForceEngine::part(int k) {
  syncLists();
  detail::ContactLists& l = *lists_;
  if (l.partsAt != l.builtAt || l.parts[0].empty()) {
    const bool built = l.builtAt != detail::ContactLists::kNoBuild;
    l.split(built ? neighbours_.refX() : nullptr, grainCount());
    l.partsAt = l.builtAt;
  }
  return l.parts[k];
}

unsigned ForceEngine::pairForces(const double* y, std::size_t lo, std::size_t hi) {
  return system_.withLaw([&](const auto& law) { return pairForces(law, y, lo, hi); });
}

unsigned ForceEngine::accelerations(const double* y, std::size_t lo, std::size_t hi, double* acc) {
  system_.withLaw([&](const auto& law) { sumForces(law, y, lo, hi); });
  const std::size_t n = grainCount();
  const std::size_t m = hi - lo;
  if (friction_) {
    // The tangential forces act on both grains of a pair: one range, all grains.
    if (lo != 0 || hi != n) throw Error("model C evaluates its forces on one thread (integrator.threads = 1)");
    friction_->forces(y, neighbours_, *lists_, lists_->force.data(), torque_.data(), slotRate_.data());
    ratesOf_ = y;
  }
  const bool bad = kernels::finishAccelerations(
                       acc + lo, acc + n + lo, lists_->force.data() + 2 * lo, y + 2 * n + lo,
                       y + 3 * n + lo, system_.inverseMass().data() + lo, m, system_.gravityX(),
                       system_.gravityY(), system_.dragRate()) != 0;
  return bad ? kNonFinite : 0u;
}

template <class Law>
unsigned ForceEngine::pairForces(const Law& law, const double* y, std::size_t lo, std::size_t hi) {
  const std::size_t n = grainCount();
  detail::ContactLists& w = *lists_;
  const bool uniform = system_.monodisperse();
  const std::vector<double>& radius = system_.radius();
  const std::vector<double>& mass = system_.mass();
  const model::BaseRow& row = system_.baseRow();
  kernels::LoopData d{};
  d.x = y;
  d.h = y + n;
  d.vx = y + 2 * n;
  d.vy = y + 3 * n;
  d.radius = radius.data();
  d.mass = mass.data();
  d.baseX = row.x().data();
  d.baseRadius = row.radius();
  d.minFraction = system_.minContactFraction();
  // Grain pairs (the pairs of first grains lo .. hi - 1 are contiguous).
  const std::uint32_t* offsets = neighbours_.offsets();
  const std::size_t from = offsets[lo], to = offsets[hi];
  d.first = neighbours_.first() + from;
  d.second = neighbours_.second() + from;
  d.count = to - from;
  d.uniformContact = uniform ? 2 * radius[0] : 1.0;
  d.uniformMeff = uniform ? 0.5 * mass[0] : 0.0;
  d.out = w.pairForce.data() + 2 * from;
  unsigned faults = pairsThen(law, d, uniform, false) ? kPairOverlap : 0u;
  if (system_.baseType() == BaseType::ImmobileRow) {
    const std::size_t baseLo = w.baseGrain.from(lo), baseHi = w.baseGrain.from(hi);
    d.first = w.baseGrain.grain.data() + baseLo;
    d.second = w.baseIndex.data() + baseLo;
    d.count = baseHi - baseLo;
    d.uniformContact = uniform ? radius[0] + row.radius() : 1.0;
    d.uniformMeff = uniform ? mass[0] : 0.0;
    d.out = w.baseForce.data() + 2 * baseLo;
    if (pairsThen(law, d, uniform, true)) faults |= kBaseOverlap;
  }
  return faults;
}

template <class Law>
void ForceEngine::sumForces(const Law& law, const double* y, std::size_t lo, std::size_t hi) {
  const std::size_t n = grainCount();
  const double* x = y;
  const double* h = y + n;
  const double* vx = y + 2 * n;
  const double* vy = y + 3 * n;
  const std::vector<double>& radius = system_.radius();
  const std::vector<double>& mass = system_.mass();
  detail::ContactLists& w = *lists_;
  Vec2* const force = reinterpret_cast<Vec2*>(w.force.data());
  {
    // Grain i: minus the forces of the pairs it is second in, in pair order, plus the sum
    // over its own row. The same operations in the same order as accumulating
    // force[second] -= f pair by pair and then force[i] += (row sum), so the same bits; but
    // each grain's sums are independent, with no store to reload.
    const std::size_t ownWidth = w.ownWidth, inWidth = w.incomingWidth;
    const std::uint32_t* own = w.own.data();
    const std::uint32_t* incoming = w.incoming.data();
    const Vec2* const pairForce = reinterpret_cast<const Vec2*>(w.pairForce.data());
    for (std::size_t i = lo; i < hi; ++i) {
      Vec2 in = {0.0, 0.0};
      for (std::size_t k = 0; k < inWidth; ++k) in -= pairForce[incoming[i * inWidth + k]];
      Vec2 sum = {0.0, 0.0};
      for (std::size_t k = 0; k < ownWidth; ++k) sum += pairForce[own[i * ownWidth + k]];
      force[i] = in + sum;
    }
  }

  const model::Walls& walls = system_.walls();
  for (std::size_t e = w.wallGrains.from(lo), end = w.wallGrains.from(hi); e < end; ++e) {
    const std::uint32_t i = w.wallGrains.grain[e];
    double fx;
    if (walls.force(law, x[i], vx[i], radius[i], mass[i], fx)) force[i][0] += fx;
  }

  if (system_.baseType() == BaseType::ImmobileRow) {
    const Vec2* const baseForce = reinterpret_cast<const Vec2*>(w.baseForce.data());
    for (std::size_t e = w.baseGrain.from(lo), end = w.baseGrain.from(hi); e < end; ++e)
      force[w.baseGrain.grain[e]] += baseForce[e];
  } else {
    const model::CosineBase& base = system_.cosineBase();
    for (std::size_t e = w.floorGrains.from(lo), end = w.floorGrains.from(hi); e < end; ++e) {
      const std::uint32_t i = w.floorGrains.grain[e];
      double fy;
      if (base.floorForce(law, h[i], vy[i], radius[i], mass[i], fy)) force[i][1] += fy;
    }
    for (std::size_t e = w.bandGrains.from(lo), end = w.bandGrains.from(hi); e < end; ++e) {
      const std::uint32_t i = w.bandGrains.grain[e];
      double fx, fy;
      if (!base.corrugationForce(x[i], h[i], fx, fy)) continue;
      force[i][0] += fx;
      force[i][1] += fy;
    }
  }
}

void ForceEngine::raise(double t, const double* y, const double* acc, unsigned faults) const {
  if (faults == 0) return;
  if ((faults & (kPairOverlap | kBaseOverlap)) != 0) throwOverlap(t, y, faults);
  if ((faults & kNonFinite) == 0) return;
  const std::size_t n = grainCount();
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(acc[i]) || !std::isfinite(acc[n + i]))
      throw NumericalError("non-finite force", t, i);
  }
}

void ForceEngine::throwOverlap(double t, const double* y, unsigned faults) const {
  const std::size_t n = grainCount();
  const double* x = y;
  const double* h = y + n;
  const double minFraction = system_.minContactFraction();
  const std::vector<double>& radius = system_.radius();
  const detail::ContactLists& w = *lists_;
  if (faults & kPairOverlap) {
    const std::uint32_t* first = neighbours_.first();
    const std::uint32_t* second = neighbours_.second();
    for (std::size_t p = 0; p < neighbours_.pairCount(); ++p) {
      const std::uint32_t i = first[p], j = second[p];
      const double contact = radius[i] + radius[j];
      const double dist = std::hypot(x[i] - x[j], h[i] - h[j]);
      if (dist < contact && dist < minFraction * contact)
        throw NumericalError("pair overlap past the model's safe core (grains " + std::to_string(i) +
                                 " and " + std::to_string(j) + ", distance " +
                                 std::to_string(dist / contact) + " of contact)",
                             t, i);
    }
  }
  if (faults & kBaseOverlap) {
    const model::BaseRow& row = system_.baseRow();
    for (std::size_t e = 0; e < w.baseGrain.grain.size(); ++e) {
      const std::uint32_t i = w.baseGrain.grain[e];
      const double contact = radius[i] + row.radius();
      const double dist = std::hypot(x[i] - row.x()[w.baseIndex[e]], h[i]);
      if (dist < contact && dist < minFraction * contact)
        throw NumericalError("overlap with the base past the model's safe core", t, i);
    }
  }
}

template <class Law>
double ForceEngine::elasticEnergy(const Law& law, const double* y) {
  const std::size_t n = grainCount();
  const double* x = y;
  const double* h = y + n;
  const std::vector<double>& radius = system_.radius();
  double e = 0.0;
  neighbours_.update(x, h, n);
  for (std::size_t p = 0; p < neighbours_.pairCount(); ++p) {
    const std::uint32_t i = neighbours_.first()[p], j = neighbours_.second()[p];
    const double contact = radius[i] + radius[j];
    const double d = std::hypot(x[i] - x[j], h[i] - h[j]);
    if (d < contact) e += law.energy(d, contact);
  }
  const model::Walls& walls = system_.walls();
  for (std::size_t i = 0; i < n; ++i) {
    double wall;
    if (walls.energy(law, x[i], radius[i], wall)) e += wall;
  }
  if (system_.baseType() == BaseType::ImmobileRow) {
    const model::BaseRow& row = system_.baseRow();
    for (std::size_t i = 0; i < n; ++i) row.addEnergy(law, x[i], h[i], radius[i], e);
  } else {
    const model::CosineBase& base = system_.cosineBase();
    for (std::size_t i = 0; i < n; ++i) {
      double part;
      if (base.floorEnergy(law, h[i], radius[i], part)) e += part;
      if (base.corrugationEnergy(x[i], h[i], part)) e += part;
    }
  }
  return e;
}

double ForceEngine::potentialEnergy(const double* y) {
  const std::size_t n = grainCount();
  double e = system_.withLaw([&](const auto& law) { return elasticEnergy(law, y); });
  if (friction_) e += friction_->springEnergy(y);
  const std::vector<double>& mass = system_.mass();
  const double gx = system_.gravityX(), gy = system_.gravityY();
  for (std::size_t i = 0; i < n; ++i) e -= mass[i] * (gx * y[i] + gy * y[n + i]);
  return e;
}

}  // namespace grainpile::engine
