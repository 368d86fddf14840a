#pragma once
/**
 * What a settled pile looks like, by rules fixed before any run used them
 * (docs/physics.md "The settled pile"):
 *
 * - mean diameter d = 2 <r>, layer step h = (sqrt(3)/2) d, bottom layer height
 *   y_1 = (sqrt(3)/2) sigma (a grain in a pocket of the base row, whose centres are at y = 0);
 * - a grain's layer is l_i = max(0, round((y_i - y_1) / h)); the pile has max(l_i) + 1 layers
 *   and its top layer is the grains with the largest l_i;
 * - top-layer occupancy = top-layer grains / (L / d), the fraction of a full row;
 * - packing fraction = sum_i pi r_i^2 / A with A the area of the box between the base row's
 *   centre line y = 0 and H = (mean y of the top layer) + d / 2, less the base row's upper
 *   half-disks inside the box, (L / sigma) pi sigma^2 / 8.
 */
#include <cstddef>
#include <vector>

#include "grainpile/core/state.hpp"

namespace grainpile::observe {

struct PileDescription {
  std::size_t grains = 0;
  double boxWidthSigma = 0.0;        ///< L / sigma
  int layers = 0;                    ///< counted from the heights
  std::size_t topLayerGrains = 0;
  double topLayerOccupancy = 0.0;    ///< top-layer grains / (L / d)
  double packingFraction = 0.0;
};

/**
 * @param state positions (velocities unused)
 * @param radius per grain [m]
 * @param boxWidth L [m]
 * @param sigma the nominal grain diameter (and the base row's spacing) [m]
 */
PileDescription describePile(const State& state, const std::vector<double>& radius, double boxWidth, double sigma);

}  // namespace grainpile::observe
