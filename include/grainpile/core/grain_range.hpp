#pragma once
/**
 * A run of consecutive grain indices [lo, hi): the unit in which forces are evaluated and
 * grains are shared between threads.
 */
#include <cstddef>

namespace grainpile {

struct GrainRange {
  std::size_t lo = 0;  ///< first grain
  std::size_t hi = 0;  ///< one past the last grain
};

}  // namespace grainpile
