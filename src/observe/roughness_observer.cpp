#include "grainpile/observe/roughness_observer.hpp"

#include <cmath>
#include <string>

#include "grainpile/core/error.hpp"
#include "observe_checks.hpp"

namespace grainpile::observe {

double surfaceWidth(const double* y, std::size_t grainCount,
                     const std::vector<std::size_t>& surface) {
  if (surface.empty()) throw ConfigError("surface width needs at least one surface grain");
  const double* h = y + grainCount;
  double mean = 0.0;
  for (std::size_t i : surface) mean += h[i];
  mean /= double(surface.size());
  double sumSquares = 0.0;
  for (std::size_t i : surface) sumSquares += (h[i] - mean) * (h[i] - mean);
  return std::sqrt(sumSquares / double(surface.size()));
}

double singleSnapshotRoughness(const double* y, std::size_t grainCount,
                               const std::vector<std::size_t>& topLayers) {
  if (topLayers.empty()) throw ConfigError("roughness needs at least one top-layer grain");
  const double* h = y + grainCount;
  double mean = 0.0;
  for (std::size_t i : topLayers) mean += h[i];
  mean /= double(topLayers.size());
  double sum = 0.0;
  for (std::size_t i : topLayers) sum += std::abs(h[i] - mean);
  return sum;
}

double windowedRoughness(const double* heights, std::size_t snapshotCount,
                         std::size_t grainCount) {
  if (snapshotCount == 0 || grainCount == 0)
    throw ConfigError("roughness needs at least one snapshot of at least one grain (got " +
                      std::to_string(snapshotCount) + " snapshots of " +
                      std::to_string(grainCount) + " grains)");
  const std::size_t total = snapshotCount * grainCount;
  double mean = 0.0;
  for (std::size_t k = 0; k < total; ++k) mean += heights[k];
  mean /= double(total);
  double roughness = 0.0;
  for (std::size_t i = 0; i < grainCount; ++i) {
    double sumSquares = 0.0;
    for (std::size_t k = 0; k < snapshotCount; ++k) {
      const double d = heights[k * grainCount + i] - mean;
      sumSquares += d * d;
    }
    roughness += std::sqrt(sumSquares / double(snapshotCount));
  }
  return roughness;
}

RoughnessObserver::RoughnessObserver(const SurfaceSets& sets, const State& start,
                                     RoughnessSettings settings)
    : sets_(sets), settings_(settings), grainCount_(start.grainCount),
      grid_(start.time, settings.window, settings.snapshotCount == 0 ? 1 : settings.snapshotCount,
            settings.lastTime, "roughness window") {
  requireParam(settings.snapshotCount >= 1, "roughness snapshot count",
               double(settings.snapshotCount), ">= 1");
  detail::requireIndices(sets_.topLayers, grainCount_, "roughness top layers");
  detail::requireIndices(sets_.surface, grainCount_, "roughness surface grains");
  ring_.assign(settings_.snapshotCount * sets_.topLayers.size(), 0.0);
}

void RoughnessObserver::restore(const RoughnessProgress& progress) {
  if (progress.ring.size() != ring_.size())
    throw ConfigError("roughness observer progress must hold " + std::to_string(ring_.size()) +
                      " snapshot heights (got " + std::to_string(progress.ring.size()) + ")");
  if (progress.samples.size() != progress.stored || progress.nextIndex != progress.stored + 1)
    throw ConfigError("roughness observer progress must hold one row per snapshot taken (" +
                      std::to_string(progress.stored) + " snapshots, " + std::to_string(progress.samples.size()) +
                      " rows, next index " + std::to_string(progress.nextIndex) + ")");
  grid_.setNextIndex(progress.nextIndex);
  stored_ = std::size_t(progress.stored);
  ring_ = progress.ring;
  samples_ = progress.samples;
}

void RoughnessObserver::observe(const State& sampled) {
  const double t = grid_.nextTime();
  detail::requireSample(sampled, grainCount_, t, grid_.period() / double(grid_.subdivisions()),
                        "roughness observer");
  const std::size_t nTop = sets_.topLayers.size();
  const std::size_t k = settings_.snapshotCount;
  const double* h = sampled.data() + grainCount_;
  double* slot = ring_.data() + (stored_ % k) * nTop;
  for (std::size_t j = 0; j < nTop; ++j) slot[j] = h[sets_.topLayers[j]];
  ++stored_;

  RoughnessSample row;
  row.time = t;
  row.roughness = stored_ >= k ? windowedRoughness(ring_.data(), k, nTop)
                               : std::numeric_limits<double>::quiet_NaN();
  row.surfaceWidth = surfaceWidth(sampled.data(), grainCount_, sets_.surface);
  samples_.push_back(row);
  grid_.advance();
}

}  // namespace grainpile::observe
