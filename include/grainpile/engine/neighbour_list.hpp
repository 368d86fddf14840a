#pragma once
/**
 * Verlet neighbour list built through a cell grid. A pair (i < j) is listed when its centre
 * distance is below cutoff + skin at build time. The list is rebuilt when any grain has moved
 * more than skin / 2 from where it was at the last build, which keeps every pair closer than
 * cutoff listed for ANY positions handed to update() (trial stage states of an integrator
 * included): two grains each moved by less than skin/2 have closed in by less than skin.
 * The grid spans the grains' actual extent; cells are at least cutoff + skin wide, and the
 * grid is capped in size with the outermost cells unbounded, so a grain far away costs
 * nothing but stays correct. O(N) per build.
 * The pairs are stored sorted by (first, second), first < second, with offsets() indexing
 * the pairs of each first grain (compressed rows): pairs offsets()[i] .. offsets()[i+1] - 1
 * have first() == i. The order depends only on the positions at the build.
 */
#include <cstddef>
#include <cstdint>
#include <vector>

namespace grainpile::engine {

class NeighbourList {
 public:
  /// @param cutoff largest contact distance [m]; @param skin [m]
  NeighbourList(double cutoff, double skin);

  /// Makes the list valid for the positions x, y (n grains each). Returns true if rebuilt.
  /// @pre all positions finite
  bool update(const double* x, const double* y, std::size_t n);
  /// Forces a rebuild at the next update().
  void invalidate() { valid_ = false; }
  /// Whether update() with n grains may keep the list: built, for n grains, not invalidated.
  bool valid(std::size_t n) const { return valid_ && refX_.size() == n; }
  /// Whether any of grains lo .. hi - 1 moved more than skin/2 from the last build (the
  /// test update() makes, for a range; @pre valid(n)).
  bool movedBeyond(const double* x, const double* y, std::size_t lo, std::size_t hi) const;

  std::size_t pairCount() const { return first_.size(); }
  const std::uint32_t* first() const { return first_.data(); }
  const std::uint32_t* second() const { return second_.data(); }
  /// n + 1 offsets into the pair arrays, by first grain (valid after update()).
  const std::uint32_t* offsets() const { return offsets_.data(); }
  std::size_t rebuilds() const { return rebuilds_; }
  /// Positions at the last build (n values each).
  const double* refX() const { return refX_.data(); }
  const double* refY() const { return refY_.data(); }

 private:
  void rebuild(const double* x, const double* y, std::size_t n);
  double cutoff_, skin_;
  bool valid_ = false;
  std::size_t rebuilds_ = 0;
  std::vector<double> refX_, refY_;
  std::vector<std::uint32_t> first_, second_, offsets_;
  std::vector<std::uint32_t> cellStart_, cellOf_, sorted_, fill_, unsortedFirst_, unsortedSecond_;
};

}  // namespace grainpile::engine
