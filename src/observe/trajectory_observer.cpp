#include "grainpile/observe/trajectory_observer.hpp"

#include <cmath>
#include <string>

#include "grainpile/core/error.hpp"

namespace grainpile::observe {

TrajectoryObserver::TrajectoryObserver(std::vector<std::size_t> grains, double interval, double lastTime,
                                       std::size_t grainCount)
    : grains_(std::move(grains)),
      grid_(0.0, interval, 1, lastTime, "observe.trajectory_interval") {
  for (std::size_t i : grains_)
    if (i >= grainCount)
      throw ConfigError("observe.trajectory: grain " + std::to_string(i) + " is not in the pile (grains 0 to " +
                        std::to_string(grainCount - 1) + ")");
}

std::vector<double> TrajectoryObserver::values(const State& s) const {
  std::vector<double> v;
  v.reserve(4 * grains_.size());
  for (std::size_t i : grains_) {
    const long k = long(i);
    v.push_back(s.posX()[k]);
    v.push_back(s.posY()[k]);
    v.push_back(s.velX()[k]);
    v.push_back(s.velY()[k]);
  }
  return v;
}

void TrajectoryObserver::observe(const State& sampled) {
  samples_.push_back({grid_.nextTime(), values(sampled)});
  grid_.advance();
}

void TrajectoryObserver::skipThrough(double t) {
  std::uint64_t k = std::uint64_t(std::max(0.0, std::floor(t / grid_.period()))) + 1;
  while (k > 1 && grid_.time(k - 1) > t) --k;
  while (grid_.time(k) <= t) ++k;
  grid_.setNextIndex(k);
}

}  // namespace grainpile::observe
