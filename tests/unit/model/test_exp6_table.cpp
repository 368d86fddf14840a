// Model A's tabulated exp-6 law (exp6_table.hpp) against the law itself: the relative error
// of the force and the energy over the fitted range, for the default parameters and the
// extremes the configuration allows, and the force engine with the table against the
// engine evaluating the law exactly.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "grainpile/engine/force_engine.hpp"
#include "grainpile/model/contact_law.hpp"
#include "model_fixtures.hpp"

using namespace grainpile;

namespace {

struct Worst {
  double force = 0, energy = 0, nearForce = 0;
};

/// Largest relative errors of the factors (F / d = forceFactor s / sigma^2,
/// V = energyFactor s^2; s = 1 - (d / sigma)^2) over `points` values of s in [0, sFit]:
/// half uniform, half log-spaced from 1e-16 sFit (where F and V vanish).
Worst scan(const model::Exp6Law& law, int points) {
  const model::Exp6Table& t = law.table();
  const double eps = law.epsilon(), alpha = law.alpha();
  Worst w;
  auto rel = [](double got, long double want) { return double(std::fabs((got - want) / want)); };
  for (int k = 0; k < points; ++k) {
    const int half = points / 2;
    const double s = k < half ? t.sFit() * k / (half - 1)
                              : t.sFit() * std::pow(10.0, -16.0 * (k - half) / (points - half - 1));
    w.force = std::max(w.force, rel(t.forceFactor(s), model::Exp6Table::exactForceFactor(eps, alpha, s)));
    w.energy = std::max(w.energy, rel(t.energyFactor(s), model::Exp6Table::exactEnergyFactor(eps, alpha, s)));
    const double sn = s * (t.nearS() / t.sFit());
    w.nearForce = std::max(w.nearForce, rel(t.nearForceFactor(sn), model::Exp6Table::exactForceFactor(eps, alpha, sn)));
  }
  return w;
}

/// The law's lowest allowed d / sigma for model.max_overlap, as System computes it.
double lowest(const model::Exp6Law& exact, double maxOverlap) {
  return std::max(1.0 - maxOverlap, exact.coreFraction());
}

}  // namespace

TEST_CASE("The long-double reference is the exp-6 law", "[model]") {
  // Where the double formula has no cancellation to speak of (1 % to 30 % overlap) the two
  // agree to its round-off; at s = 0 the reference is the limit (alpha - 7) / 2 x 6 eps / (1 - 6/alpha).
  for (double alpha : {7.5, 55.0, 300.0}) {
    const double eps = 2.9697e-4, sigma = 2e-3;
    const model::Exp6Law law(eps, alpha);
    for (double x : {0.7, 0.8, 0.9, 0.95, 0.99}) {
      const double d = x * sigma;
      const double s = (1 - x) * (1 + x);
      const double f = double(model::Exp6Table::exactForceFactor(eps, alpha, s)) * s * x / sigma;
      const double v = double(model::Exp6Table::exactEnergyFactor(eps, alpha, s)) * s * s;
      const double pre = eps / (1 - 6 / alpha);
      const double fd = pre * (6 / sigma * std::exp(alpha * (1 - x)) - 6 / (sigma * std::pow(x, 7)));
      const double vd = pre * (6 / alpha * std::exp(alpha * (1 - x)) - std::pow(x, -6)) + eps;
      CHECK_THAT(f, Catch::Matchers::WithinRel(fd, 1e-12));
      CHECK_THAT(v, Catch::Matchers::WithinRel(vd, 1e-11));
    }
    CHECK_THAT(double(model::Exp6Table::exactForceFactor(eps, alpha, 0.0)),
               Catch::Matchers::WithinRel(6 * eps / (1 - 6 / alpha) * (alpha - 7) / 2, 1e-15));
  }
}

TEST_CASE("The exp-6 table is within 1e-12 of the law for any allowed parameters", "[model]") {
  struct Case {
    double epsilon, alpha, maxOverlap;
  };
  // Defaults; the steepest alpha; alpha near 7, where the core (the force's sign change)
  // sets the lower end (x_c = 0.87 at 7.5); the largest and smallest eps; overlaps reaching
  // below d = sigma / 2 (the table stops there).
  const std::vector<Case> cases = {{2.9697e-4, 55.0, 0.2}, {2.9697e-4, 1000.0, 0.2}, {2.9697e-4, 1000.0, 0.9},
                                   {2.9697e-4, 7.5, 0.2},   {2.9697e-4, 8.0, 0.99},    {1e-30, 55.0, 0.2},
                                   {1e9, 55.0, 0.5},        {2.9697e-4, 20.0, 0.01}};
  for (const Case& c : cases) {
    const model::Exp6Law exact(c.epsilon, c.alpha);
    const model::Exp6Law law(c.epsilon, c.alpha, lowest(exact, c.maxOverlap));
    INFO("eps " << c.epsilon << ", alpha " << c.alpha << ", max_overlap " << c.maxOverlap);
    REQUIRE(law.tabulated());
    const model::Exp6Table& t = law.table();
    INFO("from d/sigma " << law.tableFrom() << ", " << t.segments() << " segments, near s " << t.nearS());
    CHECK(law.tableFrom() >= std::max({0.5, 1 - c.maxOverlap, exact.coreFraction()}));
    CHECK(t.nearS() > 0);
    const Worst w = scan(law, 1000000);
    INFO("max relative error: force " << w.force << ", energy " << w.energy << ", near force " << w.nearForce);
    CHECK(w.force < 1e-12);
    CHECK(w.energy < 1e-12);
    CHECK(w.nearForce < 1e-12);
  }
  // alpha <= 7: attractive at every overlap (any contact is a blow-up): no table.
  CHECK_FALSE(model::Exp6Law(2.9697e-4, 6.5, 0.8).tabulated());
}

TEST_CASE("The tabulated law's force and energy follow from each other and vanish at contact", "[model]") {
  const model::Exp6Law law(2.9697e-4, 55.0, 0.8);
  const double sigma = 2e-3;
  CHECK(law.energy(sigma, sigma) == 0.0);
  CHECK(law.force(sigma, sigma, 0, 0) == 0.0);
  // F = -dV/dd by central differences, from tiny overlaps to 15 %.
  for (double x : {0.9999, 0.999, 0.99, 0.95, 0.85}) {
    const double d = x * sigma, h = 1e-4 * (sigma - d);
    const double dv = -(law.energy(d + h, sigma) - law.energy(d - h, sigma)) / (2 * h);
    CHECK_THAT(dv, Catch::Matchers::WithinRel(law.force(d, sigma, 0, 0), 1e-6));
  }
}

TEST_CASE("The force engine with the exp-6 table gives the exact law's forces", "[model]") {
  // A jostled pile with overlaps up to 20 %, pressed further: pairs near contact (the near
  // polynomial), deeper (the segments) and, with max_overlap 0.9, below sigma / 2 (exact).
  const model::Pile pile = test::smallPile({12, 11, 12}, 2e-4, 11);
  for (double maxOverlap : {0.2, 0.9}) {
    ModelParams p = test::modelParams(ModelType::A, 0.95);
    p.maxOverlapFraction = maxOverlap;
    p.exp6.evaluation = PairEvaluation::Exact;
    model::System exactSystem(p, pile);
    p.exp6.evaluation = PairEvaluation::Table;
    model::System tableSystem(p, pile);
    REQUIRE(tableSystem.withLaw([](const auto& law) {
      if constexpr (std::is_same_v<std::decay_t<decltype(law)>, model::Exp6Law>) return law.tabulated();
      return false;
    }));
    engine::ForceEngine exactEngine(exactSystem), tableEngine(tableSystem);
    State s = pile.initial;
    const std::size_t n = s.grainCount;
    // Grain 1 onto grain 0 at 0.97 sigma (beyond the near polynomial), grain 3 onto grain 2
    // at 0.6 sigma (the segments; exact with max_overlap 0.9 only below 0.5), grain 5 onto 4
    // at 0.45 sigma with max_overlap 0.9 (exact).
    auto press = [&](std::size_t a, std::size_t b, double x) {
      s.posX()[long(b)] = s.posX()[long(a)] + x * 2e-3;
      s.posY()[long(b)] = s.posY()[long(a)];
    };
    press(0, 1, 0.97);
    if (maxOverlap > 0.5) {
      press(2, 3, 0.6);
      press(4, 5, 0.45);
    }
    std::vector<double> a(2 * n), b(2 * n);
    exactEngine.accelerations(0.0, s.data(), a.data());
    tableEngine.accelerations(0.0, s.data(), b.data());
    double worst = 0, scale = 0;
    for (std::size_t i = 0; i < 2 * n; ++i) scale = std::max(scale, std::fabs(a[i]));
    for (std::size_t i = 0; i < 2 * n; ++i) worst = std::max(worst, std::fabs(a[i] - b[i]));
    INFO("max_overlap " << maxOverlap << ": largest difference " << worst << " of " << scale << " m/s^2");
    CHECK(worst <= 1e-12 * scale);
    CHECK_THAT(tableEngine.potentialEnergy(s.data()),
               Catch::Matchers::WithinRel(exactEngine.potentialEnergy(s.data()), 1e-12));
  }
}

TEST_CASE("With the table an overlap past the safe core still stops the run", "[model]") {
  const model::Pile pile = test::smallPile({5, 4}, 0.0);
  ModelParams p;
  p.maxOverlapFraction = 0.9;  // lowest d = max(0.1, core) sigma: below the table (sigma / 2)
  // sigma apart: past the blow-up; below the table (exact law); in the table
  for (double gap : {0.05, 0.15, 0.7}) {
    model::System system(p, pile);
    engine::ForceEngine sys(system);
    std::vector<double> acc(2 * sys.grainCount());
    State s = pile.initial;
    s.posX()[1] = s.posX()[0] + gap * 2e-3;
    s.posY()[1] = s.posY()[0];
    if (gap < 0.1) {
      CHECK_THROWS_WITH(sys.accelerations(0.25, s.data(), acc.data()),
                        Catch::Contains("safe core") && Catch::Contains("t = 0.25") && Catch::Contains("grain 0"));
    } else {
      CHECK_NOTHROW(sys.accelerations(0.25, s.data(), acc.data()));
      CHECK(std::isfinite(acc[0]));
    }
  }
}
