#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "grainpile/core/error.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "test_problems.hpp"

using namespace grainpile;
using namespace grainpile::integrate;
using grainpile::testing::maxError;
using grainpile::testing::observedOrders;
using grainpile::testing::Oscillators;
using grainpile::testing::report;

namespace {

/// Global errors at tEnd for dt = tEnd / (n0 2^k), k = 0..3, over components [begin, end).
std::vector<double> verletErrors(const Oscillators& problem, double tEnd, int n0,
                                 std::size_t begin, std::size_t end) {
  std::vector<double> errors;
  const State initial = problem.initialState();
  for (int k = 0; k < 4; ++k) {
    VerletIntegrator verlet({tEnd / double(n0 << k)});
    State s = initial;
    verlet.advance(problem, s, tEnd, nullptr, nullptr);
    REQUIRE(s.time == tEnd);
    errors.push_back(maxError(s, problem.exact(initial, tEnd), begin, end));
  }
  return errors;
}

void checkSecondOrder(const std::vector<double>& errors, const std::string& what) {
  const std::vector<double> orders = observedOrders(errors);
  report(what + " errors", errors);
  report(what + " orders", orders);
  for (double order : orders) {
    INFO(what << ": observed order " << order);
    // The stated order of velocity Verlet (and Heun for aux) is 2; 0.1 leaves room for the
    // next term of the error expansion at these dt.
    CHECK(order == Approx(2.0).margin(0.1));
  }
}

}  // namespace

TEST_CASE("Velocity Verlet converges with order 2 without dashpots", "[integrate]") {
  const Oscillators problem = testing::undampedOscillators(true);
  const std::size_t mechanical = 4 * problem.grainCount();
  checkSecondOrder(verletErrors(problem, 3.0, 60, 0, mechanical), "verlet undamped");
  checkSecondOrder(verletErrors(problem, 3.0, 60, mechanical, mechanical + 2),
                   "verlet undamped aux");
}

TEST_CASE("Velocity Verlet with the velocity predictor stays second order with dashpots",
          "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  const std::size_t mechanical = 4 * problem.grainCount();
  checkSecondOrder(verletErrors(problem, 3.0, 60, 0, mechanical), "verlet damped");
  checkSecondOrder(verletErrors(problem, 3.0, 60, mechanical, mechanical + 2),
                   "verlet damped aux");
}

TEST_CASE("Velocity Verlet energy error is bounded without drift and scales as dt^2",
          "[integrate]") {
  const Oscillators problem = testing::undampedOscillators(false);
  const State initial = problem.initialState();
  const double e0 = problem.energy(initial);
  const double wMax = 2.0;                  // fastest mode [rad/s]
  const double tEnd = 100.0 * 2.0 * testing::kPi;  // 100 periods of the slowest mode
  std::vector<double> amplitudes;
  for (double dt : {1.0 / 64.0, 1.0 / 128.0}) {
    // Samples on step ends (1/8 s is a multiple of dt): no interpolation error.
    auto relativeEnergyError = [&](const State& s) { return (problem.energy(s) - e0) / e0; };
    testing::GridObserver<decltype(relativeEnergyError)> energy(1.0 / 8.0, relativeEnergyError);
    VerletIntegrator verlet({dt});
    State s = initial;
    verlet.advance(problem, s, tEnd, nullptr, &energy);
    REQUIRE(energy.values.size() > 1000);

    double amplitude = 0.0;
    for (double e : energy.values) amplitude = std::max(amplitude, std::abs(e));
    amplitudes.push_back(amplitude);
    // Per mode the energy oscillates between the conserved modified energy and it plus
    // (w dt)^2/4 of the mode's energy, so the total stays within (wMax dt)^2/4 of E0.
    CHECK(amplitude <= 0.25 * wMax * wMax * dt * dt);

    // No drift: the least-squares slope of the error over the run moves it by less than 1 %
    // of its oscillation amplitude (a non-symplectic method of this order drifts by far more).
    double st = 0, se = 0, stt = 0, ste = 0;
    const double n = double(energy.values.size());
    for (std::size_t i = 0; i < energy.values.size(); ++i) {
      st += energy.times[i];
      se += energy.values[i];
      stt += energy.times[i] * energy.times[i];
      ste += energy.times[i] * energy.values[i];
    }
    const double slope = (n * ste - st * se) / (n * stt - st * st);
    report("verlet energy dt=" + std::to_string(dt) + " amplitude, drift over run",
           {amplitude, slope * tEnd});
    CHECK(std::abs(slope * tEnd) < 0.01 * amplitude);
  }
  const double order = std::log2(amplitudes[0] / amplitudes[1]);
  report("verlet energy error order", {order});
  CHECK(order == Approx(2.0).margin(0.1));  // energy error O(dt^2) for a second-order method
}

TEST_CASE("Velocity Verlet split into several advances on the step grid matches one advance "
          "bitwise",
          "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  struct Case {
    double dt;
    std::vector<double> ends;  // on the step grid t = k dt
  };
  for (const Case& c : {Case{1.0 / 256.0, {0.25, 0.5, 0.75, 1.0}},
                        Case{1e-3, {0.25, 0.3, 0.5, 1.0}}}) {
    const double dt = c.dt;
    INFO("dt = " << dt);
    VerletIntegrator whole({dt});
    State one = problem.initialState();
    whole.advance(problem, one, 1.0, nullptr, nullptr);

    VerletIntegrator split({dt});
    State parts = problem.initialState();
    std::size_t steps = 0, rhs = 0;
    for (double t : c.ends) {
      const AdvanceResult r = split.advance(problem, parts, t, nullptr, nullptr);
      steps += r.work.steps;
      rhs += r.work.rhsEvaluations;
    }
    CHECK(parts.time == one.time);
    CHECK(parts.values == one.values);  // bitwise
    CHECK(steps == whole.stats().steps);
    CHECK(rhs == whole.stats().rhsEvaluations);
    CHECK(split.stats().steps == steps);
    CHECK(split.stats().rhsEvaluations == rhs);
    // One force evaluation per step plus the initial one.
    CHECK(whole.stats().rhsEvaluations == whole.stats().steps + 1);
    CHECK(whole.stats().rejectedSteps == 0);
  }
}

TEST_CASE("Velocity Verlet steps past tEnd and returns the interpolant there", "[integrate]") {
  const Oscillators problem = testing::undampedOscillators(false);
  VerletIntegrator verlet({0.01});
  State s = problem.initialState();
  const AdvanceResult r = verlet.advance(problem, s, 0.125, nullptr, nullptr);
  CHECK(s.time == 0.125);
  CHECK(r.work.steps == 13);  // 13 full steps, to 0.13 s
  CHECK(r.reason == StopReason::ReachedEnd);
  // The interpolant is within the O(dt^2) global error of the exact solution.
  CHECK(maxError(s, problem.exact(problem.initialState(), 0.125)) < 1e-4);
  // Continuing takes no step until the last one is used up, then continues the grid.
  CHECK(verlet.advance(problem, s, 0.13, nullptr, nullptr).work.steps == 0);
  VerletIntegrator whole({0.01});
  State one = problem.initialState();
  whole.advance(problem, one, 0.13, nullptr, nullptr);
  CHECK(s.values == one.values);  // the step end itself, bitwise
}

TEST_CASE("Velocity Verlet split anywhere, with stops and samples, matches one advance bitwise",
          "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  const double dt = 1.0 / 300.0;
  VerletIntegrator whole({dt});
  State one = problem.initialState();
  whole.advance(problem, one, 1.0, nullptr, nullptr);

  testing::GridObserver grid(0.0071, [](const State& y) { return y.values[0]; });
  EventDetector events;
  events.add({"x_0 falls through 0", -1, true, [](double, const double* y) { return y[0]; }});
  VerletIntegrator split({dt});
  State parts = problem.initialState();
  std::size_t stops = 0;
  for (double t : {0.0123, 0.25, 0.2501, 0.777, 1.0}) {
    while (split.advance(problem, parts, t, &events, &grid).reason == StopReason::Event) ++stops;
  }
  CHECK(stops >= 1);
  CHECK(grid.times.size() == 141);  // from t = 0
  CHECK(grid.times.back() == 140 * 0.0071);
  CHECK(parts.time == one.time);
  CHECK(parts.values == one.values);
  CHECK(split.stats().steps == whole.stats().steps);
  CHECK(split.stats().rhsEvaluations == whole.stats().rhsEvaluations);
}

TEST_CASE("A restored Verlet continues bitwise as the one that saved", "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  const double dt = 1.0 / 300.0;
  VerletIntegrator whole({dt});
  State one = problem.initialState();
  whole.advance(problem, one, 0.4321, nullptr, nullptr);
  const IntegratorMemory memory = whole.save(one);
  REQUIRE_FALSE(memory.empty());
  State copy = one;  // another object, as a resumed run has
  whole.advance(problem, one, 1.0, nullptr, nullptr);

  VerletIntegrator restored({dt});
  restored.restore(memory, copy);
  const AdvanceResult r = restored.advance(problem, copy, 1.0, nullptr, nullptr);
  CHECK(r.work.rhsEvaluations == r.work.steps);  // the cached accelerations, no fresh start
  CHECK(copy.values == one.values);
  // A memory that does not fit is refused.
  State other(3, 0);
  CHECK_THROWS_AS(restored.restore(memory, other), ConfigError);
}

TEST_CASE("Velocity Verlet reuses its cached accelerations only for the state it left",
          "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  const double dt = 1.0 / 128.0;
  VerletIntegrator verlet({dt});
  State s = problem.initialState();
  AdvanceResult r = verlet.advance(problem, s, 0.5, nullptr, nullptr);
  CHECK(r.work.rhsEvaluations == r.work.steps + 1);

  SECTION("same state, same time: cache reused") {
    r = verlet.advance(problem, s, 1.0, nullptr, nullptr);
    CHECK(r.work.steps == 64);
    CHECK(r.work.rhsEvaluations == 64);
  }
  SECTION("reset drops the cache and the run stays accurate") {
    verlet.reset();
    const State atHalf = s;
    r = verlet.advance(problem, s, 1.0, nullptr, nullptr);
    CHECK(r.work.rhsEvaluations == r.work.steps + 1);
    // Equal to a fresh integrator started from the same state.
    VerletIntegrator fresh({dt});
    State t = atHalf;
    fresh.advance(problem, t, 1.0, nullptr, nullptr);
    CHECK(t.values == s.values);
    CHECK(maxError(s, problem.exact(problem.initialState(), 1.0)) < 1e-3);
  }
  SECTION("a modified state is picked up") {
    s.posX()[0] += 0.1;
    s.velY()[1] = 0.0;
    const State modified = s;
    r = verlet.advance(problem, s, 1.0, nullptr, nullptr);
    CHECK(r.work.rhsEvaluations == r.work.steps + 1);
    VerletIntegrator fresh({dt});
    State t = modified;
    fresh.advance(problem, t, 1.0, nullptr, nullptr);
    CHECK(t.values == s.values);
    CHECK(maxError(s, problem.exact(modified, 1.0)) < 1e-3);
  }
  SECTION("a modified time is picked up") {
    State restart = problem.initialState();
    restart.time = 0.5;
    s = restart;  // same buffer object, new time and values
    r = verlet.advance(problem, s, 1.0, nullptr, nullptr);
    CHECK(r.work.rhsEvaluations == r.work.steps + 1);
    CHECK(maxError(s, problem.exact(restart, 1.0)) < 1e-3);
  }
  SECTION("another State object with equal contents is not trusted") {
    State copy = s;
    r = verlet.advance(problem, copy, 1.0, nullptr, nullptr);
    CHECK(r.work.rhsEvaluations == r.work.steps + 1);
  }
}

TEST_CASE("Velocity Verlet advance to the current time does nothing", "[integrate]") {
  const Oscillators problem = testing::undampedOscillators(false);
  VerletIntegrator verlet({0.01});
  State s = problem.initialState();
  const State before = s;
  const AdvanceResult r = verlet.advance(problem, s, 0.0, nullptr, nullptr);
  CHECK(r.work.steps == 0);
  CHECK(r.work.rhsEvaluations == 0);
  CHECK(s.values == before.values);
}

TEST_CASE("Velocity Verlet rejects a time step that is not positive and finite", "[integrate]") {
  for (double dt : {0.0, -1e-3, std::numeric_limits<double>::quiet_NaN(),
                    std::numeric_limits<double>::infinity()}) {
    INFO("dt = " << dt);
    try {
      VerletIntegrator bad({dt});
      FAIL("no ConfigError");
    } catch (const ConfigError& e) {
      CHECK_THAT(e.what(), Catch::Contains("integrator.dt"));
    }
  }
}

TEST_CASE("Verlet advance rejects a state that does not fit the dynamics or a past tEnd",
          "[integrate]") {
  const Oscillators problem = testing::undampedOscillators(false);
  VerletIntegrator verlet({0.01});
  State wrong(2, 0);
  CHECK_THROWS_AS(verlet.advance(problem, wrong, 1.0, nullptr, nullptr), ConfigError);
  State s = problem.initialState();
  s.time = 1.0;
  CHECK_THROWS_WITH(verlet.advance(problem, s, 0.5, nullptr, nullptr), Catch::Contains("tEnd"));
  CHECK_THROWS_WITH(
      verlet.advance(problem, s, std::numeric_limits<double>::quiet_NaN(), nullptr, nullptr),
      Catch::Contains("tEnd"));
}

TEST_CASE("An exception from the dynamics leaves Verlet at the last completed step",
          "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  const testing::FailingDynamics failing(problem, 0.5);
  const double dt = 1.0 / 64.0;
  VerletIntegrator verlet({dt});
  State s = problem.initialState();
  // The integrator names its own setting.
  CHECK_THROWS_WITH(verlet.advance(failing, s, 1.0, nullptr, nullptr),
                    Catch::Contains("test force failure") &&
                        Catch::Contains("(try a smaller integrator.dt)"));
  CHECK(s.time == 0.5);  // the step to 0.5 + dt failed
  CHECK(maxError(s, problem.exact(problem.initialState(), 0.5)) < 1e-3);
  // The integrator recovers with working dynamics.
  const AdvanceResult r = verlet.advance(problem, s, 1.0, nullptr, nullptr);
  CHECK(r.work.rhsEvaluations == r.work.steps + 1);
  CHECK(maxError(s, problem.exact(problem.initialState(), 1.0)) < 1e-3);
}

TEST_CASE("A Verlet time step below the resolution of the time is an IntegrationError",
          "[integrate]") {
  const Oscillators problem = testing::undampedOscillators(false);
  VerletIntegrator verlet({1e-20});
  State s = problem.initialState();
  s.time = 1.0;
  CHECK_THROWS_WITH(verlet.advance(problem, s, 2.0, nullptr, nullptr),
                    Catch::Contains("does not advance"));
  CHECK(s.time == 1.0);
}

TEST_CASE("Verlet describes itself with its time step", "[integrate]") {
  CHECK(VerletIntegrator({1e-7}).describe() == "verlet dt=1e-07");
}
