#pragma once
/**
 * Displacements s of tracked grains since the start of a tilt (docs/physics.md "Observables"),
 * the raw material of D(s).
 *
 * Positions r_i = (x_i, y_i) in the box frame [m], x downslope; t0 = start of the tilt [s].
 *   Net:        s_i(t) = |r_i(t) - r_i(t0)|                                        [m]
 *   PathLength: s_i(t) = sum over consecutive samples t_{j-1} < t_j <= t of
 *                        |r_i(t_j) - r_i(t_{j-1})|, with t_0 = t0                  [m]
 *   downslope:  dx_i(t) = x_i(t) - x_i(t0) (signed)                                [m]
 *
 * The path length is resolved only on the sample grid: it is the length of the polygon
 * through the sampled positions, a lower bound on the true path that misses any motion
 * between samples (a grain that rattles in its pocket faster than the grid looks still).
 * Setting pathResolution to a divisor of the interval makes the observer sample every
 * pathResolution while still recording rows only on the main grid t0 + k interval.
 *
 * Fires at fixed output times, not at every step: t0 + k interval, k = 1, 2, ... up to
 * lastTime, each computed from k (SampleGrid), plus the sub-grid points in PathLength mode.
 */
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "grainpile/core/state.hpp"
#include "grainpile/observe/observer.hpp"
#include "grainpile/observe/sample_grid.hpp"

namespace grainpile::observe {

/// What s is: the net displacement or the sampled path length (above).
enum class DisplacementMode { Net, PathLength };

/// One recorded row: s of every tracked grain at one main-grid time.
struct DisplacementSample {
  double time = 0.0;      ///< t [s]
  std::vector<double> s;  ///< one per tracked grain, in the tracked order [m]
};

struct DisplacementSettings {
  double interval = kPaperTimeUnit;  ///< spacing of recorded rows [s], > 0
  /// Last recorded time [s], >= t0; +infinity: sample for as long as the run goes.
  double lastTime = std::numeric_limits<double>::infinity();
  DisplacementMode mode = DisplacementMode::Net;
  /// PathLength only: sub-interval at which positions are sampled for the path [s]. 0 means
  /// the interval itself; otherwise interval / pathResolution must be an integer (to within
  /// 1e-9). Ignored in Net mode.
  double pathResolution = 0.0;
};

/// What a DisplacementObserver has accumulated, to continue it later (checkpoints).
struct DisplacementProgress {
  std::uint64_t nextIndex = 1;        ///< index of the next grid sample
  std::vector<double> lastX, lastY;   ///< positions at the previous sample, tracked order [m]
  std::vector<double> path;           ///< path lengths so far, tracked order [m]
};

/// Records s_i on a fixed time grid; never changes the simulation.
class DisplacementObserver final : public Observer {
 public:
  /**
   * @param tracked grain indices to follow (usually SurfaceSets::surface); any order,
   *   repeated indices allowed
   * @param start the state at the start of the tilt: r_i(t0) and t0 = start.time
   * @throws ConfigError if tracked is empty or holds an index >= N, or a setting is out of
   *   range (the message names it)
   */
  DisplacementObserver(std::vector<std::size_t> tracked, const State& start,
                       DisplacementSettings settings = {});

  double nextSampleTime() const override { return grid_.nextTime(); }
  /**
   * Updates the path lengths and, on the main grid, appends a row.
   * @throws ConfigError if sampled has a different grain count
   * @throws IntegrationError if called past lastTime or at a time off the requested one
   */
  void observe(const State& sampled) override;

  /// The recorded rows, in time order.
  const std::vector<DisplacementSample>& samples() const { return samples_; }
  /// Net displacement |r_i - r_i(t0)| of each tracked grain in state s [m].
  std::vector<double> current(const State& s) const;
  /// Downslope displacement x_i - x_i(t0) of each tracked grain in state s [m].
  std::vector<double> downslope(const State& s) const;
  /// Path length up to the last observe() (0 before it; in Net mode never updated) [m].
  const std::vector<double>& pathLength() const { return path_; }

  /// The accumulated progress (grid position, path lengths), rows excluded.
  DisplacementProgress progress() const;
  /**
   * Continues from saved progress: an observer built with the same tracked grains, start
   * state and settings then behaves as the one that was saved. samples() starts empty.
   * @throws ConfigError if the vectors do not have one entry per tracked grain
   */
  void restore(const DisplacementProgress& progress);

  const std::vector<std::size_t>& tracked() const { return tracked_; }
  double startTime() const { return grid_.start(); }
  const DisplacementSettings& settings() const { return settings_; }

 private:
  void requireGrainCount(const State& s) const;

  std::vector<std::size_t> tracked_;
  DisplacementSettings settings_;
  std::size_t grainCount_;
  std::vector<double> startX_, startY_;  // r_i(t0), tracked order
  std::vector<double> lastX_, lastY_;    // r_i at the previous sample (PathLength)
  std::vector<double> path_;
  SampleGrid grid_;
  std::vector<DisplacementSample> samples_;
};

}  // namespace grainpile::observe
