#include "grainpile/engine/neighbour_list.hpp"

#include <algorithm>
#include <cmath>

#include "../core/simd_clones.hpp"

namespace grainpile::engine {

namespace {
constexpr long kMaxCellsPerAxis = 4096;
}

// External linkage on purpose (simd_clones.hpp).
namespace kernels {

/// Nonzero if any grain is farther than sqrt(limit2) from its reference position.
GRAINPILE_CLONES long movedBeyond(const double* x, const double* y, const double* rx,
                                  const double* ry, std::size_t n, double limit2) {
  long moved = 0;
#pragma omp simd reduction(| : moved)
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = x[i] - rx[i], dy = y[i] - ry[i];
    moved |= long(dx * dx + dy * dy > limit2);
  }
  return moved;
}

}  // namespace kernels

NeighbourList::NeighbourList(double cutoff, double skin) : cutoff_(cutoff), skin_(skin) {}

bool NeighbourList::movedBeyond(const double* x, const double* y, std::size_t lo,
                                std::size_t hi) const {
  return kernels::movedBeyond(x + lo, y + lo, refX_.data() + lo, refY_.data() + lo, hi - lo,
                              0.25 * skin_ * skin_) != 0;
}

bool NeighbourList::update(const double* x, const double* y, std::size_t n) {
  if (valid_ && refX_.size() == n) {
    if (kernels::movedBeyond(x, y, refX_.data(), refY_.data(), n, 0.25 * skin_ * skin_) == 0)
      return false;
  }
  rebuild(x, y, n);
  return true;
}

void NeighbourList::rebuild(const double* x, const double* y, std::size_t n) {
  refX_.assign(x, x + n);
  refY_.assign(y, y + n);
  first_.clear();
  second_.clear();
  offsets_.assign(n + 1, 0);
  valid_ = true;
  ++rebuilds_;
  if (n == 0) return;
  std::vector<std::uint32_t>& pairFirst = unsortedFirst_;
  std::vector<std::uint32_t>& pairSecond = unsortedSecond_;
  pairFirst.clear();
  pairSecond.clear();
  const double range = cutoff_ + skin_;
  const double range2 = range * range;
  // Plain variables rather than structured bindings: lambdas capture them in every compiler.
  const auto xBounds = std::minmax_element(x, x + n);
  const auto yBounds = std::minmax_element(y, y + n);
  const double xMin = *xBounds.first, xMax = *xBounds.second;
  const double yMin = *yBounds.first, yMax = *yBounds.second;
  const long nx = std::clamp(long((xMax - xMin) / range) + 1, 1L, kMaxCellsPerAxis);
  const long ny = std::clamp(long((yMax - yMin) / range) + 1, 1L, kMaxCellsPerAxis);
  auto cellIndex = [&](std::size_t i) {
    // Clamping is monotone, so grains within `range` stay in the same or adjacent cells.
    const long cx = std::clamp(long((x[i] - xMin) / range), 0L, nx - 1);
    const long cy = std::clamp(long((y[i] - yMin) / range), 0L, ny - 1);
    return std::uint32_t(cy * nx + cx);
  };
  const std::size_t cells = std::size_t(nx * ny);
  cellStart_.assign(cells + 1, 0);
  cellOf_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    cellOf_[i] = cellIndex(i);
    ++cellStart_[cellOf_[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) cellStart_[c + 1] += cellStart_[c];
  sorted_.resize(n);
  fill_.assign(cellStart_.begin(), cellStart_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) sorted_[fill_[cellOf_[i]]++] = std::uint32_t(i);
  for (long cy = 0; cy < ny; ++cy) {
    for (long cx = 0; cx < nx; ++cx) {
      const std::size_t c = std::size_t(cy * nx + cx);
      for (long oy = -1; oy <= 1; ++oy) {
        for (long ox = -1; ox <= 1; ++ox) {
          const long ncx = cx + ox, ncy = cy + oy;
          if (ncx < 0 || ncy < 0 || ncx >= nx || ncy >= ny) continue;
          const std::size_t nc = std::size_t(ncy * nx + ncx);
          if (nc < c) continue;  // each unordered cell pair once
          for (std::uint32_t a = cellStart_[c]; a < cellStart_[c + 1]; ++a) {
            const std::uint32_t i = sorted_[a];
            for (std::uint32_t b = (nc == c ? a + 1 : cellStart_[nc]); b < cellStart_[nc + 1]; ++b) {
              const std::uint32_t j = sorted_[b];
              const double dx = x[i] - x[j], dy = y[i] - y[j];
              if (dx * dx + dy * dy < range2) {
                pairFirst.push_back(std::min(i, j));
                pairSecond.push_back(std::max(i, j));
              }
            }
          }
        }
      }
    }
  }

  // Compressed rows by first grain, each row sorted by second grain.
  const std::size_t pairs = pairFirst.size();
  for (std::size_t p = 0; p < pairs; ++p) ++offsets_[pairFirst[p] + 1];
  for (std::size_t i = 0; i < n; ++i) offsets_[i + 1] += offsets_[i];
  first_.resize(pairs);
  second_.resize(pairs);
  fill_.assign(offsets_.begin(), offsets_.end() - 1);
  for (std::size_t p = 0; p < pairs; ++p) {
    const std::uint32_t slot = fill_[pairFirst[p]]++;
    first_[slot] = pairFirst[p];
    second_[slot] = pairSecond[p];
  }
  for (std::size_t i = 0; i < n; ++i) std::sort(second_.begin() + offsets_[i], second_.begin() + offsets_[i + 1]);
}

}  // namespace grainpile::engine
