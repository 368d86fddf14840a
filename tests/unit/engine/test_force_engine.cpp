#include <catch2/catch.hpp>

#include <vector>

#include "grainpile/engine/force_engine.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "../model/model_fixtures.hpp"

// The force engine's range entry: the accelerations of grains [lo, hi) after the shared
// phases. Whatever the ranges, the bits of each grain are those of one whole-range call.

using namespace grainpile;

namespace {

struct Case {
  ModelType type;
  BaseType base;
  double sizeSpread;
};

model::Pile jostledPile(const Case& c) {
  PileParams pp;
  pp.layerCounts = {16, 15, 16, 15};
  pp.displacementAmplitude = 8e-6;
  pp.velocityAmplitude = 0.2;
  pp.sizeSpread = c.sizeSpread;
  pp.maxInitialOverlap = 0.2;
  pp.seed = 4;
  return model::buildPile(pp, GrainParams{});
}

/// The accelerations by the phases, with [0, N) cut at the given points (each phase for
/// every range, in order, before the next phase).
std::vector<double> inPieces(engine::ForceEngine& engine, const State& s,
                             const std::vector<std::size_t>& cuts) {
  const std::size_t n = engine.grainCount();
  std::vector<GrainRange> ranges;
  std::size_t lo = 0;
  for (std::size_t cut : cuts) {
    ranges.push_back({lo, cut});
    lo = cut;
  }
  ranges.push_back({lo, n});
  std::vector<double> acc(2 * n, -1.0);
  bool check = false;
  for (const GrainRange& r : ranges) check = engine.needsCheck(s.data(), r.lo, r.hi) || check;
  engine.prepare(s.time, s.data(), check);
  unsigned faults = 0;
  for (const GrainRange& r : ranges) faults |= engine.pairForces(s.data(), r.lo, r.hi);
  for (const GrainRange& r : ranges) faults |= engine.accelerations(s.data(), r.lo, r.hi, acc.data());
  engine.raise(s.time, s.data(), acc.data(), faults);
  return acc;
}

}  // namespace

TEST_CASE("The range entry over all grains in pieces gives bitwise the whole-range accelerations",
          "[engine]") {
  const Case cases[] = {
      {ModelType::A, BaseType::ImmobileRow, 0.0},
      {ModelType::A, BaseType::Cosine, 0.05},
      {ModelType::B, BaseType::ImmobileRow, 0.05},
      {ModelType::B, BaseType::Cosine, 0.0},
  };
  for (const Case& c : cases) {
    const model::Pile pile = jostledPile(c);
    ModelParams p = test::modelParams(c.type, 0.5, 0.75);
    p.base.type = c.base;
    model::System sys(p, pile);
    sys.setTilt(0.3);
    sys.setDragRate(5.0);
    const std::size_t n = sys.grainCount();
    INFO("model " << (c.type == ModelType::A ? "A" : "B") << ", base "
                  << (c.base == BaseType::ImmobileRow ? "row" : "cosine"));
    engine::ForceEngine whole(sys);
    std::vector<double> reference(2 * n);
    whole.accelerations(0.0, pile.initial.data(), reference.data());
    for (const std::vector<std::size_t>& cuts :
         {std::vector<std::size_t>{n / 2}, std::vector<std::size_t>{1, 17, n - 3},
          std::vector<std::size_t>{n / 3, n / 3, 2 * n / 3}}) {
      // A fresh engine (its list built in the first phase) and the one of the whole call.
      engine::ForceEngine fresh(sys);
      CHECK(inPieces(fresh, pile.initial, cuts) == reference);  // bitwise
      CHECK(inPieces(whole, pile.initial, cuts) == reference);
    }
  }
}

TEST_CASE("The engine's two parts cover every grain once", "[engine]") {
  const model::Pile pile = jostledPile({ModelType::A, BaseType::ImmobileRow, 0.0});
  model::System sys(test::modelParams(ModelType::A), pile);
  engine::ForceEngine engine(sys);
  const std::size_t n = sys.grainCount();
  for (int built = 0; built < 2; ++built) {
    if (built == 1) {
      std::vector<double> acc(2 * n);
      engine.accelerations(0.0, pile.initial.data(), acc.data());
    }
    std::vector<int> seen(n, 0);
    for (int k = 0; k < 2; ++k) {
      CHECK_FALSE(engine.part(k).empty());
      for (const GrainRange& r : engine.part(k))
        for (std::size_t i = r.lo; i < r.hi; ++i) ++seen[i];
    }
    CHECK(std::vector<int>(n, 1) == seen);
  }
}

TEST_CASE("SystemDynamics evaluates through the engine's range phases", "[engine][integrate]") {
  const model::Pile pile = jostledPile({ModelType::B, BaseType::ImmobileRow, 0.05});
  model::System sys(test::modelParams(ModelType::B, 0.5, 0.75), pile);
  engine::ForceEngine engine(sys);
  const integrate::SystemDynamics dyn(engine);
  const std::size_t n = sys.grainCount();
  std::vector<double> viaDynamics(2 * n), direct(2 * n);
  dyn.accelerations(0.0, pile.initial.data(), viaDynamics.data());
  engine::ForceEngine(sys).accelerations(0.0, pile.initial.data(), direct.data());
  CHECK(viaDynamics == direct);
}
