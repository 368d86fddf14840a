#pragma once
/**
 * The trajectory of chosen grains: position and velocity of each, in the box frame, on the
 * grid t0 + k interval (k = 1, 2, ... up to lastTime; SampleGrid), within one tilt. The
 * state at t0 itself is the tilt's start (the protocol reports it with the tilt's start).
 * It only records: the simulation is the same with or without it.
 */
#include <cstddef>
#include <limits>
#include <vector>

#include "grainpile/core/state.hpp"
#include "grainpile/observe/observer.hpp"
#include "grainpile/observe/sample_grid.hpp"

namespace grainpile::observe {

/// One row per sample time: x, y, vx, vy of every chosen grain, in the chosen order
/// (values[4 k + 0..3] for grain k) [m, m/s].
struct TrajectorySample {
  double time = 0.0;
  std::vector<double> values;
};

class TrajectoryObserver final : public Observer {
 public:
  /**
   * @param grains grain indices to record (empty: records nothing)
   * @param interval grid spacing [s], > 0
   * @param lastTime last sample time [s] (the grid starts at t0 = 0)
   * @throws ConfigError naming observe.trajectory if a grain index is >= grainCount
   */
  TrajectoryObserver(std::vector<std::size_t> grains, double interval, double lastTime, std::size_t grainCount);

  double nextSampleTime() const override {
    return grains_.empty() ? std::numeric_limits<double>::infinity() : grid_.nextTime();
  }
  void observe(const State& sampled) override;
  /// Continuing a tilt at time t whose samples up to t were taken: the next is the first
  /// grid time after t.
  void skipThrough(double t);

  const std::vector<std::size_t>& grains() const { return grains_; }
  /// The rows recorded since the last clearSamples(), in time order.
  const std::vector<TrajectorySample>& samples() const { return samples_; }
  /// Forgets the recorded rows (once delivered); the grid goes on.
  void clearSamples() { samples_.clear(); }
  /// x, y, vx, vy of the chosen grains in state s (the layout of TrajectorySample::values).
  std::vector<double> values(const State& s) const;

 private:
  std::vector<std::size_t> grains_;
  SampleGrid grid_;
  std::vector<TrajectorySample> samples_;
};

}  // namespace grainpile::observe
