#include "grainpile/protocol/events.hpp"

#include <algorithm>
#include <cmath>

#include "grainpile/core/error.hpp"
#include "grainpile/observe/roughness_observer.hpp"

namespace grainpile::protocol {

OnsetCriterion::OnsetCriterion(std::vector<std::size_t> grains, const State& start, double distance,
                               double quantile)
    : grains_(std::move(grains)), distance_(distance), scratch_(grains_.size()) {
  if (grains_.empty()) throw ConfigError("onset criterion: no surface grains to watch");
  requireParam(quantile > 0 && quantile < 1, "observe.onset_quantile", quantile, "in (0, 1)");
  requireParam(distance > 0, "observe.onset_distance", distance, "> 0");
  x0_.reserve(grains_.size());
  for (std::size_t i : grains_) x0_.push_back(start.posX()[long(i)]);
  rank_ = std::size_t(std::floor(quantile * double(grains_.size() - 1)));
}

double OnsetCriterion::operator()(const double* y) const {
  for (std::size_t k = 0; k < grains_.size(); ++k) scratch_[k] = y[grains_[k]] - x0_[k];
  std::nth_element(scratch_.begin(), scratch_.begin() + long(rank_), scratch_.end());
  return scratch_[rank_] - distance_;
}

FilteredRoughness::FilteredRoughness(std::vector<std::size_t> grains, std::size_t grainCount, Signal signal,
                                     double filterTime)
    : grains_(std::move(grains)), grainCount_(grainCount), signal_(signal), filterTime_(filterTime) {
  if (grains_.empty()) throw ConfigError("filtered roughness: no grains to measure");
  requireParam(filterTime > 0, "observe.filter_time", filterTime, "> 0 s");
}

double FilteredRoughness::signal(const double* y) const {
  return signal_ == Signal::TopLayerWidth ? observe::topLayerWidth(y, grainCount_, grains_)
                                          : observe::singleSnapshotRoughness(y, grainCount_, grains_);
}

}  // namespace grainpile::protocol
