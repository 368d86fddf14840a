#include <catch2/catch.hpp>

#include <cmath>

#include "grainpile/core/error.hpp"
#include "grainpile/model/contact_law.hpp"

using namespace grainpile;
using Catch::Matchers::WithinRel;

namespace {
constexpr double kStiffness = 1e6;
constexpr double kMeff = 2.2e-4;  // m/2 for m = 4.4e-4 kg
const double kVref = std::sqrt(9.81 * 2e-3);
}  // namespace

TEST_CASE("The constant-dashpot calibration hits e = 0.75 at G = 0.1749 (docs/physics.md, Model B cross-check)", "[model]") {
  const double gamma = model::calibrateHertzDampingRate(kStiffness, kMeff, kVref, 0.75);
  const double c = gamma * kMeff;
  const double g = c * std::pow(kMeff, -0.6) * std::pow(kStiffness, -0.4) * std::pow(kVref, -0.2);
  // docs/physics.md quotes four digits.
  CHECK_THAT(g, WithinRel(0.1749, 1e-3));
  CHECK_THAT(model::hertzRestitution(kStiffness, kMeff, kVref, c, false), WithinRel(0.75, 1e-6));
}

TEST_CASE("Constant-dashpot restitution rises with impact speed and Tsuji damping makes it speed-independent", "[model]") {
  const double gamma = model::calibrateHertzDampingRate(kStiffness, kMeff, kVref, 0.75);
  const double slow = model::hertzRestitution(kStiffness, kMeff, 0.1 * kVref, gamma * kMeff, false);
  const double fast = model::hertzRestitution(kStiffness, kMeff, 10 * kVref, gamma * kMeff, false);
  CHECK(slow < 0.75);
  CHECK(fast > 0.75);
  const double a = model::calibrateTsujiCoefficient(0.75);
  for (double v : {0.1 * kVref, kVref, 10 * kVref})
    CHECK_THAT(model::hertzRestitution(kStiffness, kMeff, v, a, true), WithinRel(0.75, 1e-5));
}

TEST_CASE("Undamped Hertz collision: restitution 1, analytic contact time and peak overlap", "[model]") {
  CHECK_THAT(model::hertzRestitution(kStiffness, kMeff, kVref, 0.0, false), WithinRel(1.0, 1e-6));
  // delta_max = (5 m v^2 / 4 k)^{2/5}; t_c = 3.2181 (m/k)^{2/5} v^{-1/5}.
  CHECK_THAT(model::hertzPeakOverlap(kStiffness, kMeff, kVref),
             WithinRel(std::pow(1.25 * kMeff * kVref * kVref / kStiffness, 0.4), 1e-12));
  CHECK_THAT(model::hertzContactTime(kStiffness, kMeff, kVref),
             WithinRel(3.2181 * std::pow(kMeff / kStiffness, 0.4) * std::pow(kVref, -0.2), 1e-4));
}

TEST_CASE("Calibration refuses a restitution outside the range from 0 (excluded) to 1", "[model]") {
  CHECK_THROWS_WITH(model::calibrateHertzDampingRate(kStiffness, kMeff, kVref, 0.0),
                    Catch::Contains("model.restitution") && Catch::Contains("(0, 1]"));
  CHECK_THROWS_AS(model::calibrateTsujiCoefficient(1.5), ConfigError);
  CHECK(model::calibrateHertzDampingRate(kStiffness, kMeff, kVref, 1.0) == 0.0);
}
