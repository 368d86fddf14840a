#pragma once
/**
 * The force engine: evaluates the accelerations of a model::System (docs/physics.md) over a
 * state, for a range of grains at a time,
 *
 *   a_i = (sum_j F_ij + F_wall,i + F_base,i) / m_i + g - b v_i,   i in [lo, hi),
 *
 * and the potential energy of a state. It keeps a Verlet neighbour list (NeighbourList)
 * and, from each list build, the candidate lists of the grains that may touch a side wall,
 * a base disk, the floor or the corrugation band (those within the skin of it at the build).
 *
 * An evaluation at (t, y) runs in phases; each range phase is called for ranges that cover
 * [0, N) exactly once, and every call of a phase returns before the next phase starts:
 *   1. needsCheck(y, lo, hi)       reads only: whether the range needs the full state check
 *   2. prepare(t, y, check)        once: the state check and a list rebuild if any range
 *                                  needed it (throws NumericalError naming the grain)
 *   3. pairForces(y, lo, hi)       the forces of the pairs whose first grain is in the range
 *   4. accelerations(y, lo, hi, a) the sums onto the grains of the range, then a
 *   5. raise(t, y, a, faults)      once after phase 3 and once after 4 (or once after
 *                                  both): throws for the faults they returned
 * Calls of phases 1, 3 and 4 for disjoint ranges may run on different threads at once (they
 * write disjoint memory); prepare() and raise() run alone. The order of the phases is the
 * engine's; how the ranges are shared out is the caller's.
 * Evaluation order: the pair forces of the neighbour list are computed pair by pair
 * (vectorised), then summed onto each grain in the list's order, then the side walls and the
 * base. The accelerations of a grain depend only on the state and the positions at the last
 * list build: neither on the ranges nor on the instruction set (no fused multiply-add, no
 * library call in the loops) nor on the threads.
 * Blow-ups throw NumericalError with the cause, the time and the grain, and no hint (the
 * integrator that drives the evaluation knows what to change).
 */
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "grainpile/core/grain_range.hpp"
#include "grainpile/engine/neighbour_list.hpp"
#include "grainpile/model/system.hpp"

namespace grainpile::engine {

namespace detail {
struct ContactLists;
class Friction;
}

class ForceEngine {
 public:
  /// What phases 3 and 4 report (bits, or-ed over the ranges).
  enum Fault : unsigned {
    kPairOverlap = 1u,  ///< a grain pair closer than the model's safe core
    kBaseOverlap = 2u,  ///< a grain and base disk closer than the safe core
    kNonFinite = 4u,    ///< a non-finite acceleration
  };

  /// @param system the model; must outlive the engine (its tilt and drag are read at every
  ///   evaluation)
  explicit ForceEngine(const model::System& system);
  ~ForceEngine();
  ForceEngine(const ForceEngine&) = delete;
  ForceEngine& operator=(const ForceEngine&) = delete;

  const model::System& system() const { return system_; }
  std::size_t grainCount() const { return system_.grainCount(); }

  /**
   * All phases over [0, N) on the calling thread.
   * @param y state (State layout, 4N values used); @param acc 2N values: ax..., ay... [m/s^2]
   * @throws NumericalError on a blow-up, with the time t and the grain
   */
  void accelerations(double t, const double* y, double* acc);

  /// Phase 1: whether a position or velocity of grains [lo, hi) is not finite, a grain is
  /// outside the box, or one moved more than skin/2 since the list build (or there is none).
  bool needsCheck(const double* y, std::size_t lo, std::size_t hi) const;
  /// Phase 2: with check, the state check (@throws NumericalError) and the list update; then
  /// the candidate lists of the latest list build.
  void prepare(double t, const double* y, bool check);
  /// Phase 3: the forces of the listed pairs of first grains [lo, hi) and of their base-disk
  /// pairs; returns Fault bits.
  unsigned pairForces(const double* y, std::size_t lo, std::size_t hi);
  /// Phase 4: the accelerations of grains [lo, hi) into acc (2N values); returns Fault bits.
  unsigned accelerations(const double* y, std::size_t lo, std::size_t hi, double* acc);
  /// Phase 5, after phase 3 and again after phase 4 (or once after both): throws
  /// NumericalError for the faults (an overlap, the first in list order; else the first
  /// grain of non-finite acceleration); returns if faults is 0.
  void raise(double t, const double* y, const double* acc, unsigned faults) const;

  /**
   * The engine's split of the grains into two parts for two threads, from the positions of
   * the last list build: part 0 left of the median x, part 1 the rest, each as runs of
   * consecutive indices (one run for a pile numbered along x); by index halves before the
   * first build or when a part would need more than 64 runs. Only the few pairs across the
   * median join grains of different parts. Valid until the next prepare().
   */
  const std::vector<GrainRange>& part(int k);

  /**
   * Model C: the rates of the model components (System layout: phi' = omega,
   * omega' = torque / I, the slots' xi', 0 for the codes) into out (modelAuxCount() values),
   * from the evaluation of accelerations() at the same y just before (evaluated afresh if
   * the last one was at another buffer). Nothing for models A and B.
   */
  void modelRates(double t, const double* y, double* out);
  /**
   * Model C: the contact table's update between steps (src/engine/friction.hpp), on y in
   * place; integrators call it at their start and at every step end. Nothing for A and B.
   * @throws NumericalError when a grain's table is full
   */
  void updateContacts(double t, double* y);
  /// Model C: touching contacts that had no slot, summed over evaluations and updates.
  std::size_t lateContacts() const { return lateContacts_; }

  /// Pair, wall, base and gravitational potential energy [J] (updates the neighbour list);
  /// model C: the tangential springs' energy too.
  double potentialEnergy(const double* y);
  double totalEnergy(const double* y) { return system_.kineticEnergy(y) + potentialEnergy(y); }

  std::size_t neighbourRebuilds() const { return neighbours_.rebuilds(); }
  /// Pairs in the neighbour list as last built (listed pairs, touching or not).
  std::size_t neighbourPairs() const { return neighbours_.pairCount(); }

 private:
  template <class Law> unsigned pairForces(const Law& law, const double* y, std::size_t lo, std::size_t hi);
  template <class Law> void sumForces(const Law& law, const double* y, std::size_t lo, std::size_t hi);
  template <class Law> double elasticEnergy(const Law& law, const double* y);
  void checkState(double t, const double* y) const;
  void throwOverlap(double t, const double* y, unsigned faults) const;
  /// The candidate lists and sum rows from the neighbour list's latest build, if not yet.
  void syncLists();

  const model::System& system_;
  double skin_;
  NeighbourList neighbours_;
  std::unique_ptr<detail::ContactLists> lists_;
  std::unique_ptr<detail::Friction> friction_;  ///< model C only
  std::vector<double> torque_, slotRate_;       ///< model C: of the last evaluation
  const double* ratesOf_ = nullptr;             ///< the y of the last model C evaluation
  std::size_t lateContacts_ = 0;
};

}  // namespace grainpile::engine
