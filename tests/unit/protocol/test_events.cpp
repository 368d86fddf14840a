#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <vector>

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
  // Two surface grains at c +- u(t), u = a + b (t - t_m)^2: the top-layer width is u. The filter
  // z' = (u - z)/tau, z(0) = u(0), gives z = u - tau u' + tau^2 u'' + C exp(-t/tau) with
  // C = tau u'(0) - tau^2 u''; its minimum solves t - t_m = tau - (t_m + tau) exp(-t/tau).
  const double a = 1e-4, b = 0.1, tm = 0.05, tau = 0.005, c = 0.01;
  double expected = tm + tau;
  for (int it = 0; it < 100; ++it) expected = tm + tau - (tm + tau) * std::exp(-expected / tau);
  State start(2, 1);
  const double u0 = a + b * tm * tm, du0 = -2 * b * tm;
  start.posY() << c + u0, c - u0;
  start.velY() << du0, -du0;
  const protocol::FilteredRoughness filter({0, 1}, 2, protocol::FilteredRoughness::Signal::TopLayerWidth, tau);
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
