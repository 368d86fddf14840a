#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <set>

#include "grainpile/engine/force_engine.hpp"
#include "grainpile/core/error.hpp"
#include "model_fixtures.hpp"

using namespace grainpile;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

TEST_CASE("The paper's lattice: 300/298/300/298 grains, registered on the base row", "[model]") {
  const model::Pile pile = model::buildPile(PileParams{}, GrainParams{});
  REQUIRE(pile.grainCount() == 1196);
  const double sigma = 2e-3;
  CHECK_THAT(pile.boxWidth, WithinRel(300 * sigma, 1e-14));
  CHECK(pile.baseX.size() == 301);
  // Bottom layer sits in the pockets: touching its two base neighbours.
  const auto x = pile.initial.posX();
  const auto y = pile.initial.posY();
  CHECK_THAT(std::hypot(x[0] - pile.baseX[0], y[0]), WithinRel(sigma, 1e-12));
  CHECK_THAT(std::hypot(x[0] - pile.baseX[1], y[0]), WithinRel(sigma, 1e-12));
  // Second layer (offset) starts at x = sigma and leaves one empty pocket downslope.
  CHECK_THAT(x[300], WithinRel(sigma, 1e-12));
  CHECK_THAT(x[597], WithinRel(298 * sigma, 1e-12));
  CHECK(pile.layer[0] == 0);
  CHECK(pile.layer[1195] == 3);
  CHECK_NOTHROW(model::checkOverlaps(pile, 1e-9));
}

TEST_CASE("Preparation knobs: spacing, vacancies, size spread and jitter are seeded", "[model]") {
  PileParams p;
  p.layerCounts = {20, 19, 20};
  p.spacingFactor = 1.1;
  p.vacancyFraction = 0.1;
  p.sizeSpread = 0.05;
  p.displacementAmplitude = 5e-5;
  p.velocityAmplitude = 0.01;
  p.seed = 42;
  const model::Pile a = model::buildPile(p, GrainParams{});
  const model::Pile b = model::buildPile(p, GrainParams{});
  // a = 1.155 sigma in a box of 20 sigma: rows of 17 and 16, 50 grains, 5 vacancies.
  CHECK(a.layerGrains == std::vector<int>{17, 16, 17});
  CHECK(a.grainCount() == 50 - 5);
  CHECK(a.initial.values == b.initial.values);
  CHECK(a.radius == b.radius);
  for (std::size_t i = 0; i < a.grainCount(); ++i) {
    CHECK(std::fabs(a.radius[i] / 1e-3 - 1) <= 0.05 + 1e-15);
    CHECK_THAT(a.mass[i], WithinRel(4.4e-4 * std::pow(a.radius[i] / 1e-3, 2), 1e-12));
  }
  p.seed = 43;
  const model::Pile c = model::buildPile(p, GrainParams{});
  CHECK(c.initial.values != a.initial.values);
}

TEST_CASE("The box width is its own input: spacing and size spread do not widen it", "[model]") {
  const double sigma = 2e-3;
  PileParams p;
  p.spacingFactor = 1.1;
  p.sizeSpread = 0.05;
  p.displacementAmplitude = 1e-6;
  const model::Pile pile = model::buildPile(p, GrainParams{});
  // The paper's 300 sigma, whatever the lattice constant a = 1.155 sigma.
  CHECK_THAT(pile.boxWidth, WithinRel(300 * sigma, 1e-14));
  // floor(300 / 1.155) = 259 in a full row, one less offset.
  CHECK(pile.layerGrains == std::vector<int>{259, 258, 259, 258});
  CHECK(pile.grainCount() == 1034);
  // The rows are centred: the gaps to the two walls are equal (up to the jitter).
  const auto x = pile.initial.posX();
  double lo = pile.boxWidth, hi = 0.0;
  for (std::size_t i = 0; i < 259; ++i) {
    lo = std::min(lo, x[long(i)]);
    hi = std::max(hi, x[long(i)]);
  }
  CHECK_THAT(lo, WithinAbs(pile.boxWidth - hi, 2.1e-6));
  for (std::size_t i = 0; i < pile.grainCount(); ++i) {
    CHECK(x[long(i)] >= pile.radius[i]);
    CHECK(x[long(i)] <= pile.boxWidth - pile.radius[i]);
  }
  CHECK_NOTHROW(model::checkOverlaps(pile, 1e-9));

  SECTION("an explicit width, wider than the layers") {
    PileParams q;
    q.layerCounts = {100, 99};
    q.boxWidthSigma = 150;
    const model::Pile wide = model::buildPile(q, GrainParams{});
    CHECK_THAT(wide.boxWidth, WithinRel(150 * sigma, 1e-14));
    CHECK(wide.grainCount() == 199);
    CHECK(wide.baseX.size() == 151);
  }
  SECTION("a layer longer than the box is refused, naming both keys") {
    PileParams q;
    q.layerCounts = {20, 19};
    q.boxWidthSigma = 15;
    CHECK_THROWS_WITH(model::buildPile(q, GrainParams{}),
                      Catch::Contains("pile.layers") && Catch::Contains("pile.box_width = 15 sigma holds at most 15"));
    q.boxWidthSigma = 2;
    CHECK_THROWS_WITH(model::buildPile(q, GrainParams{}), Catch::Contains("pile.box_width"));
  }
}

TEST_CASE("Bad preparations are refused with the key that caused them", "[model]") {
  PileParams p;
  p.layerCounts = {20, 19};
  SECTION("overlap from jitter on a touching lattice") {
    p.displacementAmplitude = 2e-4;
    CHECK_THROWS_WITH(model::buildPile(p, GrainParams{}),
                      Catch::Contains("overlap") && Catch::Contains("pile.spacing_factor"));
  }
  SECTION("too few grains") {
    p.layerCounts = {2};
    CHECK_THROWS_WITH(model::buildPile(p, GrainParams{}), Catch::Contains("pile.layers"));
  }
  SECTION("an offset row too long for the box") {
    p.layerCounts = {20, 20};
    CHECK_THROWS_WITH(model::buildPile(p, GrainParams{}), Catch::Contains("pile.layers"));
  }
  SECTION("out-of-range knobs") {
    p.spacingFactor = 0.9;
    CHECK_THROWS_WITH(model::buildPile(p, GrainParams{}), Catch::Contains("pile.spacing_factor"));
    p.spacingFactor = 1;
    p.vacancyFraction = 0.7;
    CHECK_THROWS_WITH(model::buildPile(p, GrainParams{}), Catch::Contains("pile.vacancy_fraction"));
  }
  SECTION("negative grain radius") {
    GrainParams g;
    g.radius = -1e-3;
    CHECK_THROWS_WITH(model::buildPile(p, g), Catch::Contains("grain.radius") && Catch::Contains("-0.001"));
  }
}

TEST_CASE("Bad model parameters are refused naming the parameter and its range", "[model]") {
  const model::Pile pile = test::smallPile({5, 4}, 0.0);
  ModelParams p;
  p.wallEta = 1.5;
  CHECK_THROWS_WITH(model::System(p, pile), Catch::Contains("model.eta") && Catch::Contains("[0, 1]"));
  p.wallEta = -0.1;
  CHECK_THROWS_AS(model::System(p, pile), ConfigError);
  p = ModelParams{};
  p.type = ModelType::B;
  p.hertz.restitution = 0.0;
  CHECK_THROWS_WITH(model::System(p, pile), Catch::Contains("model.restitution") && Catch::Contains("(0, 1]"));
  p.hertz.restitution = 1.2;
  CHECK_THROWS_AS(model::System(p, pile), ConfigError);
  p = ModelParams{};
  p.exp6.alpha = 5;
  CHECK_THROWS_WITH(model::System(p, pile), Catch::Contains("model.alpha"));
  p = ModelParams{};
  p.settlingDragRate = -1;
  CHECK_THROWS_WITH(model::System(p, pile), Catch::Contains("model.settling_drag_rate"));
  // The tilt is set by the protocol, not by a key: the message names the quantity.
  model::System sys(ModelParams{}, pile);
  CHECK_THROWS_WITH(sys.setTilt(0.5 * M_PI), "tilt must be in (-90, 90) deg (got 90 deg)");
  CHECK_THROWS_AS(sys.setTilt(std::nan("")), ConfigError);
}

TEST_CASE("Blow-ups stop with the time, the grain and the cause", "[model]") {
  const model::Pile pile = test::smallPile({5, 4}, 0.0);
  model::System system(ModelParams{}, pile);
  engine::ForceEngine sys(system);
  std::vector<double> acc(2 * sys.grainCount());
  State s = pile.initial;
  s.posX()[3] = std::nan("");
  CHECK_THROWS_WITH(sys.accelerations(0.125, s.data(), acc.data()),
                    Catch::Contains("non-finite") && Catch::Contains("t = 0.125") && Catch::Contains("grain 3"));
  s = pile.initial;
  s.posX()[1] = s.posX()[0] + 1e-4;  // 0.05 sigma apart: deep inside the repulsive core
  s.posY()[1] = s.posY()[0];
  CHECK_THROWS_WITH(sys.accelerations(0.5, s.data(), acc.data()),
                    Catch::Contains("safe core") && Catch::Contains("t = 0.5"));
  s = pile.initial;
  s.posY()[2] = -0.01;
  CHECK_THROWS_WITH(sys.accelerations(0.0, s.data(), acc.data()),
                    Catch::Contains("left the box") && Catch::Contains("grain 2"));
}

TEST_CASE("The neighbour list stays correct for states far from its last build", "[model]") {
  // Compare against brute force after large random moves, as trial stages would make.
  model::Pile pile = test::smallPile({12, 11, 12}, 3e-6, 5);
  ModelParams p = test::modelParams(ModelType::B, 0.0, 0.75);
  p.maxOverlapFraction = 0.9;
  model::System system(p, pile);
  engine::ForceEngine sys(system);
  std::vector<double> acc(2 * sys.grainCount());
  State s = pile.initial;
  sys.accelerations(0.0, s.data(), acc.data());
  const std::size_t before = sys.neighbourRebuilds();
  s.posX()[4] += 1.5e-3;  // move one grain most of a diameter: must trigger a rebuild
  sys.accelerations(0.0, s.data(), acc.data());
  CHECK(sys.neighbourRebuilds() == before + 1);
  model::System freshSystem(p, pile);
  engine::ForceEngine fresh(freshSystem);
  std::vector<double> acc2(2 * sys.grainCount());
  fresh.accelerations(0.0, s.data(), acc2.data());
  for (std::size_t k = 0; k < acc.size(); ++k) CHECK(acc[k] == acc2[k]);
}

TEST_CASE("pile.order = x numbers the same pile by increasing x", "[model][pile]") {
  PileParams pp;
  pp.layerCounts = {20, 19, 20, 19};
  pp.displacementAmplitude = 1e-5;
  pp.velocityAmplitude = 0.01;
  pp.sizeSpread = 0.05;
  pp.vacancyFraction = 0.1;
  pp.seed = 3;
  const model::Pile layers = model::buildPile(pp, GrainParams{});
  pp.orderAlongX = true;
  const model::Pile alongX = model::buildPile(pp, GrainParams{});
  const std::size_t n = layers.grainCount();
  REQUIRE(alongX.grainCount() == n);
  const double* x = alongX.initial.data();
  CHECK(std::is_sorted(x, x + n));
  CHECK_FALSE(std::is_sorted(layers.initial.data(), layers.initial.data() + n));
  // Every grain of one numbering is in the other, with its radius, mass, layer and state.
  using Grain = std::vector<double>;
  auto grains = [](const model::Pile& p) {
    const std::size_t m = p.grainCount();
    std::vector<Grain> out;
    for (std::size_t i = 0; i < m; ++i) {
      Grain g{p.radius[i], p.mass[i], double(p.layer[i])};
      for (std::size_t b = 0; b < 4; ++b) g.push_back(p.initial.values[b * m + i]);
      out.push_back(g);
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  CHECK(grains(alongX) == grains(layers));
}
