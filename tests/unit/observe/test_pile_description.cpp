#include <catch2/catch.hpp>

#include <cmath>

#include "grainpile/observe/pile_description.hpp"
#include "observe_fixtures.hpp"

using namespace grainpile;
using namespace grainpile::observe::testing;
using Catch::Matchers::WithinRel;

namespace {

constexpr double kPi = M_PI;

/// The area rule of pile_description.hpp for a lattice of equal grains whose top layer is
/// layer `top` (y = b (top + 1)).
double latticePacking(std::size_t grains, double width, int top) {
  const double r = 0.5 * kSigma;
  const double height = kLayerThickness * (top + 1) + r;
  return double(grains) * kPi * r * r / (width * height - (width / kSigma) * kPi * kSigma * kSigma / 8.0);
}

}  // namespace

TEST_CASE("The settled-pile description of the paper's lattice: 4 layers, top row 298 of 300", "[observe]") {
  const LatticePile pile = latticePile({300, 298, 300, 298});
  const std::vector<double> radius(pile.state.grainCount, 0.5 * kSigma);
  const double width = 300 * kSigma;
  const observe::PileDescription d = observe::describePile(pile.state, radius, width, kSigma);
  CHECK(d.grains == 1196);
  CHECK_THAT(d.boxWidthSigma, WithinRel(300.0, 1e-14));
  CHECK(d.layers == 4);
  CHECK(d.topLayerGrains == 298);
  CHECK_THAT(d.topLayerOccupancy, WithinRel(298.0 / 300.0, 1e-12));
  CHECK_THAT(d.packingFraction, WithinRel(latticePacking(1196, width, 3), 1e-12));
  // Well below the triangular lattice's pi / sqrt(12) = 0.9069 (the base and the top's half
  // rows count as space) and well above a loose pile.
  CHECK(d.packingFraction > 0.85);
  CHECK(d.packingFraction < 0.9069);
}

TEST_CASE("A half-filled top layer reads as occupancy 0.5, and displaced grains keep their layer", "[observe]") {
  LatticePile pile = latticePile({20, 19, 10});
  auto y = pile.state.posY();
  // Heights scattered by less than half a layer step leave every grain in its layer.
  for (long i = 0; i < long(pile.state.grainCount); ++i) y[i] += (i % 2 == 0 ? 0.4 : -0.4) * kLayerThickness;
  const std::vector<double> radius(pile.state.grainCount, 0.5 * kSigma);
  const observe::PileDescription d = observe::describePile(pile.state, radius, 20 * kSigma, kSigma);
  CHECK(d.layers == 3);
  CHECK(d.topLayerGrains == 10);
  CHECK_THAT(d.topLayerOccupancy, WithinRel(0.5, 1e-12));
  // One grain lifted by a whole layer step makes a fourth, nearly empty layer.
  y[long(pile.state.grainCount) - 1] += kLayerThickness;
  const observe::PileDescription lifted = observe::describePile(pile.state, radius, 20 * kSigma, kSigma);
  CHECK(lifted.layers == 4);
  CHECK(lifted.topLayerGrains == 1);
}
