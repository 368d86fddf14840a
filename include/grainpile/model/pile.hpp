#pragma once
/**
 * The pile's geometry and its prepared initial state (docs/physics.md "The pile", "Preparation").
 *
 * Box frame: x along the base from the left (upslope) wall at x = 0 to the right (downslope)
 * wall at x = L; y normal to the base, measured from the centres of the immobile base row.
 * The lattice constant is a = sigma f (1 + spread), f the spacing factor and spread the size
 * spread. Layer k (k = 0 at the bottom) lies at y_k = y_0 + (sqrt(3)/2) a k, with
 * y_0 = (sqrt(3)/2) sigma for the literal lattice (a = sigma: registered in the base pockets)
 * and y_0 = a + jitter amplitude otherwise (clear of the base, to settle); even layers are
 * full rows at x = x_0 + (i + 1/2) a, odd layers are offset by a/2: x = x_0 + (i + 1) a.
 * The box width L is its own input (pile.box_width in sigma; by default n_max sigma, n_max the
 * longest layer of pile.layers), independent of f and the spread: a full row then holds
 * n_fit = floor(L / a) grains and an offset row n_fit - 1, layer k holds
 * min(pile.layers[k], that many), and the rows are centred, x_0 = (L - n_fit a) / 2 (0 for the
 * literal lattice). The base row
 * sits at x = j sigma, y = 0, j = 0 .. ceil(L / sigma): at f = 1 the bottom layer is
 * registered in its pockets and every 298-row of a 300/298 lattice has one empty pocket at
 * the downslope (x = L) end.
 */
#include <optional>
#include <string>
#include <vector>

#include "grainpile/core/params.hpp"
#include "grainpile/core/state.hpp"

namespace grainpile::model {

struct Pile {
  double boxWidth = 0.0;          ///< L [m]
  double bottomLayerHeight = 0.0;  ///< y of the registered bottom layer, (sqrt(3)/2) sigma [m]
  std::vector<double> radius;     ///< per grain [m]
  std::vector<double> mass;       ///< per grain [kg]
  std::vector<int> layer;         ///< lattice layer each grain was built in (0 = bottom)
  /// Grains each lattice layer holds before vacancies (empty for a pile from a state file).
  std::vector<int> layerGrains;
  std::vector<double> baseX;      ///< x of the immobile base-row grains (at y = 0) [m]
  State initial;                  ///< positions and velocities as prepared, time 0
  /// True for the literal touching lattice (no spacing, jitter, vacancies or size spread).
  bool perfectLattice = false;
  std::size_t grainCount() const { return radius.size(); }
};

/**
 * Builds the lattice, then applies the preparation: vacancies, size spread, random
 * displacements and velocities, all from one generator seeded with pile.seed.
 * @throws ConfigError naming the key when a layer of pile.layers does not fit a box of
 *   pile.box_width (a full row holds at most L / sigma grains, an offset row one less), when the preparation
 *   leaves two grains (or a grain and a wall or the base) overlapping by more than
 *   pile.max_initial_overlap of their contact distance, or when fewer than 3 grains remain
 */
Pile buildPile(const PileParams& pile, const GrainParams& grain);

/// Renumbers the grains by their initial x (ties: the old order), every per-grain array
/// and the initial state alike (pile.order = "x").
void orderAlongX(Pile& pile);

/**
 * A pile from explicit positions and velocities (e.g. a saved state), with the same checks.
 * @param layer may be empty (then all -1)
 * @throws ConfigError as checkOverlaps, or for a box width outside (0, kMaxBoxDiameters sigma]
 */
Pile makePile(double boxWidth, const GrainParams& grain, std::vector<double> radius,
              std::vector<double> mass, const State& initial, double maxInitialOverlap);

/// The largest box makePile accepts, in grain diameters.
inline constexpr double kMaxBoxDiameters = 1e6;

/// The first defect checkOverlaps reports.
struct PileDefect {
  enum class Kind { NonFinite, PairOverlap, WallOverlap, BaseOverlap };
  Kind kind;
  std::size_t grain;   ///< the grain (the lower index of a pair)
  std::size_t other;   ///< the pair's other grain (== grain for the other kinds)
  double distance;     ///< centre distance (pair, base) or distance to the wall [m]
  double contact;      ///< contact distance [m]
  std::string message; ///< as checkOverlaps throws it
};

/// The first non-finite position or overlap beyond maxOverlap of the contact distance
/// (pairs, side walls, the base row), or none.
std::optional<PileDefect> findPileDefect(const Pile& pile, double maxOverlap);

/// Throws ConfigError if any two grains, a grain and a wall, or a grain and the base row
/// overlap by more than maxOverlap of their contact distance.
void checkOverlaps(const Pile& pile, double maxOverlap);

}  // namespace grainpile::model
