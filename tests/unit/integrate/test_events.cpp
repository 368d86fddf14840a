#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "grainpile/protocol/events.hpp"
#include "test_problems.hpp"

using namespace grainpile;
using namespace grainpile::integrate;
using grainpile::testing::maxError;
using grainpile::testing::Oscillators;
using grainpile::testing::report;

namespace {

/**
 * On the circular orbit x = cos(2 pi t): x crosses 0 downward at t = 1/4 + k, upward at
 * 3/4 + k; x - 1/2 crosses downward at 1/6 + k, upward at 5/6 + k.
 */
EventDetector orbitEvents(bool stopAtDownwardZero) {
  EventDetector events;
  events.add({"x falls through 0", -1, stopAtDownwardZero,
              [](double, const double* y) { return y[0]; }});
  events.add({"x rises through 0", +1, false, [](double, const double* y) { return y[0]; }});
  events.add({"x passes 1/2", 0, false, [](double, const double* y) { return y[0] - 0.5; }});
  return events;
}

struct Expected {
  double time;
  std::size_t index;
  int direction;
};

/// Every crossing of orbitEvents in (t0, t1], in time order.
std::vector<Expected> expectedCrossings(double t0, double t1) {
  std::vector<Expected> all;
  for (int k = 0; k < 4; ++k) {
    all.push_back({1.0 / 6.0 + k, 2, -1});
    all.push_back({0.25 + k, 0, -1});
    all.push_back({0.75 + k, 1, +1});
    all.push_back({5.0 / 6.0 + k, 2, +1});
  }
  std::vector<Expected> in;
  for (const Expected& e : all) {
    if (e.time > t0 && e.time <= t1) in.push_back(e);
  }
  return in;
}

void checkEvents(const std::vector<Event>& found, const std::vector<Expected>& expected,
                 double tolerance, const std::string& what) {
  REQUIRE(found.size() == expected.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < found.size(); ++k) {
    INFO(what << " event " << k << " at " << found[k].time);
    CHECK(found[k].index == expected[k].index);
    CHECK(found[k].direction == expected[k].direction);
    CHECK(found[k].time == Approx(expected[k].time).margin(tolerance));
    worst = std::max(worst, std::abs(found[k].time - expected[k].time));
  }
  report(what + " worst event time error [s]", {worst});
}

std::unique_ptr<Integrator> makeArkode() {
  ArkodeParams p;
  p.relativeTolerance = 1e-10;
  p.absoluteTolerancePosition = 1e-12;
  p.absoluteToleranceVelocity = 1e-12;
  p.maxStep = 0.01;
  return std::make_unique<ArkodeIntegrator>(p);
}

constexpr double kVerletDt = 1e-3;
// Verlet: bisection on the Hermite interpolant locates a crossing of its trajectory to far
// below dt; the trajectory's own phase error, (w dt)^2/24 w t ~ 1.6e-6 t here, dominates.
// Asked: 1 % of dt.
constexpr double kVerletEventTolerance = 0.01 * kVerletDt;
// ARKODE: rtol 1e-10 gives positions to ~1e-10, so crossing times to ~1e-10 / |x'| (2 pi).
constexpr double kArkodeEventTolerance = 1e-9;

}  // namespace

TEST_CASE("Both integrators find the crossings of the orbit at the right times and "
          "directions",
          "[integrate]") {
  const Oscillators problem = testing::circularOrbit();
  const EventDetector events = orbitEvents(false);
  const double tEnd = 2.3;
  SECTION("Verlet") {
    VerletIntegrator verlet({kVerletDt});
    State s = testing::circularStart();
    const AdvanceResult r = verlet.advance(problem, s, tEnd, &events, nullptr);
    CHECK(r.reason == StopReason::ReachedEnd);
    checkEvents(r.events, expectedCrossings(0.0, tEnd), kVerletEventTolerance, "verlet");
  }
  SECTION("ARKODE") {
    auto arkode = makeArkode();
    State s = testing::circularStart();
    const AdvanceResult r = arkode->advance(problem, s, tEnd, &events, nullptr);
    CHECK(r.reason == StopReason::ReachedEnd);
    CHECK(s.time == tEnd);
    checkEvents(r.events, expectedCrossings(0.0, tEnd), kArkodeEventTolerance, "arkode");
  }
}

TEST_CASE("A stopping event ends the advance at the crossing with the state there",
          "[integrate]") {
  const Oscillators problem = testing::circularOrbit();
  const EventDetector events = orbitEvents(true);
  struct Setup {
    std::string name;
    std::unique_ptr<Integrator> integrator;
    double timeTolerance, stateTolerance;
  };
  std::vector<Setup> setups;
  // Verlet's state at the crossing: the linear velocity interpolant errs by up to
  // |v''| dt^2 / 8 = (2 pi)^3 dt^2 / 8 = 3.1e-5 m/s; the positions (cubic Hermite) and the
  // scheme's global error, (2 pi)^3 dt^2 t / 24, are far smaller.
  setups.push_back({"verlet", std::make_unique<VerletIntegrator>(VerletParams{kVerletDt}),
                    kVerletEventTolerance, 2.0 * 31.0 * kVerletDt * kVerletDt});
  setups.push_back({"arkode", makeArkode(), kArkodeEventTolerance, 1e-8});
  for (Setup& setup : setups) {
    INFO(setup.name);
    Integrator& integrator = *setup.integrator;
    State s = testing::circularStart();
    AdvanceResult r = integrator.advance(problem, s, 1.0, &events, nullptr);
    CHECK(r.reason == StopReason::Event);
    checkEvents(r.events, expectedCrossings(0.0, 0.25), setup.timeTolerance,
                setup.name + " stop");
    REQUIRE(!r.events.empty());
    CHECK(s.time == r.events.back().time);
    CHECK(std::abs(s.posX()[0]) < setup.timeTolerance);  // |x'| = 2 pi at the crossing
    CHECK(maxError(s, problem.exact(testing::circularStart(), s.time)) < setup.stateTolerance);

    // Resuming does not report the same crossing again and runs to the next stop.
    r = integrator.advance(problem, s, 1.0, &events, nullptr);
    CHECK(r.reason == StopReason::ReachedEnd);
    CHECK(s.time == 1.0);
    checkEvents(r.events, expectedCrossings(0.25, 1.0), setup.timeTolerance,
                setup.name + " resume");
    r = integrator.advance(problem, s, 2.0, &events, nullptr);
    CHECK(r.reason == StopReason::Event);
    checkEvents(r.events, expectedCrossings(1.0, 1.25), setup.timeTolerance,
                setup.name + " second stop");
    CHECK(s.time == Approx(1.25).margin(setup.timeTolerance));
  }
}

TEST_CASE("A crossing exactly at a Verlet step end is reported once", "[integrate]") {
  // Free flight x = -1 + t (no spring): x = 0 at t = 1, a step end for dt = 1/64.
  const Oscillators freeFlight({1.0}, 0.0, 0.0, false);
  EventDetector events;
  events.add({"x rises through 0", +1, true, [](double, const double* y) { return y[0]; }});
  VerletIntegrator verlet({1.0 / 64.0});
  State s(1, 0);
  s.posX()[0] = -1.0;
  s.velX()[0] = 1.0;
  AdvanceResult r = verlet.advance(freeFlight, s, 2.0, &events, nullptr);
  REQUIRE(r.events.size() == 1);
  CHECK(r.events[0].time == 1.0);
  CHECK(s.time == 1.0);
  CHECK(s.posX()[0] == 0.0);
  r = verlet.advance(freeFlight, s, 2.0, &events, nullptr);
  CHECK(r.events.empty());
  CHECK(s.time == 2.0);
}

TEST_CASE("A root function flat at zero amid 1e-19 rounding noise is located, not looped on",
          "[integrate]") {
  // g is x - 1/2 scaled to 1e-7 and rounded to steps of 1e-19: exactly 0 on a plateau a few
  // 1e-12 wide around the crossing at t = 5/6, +-1e-19 just outside it, as the filtered
  // roughness's R - z is near its minimum. Read through awayFromZero, as the tilt events
  // are. With an exact zero read as the smallest denormal (the old rule) ARKODE's bracketing
  // product glo * ghi underflowed to -0, the Illinois weight doubled without bound and the
  // rootfinding asked for g at t = +-inf forever.
  const Oscillators problem = testing::circularOrbit();
  EventDetector events;
  events.add({"noisy x rises through 1/2", +1, true, [](double, const double* y) {
                return protocol::awayFromZero(std::round((y[0] - 0.5) * 1e12) * 1e-19);
              }});
  CHECK(protocol::awayFromZero(0.0) == protocol::kEventFloor);
  CHECK(protocol::awayFromZero(-0.0) == protocol::kEventFloor);
  CHECK(protocol::awayFromZero(-1e-200) == -protocol::kEventFloor);
  CHECK(protocol::awayFromZero(-1e-19) == -1e-19);
  CHECK(-1e-19 * protocol::awayFromZero(0.0) < 0.0);  // the product ARKODE tests stays signed
  std::vector<std::unique_ptr<Integrator>> integrators;
  integrators.push_back(std::make_unique<VerletIntegrator>(VerletParams{kVerletDt}));
  integrators.push_back(makeArkode());
  for (auto& integrator : integrators) {
    INFO(integrator->describe());
    State s = testing::circularStart();
    const AdvanceResult r = integrator->advance(problem, s, 1.0, &events, nullptr);
    REQUIRE(r.reason == StopReason::Event);
    REQUIRE(r.events.size() == 1);
    CHECK(r.events[0].time == Approx(5.0 / 6.0).margin(kVerletEventTolerance));
  }
}
