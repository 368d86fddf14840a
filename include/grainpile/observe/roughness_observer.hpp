#pragma once
/**
 * Surface roughness (docs/physics.md "Observables"; the paper's Eq. 6-7).
 *
 * Heights h are box-frame y [m] (above the base-row centres). Over the N' grains of the top
 * three layers and K snapshots k = 1..K of the window (t - Delta, t]:
 *
 *   <h>  = (1 / (K N')) sum_k sum_i h_i(t_k)                                (Eq. 7)
 *   W(t) = sum_i sqrt( (1/K) sum_k (h_i(t_k) - <h>)^2 )          [m]       (Eq. 6)
 *
 * The snapshots are spaced Delta / K, so the K of them sample Eq. 7's time integral over a
 * window of length Delta as a Riemann sum (the paper: K = 10, "uniformly spaced over a time
 * window Delta"). W sums, not averages, over grains: it grows with N' and, on a lattice, is
 * dominated by the fixed spacing b = (sqrt(3)/2) sigma between the three layers: a static
 * lattice of three equal layers has W = (2/3) N' b, and the paper's 298/300/298 top layers
 * have W = 596 b (the middle layer lies exactly at <h>).
 *
 * Also the surface width, the instantaneous width of the surface set S (SurfaceSets::surface,
 * the top row on a lattice; not the top three layers of Eq. 6-7):
 *
 *   w(t) = sqrt( (1/|S|) sum_{i in S} (h_i - hbar)^2 ),   hbar = mean of h over S   [m]
 *
 * and Eq. 6 from a single snapshot, sum_i |h_i - hbar| over the top layers [m]. These two are
 * functions of the state alone, for root functions and auxiliary ODE terms.
 *
 * RoughnessObserver fires at fixed output times t0 + Delta (k / K), k = 1, 2, ..., not at
 * every step; it records one row per sample, with W = NaN until K snapshots exist.
 */
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "grainpile/core/state.hpp"
#include "grainpile/observe/observer.hpp"
#include "grainpile/observe/sample_grid.hpp"
#include "grainpile/observe/surface.hpp"

namespace grainpile::observe {

/**
 * Surface width, w = sqrt(mean over S of (h - mean h)^2) [m]. O(|S|), no allocation.
 * @param y the flat ODE state in State's layout (heights are y[grainCount + i]), not the
 *   heights block alone
 * @param grainCount N of that state
 * @param surface the surface grains S, indices < grainCount
 * @throws ConfigError if surface is empty
 */
double surfaceWidth(const double* y, std::size_t grainCount,
                     const std::vector<std::size_t>& surface);

/**
 * Eq. 6 with one snapshot: sum over the top-layer grains of |h_i - mean h| [m]. O(N'), no
 * allocation. Same layout of y as surfaceWidth.
 * @throws ConfigError if topLayers is empty
 */
double singleSnapshotRoughness(const double* y, std::size_t grainCount,
                               const std::vector<std::size_t>& topLayers);

/**
 * Eq. 6-7 from stored heights: heights[k * grainCount + i] is h of grain i in snapshot k
 * [m]; the order of the snapshots does not matter. O(K N'), no allocation.
 * @throws ConfigError if snapshotCount or grainCount is 0
 */
double windowedRoughness(const double* heights, std::size_t snapshotCount,
                         std::size_t grainCount);

/// One row of the roughness record.
struct RoughnessSample {
  double time = 0.0;           ///< t [s]
  double roughness = 0.0;      ///< W(t) of Eq. 6-7 [m]; NaN until K snapshots exist
  double surfaceWidth = 0.0;   ///< w(t), the surface width, instantaneous [m]
};

struct RoughnessSettings {
  std::size_t snapshotCount = 10;  ///< K, >= 1
  double window = kPaperTimeUnit;  ///< Delta [s], > 0; snapshots every Delta / K
  /// Last sample time [s], >= the start time; +infinity: sample for as long as the run goes.
  double lastTime = std::numeric_limits<double>::infinity();
};

/// What a RoughnessObserver has accumulated, to continue it later (checkpoints).
struct RoughnessProgress {
  std::uint64_t nextIndex = 1;  ///< index of the next snapshot on the grid
  std::uint64_t stored = 0;     ///< snapshots taken so far
  std::vector<double> ring;     ///< K x N' heights of the snapshot ring [m]
  /// Every row recorded so far: the tilt's roughness minimum is found on the whole record
  /// (analysis::prominentMinimum, at the tilt's end), so a resumed tilt needs the rows
  /// before the checkpoint too.
  std::vector<RoughnessSample> samples;
};

/// Records W(t) and w(t) at t0 + Delta k / K, k = 1, 2, ...; never changes the simulation.
class RoughnessObserver final : public Observer {
 public:
  /**
   * @param sets topLayers are the N' grains of Eq. 6-7, surface those of w(t)
   * @param start the state at the start of the tilt: gives t0 and N (not itself a snapshot)
   * @throws ConfigError if a set is empty or holds an index >= N, or a setting is out of range
   */
  RoughnessObserver(const SurfaceSets& sets, const State& start,
                    RoughnessSettings settings = {});

  double nextSampleTime() const override { return grid_.nextTime(); }
  /**
   * Stores the heights of the top layers as the newest snapshot and appends a row.
   * @throws ConfigError if sampled has a different grain count
   * @throws IntegrationError if called past lastTime or at a time off the requested one
   */
  void observe(const State& sampled) override;

  /// Every row since the start (of the tilt, also across a restore).
  const std::vector<RoughnessSample>& samples() const { return samples_; }
  /// The accumulated progress: grid position, snapshot ring and the rows so far.
  RoughnessProgress progress() const { return {grid_.nextIndex(), stored_, ring_, samples_}; }
  /**
   * Continues from saved progress (same sets, start state and settings). samples() starts
   * with the saved rows. @throws ConfigError if the ring does not have K x N' entries, or
   * it does not hold one row per snapshot taken (`stored` rows, nextIndex = stored + 1)
   */
  void restore(const RoughnessProgress& progress);
  const RoughnessSettings& settings() const { return settings_; }
  const SurfaceSets& sets() const { return sets_; }

 private:
  SurfaceSets sets_;
  RoughnessSettings settings_;
  std::size_t grainCount_;
  SampleGrid grid_;
  std::vector<double> ring_;  // K x N' heights, row k = snapshot (slot k of the ring)
  std::size_t stored_ = 0;    // snapshots taken so far
  std::vector<RoughnessSample> samples_;
};

}  // namespace grainpile::observe
