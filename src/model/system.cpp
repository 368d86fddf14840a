#include "grainpile/model/system.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <sstream>
#include <vector>

#include "grainpile/core/error.hpp"
#include "../core/simd_clones.hpp"
#include "helper_thread.hpp"


namespace grainpile::model {

namespace {
constexpr double kStandardGravity = 9.81;
constexpr const char* kBlowUpHint = "try a smaller integrator.dt (verlet) or a tighter integrator.rtol (arkode)";
constexpr double kFiniteMax = std::numeric_limits<double>::max();
}  // namespace

// External linkage on purpose (simd_clones.hpp).
namespace kernels {

/// A force (x, y) as one 16-byte vector (GCC vector extension): the sums onto grains move
/// both components with one instruction. May alias double (read and written as both).
typedef double Vec2 __attribute__((vector_size(16), __may_alias__));

/// Nonzero if any position or velocity is not finite or a grain is outside [lo, hi] in x or
/// below lo in y.
GRAINPILE_CLONES long stateFlags(const double* x, const double* h, const double* vx,
                                 const double* vy, std::size_t n, double lo, double hi) {
  long bad = 0;
#pragma omp simd reduction(| : bad)
  for (std::size_t i = 0; i < n; ++i) {
    bad |= long(!(std::fabs(x[i]) <= kFiniteMax)) | long(!(std::fabs(h[i]) <= kFiniteMax)) |
           long(!(std::fabs(vx[i]) <= kFiniteMax)) | long(!(std::fabs(vy[i]) <= kFiniteMax)) |
           long(x[i] < lo) | long(x[i] > hi) | long(h[i] < lo);
  }
  return bad;
}

/// a = f / m + g - drag v, f interleaved (x, y per grain); nonzero if any a is not finite.
GRAINPILE_CLONES long finishAccelerations(double* ax, double* ay, const double* f,
                                          const double* vx, const double* vy,
                                          const double* invMass, std::size_t n, double gx,
                                          double gy, double drag) {
  long bad = 0;
#pragma omp simd reduction(| : bad)
  for (std::size_t i = 0; i < n; ++i) {
    ax[i] = f[2 * i] * invMass[i] + gx - drag * vx[i];
    ay[i] = f[2 * i + 1] * invMass[i] + gy - drag * vy[i];
    bad |= long(!(std::fabs(ax[i]) <= kFiniteMax)) | long(!(std::fabs(ay[i]) <= kFiniteMax));
  }
  return bad;
}

}  // namespace kernels

/// A run of grains [lo, hi) and the slices of the candidate lists that belong to it (the
/// lists are sorted by grain): walls, base-row pairs, floor and corrugation band.
struct System::Share {
  std::size_t lo = 0, hi = 0;
  std::size_t wallLo = 0, wallHi = 0, baseLo = 0, baseHi = 0;
  std::size_t floorLo = 0, floorHi = 0, bandLo = 0, bandHi = 0;
};

/// Scratch space of the force loop, sized at neighbour-list builds (no allocation per call).
struct System::Workspace {
  std::size_t builtAt = std::size_t(-1);  ///< neighbour-list build the lists belong to
  /// Per grain: the force (x, y) summed so far [N]. Components interleaved, so that one
  /// 16-byte operation updates both.
  std::vector<double> force;
  std::vector<double> pairForce;  ///< per listed pair, interleaved: force on the first grain [N]
  /// The sums onto the grains, as fixed-width index rows (so that their loops have fixed trip
  /// counts, which the branch predictor follows): grain i sums the pair forces
  /// pairForce[own[i * ownWidth + k]], k < ownWidth (its own row, first grain i), and
  /// subtracts pairForce[incoming[i * incomingWidth + k]] (the pairs it is second in, in
  /// increasing pair order). Rows are padded with the index of a zero entry past the pairs.
  /// The padding changes no bit: subtracting +0 leaves any value as it is, and adding +0
  /// leaves any sum started at +0 as it is (such a sum is never -0).
  std::size_t ownWidth = 0, incomingWidth = 0;
  std::vector<std::uint32_t> own, incoming, rowCount;
  /// Immobile-row base: candidate (grain, base grain) pairs sorted by grain, their forces.
  std::vector<std::uint32_t> baseGrain, baseIndex;
  std::vector<double> baseForce;  ///< per candidate pair, interleaved [N]
  /// Grains that may touch a side wall; cosine base: the floor and the corrugation band.
  std::vector<std::uint32_t> wallGrains, floorGrains, bandGrains;
  /// numerics.threads = 2: the runs of grains of each thread (splitGrains()).
  std::vector<Share> runs[2];
};

System::System(const ModelParams& params, const Pile& pile)
    : params_(params),
      boxWidth_(pile.boxWidth),
      bottomLayerHeight_(pile.bottomLayerHeight),
      sigma_(2 * params.grain.radius),
      radius_(pile.radius),
      mass_(pile.mass),
      baseX_(pile.baseX),
      baseRadius_(params.grain.radius) {
  params_.validate();
  if (radius_.size() < 3) throw ConfigError("pile: at least 3 grains are needed");
  invMass_.resize(mass_.size());
  for (std::size_t i = 0; i < mass_.size(); ++i) invMass_[i] = 1.0 / mass_[i];
  if (params_.type == ModelType::A) {
    exp6_ = std::make_unique<Exp6Law>(params_.exp6.epsilon, params_.exp6.alpha);
  } else {
    const HertzParams& h = params_.hertz;
    const double meff = 0.5 * params_.grain.mass;
    const double g = params_.gravity > 0 ? params_.gravity : kStandardGravity;
    const double vRef = h.referenceSpeed > 0 ? h.referenceSpeed : std::sqrt(g * sigma_);
    const double gamma = h.tsujiDamping ? 0.0
                                        : calibrateHertzDampingRate(h.normalStiffness, meff, vRef,
                                                                    h.restitution);
    const double a = h.tsujiDamping ? calibrateTsujiCoefficient(h.restitution) : 0.0;
    hertz_ = std::make_unique<HertzLaw>(h.normalStiffness, gamma, h.tsujiDamping, a);
  }
  const double rMax = *std::max_element(radius_.begin(), radius_.end());
  skin_ = params_.neighbourSkin * sigma_;
  minFraction_ = std::max(1.0 - params_.maxOverlapFraction, exp6_ ? exp6_->coreFraction() : 0.0);
  neighbours_ = std::make_unique<NeighbourList>(2 * rMax, skin_);
  work_ = std::make_unique<Workspace>();
  uniform_ = std::all_of(radius_.begin(), radius_.end(), [&](double r) { return r == radius_[0]; }) &&
             std::all_of(mass_.begin(), mass_.end(), [&](double m) { return m == mass_[0]; });
  if (params_.threads == 2) helper_ = std::make_unique<detail::HelperThread>();
  setTilt(0.0);
  setDragRate(params_.settlingDragRate);
}

void System::setTilt(double theta) {
  requireParam(std::isfinite(theta) && std::fabs(theta) < 0.5 * M_PI, "System::setTilt theta", theta,
               "in (-pi/2, pi/2) rad");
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

void System::checkState(double t, const double* y) const {
  const std::size_t n = grainCount();
  const double* x = y;
  const double* h = y + n;
  const double* vx = y + 2 * n;
  const double* vy = y + 3 * n;
  // One branch-free pass for the common case; the slow loop below names the grain.
  if (kernels::stateFlags(x, h, vx, vy, n, -sigma_, boxWidth_ + sigma_) == 0) return;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(h[i]) || !std::isfinite(vx[i]) || !std::isfinite(vy[i]))
      throw NumericalError("non-finite position or velocity", t, i, kBlowUpHint);
    if (x[i] < -sigma_ || x[i] > boxWidth_ + sigma_ || h[i] < -sigma_)
      throw NumericalError("grain left the box", t, i, kBlowUpHint);
  }
}

System::~System() = default;

void System::refreshContactLists(const double* x, const double* h) const {
  // Built from the positions of the neighbour-list build: until the next build no grain
  // moves more than skin/2 from them, so a grain missing here cannot be in contact.
  Workspace& w = *work_;
  const std::size_t n = grainCount();
  w.builtAt = neighbours_->rebuilds();
  w.force.resize(2 * n);
  {
    const std::size_t pairs = neighbours_->pairCount();
    const std::uint32_t* offsets = neighbours_->offsets();
    const std::uint32_t* second = neighbours_->second();
    const auto zero = std::uint32_t(pairs);
    w.pairForce.assign(2 * (pairs + 1), 0.0);  // entry `pairs`: the zero the rows pad with
    std::vector<std::uint32_t>& count = w.rowCount;
    count.assign(n, 0);
    for (std::size_t p = 0; p < pairs; ++p) ++count[second[p]];
    w.ownWidth = 0;
    for (std::size_t i = 0; i < n; ++i) w.ownWidth = std::max<std::size_t>(w.ownWidth, offsets[i + 1] - offsets[i]);
    w.incomingWidth = n > 0 ? *std::max_element(count.begin(), count.end()) : 0;
    w.own.assign(n * w.ownWidth, zero);
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t p = offsets[i]; p < offsets[i + 1]; ++p) w.own[i * w.ownWidth + (p - offsets[i])] = p;
    w.incoming.assign(n * w.incomingWidth, zero);
    count.assign(n, 0);
    for (std::size_t p = 0; p < pairs; ++p) {
      const std::uint32_t j = second[p];
      w.incoming[j * w.incomingWidth + count[j]++] = std::uint32_t(p);
    }
  }
  w.wallGrains.clear();
  w.baseGrain.clear();
  w.baseIndex.clear();
  w.floorGrains.clear();
  w.bandGrains.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const double r = radius_[i];
    if (x[i] < r + skin_ || x[i] > boxWidth_ - r - skin_) w.wallGrains.push_back(std::uint32_t(i));
  }
  if (params_.base.type == BaseType::ImmobileRow) {
    const double spacing = sigma_;
    const long nb = long(baseX_.size());
    for (std::size_t i = 0; i < n; ++i) {
      const double reach = radius_[i] + baseRadius_ + skin_;
      if (h[i] >= reach) continue;
      const long lo = std::max(0L, long(std::floor((x[i] - reach) / spacing)));
      const long hi = std::min(nb - 1, long(std::ceil((x[i] + reach) / spacing)));
      for (long b = lo; b <= hi; ++b) {
        if (std::hypot(x[i] - baseX_[std::size_t(b)], h[i]) >= reach) continue;
        w.baseGrain.push_back(std::uint32_t(i));
        w.baseIndex.push_back(std::uint32_t(b));
      }
    }
    w.baseForce.resize(2 * w.baseGrain.size());
  } else {
    const double floorY = bottomLayerHeight_ - params_.grain.radius;
    const double bandTop = bottomLayerHeight_ + 0.5 * sigma_;
    for (std::size_t i = 0; i < n; ++i) {
      if (h[i] - floorY < radius_[i] + skin_) w.floorGrains.push_back(std::uint32_t(i));
      if (h[i] < bandTop + skin_) w.bandGrains.push_back(std::uint32_t(i));
    }
  }
  if (helper_) splitGrains(x);
}

namespace {

/// More runs than this per thread (grains not numbered along x): split by index instead.
constexpr std::size_t kMaxRuns = 64;

/// The slice [lo, hi) of a list of grains sorted by grain that holds grains lo .. hi - 1.
void slice(const std::vector<std::uint32_t>& list, std::size_t lo, std::size_t hi,
           std::size_t& from, std::size_t& to) {
  from = std::size_t(std::lower_bound(list.begin(), list.end(), std::uint32_t(lo)) - list.begin());
  to = std::size_t(std::lower_bound(list.begin(), list.end(), std::uint32_t(hi)) - list.begin());
}

}  // namespace

void System::splitByIndex() const {
  Workspace& w = *work_;
  for (auto& r : w.runs) r.clear();
  Share a, b;
  a.hi = b.lo = grainCount() / 2;
  b.hi = grainCount();
  w.runs[0].push_back(a);
  w.runs[1].push_back(b);
}

void System::syncContactLists() const {
  if (neighbours_->valid(grainCount()) && work_->builtAt != neighbours_->rebuilds())
    refreshContactLists(neighbours_->refX(), neighbours_->refY());
}

void System::splitGrains(const double* x) const {
  // Grains left of the median x to thread 0, the others to thread 1, in runs of consecutive
  // indices: one run per thread for a pile numbered along x (pile.order = "x"), two per layer
  // for one numbered layer by layer. Only the few pairs across the median then join grains
  // of different threads.
  Workspace& w = *work_;
  const std::size_t n = grainCount();
  std::vector<double> sorted(x, x + n);
  std::nth_element(sorted.begin(), sorted.begin() + long(n / 2), sorted.end());
  const double median = sorted[n / 2];
  for (auto& r : w.runs) r.clear();
  for (std::size_t i = 0; i < n;) {
    const int owner = x[i] < median ? 0 : 1;
    std::size_t end = i + 1;
    while (end < n && (x[end] < median ? 0 : 1) == owner) ++end;
    Share share;
    share.lo = i;
    share.hi = end;
    w.runs[owner].push_back(share);
    i = end;
  }
  if (w.runs[0].size() > kMaxRuns || w.runs[1].size() > kMaxRuns || w.runs[0].empty() ||
      w.runs[1].empty())
    splitByIndex();
  for (auto& runs : w.runs)
    for (Share& r : runs) {
      slice(w.wallGrains, r.lo, r.hi, r.wallLo, r.wallHi);
      slice(w.baseGrain, r.lo, r.hi, r.baseLo, r.baseHi);
      slice(w.floorGrains, r.lo, r.hi, r.floorLo, r.floorHi);
      slice(w.bandGrains, r.lo, r.hi, r.bandLo, r.bandHi);
    }
}

// External linkage on purpose (simd_clones.hpp).
namespace kernels {


/// What the pair loops read. Pointers index grains (x, h, vx, vy, radius, mass) or pairs.
struct LoopData {
  const std::uint32_t* first;   ///< grain pairs: first grain; base pairs: the grain
  const std::uint32_t* second;  ///< grain pairs: second grain; base pairs: the base grain
  std::size_t count;
  const double *x, *h, *vx, *vy, *radius, *mass;
  const double* baseX;
  double baseRadius;
  double uniformContact, uniformMeff;  ///< used when the pile is monodisperse
  double minFraction;                  ///< closer than this fraction of contact: blow-up
  double* out;  ///< per pair, interleaved (x, y): force on the first grain [N]
};

/**
 * Normal force of every listed grain pair (Base = false) or grain/base-row pair (true),
 * written per pair; zero for pairs not in contact. No branch on the contact test (a
 * select), so the loop vectorises. Returns nonzero if a pair in contact is closer than
 * minFraction of its contact distance.
 */
template <class Law, bool Uniform, bool Base>
[[gnu::always_inline]] inline int pairLoop(const Law& law, const LoopData& d) {
  // Everything in locals: the loop then provably reads nothing that it writes.
  const std::uint32_t* const first = d.first;
  const std::uint32_t* const second = d.second;
  const double *const x = d.x, *const h = d.h, *const vx = d.vx, *const vy = d.vy;
  const double *const radius = d.radius, *const mass = d.mass, *const baseX = d.baseX;
  const double baseRadius = d.baseRadius, minFraction = d.minFraction;
  const double uniformContact = d.uniformContact, uniformMeff = d.uniformMeff;
  const double uniformInv = 1.0 / uniformContact;
  double* const out = d.out;
  const std::size_t count = d.count;
  int bad = 0;
#pragma omp simd reduction(| : bad)
  for (std::size_t p = 0; p < count; ++p) {
    const std::uint32_t i = first[p], j = second[p];
    const double dx = Base ? x[i] - baseX[j] : x[i] - x[j];
    const double dy = Base ? h[i] : h[i] - h[j];
    const double contact =
        Uniform ? uniformContact : (Base ? radius[i] + baseRadius : radius[i] + radius[j]);
    const double invContact = Uniform ? uniformInv : 1.0 / contact;
    const double d2 = dx * dx + dy * dy;
    const bool touching = d2 < contact * contact;
    const double dist = std::sqrt(d2);
    const double invD = 1.0 / dist;
    const double nx = dx * invD, ny = dy * invD;
    double vn = 0.0, meff = 0.0;
    if constexpr (Law::kVelocityDependent) {
      if constexpr (Base) {
        vn = vx[i] * nx + vy[i] * ny;
        meff = Uniform ? uniformMeff : mass[i];
      } else {
        vn = (vx[i] - vx[j]) * nx + (vy[i] - vy[j]) * ny;
        meff = Uniform ? uniformMeff : mass[i] * mass[j] / (mass[i] + mass[j]);
      }
    }
    const double fn = law.force(dist, invD, contact, invContact, vn, meff);
    bad |= int(touching) & int(dist < minFraction * contact);
    out[2 * p] = touching ? fn * nx : 0.0;
    out[2 * p + 1] = touching ? fn * ny : 0.0;
  }
  return bad;
}


GRAINPILE_CLONES int exp6Pairs(const Exp6Law& law, const LoopData& d, bool uniform, bool base) {
  if (base) return uniform ? pairLoop<Exp6Law, true, true>(law, d) : pairLoop<Exp6Law, false, true>(law, d);
  return uniform ? pairLoop<Exp6Law, true, false>(law, d) : pairLoop<Exp6Law, false, false>(law, d);
}

/// The Hertz law with its damping form fixed at compile time.
template <bool Tsuji>
struct HertzAs {
  const HertzLaw& law;
  static constexpr bool kVelocityDependent = HertzLaw::kVelocityDependent;
  double force(double d, double, double sigma, double, double vn, double meff) const {
    return law.forceAs<Tsuji>(d, sigma, vn, meff);
  }
};

template <bool Tsuji>
[[gnu::always_inline]] inline int hertzLoops(const HertzLaw& law, const LoopData& d, bool uniform,
                                             bool base) {
  const HertzAs<Tsuji> as{law};
  if (base) return uniform ? pairLoop<HertzAs<Tsuji>, true, true>(as, d) : pairLoop<HertzAs<Tsuji>, false, true>(as, d);
  return uniform ? pairLoop<HertzAs<Tsuji>, true, false>(as, d) : pairLoop<HertzAs<Tsuji>, false, false>(as, d);
}

GRAINPILE_CLONES int hertzPairs(const HertzLaw& law, const LoopData& d, bool uniform, bool base) {
  return law.tsuji() ? hertzLoops<true>(law, d, uniform, base) : hertzLoops<false>(law, d, uniform, base);
}

int runPairs(const Exp6Law& law, const LoopData& d, bool uniform, bool base) {
  return exp6Pairs(law, d, uniform, base);
}
int runPairs(const HertzLaw& law, const LoopData& d, bool uniform, bool base) {
  return hertzPairs(law, d, uniform, base);
}

}  // namespace kernels

using kernels::LoopData;
using kernels::runPairs;

namespace {

/// The pair loop over all d.count pairs (each pair's force to its own slot).
template <class Law>
int pairForces(const Law& law, const LoopData& d, bool uniform, bool base) {
  return d.count > 0 ? runPairs(law, d, uniform, base) : 0;
}

}  // namespace

template <class Law>
int System::pairLoops(const Law& law, const double* y, const Share& s) const {
  const std::size_t n = grainCount();
  Workspace& w = *work_;
  LoopData d{};
  d.x = y;
  d.h = y + n;
  d.vx = y + 2 * n;
  d.vy = y + 3 * n;
  d.radius = radius_.data();
  d.mass = mass_.data();
  d.baseX = baseX_.data();
  d.baseRadius = baseRadius_;
  d.minFraction = minFraction_;
  // Pairs: forces per pair (the pairs of first grains lo .. hi - 1 are contiguous).
  const std::uint32_t* offsets = neighbours_->offsets();
  const std::size_t from = offsets[s.lo], to = offsets[s.hi];
  d.first = neighbours_->first() + from;
  d.second = neighbours_->second() + from;
  d.count = to - from;
  d.uniformContact = uniform_ ? 2 * radius_[0] : 1.0;
  d.uniformMeff = uniform_ ? 0.5 * mass_[0] : 0.0;
  d.out = w.pairForce.data() + 2 * from;
  int flags = pairForces(law, d, uniform_, false) != 0 ? 1 : 0;
  if (params_.base.type == BaseType::ImmobileRow) {
    d.first = w.baseGrain.data() + s.baseLo;
    d.second = w.baseIndex.data() + s.baseLo;
    d.count = s.baseHi - s.baseLo;
    d.uniformContact = uniform_ ? radius_[0] + baseRadius_ : 1.0;
    d.uniformMeff = uniform_ ? mass_[0] : 0.0;
    d.out = w.baseForce.data() + 2 * s.baseLo;
    if (pairForces(law, d, uniform_, true) != 0) flags |= 2;
  }
  return flags;
}

void System::throwOverlap(double t, const double* y, int flags) const {
  const std::size_t n = grainCount();
  const double* x = y;
  const double* h = y + n;
  const double minFraction = minFraction_;
  const Workspace& w = *work_;
  if (flags & 1) {
    const std::uint32_t* first = neighbours_->first();
    const std::uint32_t* second = neighbours_->second();
    for (std::size_t p = 0; p < neighbours_->pairCount(); ++p) {
      const std::uint32_t i = first[p], j = second[p];
      const double contact = radius_[i] + radius_[j];
      const double dist = std::hypot(x[i] - x[j], h[i] - h[j]);
      if (dist < contact && dist < minFraction * contact)
        throw NumericalError("pair overlap past the model's safe core (grains " + std::to_string(i) +
                                 " and " + std::to_string(j) + ", distance " +
                                 std::to_string(dist / contact) + " of contact)",
                             t, i, kBlowUpHint);
    }
  }
  if (flags & 2) {
    for (std::size_t e = 0; e < w.baseGrain.size(); ++e) {
      const std::uint32_t i = w.baseGrain[e];
      const double contact = radius_[i] + baseRadius_;
      const double dist = std::hypot(x[i] - baseX_[w.baseIndex[e]], h[i]);
      if (dist < contact && dist < minFraction * contact)
        throw NumericalError("overlap with the base past the model's safe core", t, i, kBlowUpHint);
    }
  }
}

template <class Law>
void System::sumForces(const Law& law, const double* y, const Share& s) const {
  const std::size_t n = grainCount();
  const double* x = y;
  const double* h = y + n;
  const double* vx = y + 2 * n;
  const double* vy = y + 3 * n;
  Workspace& w = *work_;
  kernels::Vec2* const force = reinterpret_cast<kernels::Vec2*>(w.force.data());
  {
    // Grain i: minus the forces of the pairs it is second in, in pair order, plus the sum
    // over its own row. The same operations in the same order as accumulating
    // force[second] -= f pair by pair and then force[i] += (row sum), so the same bits; but
    // each grain's sums are independent, with no store to reload.
    const std::size_t ownWidth = w.ownWidth, inWidth = w.incomingWidth;
    const std::uint32_t* own = w.own.data();
    const std::uint32_t* incoming = w.incoming.data();
    const kernels::Vec2* const pairForce = reinterpret_cast<const kernels::Vec2*>(w.pairForce.data());
    for (std::size_t i = s.lo; i < s.hi; ++i) {
      kernels::Vec2 in = {0.0, 0.0};
      for (std::size_t k = 0; k < inWidth; ++k) in -= pairForce[incoming[i * inWidth + k]];
      kernels::Vec2 sum = {0.0, 0.0};
      for (std::size_t k = 0; k < ownWidth; ++k) sum += pairForce[own[i * ownWidth + k]];
      force[i] = in + sum;
    }
  }

  // Side walls: mirror images, with the eta hysteresis while moving away.
  const double keep = 1.0 - params_.wallEta;
  for (std::size_t e = s.wallLo; e < s.wallHi; ++e) {
    const std::uint32_t i = w.wallGrains[e];
    const double r = radius_[i];
    if (x[i] < r) {
      double fn = law.force(2 * x[i], 2 * r, 2 * vx[i], 0.5 * mass_[i]);
      if (vx[i] > 0) fn *= keep;
      force[i][0] += fn;
    } else if (x[i] > boxWidth_ - r) {
      double fn = law.force(2 * (boxWidth_ - x[i]), 2 * r, -2 * vx[i], 0.5 * mass_[i]);
      if (vx[i] < 0) fn *= keep;
      force[i][0] -= fn;
    }
  }

  // Base.
  if (params_.base.type == BaseType::ImmobileRow) {
    const kernels::Vec2* const baseForce = reinterpret_cast<const kernels::Vec2*>(w.baseForce.data());
    for (std::size_t e = s.baseLo; e < s.baseHi; ++e) force[w.baseGrain[e]] += baseForce[e];
  } else {
    const double v0 = params_.base.cosineAmplitude;
    const double k = 2 * M_PI / sigma_;
    const double yb = bottomLayerHeight_;
    const double band = 0.5 * sigma_;
    const double floorY = yb - params_.grain.radius;
    for (std::size_t e = s.floorLo; e < s.floorHi; ++e) {
      const std::uint32_t i = w.floorGrains[e];
      const double r = radius_[i];
      if (h[i] - floorY < r) {
        const double fn = law.force(2 * (h[i] - floorY), 2 * r, 2 * vy[i], 0.5 * mass_[i]);
        force[i][1] += fn;
      }
    }
    for (std::size_t e = s.bandLo; e < s.bandHi; ++e) {
      const std::uint32_t i = w.bandGrains[e];
      if (h[i] >= yb + band) continue;
      const double phase = k * (x[i] - params_.grain.radius);
      double wgt = 1.0, dw = 0.0;
      if (h[i] > yb) {
        const double u = (h[i] - yb) / band;
        wgt = 1 - 3 * u * u + 2 * u * u * u;
        dw = (-6 * u + 6 * u * u) / band;
      }
      force[i][0] -= v0 * k * std::sin(phase) * wgt;
      force[i][1] -= v0 * (1 - std::cos(phase)) * dw;
    }
  }
}

template <class Law>
void System::accumulate(const Law& law, double t, const double* y) const {
  const std::size_t n = grainCount();
  neighbours_->update(y, y + n, n);
  syncContactLists();
  const Workspace& w = *work_;
  Share all;
  all.hi = n;
  all.wallHi = w.wallGrains.size();
  all.baseHi = w.baseGrain.size();
  all.floorHi = w.floorGrains.size();
  all.bandHi = w.bandGrains.size();
  const int flags = pairLoops(law, y, all);
  if (flags != 0) throwOverlap(t, y, flags);
  sumForces(law, y, all);
}

template <class Law>
void System::evaluateSplit(const Law& law, double t, double* y, double* acc,
                           const GrainWork& work) const {
  const std::size_t n = grainCount();
  const double* x = y;
  const double* h = y + n;
  const double* vx = y + 2 * n;
  const double* vy = y + 3 * n;
  Workspace& w = *work_;
  // The list may have been rebuilt by another call (energies, or accelerations()).
  syncContactLists();
  if (w.runs[0].empty() && w.runs[1].empty()) splitByIndex();  // before the first build
  struct alignas(64) Flags {
    long state = 0;  ///< a grain moved beyond skin/2, or the state fails checkState()
    int overlap = 0;  ///< pairLoops() flags
    long accel = 0;   ///< a non-finite acceleration
  };
  Flags flags[2];
  std::exception_ptr failure;
  const double lo = -sigma_, hi = boxWidth_ + sigma_;
  // 1: drift, then the state checks and the neighbour-list test, per thread.
  const auto drift = [&](int c) {
    Flags& f = flags[c];
    const bool listed = neighbours_->valid(n);
    for (const Share& r : w.runs[c]) {
      work.before(r.lo, r.hi);
      const std::size_t m = r.hi - r.lo;
      f.state |= kernels::stateFlags(x + r.lo, h + r.lo, vx + r.lo, vy + r.lo, m, lo, hi);
      f.state |= long(!listed || neighbours_->movedBeyond(x, h, r.lo, r.hi));
    }
  };
  // 2 (the calling thread alone): the checks that name a grain and a new neighbour list if
  // a test fired, then the caller's work on the whole state (work.serial()).
  const auto rebuild = [&](int) {
    try {
      if ((flags[0].state | flags[1].state) != 0) {
        checkState(t, y);
        neighbours_->update(x, h, n);
        syncContactLists();
      }
      work.serial();
    } catch (...) {
      failure = std::current_exception();
    }
  };
  // 3: pair forces of the thread's grains' rows and base-row pairs.
  const auto pairs = [&](int c) {
    if (failure) return;
    for (const Share& r : w.runs[c]) flags[c].overlap |= pairLoops(law, y, r);
  };
  // 4: sums, accelerations and kick of the thread's grains.
  const auto finish = [&](int c) {
    if (failure || (flags[0].overlap | flags[1].overlap) != 0) return;
    const double* force = w.force.data();
    for (const Share& r : w.runs[c]) {
      sumForces(law, y, r);
      const std::size_t m = r.hi - r.lo;
      flags[c].accel |= kernels::finishAccelerations(acc + r.lo, acc + n + r.lo, force + 2 * r.lo,
                                                    vx + r.lo, vy + r.lo, invMass_.data() + r.lo,
                                                    m, gx_, gy_, drag_);
      work.after(r.lo, r.hi);
    }
  };
  const detail::HelperThread::Phase phases[] = {
      detail::HelperThread::phase(drift), detail::HelperThread::phase(rebuild, true),
      detail::HelperThread::phase(pairs), detail::HelperThread::phase(finish)};
  helper_->run(phases, 4);
  if (failure) std::rethrow_exception(failure);
  if (const int overlap = flags[0].overlap | flags[1].overlap) throwOverlap(t, y, overlap);
  if ((flags[0].accel | flags[1].accel) != 0) {
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(acc[i]) || !std::isfinite(acc[n + i]))
        throw NumericalError("non-finite force", t, i, kBlowUpHint);
    }
  }
}

namespace {

/// Calls between two timings of one against two threads, and steps timed of each.
constexpr std::uint64_t kChoicePeriod = 16384, kChoiceProbe = 64;
/// Two threads must be this much faster to be kept (a spinning helper costs a core).
constexpr double kChoiceMargin = 0.95;

double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double>& v) {
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

bool System::accelerationsSplit(double t, double* y, double* acc, const GrainWork& work) const {
  if (!helper_) return false;
  ThreadChoice& c = choice_;
  const double now = steadySeconds();
  const std::uint64_t k = c.calls++ % kChoicePeriod;
  // The time since the previous call is the previous step, taken as that call chose.
  if (k >= 1 && k <= kChoiceProbe) c.two.push_back(now - c.last);
  else if (k > kChoiceProbe && k <= 2 * kChoiceProbe) c.one.push_back(now - c.last);
  if (k == 2 * kChoiceProbe) {
    c.useTwo = median(c.two) < kChoiceMargin * median(c.one);
    c.two.clear();
    c.one.clear();
  }
  c.last = now;
  const bool two = k < kChoiceProbe || (k >= 2 * kChoiceProbe && c.useTwo);
  if (!two) return false;
  if (exp6_) evaluateSplit(*exp6_, t, y, acc, work);
  else evaluateSplit(*hertz_, t, y, acc, work);
  return true;
}

void System::accelerations(double t, const double* y, double* acc) const {
  const std::size_t n = grainCount();
  checkState(t, y);
  if (exp6_) accumulate(*exp6_, t, y);
  else accumulate(*hertz_, t, y);
  const double* vx = y + 2 * n;
  const double* vy = y + 3 * n;
  double* ax = acc;
  double* ay = acc + n;
  const double* force = work_->force.data();
  if (kernels::finishAccelerations(ax, ay, force, vx, vy, invMass_.data(), n, gx_, gy_, drag_) == 0)
    return;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(ax[i]) || !std::isfinite(ay[i]))
      throw NumericalError("non-finite force", t, i, kBlowUpHint);
  }
}

double System::kineticEnergy(const double* y) const {
  const std::size_t n = grainCount();
  double e = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double vx = y[2 * n + i], vy = y[3 * n + i];
    e += 0.5 * mass_[i] * (vx * vx + vy * vy);
  }
  return e;
}

template <class Law>
double System::elasticEnergy(const Law& law, const double* y) const {
  const std::size_t n = grainCount();
  const double* x = y;
  const double* h = y + n;
  double e = 0.0;
  neighbours_->update(x, h, n);
  for (std::size_t p = 0; p < neighbours_->pairCount(); ++p) {
    const std::uint32_t i = neighbours_->first()[p], j = neighbours_->second()[p];
    const double contact = radius_[i] + radius_[j];
    const double d = std::hypot(x[i] - x[j], h[i] - h[j]);
    if (d < contact) e += law.energy(d, contact);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double r = radius_[i];
    if (x[i] < r) e += 0.5 * law.energy(2 * x[i], 2 * r);
    else if (x[i] > boxWidth_ - r) e += 0.5 * law.energy(2 * (boxWidth_ - x[i]), 2 * r);
  }
  if (params_.base.type == BaseType::ImmobileRow) {
    for (std::size_t i = 0; i < n; ++i) {
      const double contact = radius_[i] + baseRadius_;
      if (h[i] >= contact) continue;
      for (double bx : baseX_) {
        const double d = std::hypot(x[i] - bx, h[i]);
        if (d < contact) e += law.energy(d, contact);
      }
    }
  } else {
    const double v0 = params_.base.cosineAmplitude;
    const double yb = bottomLayerHeight_;
    const double band = 0.5 * sigma_;
    const double floorY = yb - params_.grain.radius;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = radius_[i];
      if (h[i] - floorY < r) e += 0.5 * law.energy(2 * (h[i] - floorY), 2 * r);
      if (h[i] >= yb + band) continue;
      double w = 1.0;
      if (h[i] > yb) {
        const double u = (h[i] - yb) / band;
        w = 1 - 3 * u * u + 2 * u * u * u;
      }
      e += v0 * (1 - std::cos(2 * M_PI / sigma_ * (x[i] - params_.grain.radius))) * w;
    }
  }
  return e;
}

double System::potentialEnergy(const double* y) const {
  const std::size_t n = grainCount();
  double e = exp6_ ? elasticEnergy(*exp6_, y) : elasticEnergy(*hertz_, y);
  for (std::size_t i = 0; i < n; ++i) e -= mass_[i] * (gx_ * y[i] + gy_ * y[n + i]);
  return e;
}

double System::lowestPotentialEnergy() const {
  // -m (gx x + gy y) over x in [-sigma, L + sigma], y >= -sigma (gy <= 0 for |tilt| < 90 deg).
  const double lowX = std::min(gx_ * sigma_, -gx_ * (boxWidth_ + sigma_));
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
  throw NumericalError(out.str(), t, fastest, kBlowUpHint);
}

}  // namespace grainpile::model
