#include "grainpile/protocol/events.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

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

CommencementCriterion::CommencementCriterion(std::vector<std::size_t> grains, std::size_t grainCount, double speed,
                                             double quantile)
    : grains_(std::move(grains)), grainCount_(grainCount), speed_(speed), scratch_(grains_.size()) {
  if (grains_.empty()) throw ConfigError("commencement criterion: no surface grains to watch");
  requireParam(quantile > 0 && quantile < 1, "observe.onset_quantile", quantile, "in (0, 1)");
  requireParam(speed > 0, "observe.commencement_speed", speed, "> 0 m/s");
  rank_ = std::size_t(std::floor(quantile * double(grains_.size() - 1)));
}

double CommencementCriterion::operator()(const double* y) const {
  const double* vx = y + 2 * grainCount_;
  for (std::size_t k = 0; k < grains_.size(); ++k) scratch_[k] = vx[grains_[k]];
  std::nth_element(scratch_.begin(), scratch_.begin() + long(rank_), scratch_.end());
  return scratch_[rank_] - speed_;
}

FilteredRoughness::FilteredRoughness(const observe::SurfaceSets& sets, std::size_t grainCount,
                                     RoughnessSignal signal, double filterTime, std::size_t modelAux)
    : grains_(signal == RoughnessSignal::SurfaceWidth ? sets.surface : sets.topLayers),
      grainCount_(grainCount),
      signal_(signal),
      filterTime_(filterTime),
      zIndex_(4 * grainCount + modelAux) {
  if (grains_.empty()) throw ConfigError("filtered roughness: no grains to measure");
  requireParam(filterTime > 0, "observe.filter_time", filterTime, "> 0 s");
}

double FilteredRoughness::signal(const double* y) const {
  return signal_ == RoughnessSignal::SurfaceWidth ? observe::surfaceWidth(y, grainCount_, grains_)
                                                 : observe::singleSnapshotRoughness(y, grainCount_, grains_);
}

namespace {
constexpr TiltEvent kTiltEvents[] = {TiltEvent::Onset, TiltEvent::RoughnessMinimum, TiltEvent::Commencement};
}  // namespace

const char* eventName(TiltEvent event) {
  switch (event) {
    case TiltEvent::Onset: return "onset";
    case TiltEvent::RoughnessMinimum: return "roughness_minimum";
    case TiltEvent::Commencement: return "commencement";
  }
  return "";
}

double awayFromZero(double g) {
  if (!(std::abs(g) < kEventFloor)) return g;  // NaN included: the blow-up checks name it
  return std::signbit(g) && g != 0.0 ? -kEventFloor : kEventFloor;
}

integrate::EventDetector tiltEvents(const OnsetCriterion& onset, const FilteredRoughness& filtered,
                                    const CommencementCriterion& commencement) {
  integrate::EventDetector events;
  events.add({eventName(TiltEvent::Onset), +1, true, [&onset](double, const double* y) { return awayFromZero(onset(y)); }});
  events.add({eventName(TiltEvent::RoughnessMinimum), +1, true,
              [&filtered](double, const double* y) { return awayFromZero(filtered.minimumFunction(y)); }});
  events.add({eventName(TiltEvent::Commencement), +1, false,
              [&commencement](double, const double* y) { return awayFromZero(commencement(y)); }});
  return events;
}

EventRoutes::EventRoutes(const integrate::EventDetector& events) {
  std::string known;
  for (TiltEvent kind : kTiltEvents) known += std::string(known.empty() ? "" : ", ") + eventName(kind);
  for (const integrate::EventFunction& f : events.functions()) {
    const auto* kind = std::find_if(std::begin(kTiltEvents), std::end(kTiltEvents),
                                    [&](TiltEvent k) { return f.name == eventName(k); });
    if (kind == std::end(kTiltEvents))
      throw ConfigError("event function \"" + f.name + "\" is not a tilt event (known: " + known + ")");
    if (std::find(byIndex_.begin(), byIndex_.end(), *kind) != byIndex_.end())
      throw ConfigError("event function \"" + f.name + "\" appears twice");
    byIndex_.push_back(*kind);
  }
  for (TiltEvent kind : kTiltEvents)
    if (std::find(byIndex_.begin(), byIndex_.end(), kind) == byIndex_.end())
      throw ConfigError(std::string("the tilt events need a function named \"") + eventName(kind) + "\"");
}

TiltEvent EventRoutes::operator()(const integrate::Event& e) const {
  if (e.index >= byIndex_.size())
    throw Error("event index " + std::to_string(e.index) + " is not a function of the detector (it has " +
                std::to_string(byIndex_.size()) + ")");
  return byIndex_[e.index];
}

}  // namespace grainpile::protocol
