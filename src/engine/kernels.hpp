#pragma once
/**
 * The vectorised loops of the force engine (internal to the library). Each is compiled for
 * AVX-512, AVX2 and the baseline instruction set (GRAINPILE_CLONES) and gives the same bits
 * in every version: IEEE +, -, *, /, sqrt only, no fused multiply-add.
 */
#include <cstddef>
#include <cstdint>

#include "grainpile/model/contact_law.hpp"

namespace grainpile::engine::kernels {

/// Nonzero if any position or velocity is not finite or a grain is outside [lo, hi] in x or
/// below lo in y (n grains from the given pointers).
long stateFlags(const double* x, const double* h, const double* vx, const double* vy,
                std::size_t n, double lo, double hi);

/// a = f / m + g - drag v, f interleaved (x, y per grain); nonzero if any a is not finite.
long finishAccelerations(double* ax, double* ay, const double* f, const double* vx,
                         const double* vy, const double* invMass, std::size_t n, double gx,
                         double gy, double drag);

/// What the pair loops read. Pointers index grains (x, h, vx, vy, radius, mass) or pairs.
struct LoopData {
  const std::uint32_t* first;   ///< grain pairs: first grain; base pairs: the grain
  const std::uint32_t* second;  ///< grain pairs: second grain; base pairs: the base disk
  std::size_t count;
  const double *x, *h, *vx, *vy, *radius, *mass;
  const double* baseX;
  double baseRadius;
  double uniformContact, uniformMeff;  ///< used when the pile is monodisperse
  double minFraction;                  ///< closer than this fraction of contact: blow-up
  double* out;  ///< per pair, interleaved (x, y): force on the first grain [N]
};

/// pairForces' result bits.
constexpr int kOverlap = 1;   ///< a pair in contact is closer than d.minFraction of contact
constexpr int kBelowFit = 2;  ///< a pair in contact is closer than the law's table reaches

/**
 * The normal force of each of the d.count pairs, grain pairs (base = false) or grain and
 * base-disk pairs (true), written per pair; zero for pairs not in contact. uniform: the pile
 * is monodisperse (d.uniformContact, d.uniformMeff hold the pairs' constants). Returns
 * kOverlap and kBelowFit bits. A tabulated Exp6Law is evaluated from its near-contact
 * polynomial (from d^2: no square root, no division, no look-up); a pair in contact closer
 * than that reaches gets NaN and the result kBelowFit: the caller recomputes those pairs
 * (tablePairForces on each, then exactPairForces on those still NaN).
 */
int pairForces(const model::Exp6Law& law, const LoopData& d, bool uniform, bool base);
int pairForces(const model::HertzLaw& law, const LoopData& d, bool uniform, bool base);
/// The exp-6 law evaluated exactly, table or not.
int exactPairForces(const model::Exp6Law& law, const LoopData& d, bool uniform, bool base);
/// A tabulated exp-6 law from its segments (the whole fitted range; pairs beyond it: NaN and
/// kBelowFit, as above).
int tablePairForces(const model::Exp6Law& law, const LoopData& d, bool uniform, bool base);

}  // namespace grainpile::engine::kernels
