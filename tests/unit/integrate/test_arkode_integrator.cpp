#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "grainpile/core/error.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "test_problems.hpp"

using namespace grainpile;
using namespace grainpile::integrate;
using grainpile::testing::maxError;
using grainpile::testing::observedOrders;
using grainpile::testing::Oscillators;
using grainpile::testing::report;

namespace {

/// Tolerances for the oscillator problems: atol well below rtol |y| (|y| ~ 1).
ArkodeParams accurate(const std::string& table, double rtol) {
  ArkodeParams p;
  p.table = table;
  p.relativeTolerance = rtol;
  p.absoluteTolerancePosition = 1e-3 * rtol;
  p.absoluteToleranceVelocity = 1e-3 * rtol;
  p.absoluteToleranceAux = 1e-3 * rtol;
  p.maxStep = 1.0;
  return p;
}

const char* const kTables[] = {"BOGACKI_SHAMPINE_4_2_3", "DORMAND_PRINCE_7_4_5",
                               "VERNER_8_5_6"};

}  // namespace

TEST_CASE("ARKODE lists the explicit tables with an embedding", "[integrate]") {
  const std::vector<std::string> tables = ArkodeIntegrator::availableTables();
  CHECK(tables.size() == 14);  // the 15 ERK tables of SUNDIALS 6.4 minus KNOTH_WOLKE_3_3
  for (const std::string& t : tables) CHECK(t.rfind("ARKODE_", 0) == 0);
  CHECK(std::count(tables.begin(), tables.end(), "ARKODE_DORMAND_PRINCE_7_4_5") == 1);
  CHECK(std::count(tables.begin(), tables.end(), "ARKODE_KNOTH_WOLKE_3_3") == 0);
}

TEST_CASE("ARKODE tables are found with or without the ARKODE_ prefix and report their order",
          "[integrate]") {
  struct Case {
    const char* name;
    int order;
  };
  for (const Case& c : {Case{"BOGACKI_SHAMPINE_4_2_3", 3}, Case{"ARKODE_BOGACKI_SHAMPINE_4_2_3", 3},
                        Case{"DORMAND_PRINCE_7_4_5", 5}, Case{"ARKODE_VERNER_8_5_6", 6},
                        Case{"FEHLBERG_13_7_8", 8}, Case{"HEUN_EULER_2_1_2", 2}}) {
    INFO(c.name);
    ArkodeParams p;
    p.table = c.name;
    const ArkodeIntegrator arkode(p);
    CHECK(arkode.order() == c.order);
    CHECK_THAT(arkode.describe(), Catch::Contains("order " + std::to_string(c.order)));
  }
}

TEST_CASE("ARKODE global error falls monotonically as rtol falls", "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  const State initial = problem.initialState();
  const double tEnd = 3.0;
  const State exact = problem.exact(initial, tEnd);
  for (const char* table : kTables) {
    std::vector<double> errors;
    for (double rtol : {1e-4, 1e-6, 1e-8, 1e-10}) {
      ArkodeIntegrator arkode(accurate(table, rtol));
      arkode.landAt(tEnd);  // the method's own error at tEnd, not its dense output's
      State s = initial;
      arkode.advance(problem, s, tEnd, nullptr, nullptr);
      REQUIRE(s.time == tEnd);
      errors.push_back(maxError(s, exact));
    }
    report(std::string("arkode ") + table + " errors at rtol 1e-4..1e-10", errors);
    INFO(table);
    for (std::size_t k = 0; k + 1 < errors.size(); ++k) {
      // rtol falls by 100 per row; a local-error control of order q gives a global error
      // falling by about 100^(q/(q+1)) >= 30; a factor 5 is the minimum asked for.
      CHECK(errors[k + 1] < errors[k] / 5.0);
    }
    // The global error is not bounded by rtol, but for this smooth problem it stays within
    // a modest multiple of it at the tightest setting.
    CHECK(errors.back() < 1e-7);
  }
}

TEST_CASE("ARKODE at a fixed step shows the order of its table", "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  const State initial = problem.initialState();
  const double tEnd = 2.0;
  const State exact = problem.exact(initial, tEnd);
  for (const char* table : kTables) {
    ArkodeParams p = accurate(table, 1e-4);
    std::vector<double> errors;
    int order = 0;
    for (int n : {8, 16, 32, 64}) {
      p.fixedStep = tEnd / n;  // powers of two: the steps land on tEnd exactly
      ArkodeIntegrator arkode(p);
      order = arkode.order();
      State s = initial;
      const AdvanceResult r = arkode.advance(problem, s, tEnd, nullptr, nullptr);
      CHECK(r.work.steps == std::size_t(n));
      CHECK(r.work.rejectedSteps == 0);
      errors.push_back(maxError(s, exact));
    }
    const std::vector<double> orders = observedOrders(errors);
    report(std::string("arkode fixed-step ") + table + " errors", errors);
    report(std::string("arkode fixed-step ") + table + " orders", orders);
    INFO(table);
    // The last pair is the most asymptotic; 0.3 leaves room for the next error term.
    CHECK(orders.back() == Approx(double(order)).margin(0.3));
    CHECK(orders[orders.size() - 2] == Approx(double(order)).margin(0.3));
  }
}

TEST_CASE("Every available ARKODE table keeps its order at a fixed step", "[integrate]") {
  // Guards the repair of SUNDIALS 6.4's false "first same as last" reuse for tables with
  // c_s = 1 (llnl/sundials#311): unrepaired, VERNER_8_5_6 shows order 3, SAYFY_ABURUB_6_3_4
  // and ARK324L2SA_ERK_4_2_3 order 2.
  const Oscillators problem = testing::dampedOscillators(true);
  const State initial = problem.initialState();
  const double tEnd = 2.0;
  const State exact = problem.exact(initial, tEnd);
  for (const std::string& table : ArkodeIntegrator::availableTables()) {
    ArkodeParams p = accurate(table, 1e-4);
    int order = ArkodeIntegrator(p).order();
    // Steps in the asymptotic range and above round-off for this problem.
    const int n0 = order >= 7 ? 4 : 16;
    std::vector<double> errors;
    for (int n : {n0, 2 * n0, 4 * n0}) {
      p.fixedStep = tEnd / n;
      ArkodeIntegrator arkode(p);
      State s = initial;
      arkode.advance(problem, s, tEnd, nullptr, nullptr);
      errors.push_back(maxError(s, exact));
    }
    const std::vector<double> orders = observedOrders(errors);
    report(table + " fixed-step orders", orders);
    INFO(table << " errors " << errors[0] << " " << errors[1] << " " << errors[2]);
    CHECK(orders.back() == Approx(double(order)).margin(0.3));
  }
}

TEST_CASE("ARKODE split into several advances stays close to one advance", "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  const ArkodeParams p = accurate("DORMAND_PRINCE_7_4_5", 1e-9);
  ArkodeIntegrator whole(p);
  State one = problem.initialState();
  const AdvanceResult r = whole.advance(problem, one, 2.0, nullptr, nullptr);
  CHECK(r.work.steps == whole.stats().steps);

  ArkodeIntegrator split(p);
  State parts = problem.initialState();
  IntegratorStats sum;
  for (double t : {0.3, 0.7, 0.7, 1.55, 2.0}) {
    const AdvanceResult part = split.advance(problem, parts, t, nullptr, nullptr);
    CHECK(parts.time == t);
    sum.steps += part.work.steps;
    sum.rhsEvaluations += part.work.rhsEvaluations;
    sum.rejectedSteps += part.work.rejectedSteps;
  }
  // Each stop time shortens one step; the trajectories differ by about the global error
  // (~1e-9 here, see the rtol test), far below the solution scale.
  const double difference = maxError(parts, one);
  report("arkode split vs whole difference", {difference});
  CHECK(difference < 1e-8);
  CHECK(maxError(parts, problem.exact(problem.initialState(), 2.0)) < 1e-8);
  CHECK(split.stats().steps == sum.steps);
  CHECK(split.stats().rhsEvaluations == sum.rhsEvaluations);
  CHECK(split.stats().rejectedSteps == sum.rejectedSteps);
  // Continuing without re-initialisation: far fewer steps than restarting at every split.
  CHECK(sum.steps < r.work.steps + 10);
}

TEST_CASE("ARKODE re-initialises after reset, a modified state or another State object",
          "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  const ArkodeParams p = accurate("DORMAND_PRINCE_7_4_5", 1e-9);
  ArkodeIntegrator arkode(p);
  State s = problem.initialState();
  arkode.advance(problem, s, 0.5, nullptr, nullptr);

  SECTION("reset, then advance") {
    arkode.reset();
    const State atHalf = s;
    const AdvanceResult afterReset = arkode.advance(problem, s, 1.0, nullptr, nullptr);
    // Like a fresh integrator from the same state, but ERKStepReset starts from the last
    // step size instead of estimating a small first one (measured: 27 steps against 35), so
    // the results differ within the ~1e-9 global error of rtol 1e-9 (measured: 1.5e-11).
    ArkodeIntegrator fresh(p);
    State t = atHalf;
    const AdvanceResult fromFresh = fresh.advance(problem, t, 1.0, nullptr, nullptr);
    report("arkode reset vs fresh difference, steps, rhs",
           {maxError(s, t), double(afterReset.work.steps), double(fromFresh.work.steps),
            double(afterReset.work.rhsEvaluations), double(fromFresh.work.rhsEvaluations)});
    CHECK(maxError(s, t) < 1e-9);
    CHECK(maxError(s, problem.exact(problem.initialState(), 1.0)) < 1e-8);
    // Reset keeps ARKODE's counters; the totals still equal the sum of the calls.
    CHECK(arkode.stats().steps > fresh.stats().steps);
  }
  SECTION("a modified state is picked up") {
    s.posX()[0] += 0.1;
    s.velY()[2] = -0.3;
    s.aux()[1] = 1.0;
    const State modified = s;
    arkode.advance(problem, s, 1.0, nullptr, nullptr);
    CHECK(maxError(s, problem.exact(modified, 1.0)) < 1e-8);
  }
  SECTION("a modified time is picked up") {
    State restart = problem.initialState();
    restart.time = 0.25;  // earlier than where ARKODE stands
    s = restart;
    arkode.advance(problem, s, 1.0, nullptr, nullptr);
    CHECK(maxError(s, problem.exact(restart, 1.0)) < 1e-8);
  }
  SECTION("another State object") {
    State other = problem.initialState();
    other.time = 0.1;
    const State start = other;
    arkode.advance(problem, other, 1.0, nullptr, nullptr);
    CHECK(maxError(other, problem.exact(start, 1.0)) < 1e-8);
    // And back to the first one, left at 0.5.
    arkode.advance(problem, s, 1.0, nullptr, nullptr);
    CHECK(maxError(s, problem.exact(problem.initialState(), 1.0)) < 1e-8);
  }
  SECTION("a state of another size") {
    const Oscillators small({3.0}, 2.0, 0.1, false);
    State other = small.initialState();
    const State start = other;
    arkode.advance(small, other, 1.0, nullptr, nullptr);
    CHECK(maxError(other, small.exact(start, 1.0)) < 1e-8);
  }
}

TEST_CASE("ARKODE reports its work per call and in total", "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(false);
  ArkodeParams p = accurate("BOGACKI_SHAMPINE_4_2_3", 1e-6);
  p.initialStep = 0.5;  // far too large: forces error-test failures
  ArkodeIntegrator arkode(p);
  State s = problem.initialState();
  const AdvanceResult first = arkode.advance(problem, s, 1.0, nullptr, nullptr);
  const AdvanceResult second = arkode.advance(problem, s, 2.0, nullptr, nullptr);
  CHECK(first.work.steps > 0);
  CHECK(first.work.rejectedSteps > 0);
  // BS23 is FSAL: three new evaluations per attempted step, plus the initial one.
  CHECK(first.work.rhsEvaluations ==
        3 * (first.work.steps + first.work.rejectedSteps) + 1);
  CHECK(arkode.stats().steps == first.work.steps + second.work.steps);
  CHECK(arkode.stats().rhsEvaluations ==
        first.work.rhsEvaluations + second.work.rhsEvaluations);
  CHECK(arkode.stats().rejectedSteps == first.work.rejectedSteps + second.work.rejectedSteps);
}

TEST_CASE("ARKODE running out of steps throws IntegrationError naming ARK_TOO_MUCH_WORK",
          "[integrate]") {
  const Oscillators problem = testing::undampedOscillators(false);
  ArkodeParams p = accurate("DORMAND_PRINCE_7_4_5", 1e-8);
  p.maxStep = 0.01;
  p.maxStepsPerCall = 5;
  ArkodeIntegrator arkode(p);
  State s = problem.initialState();
  try {
    arkode.advance(problem, s, 10.0, nullptr, nullptr);
    FAIL("no IntegrationError");
  } catch (const IntegrationError& e) {
    CHECK_THAT(e.what(), Catch::Contains("ARK_TOO_MUCH_WORK"));
    CHECK_THAT(e.what(), Catch::Contains("t = "));
    CHECK(e.time() > 0.0);
    CHECK(e.time() <= 0.06 + 1e-12);  // 6 steps of at most 0.01 s
    // The state holds ARKODE's last accepted step.
    CHECK(s.time == e.time());
    CHECK(maxError(s, problem.exact(problem.initialState(), s.time)) < 1e-7);
  }
  // The first step (ARK_ONE_STEP, so that ARKODE's first-step estimate does not depend on
  // the output time), then the call that runs out after 5.
  CHECK(arkode.stats().steps == 6);
}

TEST_CASE("An exception from the dynamics propagates out of ARKODE unchanged", "[integrate]") {
  const Oscillators problem = testing::dampedOscillators(true);
  const testing::FailingDynamics failing(problem, 0.5);
  ArkodeParams p = accurate("DORMAND_PRINCE_7_4_5", 1e-8);
  p.maxStep = 0.05;
  ArkodeIntegrator arkode(p);
  State s = problem.initialState();
  try {
    arkode.advance(failing, s, 1.0, nullptr, nullptr);
    FAIL("no NumericalError");
  } catch (const NumericalError& e) {
    CHECK(e.cause() == "test force failure");
    CHECK(e.time() > 0.5);
    // The integrator names its own setting.
    CHECK(std::string(e.what()).find("(try a tighter integrator.rtol)") != std::string::npos);
  }
  // The state is a consistent solution point before the failure (here: the start).
  CHECK(s.time <= 0.5);
  CHECK(maxError(s, problem.exact(problem.initialState(), s.time)) < 1e-7);
  // The integrator is usable again.
  arkode.advance(problem, s, 1.0, nullptr, nullptr);
  CHECK(maxError(s, problem.exact(problem.initialState(), 1.0)) < 1e-7);
}

TEST_CASE("An exception from a root function propagates out of ARKODE unchanged",
          "[integrate]") {
  struct RootFailure : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  const Oscillators problem = testing::circularOrbit();
  EventDetector events;
  events.add({"fails late", 0, false, [](double t, const double* y) {
                if (t > 0.3) throw RootFailure("root function failed");
                return y[0];
              }});
  ArkodeParams p = accurate("DORMAND_PRINCE_7_4_5", 1e-8);
  p.maxStep = 0.05;
  ArkodeIntegrator arkode(p);
  State s = testing::circularStart();
  CHECK_THROWS_AS(arkode.advance(problem, s, 1.0, &events, nullptr), RootFailure);
  CHECK(s.time <= 0.3);
  CHECK(maxError(s, problem.exact(testing::circularStart(), s.time)) < 1e-6);
}

TEST_CASE("ARKODE rejects every out-of-range parameter, naming it", "[integrate]") {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    const char* name;
    void (*set)(ArkodeParams&);
  };
  const Case cases[] = {
      {"integrator.rtol", [](ArkodeParams& p) { p.relativeTolerance = 0.0; }},
      {"integrator.rtol", [](ArkodeParams& p) { p.relativeTolerance = -1e-6; }},
      {"integrator.rtol", [](ArkodeParams& p) { p.relativeTolerance = 1.0; }},
      {"integrator.rtol", [](ArkodeParams& p) { p.relativeTolerance = nan; }},
      {"integrator.atol_position", [](ArkodeParams& p) { p.absoluteTolerancePosition = 0.0; }},
      {"integrator.atol_velocity", [](ArkodeParams& p) { p.absoluteToleranceVelocity = -1.0; }},
      {"ArkodeParams::absoluteToleranceAux", [](ArkodeParams& p) { p.absoluteToleranceAux = nan; }},
      {"integrator.max_step", [](ArkodeParams& p) { p.maxStep = -1e-4; }},
      {"integrator.max_step", [](ArkodeParams& p) { p.maxStep = 0.0; }},
      {"ArkodeParams::initialStep", [](ArkodeParams& p) { p.initialStep = -1e-6; }},
      {"ArkodeParams::maxStepsPerCall", [](ArkodeParams& p) { p.maxStepsPerCall = 0; }},
      {"integrator.fixed_step", [](ArkodeParams& p) { p.fixedStep = -1e-3; }},
      {"integrator.fixed_step", [](ArkodeParams& p) { p.fixedStep = 2.0 * p.maxStep; }},
      {"integrator.table", [](ArkodeParams& p) { p.table = "RUNGE_KUTTA_4"; }},
      {"integrator.table", [](ArkodeParams& p) { p.table = "KNOTH_WOLKE_3_3"; }},
  };
  for (const Case& c : cases) {
    ArkodeParams p;
    c.set(p);
    INFO(c.name);
    try {
      ArkodeIntegrator bad(p);
      FAIL("no ConfigError");
    } catch (const ConfigError& e) {
      CHECK_THAT(e.what(), Catch::Contains(c.name));
    }
  }
  // The unknown-table message lists what is available.
  ArkodeParams p;
  p.table = "RUNGE_KUTTA_4";
  CHECK_THROWS_WITH(ArkodeIntegrator(p), Catch::Contains("ARKODE_DORMAND_PRINCE_7_4_5") &&
                                             Catch::Contains("ARKODE_VERNER_8_5_6"));
}

TEST_CASE("ARKODE's steps do not depend on output times, observers or stopping events",
          "[integrate]") {
  const Oscillators problem = testing::circularOrbit();
  const ArkodeParams p = accurate("DORMAND_PRINCE_7_4_5", 1e-7);
  ArkodeIntegrator whole(p);
  State one = testing::circularStart();
  whole.advance(problem, one, 2.0, nullptr, nullptr);

  // The same span in uneven pieces, with a stopping event (x falls through 0 twice a turn)
  // and an observer sampling every 0.013 s.
  testing::GridObserver grid(0.013, [](const State& y) { return y.values[0]; });
  EventDetector events;
  events.add({"x falls through 0", -1, true, [](double, const double* y) { return y[0]; }});
  ArkodeIntegrator split(p);
  State parts = testing::circularStart();
  std::size_t stops = 0;
  for (double t : {0.1, 0.37, 0.3701, 1.0, 1.61, 2.0}) {
    while (split.advance(problem, parts, t, &events, &grid).reason == StopReason::Event) ++stops;
  }
  CHECK(stops == 2);
  CHECK(grid.times.size() == 154);  // from t = 0
  CHECK(grid.times.back() == 153 * 0.013);
  CHECK(parts.time == one.time);
  CHECK(parts.values == one.values);  // bitwise: the same steps, the same dense output
  CHECK(split.stats().steps == whole.stats().steps);
  CHECK(split.stats().rejectedSteps == whole.stats().rejectedSteps);
}

TEST_CASE("ARKODE's warnings go to the message sink, not to stderr", "[integrate]") {
  const Oscillators problem = testing::circularOrbit();
  EventDetector events;
  events.add({"always zero", 0, false, [](double, const double*) { return 0.0; }});
  ArkodeIntegrator arkode(accurate("DORMAND_PRINCE_7_4_5", 1e-6));
  std::vector<std::string> lines;
  arkode.setMessageSink([&lines](const std::string& line) { lines.push_back(line); });
  State s = testing::circularStart();
  arkode.advance(problem, s, 0.5, &events, nullptr);
  REQUIRE(lines.size() == 1);
  CHECK_THAT(lines[0], Catch::Contains("ARKODE warning") && Catch::Contains("identically 0"));
}
