#include "grainpile/analysis/roughness_minimum.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "grainpile/core/error.hpp"

namespace grainpile::analysis {

ProminentMinimum prominentMinimum(std::span<const double> time, std::span<const double> signal,
                                  const MinimumRule& rule) {
  if (time.size() != signal.size())
    throw ConfigError("roughness minimum: " + std::to_string(time.size()) + " times but " +
                      std::to_string(signal.size()) + " signal values");
  requireParam(std::isfinite(rule.skipTime) && rule.skipTime >= 0, "roughness minimum skip time", rule.skipTime, ">= 0 s");
  requireParam(std::isfinite(rule.breathingWindow) && rule.breathingWindow > 0, "roughness minimum breathing window",
               rule.breathingWindow, "> 0 s");
  requireParam(std::isfinite(rule.prominenceFactor) && rule.prominenceFactor >= 1, "roughness minimum prominence factor",
               rule.prominenceFactor, ">= 1");
  requireParam(rule.minBreathingMinima >= 1, "roughness minimum breathing count", double(rule.minBreathingMinima), ">= 1");
  std::vector<double> t, w;
  for (std::size_t k = 0; k < time.size(); ++k) {
    if (k > 0 && !(time[k] > time[k - 1]))
      throw ConfigError("roughness minimum: the sample times must increase (sample " + std::to_string(k) + ")");
    if (std::isfinite(signal[k])) {
      t.push_back(time[k]);
      w.push_back(signal[k]);
    }
  }
  ProminentMinimum result;
  const std::size_t n = w.size();
  struct Candidate {
    std::size_t index;
    double prominence;
  };
  std::vector<Candidate> candidates;
  for (std::size_t k = 1; k + 1 < n; ++k) {
    if (t[k] < rule.skipTime || !(w[k - 1] > w[k])) continue;
    std::size_t right = k + 1;
    while (right < n && w[right] == w[k]) ++right;  // a flat bottom: its first sample
    if (right == n || !(w[right] > w[k])) continue;
    double leftHigh = w[k], rightHigh = w[k];
    for (std::size_t j = k; j-- > 0 && w[j] >= w[k];) leftHigh = std::max(leftHigh, w[j]);
    for (std::size_t j = k + 1; j < n && w[j] >= w[k]; ++j) rightHigh = std::max(rightHigh, w[j]);
    candidates.push_back({k, std::min(leftHigh, rightHigh) - w[k]});
  }
  result.candidates = candidates.size();
  std::vector<double> nearby;
  for (const Candidate& c : candidates) {
    nearby.clear();
    for (const Candidate& o : candidates)
      if (o.index != c.index && std::fabs(t[o.index] - t[c.index]) <= rule.breathingWindow) nearby.push_back(o.prominence);
    if (nearby.size() < rule.minBreathingMinima) continue;
    ++result.judged;
    const auto middle = nearby.begin() + std::ptrdiff_t(nearby.size() / 2);
    std::nth_element(nearby.begin(), middle, nearby.end());
    double breathing = *middle;
    if (nearby.size() % 2 == 0) breathing = 0.5 * (breathing + *std::max_element(nearby.begin(), middle));
    if (!(c.prominence >= rule.prominenceFactor * breathing)) continue;
    if (result.found && !(c.prominence > result.prominence)) continue;
    result.found = true;
    result.time = t[c.index];
    result.value = w[c.index];
    result.prominence = c.prominence;
    result.breathing = breathing;
  }
  return result;
}

}  // namespace grainpile::analysis
