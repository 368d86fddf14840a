#include <catch2/catch.hpp>

#include <cmath>

#include "grainpile/core/error.hpp"
#include "grainpile/observe/trajectory_observer.hpp"

using namespace grainpile;

namespace {
State moving(double t) {  // 3 grains: x = i + t, y = 2 i, vx = 1, vy = -i
  State s(3);
  for (long i = 0; i < 3; ++i) {
    s.posX()[i] = double(i) + t;
    s.posY()[i] = 2.0 * double(i);
    s.velX()[i] = 1.0;
    s.velY()[i] = -double(i);
  }
  s.time = t;
  return s;
}
}  // namespace

TEST_CASE("The trajectory observer records x, y, vx, vy of its grains on its grid, in their order", "[observe]") {
  observe::TrajectoryObserver obs({2, 0}, 0.25, 1.0, 3);
  std::vector<double> times;
  while (std::isfinite(obs.nextSampleTime())) {
    times.push_back(obs.nextSampleTime());
    obs.observe(moving(obs.nextSampleTime()));
  }
  CHECK(times == std::vector<double>{0.25, 0.5, 0.75, 1.0});
  REQUIRE(obs.samples().size() == 4);
  const auto& row = obs.samples()[1];
  CHECK(row.time == 0.5);
  CHECK(row.values == std::vector<double>{2.5, 4.0, 1.0, -2.0, 0.5, 0.0, 1.0, 0.0});
  obs.clearSamples();  // delivered rows go; the grid does not restart
  CHECK(obs.samples().empty());
  CHECK(std::isinf(obs.nextSampleTime()));
}

TEST_CASE("A continued trajectory observer resumes after the last time it delivered", "[observe]") {
  observe::TrajectoryObserver obs({1}, 0.1, 10.0, 3);
  obs.skipThrough(0.3);  // 0.1 * 3 is 0.30000000000000004: the sample at 3 is still due
  CHECK(obs.nextSampleTime() == 0.1 * 3);
  obs.skipThrough(0.1 * 3);
  CHECK(obs.nextSampleTime() == 0.1 * 4);
  obs.skipThrough(0.0);
  CHECK(obs.nextSampleTime() == 0.1);
}

TEST_CASE("The trajectory observer refuses a grain not in the pile and records nothing without grains", "[observe]") {
  CHECK_THROWS_WITH(observe::TrajectoryObserver({0, 3}, 0.1, 1.0, 3),
                    Catch::Contains("observe.trajectory: grain 3 is not in the pile (grains 0 to 2)"));
  const observe::TrajectoryObserver none({}, 0.1, 1.0, 3);
  CHECK(std::isinf(none.nextSampleTime()));
}
