#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "grainpile/core/error.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "grainpile/protocol/events.hpp"

using namespace grainpile;
using Catch::Matchers::WithinAbs;

namespace {

/// Grains on prescribed trajectories: constant accelerations, plus the filtered roughness.
class Prescribed final : public integrate::Dynamics {
 public:
  Prescribed(std::vector<double> ax, std::vector<double> ay, const protocol::FilteredRoughness* filter)
      : ax_(std::move(ax)), ay_(std::move(ay)), filter_(filter) {}
  std::size_t grainCount() const override { return ax_.size(); }
  std::size_t auxCount() const override { return filter_ ? 1 : 0; }
  unsigned rangeAccelerations(double, const double*, std::size_t lo, std::size_t hi,
                              double* acc) const override {
    for (std::size_t i = lo; i < hi; ++i) {
      acc[i] = ax_[i];
      acc[ax_.size() + i] = ay_[i];
    }
    return 0;
  }
  void auxRates(double, const double* y, double* zDot) const override { zDot[0] = filter_->rate(y); }
  bool velocityDependent() const override { return false; }

 private:
  std::vector<double> ax_, ay_;
  const protocol::FilteredRoughness* filter_;
};

std::vector<std::unique_ptr<integrate::Integrator>> bothIntegrators(double verletStep) {
  std::vector<std::unique_ptr<integrate::Integrator>> list;
  list.push_back(std::make_unique<integrate::VerletIntegrator>(integrate::VerletParams{verletStep}));
  integrate::ArkodeParams ap;
  ap.relativeTolerance = 1e-10;
  ap.absoluteTolerancePosition = 1e-14;
  ap.absoluteToleranceVelocity = 1e-12;
  ap.absoluteToleranceAux = 1e-14;
  ap.maxStep = 1e-3;
  list.push_back(std::make_unique<integrate::ArkodeIntegrator>(ap));
  return list;
}

/// First event time of function 0 in [0, tEnd].
double firstEvent(integrate::Integrator& integrator, const integrate::Dynamics& dyn, State s, double tEnd,
                  std::function<double(double, const double*)> g) {
  integrate::EventDetector events;
  events.add({"event", +1, true, std::move(g)});
  const auto r = integrator.advance(dyn, s, tEnd, &events, nullptr);
  REQUIRE(r.reason == integrate::StopReason::Event);
  REQUIRE_FALSE(r.events.empty());
  return r.events.front().time;
}

}  // namespace

TEST_CASE("The onset fires when the median surface grain has moved one diameter downslope", "[protocol]") {
  // x_i = x_i0 + a_i t^2 / 2: the median acceleration 3 m/s^2 crosses d at sqrt(2 d / 3).
  const double d = 2e-3;
  State start(5);
  start.posX() << 0.01, 0.02, 0.03, 0.04, 0.05;
  const protocol::OnsetCriterion onset({0, 1, 2, 3, 4}, start, d, 0.5);
  const Prescribed dyn({5, 1, 3, 2, 4}, {0, 0, 0, 0, 0}, nullptr);
  const double expected = std::sqrt(2 * d / 3);
  std::vector<double> found;
  for (auto& integrator : bothIntegrators(1e-4)) {
    found.push_back(firstEvent(*integrator, dyn, start, 0.1, [&](double, const double* y) { return onset(y); }));
    // Verlet integrates constant accelerations exactly; its crossing comes from the Hermite
    // interpolant and bisection (well below a step); ARKODE's rootfinding to ~1e-12 s.
    CHECK_THAT(found.back(), WithinAbs(expected, 1e-7));
  }
  CHECK_THAT(found[0], WithinAbs(found[1], 1e-4));  // within one Verlet step of each other
}

TEST_CASE("The commencement is where the median surface velocity rises through v_c", "[protocol]") {
  // Five grains start moving upslope at -0.01 m/s and accelerate downslope at 1, 2, 3, 4 and
  // 5 m/s^2: the median (3 m/s^2) passes v_c = 1.4e-3 m/s at (0.01 + v_c) / 3 s, before the
  // median displacement passes d. Two fast grains (a wall collapse) cannot advance it.
  State start(5);
  start.velX() << -0.01, -0.01, -0.01, -0.01, -0.01;
  const double vc = 1.4e-3;
  const protocol::CommencementCriterion commencement({0, 1, 2, 3, 4}, 5, vc, 0.5);
  const Prescribed dyn({1, 2, 3, 4, 5}, {0, 0, 0, 0, 0}, nullptr);
  for (auto& integrator : bothIntegrators(1e-4)) {
    const double t = firstEvent(*integrator, dyn, start, 0.1, [&](double, const double* y) { return commencement(y); });
    CHECK_THAT(t, WithinAbs((0.01 + vc) / 3.0, 1e-7));
  }
  const Prescribed collapse({100, 100, 0.5, 0.5, 0.5}, {0, 0, 0, 0, 0}, nullptr);
  for (auto& integrator : bothIntegrators(1e-4)) {
    const double t = firstEvent(*integrator, collapse, start, 0.5, [&](double, const double* y) { return commencement(y); });
    CHECK_THAT(t, WithinAbs((0.01 + vc) / 0.5, 1e-7));
  }
  CHECK_THROWS_WITH(protocol::CommencementCriterion({0}, 5, 0.0, 0.5), Catch::Contains("observe.commencement_speed"));
}

TEST_CASE("A few fast grains at a wall do not fire the onset", "[protocol]") {
  // Two of five grains race away (a local collapse); the median moves at 0.5 m/s^2.
  const double d = 2e-3;
  State start(5);
  const protocol::OnsetCriterion onset({0, 1, 2, 3, 4}, start, d, 0.5);
  const Prescribed dyn({100, 100, 0.5, 0.5, 0.5}, {0, 0, 0, 0, 0}, nullptr);
  for (auto& integrator : bothIntegrators(1e-4)) {
    const double t = firstEvent(*integrator, dyn, start, 0.5, [&](double, const double* y) { return onset(y); });
    CHECK_THAT(t, WithinAbs(std::sqrt(2 * d / 0.5), 1e-7));  // not sqrt(2 d / 100) = 0.0063 s
  }
}

TEST_CASE("The filtered roughness minimum is found where theory puts it, by both integrators", "[protocol]") {
  // Two surface grains at c +- u(t), u = a + b (t - t_m)^2: the surface width is u. The filter
  // z' = (u - z)/tau, z(0) = u(0), gives z = u - tau u' + tau^2 u'' + C exp(-t/tau) with
  // C = tau u'(0) - tau^2 u''; its minimum solves t - t_m = tau - (t_m + tau) exp(-t/tau).
  const double a = 1e-4, b = 0.1, tm = 0.05, tau = 0.005, c = 0.01;
  double expected = tm + tau;
  for (int it = 0; it < 100; ++it) expected = tm + tau - (tm + tau) * std::exp(-expected / tau);
  State start(2, 1);
  const double u0 = a + b * tm * tm, du0 = -2 * b * tm;
  start.posY() << c + u0, c - u0;
  start.velY() << du0, -du0;
  const observe::SurfaceSets sets{{0, 1}, {0, 1}, observe::SurfaceRule::Lattice};
  const protocol::FilteredRoughness filter(sets, 2, protocol::RoughnessSignal::SurfaceWidth, tau);
  start.aux()[0] = filter.signal(start.data());
  REQUIRE_THAT(start.aux()[0], WithinAbs(u0, 1e-15));
  const Prescribed dyn({0, 0}, {2 * b, -2 * b}, &filter);
  std::vector<double> found;
  for (auto& integrator : bothIntegrators(1e-4)) {
    found.push_back(firstEvent(*integrator, dyn, start, 0.2,
                               [&](double, const double* y) { return filter.minimumFunction(y); }));
    // Heun's second-order error on z over 550 steps of 1e-4 s shifts the crossing by far less
    // than a step; ARKODE at rtol 1e-10 is exact to ~1e-9 s.
    CHECK_THAT(found.back(), WithinAbs(expected, 2e-6));
  }
  CHECK_THAT(found[0], WithinAbs(found[1], 1e-4));
}

namespace {

/// (event, time) of every event an integrator finds in [0, tEnd], resuming after each stop
/// as the protocol does.
std::vector<std::pair<protocol::TiltEvent, double>> routedEvents(integrate::Integrator& integrator,
                                                                  const integrate::Dynamics& dyn, State s,
                                                                  double tEnd,
                                                                  const integrate::EventDetector& events) {
  const protocol::EventRoutes routes(events);
  std::vector<std::pair<protocol::TiltEvent, double>> found;
  while (s.time < tEnd) {
    const auto r = integrator.advance(dyn, s, tEnd, &events, nullptr);
    for (const integrate::Event& e : r.events) found.emplace_back(routes(e), e.time);
  }
  return found;
}

}  // namespace

TEST_CASE("Tilt events are told apart by name, whatever the order of the functions", "[protocol]") {
  // The roughness set-up above, with both grains also sliding downslope at 2 m/s^2: the onset
  // (d = 4e-4 m) at sqrt(2 d / 2) = 0.02 s, before the filtered roughness minimum.
  const double a = 1e-4, b = 0.1, tm = 0.05, tau = 0.005, c = 0.01, d = 4e-4;
  double minimum = tm + tau;
  for (int it = 0; it < 100; ++it) minimum = tm + tau - (tm + tau) * std::exp(-minimum / tau);
  State start(2, 1);
  const double u0 = a + b * tm * tm, du0 = -2 * b * tm;
  start.posY() << c + u0, c - u0;
  start.velY() << du0, -du0;
  const observe::SurfaceSets sets{{0, 1}, {0, 1}, observe::SurfaceRule::Lattice};
  const protocol::FilteredRoughness filter(sets, 2, protocol::RoughnessSignal::SurfaceWidth, tau);
  start.aux()[0] = filter.signal(start.data());
  const protocol::OnsetCriterion onset(sets.surface, start, d, 0.5);
  const Prescribed dyn({2, 2}, {2 * b, -2 * b}, &filter);

  // Both grains move downslope at 2 m/s^2 from rest: the commencement speed is passed at
  // v_c / 2 m/s^2 = 0.7 ms, a crossing reported without stopping.
  const protocol::CommencementCriterion commencement(sets.surface, 2, 1.4e-3, 0.5);
  integrate::EventDetector reversed;  // the protocol's functions, added the other way round
  reversed.add({"commencement", +1, false, [&](double, const double* y) { return commencement(y); }});
  reversed.add({"roughness_minimum", +1, true, [&](double, const double* y) { return filter.minimumFunction(y); }});
  reversed.add({"onset", +1, true, [&](double, const double* y) { return onset(y); }});
  REQUIRE(protocol::EventRoutes(reversed)(integrate::Event{0.0, 1, +1}) == protocol::TiltEvent::RoughnessMinimum);
  const integrate::EventDetector standard = protocol::tiltEvents(onset, filter, commencement);
  REQUIRE(standard.functions().front().name == "onset");

  for (auto& integrator : bothIntegrators(1e-4)) {
    auto found = routedEvents(*integrator, dyn, start, 0.1, reversed);
    REQUIRE(found.size() == 3);
    CHECK(found[0].first == protocol::TiltEvent::Commencement);
    CHECK_THAT(found[0].second, WithinAbs(0.7e-3, 1e-7));
    found.erase(found.begin());
    CHECK(found[0].first == protocol::TiltEvent::Onset);
    CHECK_THAT(found[0].second, WithinAbs(0.02, 1e-7));  // tolerance as for the onset above
    CHECK(found[1].first == protocol::TiltEvent::RoughnessMinimum);
    CHECK_THAT(found[1].second, WithinAbs(minimum, 2e-6));  // as for the minimum above
  }
  // The same events from the protocol's own detector, in its order.
  for (auto& integrator : bothIntegrators(1e-4)) {
    const auto found = routedEvents(*integrator, dyn, start, 0.1, standard);
    REQUIRE(found.size() == 3);
    CHECK(found[0].first == protocol::TiltEvent::Commencement);
    CHECK(found[1].first == protocol::TiltEvent::Onset);
    CHECK(found[2].first == protocol::TiltEvent::RoughnessMinimum);
  }
}

TEST_CASE("An event set with an unknown, a repeated or a missing tilt event is refused", "[protocol]") {
  auto g = [](double, const double*) { return 0.0; };
  integrate::EventDetector unknown;
  unknown.add({"onset", +1, true, g});
  unknown.add({"roughness_minimum", +1, true, g});
  unknown.add({"roughness_maximum", +1, true, g});
  CHECK_THROWS_WITH(protocol::EventRoutes(unknown), Catch::Contains("\"roughness_maximum\" is not a tilt event"));
  integrate::EventDetector twice;
  twice.add({"onset", +1, true, g});
  twice.add({"roughness_minimum", +1, true, g});
  twice.add({"onset", -1, true, g});
  CHECK_THROWS_WITH(protocol::EventRoutes(twice), Catch::Contains("\"onset\" appears twice"));
  integrate::EventDetector missing;
  missing.add({"roughness_minimum", +1, true, g});
  CHECK_THROWS_WITH(protocol::EventRoutes(missing), Catch::Contains("named \"onset\""));
  integrate::EventDetector both;
  both.add({"roughness_minimum", +1, true, g});
  both.add({"onset", +1, true, g});
  CHECK_THROWS_AS(protocol::EventRoutes(both)(integrate::Event{0.0, 2, +1}), Error);
}
