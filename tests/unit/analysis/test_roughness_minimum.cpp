#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include "grainpile/analysis/roughness_minimum.hpp"
#include "grainpile/core/error.hpp"

using namespace grainpile;
using namespace grainpile::analysis;
using Catch::Matchers::WithinAbs;

namespace {

constexpr double kDt = 0.00125;      // the roughness grid of observe.roughness_window / 10 [s]
constexpr double kPeriod = 0.02;     // the full pile's ringing [s]
const double kTwoPi = 2.0 * std::acos(-1.0);

struct Signal {
  std::vector<double> t, w;
};

template <class F>
Signal sample(double duration, F f) {
  Signal s;
  for (int k = 0; k * kDt <= duration + 1e-12; ++k) {
    s.t.push_back(k * kDt);
    s.w.push_back(f(k * kDt));
  }
  return s;
}

double ringing(double t, double amplitude) { return amplitude * std::sin(kTwoPi * t / kPeriod); }

}  // namespace

TEST_CASE("Roughness minimum: a real dip among breathing minima is found, at its time", "[analysis]") {
  // Breathing of amplitude 0.5 every 20 ms; a dip of depth 3 and width 6 ms at 0.055 s, a
  // trough of the ringing; then the slide's rise.
  const Signal s = sample(0.3, [](double t) {
    return 10.0 + ringing(t, 0.5) - 3.0 * std::exp(-std::pow((t - 0.055) / 0.006, 2)) +
           (t > 0.15 ? 40.0 * (t - 0.15) : 0.0);
  });
  const ProminentMinimum m = prominentMinimum(s.t, s.w);
  REQUIRE(m.found);
  CHECK_THAT(m.time, WithinAbs(0.055, kDt));
  CHECK(m.prominence >= 3.0 * m.breathing);
  CHECK(m.breathing > 0.5);   // a breathing minimum's prominence is about its peak-to-trough, 1
  CHECK(m.breathing < 1.5);
  CHECK(m.candidates > 10);
}

TEST_CASE("Roughness minimum: breathing alone, even decaying, has no real minimum", "[analysis]") {
  SECTION("steady ringing") {
    const Signal s = sample(0.3, [](double t) { return 10.0 + ringing(t, 0.5); });
    const ProminentMinimum m = prominentMinimum(s.t, s.w);
    CHECK_FALSE(m.found);
    CHECK(m.judged > 5);
  }
  SECTION("ringing that decays over 50 ms") {
    const Signal s = sample(0.3, [](double t) { return 10.0 + ringing(t, 2.0 * std::exp(-t / 0.05) + 0.2); });
    CHECK_FALSE(prominentMinimum(s.t, s.w).found);
  }
}

TEST_CASE("Roughness minimum: a W that only rises has none, though its lowest value is at the start",
          "[analysis]") {
  // W of Eq. 6-7 on a settling pile: a steady rise with a small ringing on it. Its global
  // minimum is the first sample, which is never a candidate.
  const Signal s = sample(0.3, [](double t) { return 10.0 + 20.0 * t + ringing(t, 0.05); });
  const ProminentMinimum m = prominentMinimum(s.t, s.w);
  CHECK_FALSE(m.found);
}

TEST_CASE("Roughness minimum: the tilt step's transient is skipped", "[analysis]") {
  // A deep minimum 6 ms after the tilt step (the pile's first elastic response), nothing else.
  const Signal s = sample(0.3, [](double t) { return 10.0 + ringing(t, 0.5) - 5.0 * std::exp(-std::pow((t - 0.006) / 0.003, 2)); });
  CHECK_FALSE(prominentMinimum(s.t, s.w).found);
  MinimumRule noSkip;
  noSkip.skipTime = 0.0;
  const ProminentMinimum m = prominentMinimum(s.t, s.w, noSkip);
  REQUIRE(m.found);
  CHECK_THAT(m.time, WithinAbs(0.006, kDt));
}

TEST_CASE("Roughness minimum: undefined samples are left out, and bad input is refused", "[analysis]") {
  Signal s = sample(0.3, [](double t) {
    return 10.0 + ringing(t, 0.5) - 3.0 * std::exp(-std::pow((t - 0.095) / 0.006, 2));
  });
  for (int k = 0; k < 10; ++k) s.w[std::size_t(k)] = std::numeric_limits<double>::quiet_NaN();
  const ProminentMinimum m = prominentMinimum(s.t, s.w);
  REQUIRE(m.found);
  CHECK_THAT(m.time, WithinAbs(0.095, kDt));
  std::vector<double> shorter(s.w.begin(), s.w.end() - 1);
  CHECK_THROWS_AS(prominentMinimum(s.t, shorter), ConfigError);
  std::vector<double> backwards = s.t;
  std::swap(backwards[3], backwards[4]);
  CHECK_THROWS_WITH(prominentMinimum(backwards, s.w), Catch::Contains("must increase"));
  MinimumRule bad;
  bad.prominenceFactor = 0.5;
  CHECK_THROWS_WITH(prominentMinimum(s.t, s.w, bad), Catch::Contains("prominence factor"));
}
