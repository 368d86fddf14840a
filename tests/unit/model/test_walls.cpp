// The side walls' eta law (docs/physics.md "Walls"): the switch factor, and what an isolated
// wall collision keeps, measured by integrating one grain, for both models and both switches.
#include <catch2/catch.hpp>

#include <cmath>
#include <iomanip>
#include <string>

#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "grainpile/model/walls.hpp"
#include "model_fixtures.hpp"

using namespace grainpile;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

constexpr double kRadius = 1e-3, kMass = 4.4e-4;
const double kVref = std::sqrt(9.81 * 2 * kRadius);  // sqrt(g sigma), 0.1401 m/s

/// Normal velocity after one grain, thrown at speed v normally at the left (or right) wall,
/// has left it again; ARKODE at rtol 1e-11, gravity off.
double exitVelocity(ModelParams p, double v, bool rightWall) {
  constexpr double kWidth = 0.1, kGap = 1e-5;
  State s(1);
  s.posX()[0] = rightWall ? kWidth - kRadius - kGap : kRadius + kGap;
  s.posY()[0] = 0.05;
  s.velX()[0] = rightWall ? v : -v;
  s.velY()[0] = 0.0;
  const model::Pile pile = model::makePile(kWidth, GrainParams{}, {kRadius}, {kMass}, s, 0.0);
  p.gravity = 0.0;
  p.hertz.referenceSpeed = kVref;  // required without gravity
  model::System sys(p, pile);
  integrate::SystemDynamics dyn(sys);
  integrate::ArkodeParams ap;
  ap.relativeTolerance = 1e-11;
  ap.absoluteTolerancePosition = 1e-16;
  ap.absoluteToleranceVelocity = 1e-13;
  integrate::ArkodeIntegrator ark(ap);
  State run = s;
  // Contact lasts at most a few ms at these speeds (the slow receding half included).
  ark.advance(dyn, run, kGap / v + 8e-3, nullptr, nullptr);
  const double x = run.posX()[0];
  REQUIRE((x > kRadius && x < kWidth - kRadius));  // out of contact again
  return rightWall ? -run.velX()[0] : run.velX()[0];
}

}  // namespace

TEST_CASE("The wall factor is 1 while approaching, 1 - eta once leaving faster than the switch speed, and C0 between", "[model]") {
  const model::Walls smooth(0.1, 0.95, 4e-3), literal(0.1, 0.95, 0.0), off(0.1, 0.0, 4e-3);
  CHECK(smooth.factor(-0.1) == 1.0);
  CHECK(smooth.factor(0.0) == 1.0);
  CHECK(smooth.factor(4e-3) == Approx(0.05).margin(1e-15));
  CHECK(smooth.factor(1.0) == Approx(0.05).margin(1e-15));
  CHECK(smooth.factor(2e-3) == Approx(1 - 0.95 * 0.5).margin(1e-15));  // S(1/2) = 1/2
  CHECK(smooth.factor(1e-9) == Approx(1.0).margin(1e-12));             // continuous at 0
  CHECK(smooth.factor(4e-3 * (1 - 1e-9)) == Approx(0.05).margin(1e-12));  // and at u_s
  double previous = 1.0;
  for (int k = 1; k <= 100; ++k) {  // monotone
    const double f = smooth.factor(4e-3 * k / 100.0);
    CHECK(f <= previous);
    previous = f;
  }
  CHECK(literal.factor(1e-12) == Approx(0.05).margin(1e-15));  // the literal switch jumps
  CHECK(literal.factor(-1e-12) == 1.0);
  CHECK(off.factor(1.0) == 1.0);
}

TEST_CASE("The default switch speed keeps 1 - eta within 1e-3 at v_ref for every eta", "[model]") {
  const double us = ModelParams{}.wallSwitchSpeed;
  for (double eta : {0.1, 0.5, 0.95, 1.0}) {
    const double kept = model::wallKeptFraction(eta, us, kVref);
    INFO("eta " << eta << " kept " << kept);
    CHECK(kept >= 1 - eta);
    CHECK(kept - (1 - eta) < 1e-3);
  }
  // The literal switch keeps exactly 1 - eta; the excess falls as (u_s / v)^2.
  CHECK(model::wallKeptFraction(0.95, 0.0, kVref) == Approx(0.05).margin(1e-15));
  const double a = model::wallKeptFraction(0.95, us, 0.1) - 0.05;
  const double b = model::wallKeptFraction(0.95, us, 0.2) - 0.05;
  CHECK_THAT(a / b, WithinRel(4.0, 1e-9));
}

TEST_CASE("A wall collision keeps the kept fraction of the eta law at three speeds, for both models and both switches", "[model][integrate]") {
  // Model B at e = 0.75: with eta > 0 the wall uses the Hertz law's elastic force and the
  // eta factor (the dashpot does not act there), so it keeps what model A's wall keeps.
  for (ModelType type : {ModelType::A, ModelType::B}) {
    for (double eta : {0.5, 0.95}) {
      for (double us : {ModelParams{}.wallSwitchSpeed, 0.0}) {
        for (double v : {0.05, kVref, 1.0}) {
          for (bool right : {false, true}) {
            ModelParams p = test::modelParams(type, eta, 0.75);
            p.wallSwitchSpeed = us;
            const double out = exitVelocity(p, v, right);
            const double kept = (out / v) * (out / v);
            const double expected = model::wallKeptFraction(eta, us, v);
            INFO(std::setprecision(10) << "model " << (type == ModelType::A ? "A" : "B") << " eta " << eta << " u_s " << us
                          << " v " << v << (right ? " right" : " left") << " wall: kept " << kept
                          << ", law " << expected);
            INFO("kept - law " << std::scientific << kept - expected);
            CHECK_THAT(kept, WithinAbs(expected, 1e-8));  // measured: at most 8.2e-10
            if (std::fabs(v - kVref) < 1e-12) CHECK_THAT(kept, WithinAbs(1 - eta, 1e-3));
          }
        }
      }
    }
  }
}

TEST_CASE("Model B with eta = 0: the wall is a mirror grain, a pair collision at twice the speed", "[model][integrate]") {
  ModelParams p = test::modelParams(ModelType::B, 0.0, 0.75);
  p.gravity = 0.0;
  p.hertz.referenceSpeed = kVref;
  const double gamma = model::calibrateHertzDampingRate(p.hertz.normalStiffness, 0.5 * kMass, kVref, 0.75);
  for (double v : {0.05, kVref, 1.0}) {
    const double out = exitVelocity(p, v, false);
    const double e = model::hertzRestitution(p.hertz.normalStiffness, 0.5 * kMass, 2 * v,
                                             gamma * 0.5 * kMass, false);
    INFO(std::setprecision(10) << "v " << v << " kept " << (out / v) * (out / v) << ", pair e(2v)^2 " << e * e);
    CHECK_THAT(out / v, WithinAbs(e, 1e-7));  // measured: 2e-9
  }
}
