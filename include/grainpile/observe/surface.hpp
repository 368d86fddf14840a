#pragma once
/**
 * The surface grains and the top three layers of a pile (docs/physics.md "Observables"), chosen
 * once from the state at the start of a tilt and then tracked by index.
 *
 * Box frame: x along the base (downslope), y = height above the base-row centres [m];
 * sigma = grain diameter [m]. Two rules:
 *
 * SurfaceRule::Lattice, for piles built as a lattice (each grain knows its layer index):
 *   surface   = the grains of the largest layer index present;
 *   topLayers = the grains of the three largest layer indices present (all grains if fewer
 *               than three layers are present).
 *   The paper's pile (300/298/300/298 from the bottom) gives 298 surface and
 *   298 + 300 + 298 = 896 top-layer grains, the paper's N' ~ 900.
 *
 * SurfaceRule::Geometric, for disordered piles (layer indices are not used):
 *   - grain i is a surface grain when it is uncovered: no other grain j with
 *     |x_j - x_i| < 0.75 sigma has y_j > y_i (grains of equal height do not cover each other);
 *   - the local surface height at grain i is H_i = max y_j over the surface grains j with
 *     |x_j - x_i| < sigma (i itself included when it is a surface grain). If no surface grain
 *     is that close, H_i is the height of the surface grain nearest in x;
 *   - topLayers = the grains with depth H_i - y_i < 2.5 b, b = (sqrt(3)/2) sigma the layer
 *     thickness of a touching triangular lattice. 2.5 b lies midway between the depths of the
 *     3rd (2 b) and 4th (3 b) lattice layers.
 *   On a touching lattice this gives the top row plus every grain left uncovered beside a gap
 *   in the row above: for the 300/298 pile, the last grain of the third layer, next to the
 *   top row's empty pocket at the downslope wall (299 surface grains), and in topLayers
 *   the 896 lattice grains plus the bottom-layer grain under that exposed grain (897).
 *   Cost O(N log N): one sort by x, then linear sweeps with sliding-window maxima.
 *
 * Limits: both rules look at positions only; an overhang (a grain above a gap) covers what
 * lies under it. The Geometric rule finds one surface grain per sigma of width while
 * neighbours in the top row stay more than 0.75 sigma apart (a lattice jostled by up to
 * +-0.1 sigma per axis); stronger disorder lets top grains cover each other, and the count
 * falls (about 0.8 per sigma at +-0.3 sigma with 10% vacancies). The index lists are in
 * ascending grain order.
 */
#include <cstddef>
#include <vector>

#include "grainpile/core/state.hpp"

namespace grainpile::observe {

/// Which definition chooses the sets (below). A configuration's "auto" is no rule: the
/// protocol resolves it to one of these before any set is chosen.
enum class SurfaceRule { Lattice, Geometric };

/// The grains an observer tracks during one tilt.
struct SurfaceSets {
  std::vector<std::size_t> surface;    ///< surface grains, ascending index
  std::vector<std::size_t> topLayers;  ///< grains of the top three layers, ascending index
  SurfaceRule rule = SurfaceRule::Lattice;  ///< the rule that chose them
};

/// Cover radius of the Geometric rule, as a fraction of sigma.
inline constexpr double kSurfaceCoverRadius = 0.75;
/// Radius of the local surface height of the Geometric rule, as a fraction of sigma.
inline constexpr double kSurfaceHeightRadius = 1.0;
/// Depth limit of the Geometric rule's top three layers, in layer thicknesses (sqrt(3)/2) sigma.
inline constexpr double kTopLayersDepth = 2.5;

/**
 * Chooses the surface grains and the top three layers of state s.
 * @param s the state at the start of the tilt (Geometric reads its positions; Lattice only
 *   its grain count)
 * @param layer the lattice layer of each grain (0 = bottom, -1 = unknown); read by the
 *   Lattice rule only, and may be empty for the Geometric rule
 * @param sigma grain diameter [m], > 0; read by the Geometric rule only
 * @param rule which definition to apply
 * @throws ConfigError if the state has no grains; Lattice: if layer.size() != N or a layer
 *   index is negative; Geometric: if sigma is not > 0 and finite
 * @throws NumericalError (Geometric) if a position is not finite
 */
SurfaceSets selectSurface(const State& s, const std::vector<int>& layer, double sigma,
                          SurfaceRule rule);

}  // namespace grainpile::observe
