#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "grainpile/core/error.hpp"
#include "grainpile/observe/roughness_observer.hpp"
#include "observe_fixtures.hpp"

using namespace grainpile;
using namespace grainpile::observe;
using Catch::Matchers::WithinAbs;
using Catch::Matchers::WithinRel;
using grainpile::observe::testing::kLayerThickness;
using grainpile::observe::testing::kSigma;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Eq. 6-7 written out directly from a list of snapshots (each a vector of N' heights).
double naiveRoughness(const std::vector<std::vector<double>>& snapshots) {
  const std::size_t k = snapshots.size();
  const std::size_t n = snapshots.front().size();
  double mean = 0.0;
  for (const auto& snap : snapshots)
    for (double h : snap) mean += h;
  mean /= double(k * n);
  double w = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    double variance = 0.0;
    for (const auto& snap : snapshots) variance += (snap[i] - mean) * (snap[i] - mean);
    w += std::sqrt(variance / double(k));
  }
  return w;
}

}  // namespace

TEST_CASE("On the static paper lattice Eq. 6-7 gives 596 layer thicknesses and a flat top",
          "[observe]") {
  const auto pile = testing::paperPile();
  const SurfaceSets sets = selectSurface(pile.state, pile.layer, kSigma, SurfaceRule::Lattice);
  // Top layers at 2b, 3b, 4b with 298, 300, 298 grains: <h> = 3b exactly, so
  // W = 298 b + 0 + 298 b = 596 b (the header's formula).
  const double expected = 596.0 * kLayerThickness;
  // Tolerance: rounding in sums of ~900 heights (~1e-13 relative at worst).
  CHECK_THAT(singleSnapshotRoughness(pile.state.data(), 1196, sets.topLayers),
             WithinRel(expected, 1e-12));
  CHECK_THAT(surfaceWidth(pile.state.data(), 1196, sets.surface), WithinAbs(0.0, 1e-15));

  RoughnessObserver observer(sets, pile.state, RoughnessSettings{10, 0.0125, 0.0125});
  State scratch = pile.state;
  const std::size_t calls =
      testing::feedObserver(observer, scratch, [](double, State&) {});  // a frozen pile
  REQUIRE(calls == 10);
  const auto& rows = observer.samples();
  for (std::size_t k = 0; k + 1 < rows.size(); ++k) CHECK(std::isnan(rows[k].roughness));
  CHECK_THAT(rows.back().roughness, WithinRel(expected, 1e-12));  // same rounding as above
  CHECK_THAT(rows.back().surfaceWidth, WithinAbs(0.0, 1e-15));
}

TEST_CASE("Eq. 6-7 over one period of oscillating grains matches its analytic value",
          "[observe]") {
  // h_i(t) = h_i0 + A sin(w t + phi_i), window Delta = one period 2 pi / w, K snapshots
  // spaced Delta / K. Over K equispaced phases of a full period the mean of sin is 0 (K >= 2)
  // and the mean of sin^2 is 1/2 (K >= 3), whatever phi_i. So <h> = H = mean_i h_i0 and
  //   W = sum_i sqrt( (h_i0 - H)^2 + A^2 / 2 )
  // for every window of K consecutive snapshots, as each one spans a full period.
  const std::size_t n = 12;
  const double amplitude = 0.1 * kSigma;  // A [m]
  const double window = 0.0125;           // Delta [s]
  const double omega = 2.0 * kPi / window;
  const double t0 = 0.7;                  // [s], an arbitrary tilt start
  std::vector<double> base(n), phase(n);
  for (std::size_t i = 0; i < n; ++i) {
    base[i] = kLayerThickness * double(1 + i % 3);  // three layers
    phase[i] = 0.37 * double(i * i);
  }
  double mean = 0.0;
  for (double h : base) mean += h;
  mean /= double(n);

  State start(n);
  start.time = t0;
  SurfaceSets sets;
  for (std::size_t i = 0; i < n; ++i) sets.topLayers.push_back(i);
  sets.surface = {2, 5, 8, 11};  // the top layer, h_i0 = 3b

  for (std::size_t k : {3u, 4u, 10u}) {
    DYNAMIC_SECTION("K = " << k) {
      double expected = 0.0;
      for (double h : base)
        expected += std::sqrt((h - mean) * (h - mean) + 0.5 * amplitude * amplitude);
      RoughnessObserver observer(sets, start, RoughnessSettings{k, window, t0 + 3 * window});
      State scratch = start;
      auto heightAt = [&](std::size_t i, double t) {
        return base[i] + amplitude * std::sin(omega * (t - t0) + phase[i]);
      };
      const std::size_t calls = testing::feedObserver(observer, scratch, [&](double t, State& s) {
        for (std::size_t i = 0; i < n; ++i) s.posY()[long(i)] = heightAt(i, t);
      });
      REQUIRE(calls == 3 * k);
      const auto& rows = observer.samples();
      for (std::size_t j = 0; j < rows.size(); ++j) {
        CHECK(rows[j].time == t0 + window * (double(j + 1) / double(k)));
        if (j + 1 < k) {
          CHECK(std::isnan(rows[j].roughness));
        } else {
          // The identity is exact; rounding of the phases w (t - t0) (~1e-16 of 2 pi * 3) and
          // of the sums stays below 1e-12 relative.
          CHECK_THAT(rows[j].roughness, WithinRel(expected, 1e-12));
        }
        // Top-layer width at that instant, from the analytic heights.
        double hbar = 0.0;
        for (std::size_t i : sets.surface) hbar += heightAt(i, rows[j].time);
        hbar /= double(sets.surface.size());
        double sq = 0.0;
        for (std::size_t i : sets.surface) {
          const double d = heightAt(i, rows[j].time) - hbar;
          sq += d * d;
        }
        // Same formula on the same doubles, summed in the same order.
        CHECK_THAT(rows[j].surfaceWidth,
                   WithinRel(std::sqrt(sq / double(sets.surface.size())), 1e-14));
      }
    }
  }
}

TEST_CASE("W recomputed from the stored heights of the last K snapshots matches the observer",
          "[observe]") {
  const std::size_t n = 30;
  const std::size_t k = 10;
  State start(n);
  start.time = 0.1;
  SurfaceSets sets;
  for (std::size_t i = 0; i < n; i += 2) sets.topLayers.push_back(i);  // every other grain
  sets.surface = {0, 4, 8};
  RoughnessObserver observer(sets, start, RoughnessSettings{k, 0.0125, 0.1 + 0.05});
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05 * kSigma);
  std::vector<std::vector<double>> stored;  // every snapshot fed, top-layer grains only
  State scratch = start;
  testing::feedObserver(observer, scratch, [&](double, State& s) {
    std::vector<double> snap;
    for (std::size_t i = 0; i < n; ++i) {
      s.posY()[long(i)] = kLayerThickness * double(1 + i % 3) + noise(rng);
      if (i % 2 == 0) snap.push_back(s.posY()[long(i)]);
    }
    stored.push_back(snap);
  });
  const auto& rows = observer.samples();
  REQUIRE(rows.size() == 40);  // 4 windows of 10 snapshots: the ring wraps three times
  REQUIRE(stored.size() == rows.size());
  for (std::size_t j = k - 1; j < rows.size(); ++j) {
    const std::vector<std::vector<double>> last(stored.begin() + long(j + 1 - k),
                                                stored.begin() + long(j + 1));
    // Same sums in a different order (the ring's slots rotate): a few ulps of W.
    CHECK_THAT(rows[j].roughness, WithinRel(naiveRoughness(last), 1e-12));
    std::vector<double> flat;
    for (const auto& snap : last) flat.insert(flat.end(), snap.begin(), snap.end());
    CHECK_THAT(windowedRoughness(flat.data(), k, sets.topLayers.size()),
               WithinRel(naiveRoughness(last), 1e-12));
  }
}

TEST_CASE("The roughness functions read heights from the flat state and reject empty sets",
          "[observe]") {
  State s(4);
  s.posY() << 1.0, 3.0, 5.0, 11.0;  // [m], deliberately unlike the x block
  s.posX() << 100.0, 200.0, 300.0, 400.0;
  // Surface {0, 1}: mean 2, deviations +-1, so w = 1; {0, 1, 2}: mean 3, sum |h - 3| = 4.
  CHECK_THAT(surfaceWidth(s.data(), 4, {0, 1}), WithinRel(1.0, 1e-15));
  CHECK_THAT(singleSnapshotRoughness(s.data(), 4, {0, 1, 2}), WithinRel(4.0, 1e-15));
  CHECK_THROWS_AS(surfaceWidth(s.data(), 4, {}), ConfigError);
  CHECK_THROWS_AS(singleSnapshotRoughness(s.data(), 4, {}), ConfigError);
  CHECK_THROWS_AS(windowedRoughness(s.data(), 0, 4), ConfigError);
}

TEST_CASE("The roughness observer rejects bad settings, sets and samples", "[observe]") {
  State start(4);
  SurfaceSets sets{{0, 1}, {0, 1, 2}, SurfaceRule::Lattice};
  CHECK_THROWS_AS(RoughnessObserver(sets, start, RoughnessSettings{0, 0.0125, 1.0}), ConfigError);
  CHECK_THROWS_AS(RoughnessObserver(sets, start, RoughnessSettings{10, 0.0, 1.0}), ConfigError);
  CHECK_THROWS_AS(RoughnessObserver(sets, start, RoughnessSettings{10, 0.0125, -1.0}),
                  ConfigError);
  CHECK_THROWS_AS(RoughnessObserver(SurfaceSets{{0}, {}, SurfaceRule::Lattice}, start),
                  ConfigError);
  CHECK_THROWS_AS(RoughnessObserver(SurfaceSets{{0}, {4}, SurfaceRule::Lattice}, start),
                  ConfigError);
  RoughnessObserver observer(sets, start, RoughnessSettings{2, 0.01, 0.01});
  State wrongSize(5);
  wrongSize.time = observer.nextSampleTime();
  CHECK_THROWS_AS(observer.observe(wrongSize), ConfigError);
  State wrongTime(4);
  wrongTime.time = 0.002;  // the first sample is wanted at 0.005 s
  CHECK_THROWS_AS(observer.observe(wrongTime), IntegrationError);
  State ok(4);
  ok.time = 0.005;
  observer.observe(ok);
  ok.time = 0.01;
  observer.observe(ok);
  CHECK(std::isinf(observer.nextSampleTime()));
  CHECK_THROWS_AS(observer.observe(ok), IntegrationError);
}
