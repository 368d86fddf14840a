#include "grainpile/observe/pile_description.hpp"

#include <algorithm>
#include <cmath>


namespace grainpile::observe {

namespace {
constexpr double kPi = M_PI;
}

PileDescription describePile(const State& state, const std::vector<double>& radius, double boxWidth, double sigma) {
  PileDescription d;
  const std::size_t n = radius.size();
  d.grains = n;
  d.boxWidthSigma = boxWidth / sigma;
  if (n == 0) return d;
  double sumR = 0.0, area = 0.0;
  for (double r : radius) {
    sumR += r;
    area += kPi * r * r;
  }
  const double diameter = 2.0 * sumR / double(n);
  const double step = 0.5 * std::sqrt(3.0) * diameter;
  const double bottom = 0.5 * std::sqrt(3.0) * sigma;
  const auto y = state.posY();
  std::vector<int> layer(n);
  int top = 0;
  for (std::size_t i = 0; i < n; ++i) {
    layer[i] = std::max(0, int(std::lround((y[long(i)] - bottom) / step)));
    top = std::max(top, layer[i]);
  }
  double topHeight = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (layer[i] != top) continue;
    ++d.topLayerGrains;
    topHeight += y[long(i)];
  }
  topHeight /= double(d.topLayerGrains);
  d.layers = top + 1;
  d.topLayerOccupancy = double(d.topLayerGrains) / (boxWidth / diameter);
  const double height = topHeight + 0.5 * diameter;
  const double free = boxWidth * height - (boxWidth / sigma) * kPi * sigma * sigma / 8.0;
  d.packingFraction = area / free;
  return d;
}

}  // namespace grainpile::observe
