#include "contact_lists.hpp"

#include <algorithm>
#include <cmath>

namespace grainpile::engine::detail {

namespace {

/// More runs than this per part (grains not numbered along x): split by index instead.
constexpr std::size_t kMaxRuns = 64;

}  // namespace

void GrainList::index(std::size_t n) {
  start.assign(n + 1, 0);
  for (const std::uint32_t i : grain) ++start[i + 1];
  for (std::size_t i = 0; i < n; ++i) start[i + 1] += start[i];
}

void ContactLists::refresh(const model::System& system, const NeighbourList& list, double skin) {
  const std::size_t n = system.grainCount();
  const double* x = list.refX();
  const double* h = list.refY();
  const std::vector<double>& radius = system.radius();
  builtAt = list.rebuilds();
  force.resize(2 * n);
  {
    const std::size_t pairs = list.pairCount();
    const std::uint32_t* offsets = list.offsets();
    const std::uint32_t* second = list.second();
    const auto zero = std::uint32_t(pairs);
    pairForce.assign(2 * (pairs + 1), 0.0);  // entry `pairs`: the zero the rows pad with
    std::vector<std::uint32_t>& count = rowCount;
    count.assign(n, 0);
    for (std::size_t p = 0; p < pairs; ++p) ++count[second[p]];
    ownWidth = 0;
    for (std::size_t i = 0; i < n; ++i)
      ownWidth = std::max<std::size_t>(ownWidth, offsets[i + 1] - offsets[i]);
    incomingWidth = n > 0 ? *std::max_element(count.begin(), count.end()) : 0;
    own.assign(n * ownWidth, zero);
    for (std::size_t i = 0; i < n; ++i)
      for (std::uint32_t p = offsets[i]; p < offsets[i + 1]; ++p)
        own[i * ownWidth + (p - offsets[i])] = p;
    incoming.assign(n * incomingWidth, zero);
    count.assign(n, 0);
    for (std::size_t p = 0; p < pairs; ++p) {
      const std::uint32_t j = second[p];
      incoming[j * incomingWidth + count[j]++] = std::uint32_t(p);
    }
  }
  wallGrains.clear();
  baseGrain.clear();
  baseIndex.clear();
  floorGrains.clear();
  bandGrains.clear();
  const double width = system.boxWidth();
  for (std::size_t i = 0; i < n; ++i) {
    const double r = radius[i];
    if (x[i] < r + skin || x[i] > width - r - skin) wallGrains.grain.push_back(std::uint32_t(i));
  }
  if (system.baseType() == BaseType::ImmobileRow) {
    const model::BaseRow& row = system.baseRow();
    const std::vector<double>& baseX = row.x();
    const double spacing = system.sigma();
    const long nb = long(baseX.size());
    for (std::size_t i = 0; i < n; ++i) {
      const double reach = radius[i] + row.radius() + skin;
      if (h[i] >= reach) continue;
      const long lo = std::max(0L, long(std::floor((x[i] - reach) / spacing)));
      const long hi = std::min(nb - 1, long(std::ceil((x[i] + reach) / spacing)));
      for (long b = lo; b <= hi; ++b) {
        if (std::hypot(x[i] - baseX[std::size_t(b)], h[i]) >= reach) continue;
        baseGrain.grain.push_back(std::uint32_t(i));
        baseIndex.push_back(std::uint32_t(b));
      }
    }
    baseForce.resize(2 * baseGrain.grain.size());
  } else {
    const model::CosineBase& base = system.cosineBase();
    const double floorY = base.floorHeight();
    const double bandTop = base.bandTop();
    for (std::size_t i = 0; i < n; ++i) {
      if (h[i] - floorY < radius[i] + skin) floorGrains.grain.push_back(std::uint32_t(i));
      if (h[i] < bandTop + skin) bandGrains.grain.push_back(std::uint32_t(i));
    }
  }
  for (GrainList* l : {&wallGrains, &baseGrain, &floorGrains, &bandGrains}) l->index(n);
}

void ContactLists::split(const double* x, std::size_t n) {
  for (auto& p : parts) p.clear();
  if (x != nullptr) {
    // Grains left of the median x to part 0, the others to part 1, in runs of consecutive
    // indices: one run per part for a pile numbered along x (pile.order = "x"), two per
    // layer for one numbered layer by layer.
    std::vector<double> sorted(x, x + n);
    std::nth_element(sorted.begin(), sorted.begin() + long(n / 2), sorted.end());
    const double median = sorted[n / 2];
    for (std::size_t i = 0; i < n;) {
      const int owner = x[i] < median ? 0 : 1;
      std::size_t end = i + 1;
      while (end < n && (x[end] < median ? 0 : 1) == owner) ++end;
      parts[owner].push_back({i, end});
      i = end;
    }
    if (parts[0].size() <= kMaxRuns && parts[1].size() <= kMaxRuns && !parts[0].empty() &&
        !parts[1].empty())
      return;
    for (auto& p : parts) p.clear();
  }
  parts[0].push_back({0, n / 2});
  parts[1].push_back({n / 2, n});
}

}  // namespace grainpile::engine::detail
