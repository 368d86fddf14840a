#include "kernels.hpp"

#include <cmath>
#include <limits>

#include "../core/simd_clones.hpp"

// External linkage on purpose (simd_clones.hpp).
namespace grainpile::engine::kernels {

namespace {
constexpr double kFiniteMax = std::numeric_limits<double>::max();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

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

/// A force in the squared form: fOverD(s, 1/contact^2) = F / d from s = 1 - d^2 / contact^2
/// (no square root, no division), and sFit, above which (closer) it is not valid.
template <class Force>
concept SquaredForm = requires(const Force& f) { f.fOverD(0.0, 0.0); f.sFit; };

/**
 * The pair loop: force(dist, 1/dist, contact, 1/contact, v_n, m_eff) of every pair, no
 * branch on the contact test (a select), so that the loop vectorises. Damped: the force
 * reads v_n and m_eff (else both are 0). Uniform: contact and m_eff are the pile's
 * constants. Base: the second index is a base disk at (baseX, 0) that does not move.
 * A SquaredForm force gives F / d from d^2 (undamped only); pairs in contact closer than its
 * sFit set kBelowFit and get NaN.
 */
template <bool Damped, bool Uniform, bool Base, class Force>
[[gnu::always_inline]] inline int pairLoop(const Force& force, const LoopData& d) {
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
  // The squared form's constants (unused otherwise).
  const double uniformInv2 = uniformInv * uniformInv;
  const double minFraction2 = minFraction * minFraction;
  const double uniformMin2 = minFraction2 * (uniformContact * uniformContact);
  const Force local = force;  // by value: its members are loop invariants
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
    if constexpr (SquaredForm<Force>) {
      static_assert(!Damped, "the squared form has no velocity");
      const double inv2 = Uniform ? uniformInv2 : invContact * invContact;
      const double min2 = Uniform ? uniformMin2 : minFraction2 * (contact * contact);
      const double s = 1.0 - d2 * inv2;
      const bool below = s > local.sFit;
      // A pair beyond the fit is marked NaN, for the caller to recompute.
      const double f = below ? kNaN : local.fOverD(s, inv2);
      bad |= (int(touching) & int(d2 < min2)) | ((int(touching) & int(below)) << 1);
      out[2 * p] = touching ? f * dx : 0.0;
      out[2 * p + 1] = touching ? f * dy : 0.0;
    } else {
      const double dist = std::sqrt(d2);
      const double invD = 1.0 / dist;
      const double nx = dx * invD, ny = dy * invD;
      double vn = 0.0, meff = 0.0;
      if constexpr (Damped) {
        if constexpr (Base) {
          vn = vx[i] * nx + vy[i] * ny;
          meff = Uniform ? uniformMeff : mass[i];
        } else {
          vn = (vx[i] - vx[j]) * nx + (vy[i] - vy[j]) * ny;
          meff = Uniform ? uniformMeff : mass[i] * mass[j] / (mass[i] + mass[j]);
        }
      }
      const double fn = local(dist, invD, contact, invContact, vn, meff);
      bad |= int(touching) & int(dist < minFraction * contact);
      out[2 * p] = touching ? fn * nx : 0.0;
      out[2 * p + 1] = touching ? fn * ny : 0.0;
    }
  }
  return bad;
}

/// pairLoop instantiated for the pile (monodisperse or not) and the pair kind.
template <bool Damped, class Force>
[[gnu::always_inline]] inline int pairLoopFor(const Force& force, const LoopData& d, bool uniform,
                                              bool base) {
  if (base)
    return uniform ? pairLoop<Damped, true, true>(force, d) : pairLoop<Damped, false, true>(force, d);
  return uniform ? pairLoop<Damped, true, false>(force, d) : pairLoop<Damped, false, false>(force, d);
}

/// The tabulated exp-6 law's near-contact polynomial in the squared form (by value: the
/// loop reads only locals; the coefficients are broadcast, no look-up).
struct Exp6Near {
  double c[model::Exp6Table::kNearDegree + 1];
  double invS, sFit;
  double fOverD(double s, double inv2) const {
    static_assert(model::Exp6Table::kNearDegree == 9);
    // Estrin's scheme (short dependency chains; Exp6Table::nearForceFactor is the same).
    const double y = s * invS;
    const double y2 = y * y, y4 = y2 * y2, y8 = y4 * y4;
    const double p01 = c[0] + c[1] * y, p23 = c[2] + c[3] * y, p45 = c[4] + c[5] * y;
    const double p67 = c[6] + c[7] * y, p89 = c[8] + c[9] * y;
    const double p03 = p01 + y2 * p23, p47 = p45 + y2 * p67;
    const double p = (p03 + y4 * p47) + y8 * p89;
    return p * s * inv2;
  }
};

/// The tabulated exp-6 law's segments in the squared form.
struct Exp6Squared {
  const double* coef;
  std::size_t n;
  double invH, top, sFit;
  double fOverD(double s, double inv2) const {
    return model::Exp6Table::evaluate(coef, n, invH, top, s) * s * inv2;
  }
};

GRAINPILE_CLONES int pairForces(const model::Exp6Law& law, const LoopData& d, bool uniform,
                                bool base) {
  if (law.tabulated()) {
    const model::Exp6Table& t = law.table();
    Exp6Near nearLaw{};
    for (int j = 0; j <= model::Exp6Table::kNearDegree; ++j) nearLaw.c[j] = t.nearCoefficients()[j];
    nearLaw.invS = t.invNearS();
    nearLaw.sFit = t.nearS();
    return pairLoopFor<false>(nearLaw, d, uniform, base);
  }
  return exactPairForces(law, d, uniform, base);
}

GRAINPILE_CLONES int tablePairForces(const model::Exp6Law& law, const LoopData& d, bool uniform,
                                     bool base) {
  const model::Exp6Table::View v = law.table().view();
  const Exp6Squared table{v.force, v.n, v.invH, v.top, v.sFit};
  return pairLoopFor<false>(table, d, uniform, base);
}

GRAINPILE_CLONES int exactPairForces(const model::Exp6Law& law, const LoopData& d, bool uniform,
                                     bool base) {
  const auto force = [&law](double dist, double invD, double contact, double invContact,
                            double vn, double meff) {
    return law.force(dist, invD, contact, invContact, vn, meff);
  };
  return pairLoopFor<model::Exp6Law::kVelocityDependent>(force, d, uniform, base);
}

GRAINPILE_CLONES int pairForces(const model::HertzLaw& law, const LoopData& d, bool uniform,
                                bool base) {
  // The damping form fixed at compile time, so that the loop holds no branch on it.
  constexpr bool kDamped = model::HertzLaw::kVelocityDependent;
  if (law.tsuji()) {
    const auto tsuji = [&law](double dist, double, double contact, double, double vn,
                              double meff) { return law.forceAs<true>(dist, contact, vn, meff); };
    return pairLoopFor<kDamped>(tsuji, d, uniform, base);
  }
  const auto dashpot = [&law](double dist, double, double contact, double, double vn,
                              double meff) { return law.forceAs<false>(dist, contact, vn, meff); };
  return pairLoopFor<kDamped>(dashpot, d, uniform, base);
}

}  // namespace grainpile::engine::kernels
