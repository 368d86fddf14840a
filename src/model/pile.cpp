#include "grainpile/model/pile.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>

#include "grainpile/core/error.hpp"

namespace grainpile::model {

namespace {

void fillBase(Pile& pile, double sigma) {
  pile.baseX.clear();
  const int last = int(std::ceil(pile.boxWidth / sigma - 1e-9));
  for (int j = 0; j <= last; ++j) pile.baseX.push_back(j * sigma);
  pile.bottomLayerHeight = 0.5 * std::sqrt(3.0) * sigma;
}

std::string overlapMessage(const std::string& what, double d, double contact, double allowed) {
  std::ostringstream out;
  out.precision(6);
  out << "pile: " << what << " overlap at the start (distance " << d << " m, contact distance "
      << contact << " m; pile.max_initial_overlap allows " << allowed
      << "): raise pile.spacing_factor or lower pile.displacement_amplitude / pile.size_spread";
  return out.str();
}

}  // namespace

std::optional<PileDefect> findPileDefect(const Pile& pile, double maxOverlap) {
  const State& s = pile.initial;
  const std::size_t n = pile.grainCount();
  const auto x = s.posX();
  const auto y = s.posY();
  const double rBase = pile.radius.empty() ? 0.0 : *std::max_element(pile.radius.begin(), pile.radius.end());
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(x[long(i)]) || !std::isfinite(y[long(i)]))
      return PileDefect{PileDefect::Kind::NonFinite, i, i, 0.0, 0.0,
                        "pile: grain " + std::to_string(i) + " has a non-finite position"};
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[long(a)] < x[long(b)]; });
  const double sigma = pile.baseX.size() >= 2 ? pile.baseX[1] - pile.baseX[0] : 0.0;
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t i = order[a];
    const long li = long(i);
    for (std::size_t b = a + 1; b < n; ++b) {
      const std::size_t j = order[b];
      const double contact = pile.radius[i] + pile.radius[j];
      if (x[long(j)] - x[li] >= contact) break;
      const double d = std::hypot(x[li] - x[long(j)], y[li] - y[long(j)]);
      if (d < contact * (1 - maxOverlap))
        return PileDefect{PileDefect::Kind::PairOverlap, std::min(i, j), std::max(i, j), d, contact,
                          overlapMessage("grains " + std::to_string(std::min(i, j)) + " and " +
                                             std::to_string(std::max(i, j)),
                                         d, contact, maxOverlap)};
    }
    const double r = pile.radius[i];
    if (x[li] < r * (1 - maxOverlap) || pile.boxWidth - x[li] < r * (1 - maxOverlap)) {
      const double d = std::min(x[li], pile.boxWidth - x[li]);
      return PileDefect{PileDefect::Kind::WallOverlap, i, i, d, r,
                        overlapMessage("grain " + std::to_string(i) + " and a side wall", d, r, maxOverlap)};
    }
    // Only the base grains within a contact distance in x can touch grain i.
    const double reach = r + rBase;
    std::size_t first = 0, last = pile.baseX.size();
    if (sigma > 0) {
      first = std::size_t(std::clamp(std::floor((x[li] - reach) / sigma), 0.0, double(pile.baseX.size())));
      last = std::size_t(std::clamp(std::ceil((x[li] + reach) / sigma) + 1, 0.0, double(pile.baseX.size())));
    }
    for (std::size_t k = first; k < last; ++k) {
      const double d = std::hypot(x[li] - pile.baseX[k], y[li]);
      if (d < reach * (1 - maxOverlap))
        return PileDefect{PileDefect::Kind::BaseOverlap, i, i, d, reach,
                          overlapMessage("grain " + std::to_string(i) + " and the base row", d, reach, maxOverlap)};
    }
  }
  return std::nullopt;
}

void checkOverlaps(const Pile& pile, double maxOverlap) {
  const std::size_t n = pile.grainCount();
  if (n < 1) throw ConfigError("pile: at least 1 grain is needed (got 0)");
  if (const auto defect = findPileDefect(pile, maxOverlap)) throw ConfigError(defect->message);
}

Pile buildPile(const PileParams& p, const GrainParams& grain) {
  p.validate();
  grain.validate();
  const double r = grain.radius;
  const double sigma = 2 * r;
  // Lattice constant: sigma scaled by the spacing factor and by the largest radius a size
  // spread can draw, so that the unjostled lattice never overlaps.
  const double a = sigma * p.spacingFactor * (1 + p.sizeSpread);
  const int nMax = *std::max_element(p.layerCounts.begin(), p.layerCounts.end());
  Pile pile;
  // The box is its own input: neither the spacing nor the spread widens it.
  const double widthSigma = p.boxWidthSigma > 0 ? p.boxWidthSigma : double(nMax);
  pile.boxWidth = widthSigma * sigma;
  fillBase(pile, sigma);
  const double layerStep = 0.5 * std::sqrt(3.0) * a;
  // The literal lattice sits in the base pockets. Any other starts above the base row by at
  // least a largest contact distance plus the jitter, wherever its grains fall in x.
  const bool literal = (a == sigma);
  const double bottom = literal ? layerStep : a + p.displacementAmplitude;
  // Rows at the lattice constant a: a full row holds nFit, an offset row nFit - 1, centred.
  const int nFit = int(std::floor(pile.boxWidth / a + 1e-9));
  const double x0 = 0.5 * (pile.boxWidth - double(nFit) * a);
  const int sigmaFit = int(std::floor(widthSigma + 1e-9));

  std::vector<double> xs, ys;
  std::vector<int> layers;
  for (std::size_t k = 0; k < p.layerCounts.size(); ++k) {
    const bool offset = (k % 2) == 1;
    const int requested = p.layerCounts[k];
    const int holds = offset ? sigmaFit - 1 : sigmaFit;
    if (requested > holds) {
      std::ostringstream out;
      out << "pile.layers: " << (offset ? "offset " : "") << "layer " << k << " asks for " << requested
          << " grains; a box of pile.box_width = " << widthSigma << " sigma holds at most " << holds
          << " in " << (offset ? "an offset" : "a full") << " row";
      throw ConfigError(out.str());
    }
    const int count = std::max(0, std::min(requested, offset ? nFit - 1 : nFit));
    pile.layerGrains.push_back(count);
    const double yk = bottom + layerStep * double(k);
    for (int i = 0; i < count; ++i) {
      xs.push_back(x0 + (offset ? i + 1.0 : i + 0.5) * a);
      ys.push_back(yk);
      layers.push_back(int(k));
    }
  }

  std::mt19937_64 rng(p.seed);
  std::vector<std::size_t> keep(xs.size());
  std::iota(keep.begin(), keep.end(), 0);
  const std::size_t vacancies = std::size_t(std::llround(p.vacancyFraction * double(xs.size())));
  if (vacancies > 0) {
    std::shuffle(keep.begin(), keep.end(), rng);
    keep.resize(keep.size() - vacancies);
    std::sort(keep.begin(), keep.end());
  }
  const std::size_t n = keep.size();
  if (n < 3) throw ConfigError("pile: at least 3 grains are needed (got " + std::to_string(n) + ")");

  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  pile.initial = State(n);
  auto x = pile.initial.posX();
  auto y = pile.initial.posY();
  auto vx = pile.initial.velX();
  auto vy = pile.initial.velY();
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t i = keep[a];
    const double ri = r * (1 + p.sizeSpread * (p.sizeSpread > 0 ? unit(rng) : 0.0));
    pile.radius.push_back(ri);
    pile.mass.push_back(grain.mass * (ri / r) * (ri / r));
    pile.layer.push_back(layers[i]);
    x[long(a)] = xs[i];
    y[long(a)] = ys[i];
    if (p.displacementAmplitude > 0) {
      x[long(a)] += p.displacementAmplitude * unit(rng);
      y[long(a)] += p.displacementAmplitude * unit(rng);
    }
    if (p.velocityAmplitude > 0) {
      vx[long(a)] = p.velocityAmplitude * unit(rng);
      vy[long(a)] = p.velocityAmplitude * unit(rng);
    }
  }
  checkOverlaps(pile, p.maxInitialOverlap);
  pile.perfectLattice = literal && vacancies == 0 && p.displacementAmplitude == 0 &&
                        p.velocityAmplitude == 0;
  if (p.orderAlongX) orderAlongX(pile);
  return pile;
}

void orderAlongX(Pile& pile) {
  const std::size_t n = pile.grainCount();
  const State old = pile.initial;
  const double* x = old.data();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  const std::vector<double> radius = pile.radius, mass = pile.mass;
  const std::vector<int> layer = pile.layer;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    pile.radius[k] = radius[i];
    pile.mass[k] = mass[i];
    pile.layer[k] = layer[i];
    for (std::size_t block = 0; block < 4; ++block) pile.initial.values[block * n + k] = old.values[block * n + i];
  }
}

Pile makePile(double boxWidth, const GrainParams& grain, std::vector<double> radius,
              std::vector<double> mass, const State& initial, double maxInitialOverlap) {
  grain.validate();
  requireParam(std::isfinite(boxWidth) && boxWidth > 0 && boxWidth <= kMaxBoxDiameters * 2 * grain.radius,
               "pile box width", boxWidth, "in (0, 1e6 grain diameters] m");
  const std::size_t n = initial.grainCount;
  if (radius.size() != n || mass.size() != n)
    throw ConfigError("pile: radius and mass lists must have one entry per grain");
  Pile pile;
  pile.boxWidth = boxWidth;
  fillBase(pile, 2 * grain.radius);
  pile.radius = std::move(radius);
  pile.mass = std::move(mass);
  pile.layer.assign(n, -1);
  pile.initial = initial;
  pile.initial.auxCount = 0;
  pile.initial.values.resize(4 * n);
  checkOverlaps(pile, maxInitialOverlap);
  return pile;
}

}  // namespace grainpile::model
