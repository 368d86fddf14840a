#include <catch2/catch.hpp>

#include <algorithm>
#include <string>
#include <vector>

#include "grainpile/core/error.hpp"
#include "grainpile/engine/force_engine.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "../model/model_fixtures.hpp"

// Verlet on two threads (integrator.threads = 2): each thread drifts, evaluates and kicks its
// own grains. The promise is bitwise the one-thread results, rebuilds and errors included.

using namespace grainpile;

namespace {

struct Case {
  ModelType type;
  BaseType base;
  bool tsuji;
  double sizeSpread;
  bool alongX;
};

model::Pile movingPile(const Case& c, std::uint64_t seed) {
  PileParams pp;
  pp.layerCounts = {30, 29, 30, 29};
  pp.displacementAmplitude = 8e-6;
  pp.velocityAmplitude = 0.2;  // grains cross skin/2 within the run: the list is rebuilt
  pp.sizeSpread = c.sizeSpread;
  pp.maxInitialOverlap = 0.2;
  pp.orderAlongX = c.alongX;
  pp.seed = seed;
  return model::buildPile(pp, GrainParams{});
}

ModelParams paramsFor(const Case& c) {
  ModelParams p = test::modelParams(c.type, 0.5, 0.75);
  p.hertz.tsujiDamping = c.tsuji;
  p.base.type = c.base;
  return p;
}

/// Verlet for `steps` steps of dt from the pile's initial state, tilted, with drag; with
/// aux, one auxiliary component as the protocol carries the filtered roughness: a low-pass
/// filter of the mean height of a few grains, dz/dt = (<y> - z) / tau.
State run(const model::Pile& pile, const ModelParams& p, int threads, double dt, long steps,
          std::size_t* rebuilds = nullptr, bool aux = false) {
  model::System sys(p, pile);
  sys.setTilt(0.4);
  sys.setDragRate(5.0);
  const std::size_t n = pile.grainCount();
  engine::ForceEngine engine(sys);
  integrate::SystemDynamics dyn(engine, aux ? 1 : 0, [n](double, const double* y, double* zDot) {
    double mean = 0.0;
    for (std::size_t i = n - 20; i < n; ++i) mean += y[n + i] / 20.0;
    zDot[0] = (mean - y[4 * n]) / 1e-3;
  });
  integrate::VerletIntegrator verlet({dt, threads});
  State s = pile.initial;
  if (aux) {
    s.auxCount = 1;
    s.values.push_back(0.0);
  }
  verlet.advance(dyn, s, double(steps) * dt, nullptr, nullptr);
  if (rebuilds) *rebuilds = engine.neighbourRebuilds();
  return s;
}

}  // namespace

TEST_CASE("Two threads give bitwise the one-thread Verlet trajectory", "[integrate][threads]") {
  const Case cases[] = {
      {ModelType::A, BaseType::ImmobileRow, false, 0.0, true},
      {ModelType::A, BaseType::ImmobileRow, false, 0.05, true},
      {ModelType::A, BaseType::Cosine, false, 0.05, true},
      {ModelType::B, BaseType::ImmobileRow, false, 0.0, true},
      {ModelType::B, BaseType::ImmobileRow, true, 0.05, true},
      {ModelType::B, BaseType::Cosine, false, 0.0, true},
      // Numbered layer by layer: many runs per thread (slow, but the same numbers).
      {ModelType::A, BaseType::ImmobileRow, false, 0.05, false},
      {ModelType::B, BaseType::Cosine, true, 0.0, false},
  };
  for (const Case& c : cases) {
    const model::Pile pile = movingPile(c, 11);
    std::size_t rebuilds = 0;
    const State one = run(pile, paramsFor(c), 1, 2e-6, 3000, &rebuilds);
    const State two = run(pile, paramsFor(c), 2, 2e-6, 3000);
    INFO("model " << (c.type == ModelType::A ? "A" : "B") << ", base "
                  << (c.base == BaseType::ImmobileRow ? "row" : "cosine") << ", tsuji " << c.tsuji
                  << ", spread " << c.sizeSpread << ", along x " << c.alongX << ", rebuilds "
                  << rebuilds);
    REQUIRE(rebuilds >= 3);  // the split is redone at every rebuild
    CHECK(two.time == one.time);
    CHECK(two.values == one.values);  // bitwise
  }
}

TEST_CASE("Two threads carry an auxiliary component bitwise as one thread does", "[integrate][threads]") {
  const Case c{ModelType::B, BaseType::ImmobileRow, false, 0.05, true};
  const model::Pile pile = movingPile(c, 2);
  const State one = run(pile, paramsFor(c), 1, 2e-6, 2000, nullptr, true);
  const State two = run(pile, paramsFor(c), 2, 2e-6, 2000, nullptr, true);
  REQUIRE(one.auxCount == 1);
  CHECK(one.values.back() != 0.0);  // the filter moved
  CHECK(two.values == one.values);  // bitwise, the aux component included
}

TEST_CASE("A blow-up on two threads stops with the one-thread error and the step start",
          "[integrate][threads]") {
  const Case c{ModelType::A, BaseType::ImmobileRow, false, 0.0, true};
  const model::Pile pile = movingPile(c, 5);
  std::string what[2];
  State state[2];
  for (int threads = 1; threads <= 2; ++threads) {
    model::System sys(paramsFor(c), pile);
    sys.setTilt(0.4);
    integrate::SystemDynamics dyn(sys);
    integrate::VerletIntegrator verlet({3e-4, threads});  // far too long: grains collide hard
    State s = pile.initial;
    try {
      verlet.advance(dyn, s, 1.0, nullptr, nullptr);
    } catch (const NumericalError& e) {
      what[threads - 1] = e.what();
    }
    state[threads - 1] = s;
  }
  INFO(what[0]);
  REQUIRE_FALSE(what[0].empty());
  // The first 64 steps of every timing period run on two threads: the failure is theirs.
  CHECK(state[1].time < 64 * 3e-4);
  CHECK(what[1] == what[0]);
  CHECK(state[1].time == state[0].time);
  CHECK(state[1].values == state[0].values);  // restored to the start of the failed step
}
