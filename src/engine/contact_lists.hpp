#pragma once
/**
 * What the force engine derives from one neighbour-list build (internal to the library):
 * the rows that sum the pair forces onto the grains, and the candidate lists of the grains
 * that may touch a side wall, a base disk, the floor or the corrugation band before the next
 * build (those within the skin of it at the build: until the next build no grain moves more
 * than skin/2 from its build position). Each candidate list is sorted by grain, with a
 * prefix index by grain, so that the entries of grains [lo, hi) are one slice.
 */
#include <cstddef>
#include <cstdint>
#include <vector>

#include "grainpile/core/grain_range.hpp"
#include "grainpile/engine/neighbour_list.hpp"
#include "grainpile/model/system.hpp"

namespace grainpile::engine::detail {

/// A list of grains sorted by grain (with repeats), and where each grain's entries start.
struct GrainList {
  std::vector<std::uint32_t> grain;
  std::vector<std::uint32_t> start;  ///< n + 1 entries: start[i] = entries of grains < i
  void clear() { grain.clear(); }
  /// Fills start for n grains (after the entries are in).
  void index(std::size_t n);
  std::size_t from(std::size_t lo) const { return start[lo]; }
};

struct ContactLists {
  static constexpr std::size_t kNoBuild = std::size_t(-1);
  std::size_t builtAt = kNoBuild;  ///< neighbour-list build the lists belong to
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
  /// Immobile-row base: candidate (grain, base disk) pairs sorted by grain, their forces.
  GrainList baseGrain;
  std::vector<std::uint32_t> baseIndex;
  std::vector<double> baseForce;  ///< per candidate pair, interleaved [N]
  /// Grains that may touch a side wall; cosine base: the floor and the corrugation band.
  GrainList wallGrains, floorGrains, bandGrains;
  /// The two parts of ForceEngine::part(), for the build partsAt.
  std::vector<GrainRange> parts[2];
  std::size_t partsAt = kNoBuild;

  /// Rebuilds everything above (but the parts) from the list's build positions.
  void refresh(const model::System& system, const NeighbourList& list, double skin);
  /// The parts from the positions x of the build (n grains), or index halves if x is null.
  void split(const double* x, std::size_t n);
};

}  // namespace grainpile::engine::detail
