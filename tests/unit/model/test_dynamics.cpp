#include <catch2/catch.hpp>

#include <cmath>
#include <iomanip>
#include <vector>

#include "grainpile/engine/force_engine.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "model_fixtures.hpp"

using namespace grainpile;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

/// Energy error of a run, relative to the initial kinetic energy: the largest |E(t) - E(0)|
/// and the root mean square of E(t) - E(0), sampled every `every` seconds.
struct EnergyError {
  double worst = 0, rms = 0;
};
EnergyError energyError(integrate::Integrator& integrator, const model::System& sys, State s,
                        double tEnd, double every) {
  engine::ForceEngine engine(sys);
  integrate::SystemDynamics dyn(engine);
  const double e0 = engine.totalEnergy(s.data());
  const double k0 = sys.kineticEnergy(s.data());
  EnergyError err;
  long samples = 0;
  for (long k = 1; double(k) * every <= tEnd * (1 + 1e-12); ++k) {
    integrator.advance(dyn, s, double(k) * every, nullptr, nullptr);
    const double d = engine.totalEnergy(s.data()) - e0;
    err.worst = std::max(err.worst, std::fabs(d));
    err.rms += d * d;
    ++samples;
  }
  err.worst /= k0;
  err.rms = std::sqrt(err.rms / double(samples)) / k0;
  return err;
}

/// Least-squares slope of log(error) against log(step).
double observedOrder(const std::vector<double>& steps, const std::vector<double>& errors) {
  double mx = 0, my = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) mx += std::log(steps[k]), my += std::log(errors[k]);
  mx /= double(steps.size());
  my /= double(steps.size());
  double sxy = 0, sxx = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    sxy += (std::log(steps[k]) - mx) * (std::log(errors[k]) - my);
    sxx += (std::log(steps[k]) - mx) * (std::log(steps[k]) - mx);
  }
  return sxy / sxx;
}

/// A conservative 3 x 20 pile with random velocities: contacts open and close throughout.
struct ConservativePile {
  explicit ConservativePile(ModelType type)
      : pile(test::smallPile({20, 19, 20}, 0.0, 21, 0.05, 1.0)), system(test::modelParams(type, 0.0, 1.0), pile) {
    system.setTilt(0.2);
  }
  model::Pile pile;
  model::System system;
};

}  // namespace

TEST_CASE("Verlet conserves energy without dissipation, with a second-order error", "[model][integrate]") {
  for (ModelType type : {ModelType::A, ModelType::B}) {
    ConservativePile p(type);
    const std::vector<double> steps = {8e-6, 4e-6, 2e-6, 1e-6};
    std::vector<double> rms, worst;
    for (double dt : steps) {
      integrate::VerletIntegrator verlet({dt});
      // Measured every 8e-5 s, on every step grid: Verlet's output between step ends is an
      // interpolant (linear velocities), whose error is not the scheme's.
      const EnergyError e = energyError(verlet, p.system, p.pile.initial, 0.05, 8e-5);
      rms.push_back(e.rms);
      worst.push_back(e.worst);
    }
    const double order = observedOrder(steps, rms);
    INFO("model " << (type == ModelType::A ? "A" : "B") << " rms " << rms[0] << " " << rms[1] << " "
                  << rms[2] << " " << rms[3] << " worst " << worst[0] << " order " << order);
    CHECK(worst[0] < 1e-2);  // bounded over 6250 steps at the coarsest dt
    // Second order: each halving of dt divides the error by about 4; the fitted order over
    // four steps lies within 0.3 of 2 (the and the validation suite's tolerance).
    // Measured: A 2.02, B 1.96. A finer step (5e-7 s) makes model A's error fall by 7x, not
    // 4x, from 1e-6 s: not understood yet (contact onsets, where the exp-6 force has a kink in
    // its derivative, are the suspect); the validation suite's work-precision study is where
    // it belongs.
    CHECK(std::fabs(order - 2.0) < 0.3);
  }
}

TEST_CASE("ARKODE's energy error falls as rtol falls", "[model][integrate]") {
  ConservativePile p(ModelType::A);
  std::vector<double> errors;
  for (double rtol : {1e-5, 1e-7, 1e-9}) {
    integrate::ArkodeParams ap;
    ap.relativeTolerance = rtol;
    ap.absoluteTolerancePosition = 1e-3 * rtol;
    ap.absoluteToleranceVelocity = rtol;
    integrate::ArkodeIntegrator ark(ap);
    errors.push_back(energyError(ark, p.system, p.pile.initial, 0.02, 1e-3).worst);
  }
  INFO("errors " << errors[0] << " " << errors[1] << " " << errors[2]);
  CHECK(errors[1] < 0.5 * errors[0]);
  CHECK(errors[2] < 0.5 * errors[1]);
}

namespace {

/// Two grains in free space on a head-on course (a pile of two: the experiment mode).
struct TwoGrains {
  explicit TwoGrains(double restitution, bool tsuji = false, double speed = 0.0) {
    const double r = 1e-3;
    vRef = std::sqrt(9.81 * 2 * r);
    State s(2);
    s.posX() << 0.05 - 1.001 * r, 0.05 + 1.001 * r;
    s.posY() << 0.05, 0.05;
    pile = model::makePile(0.1, GrainParams{}, {r, r}, {4.4e-4, 4.4e-4}, s, 0.0);
    ModelParams p = test::modelParams(ModelType::B, 0.0, restitution);
    p.gravity = 0.0;
    p.hertz.tsujiDamping = tsuji;
    p.hertz.referenceSpeed = speed > 0 ? speed : vRef;  // zero gravity: v_ref must be given
    system = std::make_unique<model::System>(p, pile);
  }
  model::Pile pile;
  std::unique_ptr<model::System> system;
  double vRef;
};

}  // namespace

TEST_CASE("Model B: a head-on collision at v_ref returns the configured restitution", "[model][integrate]") {
  for (bool tsuji : {false, true}) {
    TwoGrains g(0.75, tsuji);
    State s = g.pile.initial;
    s.velX() << 0.5 * g.vRef, -0.5 * g.vRef;  // relative speed v_ref
    integrate::SystemDynamics dyn(*g.system);
    const double tc = model::hertzContactTime(1e6, 2.2e-4, g.vRef);
    integrate::VerletIntegrator verlet({tc / 2000});
    verlet.advance(dyn, s, 3 * tc, nullptr, nullptr);
    const double e = (s.velX()[1] - s.velX()[0]) / g.vRef;
    CHECK_THAT(e, WithinAbs(0.75, 0.01));  // the tolerance
  }
}

TEST_CASE("The calibrated dashpot gives e = 0.75 at v_ref to 1e-6 in the simulator's own two-grain collision", "[model][integrate]") {
  // The calibration's integrator (hertzRestitution) against the force engine and ARKODE at
  // a tight tolerance: the dashpot acts from first contact (c v at zero overlap).
  for (double e : {0.75, 0.5}) {
    TwoGrains g(e);
    State s = g.pile.initial;
    s.velX() << 0.5 * g.vRef, -0.5 * g.vRef;
    integrate::SystemDynamics dyn(*g.system);
    integrate::ArkodeParams ap;
    ap.relativeTolerance = 1e-12;
    ap.absoluteTolerancePosition = 1e-17;
    ap.absoluteToleranceVelocity = 1e-14;
    integrate::ArkodeIntegrator ark(ap);
    const double tc = model::hertzContactTime(1e6, 2.2e-4, g.vRef);
    ark.advance(dyn, s, 3 * tc, nullptr, nullptr);
    REQUIRE(s.posX()[1] - s.posX()[0] > 2e-3);  // apart again
    const double measured = (s.velX()[1] - s.velX()[0]) / g.vRef;
    INFO(std::setprecision(10) << "configured " << e << ", measured " << measured);
    CHECK_THAT(measured, WithinAbs(e, 1e-6));  // measured: 2e-10 (before the fix: 3.7e-6 off)
  }
}

TEST_CASE("Undamped Hertz collision: contact time and peak overlap match the analytic values", "[model][integrate]") {
  TwoGrains g(1.0);
  State s = g.pile.initial;
  s.velX() << 0.5 * g.vRef, -0.5 * g.vRef;
  integrate::SystemDynamics dyn(*g.system);
  const double tc = model::hertzContactTime(1e6, 2.2e-4, g.vRef);
  const double dt = tc / 4000;
  integrate::VerletIntegrator verlet({dt});
  double start = -1, end = -1, peak = 0;
  for (int k = 1; k <= 12000; ++k) {
    verlet.advance(dyn, s, k * dt, nullptr, nullptr);
    const double overlap = 2e-3 - (s.posX()[1] - s.posX()[0]);
    if (overlap > 0 && start < 0) start = s.time;
    if (overlap <= 0 && start >= 0 && end < 0) end = s.time;
    peak = std::max(peak, overlap);
  }
  REQUIRE(end > 0);
  CHECK_THAT(end - start, WithinRel(tc, 0.01));  // the 1 %
  CHECK_THAT(peak, WithinRel(model::hertzPeakOverlap(1e6, 2.2e-4, g.vRef), 0.01));
  CHECK_THAT(s.velX()[1] - s.velX()[0], WithinRel(g.vRef, 1e-3));
}

TEST_CASE("A grain thrown normally at a side wall keeps 1 - eta of its kinetic energy", "[model][integrate]") {
  for (ModelType type : {ModelType::A, ModelType::B}) {
    for (double eta : {0.95, 0.5, 0.0}) {
      State s(3);
      s.posX() << 0.003, 0.05, 0.08;
      s.posY() << 0.05, 0.05, 0.05;
      s.velX() << -0.1, 0.0, 0.0;
      const model::Pile pile = model::makePile(0.1, GrainParams{}, {1e-3, 1e-3, 1e-3}, {4.4e-4, 4.4e-4, 4.4e-4}, s, 0.0);
      ModelParams p = test::modelParams(type, eta, 1.0);
      p.gravity = 0.0;
      model::System sys(p, pile);
      integrate::SystemDynamics dyn(sys);
      integrate::VerletIntegrator verlet({2e-7});
      State run = s;
      verlet.advance(dyn, run, 0.04, nullptr, nullptr);
      REQUIRE(run.velX()[0] > 0);  // bounced
      const double kept = std::pow(run.velX()[0] / 0.1, 2);
      INFO("model " << int(type) << " eta " << eta);
      CHECK_THAT(kept, WithinAbs(1 - eta, 0.02));  // the tolerance
    }
  }
}

TEST_CASE("A pile at zero tilt settles and its bottom layer stays registered", "[model][integrate]") {
  for (ModelType type : {ModelType::A, ModelType::B}) {
    const model::Pile pile = test::smallPile({20, 19, 20}, 0.0);
    ModelParams p = test::modelParams(type, type == ModelType::A ? 0.95 : 0.0, 0.75);
    model::System sys(p, pile);
    integrate::SystemDynamics dyn(sys);
    integrate::VerletIntegrator verlet({5e-6});
    State s = pile.initial;
    verlet.advance(dyn, s, 0.2, nullptr, nullptr);
    double worst = 0;
    for (std::size_t i = 0; i < pile.grainCount(); ++i) {
      if (pile.layer[i] != 0) continue;
      worst = std::max(worst, std::hypot(s.posX()[long(i)] - pile.initial.posX()[long(i)],
                                         s.posY()[long(i)] - pile.initial.posY()[long(i)]));
    }
    INFO("largest bottom-layer displacement " << worst);
    CHECK(worst < 1e-3 / 10);  // r / 10
  }
}
