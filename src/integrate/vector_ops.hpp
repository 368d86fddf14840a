#pragma once
/**
 * Serial N_Vector operations compiled with the project's flags.
 *
 * Debian's SUNDIALS 6.4.1 is built without optimisation: its serial vector operations cost
 * several force evaluations per ERKStep step. installVectorOps() points the operations table
 * of a serial N_Vector (and so of every clone ARKODE makes of it) at the functions below,
 * fused operations included. What ERKStep 6.4 calls per step, counted on the bench pile
 * with DORMAND_PRINCE_7_4_5: 8 N_VLinearCombination (6 stages, solution, embedding), 5
 * N_VScale (copies: the step, the first-same-as-last stage, the Hermite interpolant), 1
 * N_VLinearSum and 2 N_VWrmsNorm (error test, and arkEvolve's "too much accuracy" check);
 * the others are supplied for completeness where they run per element. The combinations
 * run at 129-162 GB/s (from L2: a 4784-double vector does not fit in L1; bench
 * BM_LinearCombination), about 12 us per step on the bench pile.
 *
 * Results: every element-wise operation gives bitwise what the stock serial one gives (the
 * same special cases, the same operation order per element; N_VLinearCombination drops
 * terms with a zero coefficient, which changes at most the sign of a zero). The weighted
 * norms are summed in 16 fixed partial sums instead of in index order: about 10 times
 * faster, and equal to the stock norms to a few ulps. Step-size decisions that sit on a
 * knife edge can therefore differ from a stock run, after which trajectories differ at
 * the level of the tolerance; runs with the same operations are reproducible bitwise.
 *
 * errorWeights() computes ARKODE's error weights in one pass (ERKStepWFtolerances) instead
 * of the four operations ARKODE's own weight function spends.
 */
#include <sundials/sundials_nvector.h>

namespace grainpile::integrate::detail {

/// Replaces the per-element operations of the serial vector v by the project's.
/// @pre v is an N_Vector of the serial implementation (SUNDIALS_NVEC_SERIAL)
void installVectorOps(N_Vector v);

/// w_i = 1 / (rtol |y_i| + atol_i), rounded as the stock N_VAbs, N_VLinearSum and N_VInv
/// round it. @return false if some rtol |y_i| + atol_i is not > 0 (w is then unusable)
/// @pre y and w serial, of length n = atol.size()
bool errorWeights(double rtol, N_Vector y, const double* atol, N_Vector w);

}  // namespace grainpile::integrate::detail
