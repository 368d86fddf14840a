#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "grainpile/engine/force_engine.hpp"
#include "grainpile/core/error.hpp"
#include "model_fixtures.hpp"

using namespace grainpile;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;

namespace {

// Forces from the accelerations (F = m (a - g)), velocities zero so no dashpot acts.
std::vector<double> forces(const model::System& sys, const State& s) {
  const std::size_t n = sys.grainCount();
  std::vector<double> acc(2 * n);
  engine::ForceEngine(sys).accelerations(0.0, s.data(), acc.data());
  for (std::size_t i = 0; i < n; ++i) {
    acc[i] *= sys.mass()[i];
    acc[n + i] *= sys.mass()[i];
  }
  return acc;
}

// Minus the gradient of the potential energy by a fourth-order central difference.
std::vector<double> gradientForces(const model::System& sys, State s, double h) {
  const std::size_t n = sys.grainCount();
  std::vector<double> f(2 * n);
  engine::ForceEngine engine(sys);
  for (std::size_t k = 0; k < 2 * n; ++k) {
    const double x0 = s.values[k];
    double e[4];
    const double offsets[4] = {-2 * h, -h, h, 2 * h};
    for (int m = 0; m < 4; ++m) {
      s.values[k] = x0 + offsets[m];
      e[m] = engine.potentialEnergy(s.data());
    }
    s.values[k] = x0;
    f[k] = -(e[0] - 8 * e[1] + 8 * e[2] - e[3]) / (12 * h);
  }
  return f;
}

double relativeError(const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0, den = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    num += (a[k] - b[k]) * (a[k] - b[k]);
    den += b[k] * b[k];
  }
  return std::sqrt(num / den);
}

void checkGradient(ModelParams params, double jitter, double tilt) {
  // A jostled lattice touching both walls and sitting in the base pockets: pair, wall and
  // base contacts all overlap by up to a few jitter amplitudes.
  const model::Pile pile = test::smallPile({8, 7, 8}, jitter, 11);
  model::System sys(params, pile);
  sys.setTilt(tilt);
  const std::vector<double> f = forces(sys, pile.initial);
  // Step: 1e-9 m is far below the force's length scale (sigma/alpha = 3.6e-5 m) and far above
  // the round-off of the summed energy (~1e-19 J / 1e-9 m = 1e-10 N against forces ~1e-2 N).
  const std::vector<double> g = gradientForces(sys, pile.initial, 1e-9);
  CHECK(relativeError(f, g) < 1e-6);  // the bound
}

}  // namespace

TEST_CASE("Model A force is minus the gradient of its potential (pairs, walls, immobile base)", "[model]") {
  checkGradient(test::modelParams(ModelType::A), 4e-6, 0.2);
}

TEST_CASE("Model B force is minus the gradient of its potential (pairs, walls, immobile base)", "[model]") {
  // Damping acts only through velocities, which are zero here.
  checkGradient(test::modelParams(ModelType::B, 0.0, 0.75), 4e-6, 0.3);
}

TEST_CASE("Both models' forces match the gradient on the cosine substrate with its floor", "[model]") {
  for (ModelType type : {ModelType::A, ModelType::B}) {
    ModelParams p = test::modelParams(type);
    p.base.type = BaseType::Cosine;
    // A larger amplitude makes the substrate term a sizeable part of the force.
    p.base.cosineAmplitude = 5e-6;
    checkGradient(p, 4e-6, 0.25);
  }
}

TEST_CASE("Pair forces obey Newton's third law", "[model]") {
  for (ModelType type : {ModelType::A, ModelType::B}) {
    // Lift the pile clear of the base and shrink it away from the walls: only pair forces.
    model::Pile pile = test::smallPile({8, 7, 8}, 5e-6, 3);
    auto y = pile.initial.posY();
    y += 0.01;
    auto x = pile.initial.posX();
    x = 0.25 * pile.boxWidth + 0.9 * x;  // squeeze: more overlap, away from the walls
    pile.boxWidth *= 1.5;
    ModelParams p = test::modelParams(type, 0.0, 0.75);
    p.gravity = 0.0;
    p.hertz.referenceSpeed = std::sqrt(9.81 * 2e-3);  // required without gravity
    p.maxOverlapFraction = 0.5;
    model::System sys(p, pile);
    State s = pile.initial;
    s.velX() = Eigen::ArrayXd::LinSpaced(long(s.grainCount), -0.1, 0.1);  // dashpots act too
    const std::size_t n = sys.grainCount();
    std::vector<double> acc(2 * n);
    engine::ForceEngine(sys).accelerations(0.0, s.data(), acc.data());
    double sumX = 0, sumY = 0, scale = 0;
    for (std::size_t i = 0; i < n; ++i) {
      sumX += sys.mass()[i] * acc[i];
      sumY += sys.mass()[i] * acc[n + i];
      scale += sys.mass()[i] * std::hypot(acc[i], acc[n + i]);
    }
    REQUIRE(scale > 1e-3);  // the squeeze produced real contact forces
    // Each pair adds +f and -f: only round-off of the per-grain sums remains.
    CHECK(std::fabs(sumX) < 1e-12 * scale);
    CHECK(std::fabs(sumY) < 1e-12 * scale);
  }
}

TEST_CASE("Grains apart feel gravity only and no force without overlap", "[model]") {
  const model::Pile pile = test::smallPile({10, 9}, 0.0, 1, 0.0, 1.3);
  State s = pile.initial;
  s.posY() += 0.05;  // clear of the base; spacing 1.3 sigma: no pair touches; no wall touched
  s.posX() = 0.05 * pile.boxWidth + 0.9 * s.posX();
  ModelParams p = test::modelParams(ModelType::A);
  model::System sys(p, pile);
  sys.setTilt(0.3);
  std::vector<double> acc(2 * sys.grainCount());
  engine::ForceEngine(sys).accelerations(0.0, s.data(), acc.data());
  for (std::size_t i = 0; i < sys.grainCount(); ++i) {
    CHECK_THAT(acc[i], WithinRel(9.81 * std::sin(0.3), 1e-14));
    CHECK_THAT(acc[sys.grainCount() + i], WithinRel(-9.81 * std::cos(0.3), 1e-14));
  }
}

TEST_CASE("The exp-6 law vanishes smoothly at contact and its core is where it turns attractive", "[model]") {
  const model::Exp6Law law(2.9697e-4, 55.0);
  const double sigma = 2e-3;
  CHECK_THAT(law.energy(sigma, sigma), WithinAbs(0.0, 1e-18));
  CHECK_THAT(law.force(sigma, sigma, 0, 0), WithinAbs(0.0, 1e-14));
  const double xc = law.coreFraction();
  CHECK(law.force(0.99 * xc * sigma, sigma, 0, 0) < 0);
  CHECK(law.force(1.01 * xc * sigma, sigma, 0, 0) > 0);
}
