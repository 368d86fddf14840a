// The optimised force routine (neighbour list, vectorised pair loop, contact candidate lists)
// against a plain O(N^2) reference written from the formulas of contact_law.hpp and
// system.hpp, on random configurations.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

#include "grainpile/engine/force_engine.hpp"
#include "grainpile/model/contact_law.hpp"
#include "model_fixtures.hpp"

using namespace grainpile;

namespace {

/// A force law as the headers write it, with library exp and pow.
struct ReferenceLaw {
  ModelType type;
  double epsilon, alpha;            // model A
  double stiffness, gamma, tsujiA;  // model B
  bool tsuji;
  double operator()(double d, double sigma, double vn, double meff) const {
    if (type == ModelType::A) {
      const double pre = epsilon / (1 - 6 / alpha);
      return pre * (6 / sigma * std::exp(alpha * (1 - d / sigma)) - 6 * std::pow(sigma, 6) / std::pow(d, 7));
    }
    const double delta = sigma - d;
    const double c = tsuji ? tsujiA * std::sqrt(meff * stiffness) * std::pow(delta, 0.25) : gamma * meff;
    return std::max(0.0, stiffness * std::pow(delta, 1.5) - c * vn);
  }
};

/**
 * Reference accelerations, and per grain the scale against which round-off is measured:
 * the sum of the magnitudes of every term added to the grain's acceleration (each force
 * term / m, gravity, drag). A sum of terms is exact to a few ulp of that scale.
 */
void reference(const model::System& sys, const ModelParams& p, const State& s,
               std::vector<double>& acc, std::vector<double>& scale) {
  const std::size_t n = sys.grainCount();
  const double* x = s.data();
  const double* h = x + n;
  const double* vx = x + 2 * n;
  const double* vy = x + 3 * n;
  const ReferenceLaw law{p.type, p.exp6.epsilon, p.exp6.alpha, p.hertz.normalStiffness,
                         sys.dampingRate(), sys.tsujiCoefficient(), p.hertz.tsujiDamping};
  const auto& r = sys.radius();
  const auto& m = sys.mass();
  std::vector<double> fx(n, 0.0), fy(n, 0.0), mag(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dx = x[i] - x[j], dy = h[i] - h[j];
      const double d = std::sqrt(dx * dx + dy * dy), contact = r[i] + r[j];
      if (d >= contact) continue;
      const double nx = dx / d, ny = dy / d;
      const double vn = (vx[i] - vx[j]) * nx + (vy[i] - vy[j]) * ny;
      const double f = law(d, contact, vn, m[i] * m[j] / (m[i] + m[j]));
      fx[i] += f * nx, fy[i] += f * ny, fx[j] -= f * nx, fy[j] -= f * ny;
      mag[i] += std::fabs(f), mag[j] += std::fabs(f);
    }
    // Side walls: the mirror image; with eta > 0 its elastic force (no dashpot), scaled by
    // 1 - eta S(u / u_s) while moving away at u (docs/physics.md "Walls").
    const double L = sys.boxWidth();
    const double eta = p.wallEta, us = p.wallSwitchSpeed;
    auto factor = [&](double u) {
      if (eta == 0 || u <= 0) return 1.0;
      const double q = us == 0 ? 1.0 : std::min(u / us, 1.0);
      return 1 - eta * (6 * std::pow(q, 5) - 15 * std::pow(q, 4) + 10 * std::pow(q, 3));
    };
    if (x[i] < r[i]) {
      const double f = law(2 * x[i], 2 * r[i], eta > 0 ? 0.0 : 2 * vx[i], 0.5 * m[i]) * factor(vx[i]);
      fx[i] += f, mag[i] += std::fabs(f);
    } else if (x[i] > L - r[i]) {
      const double f = law(2 * (L - x[i]), 2 * r[i], eta > 0 ? 0.0 : -2 * vx[i], 0.5 * m[i]) * factor(-vx[i]);
      fx[i] -= f, mag[i] += std::fabs(f);
    }
    if (p.base.type == BaseType::ImmobileRow) {
      // Every base grain, at x = j sigma, y = 0, radius r, m_eff = m_i.
      const double sigma = 2 * p.grain.radius;
      for (int b = 0; b * sigma <= L + sigma; ++b) {
        const double dx = x[i] - b * sigma, dy = h[i];
        const double d = std::sqrt(dx * dx + dy * dy), contact = r[i] + p.grain.radius;
        if (d >= contact) continue;
        const double f = law(d, contact, (vx[i] * dx + vy[i] * dy) / d, m[i]);
        fx[i] += f * dx / d, fy[i] += f * dy / d, mag[i] += std::fabs(f);
      }
    } else {
      const double yb = sys.bottomLayerHeight(), band = p.grain.radius, floorY = yb - p.grain.radius;
      if (h[i] - floorY < r[i]) {
        const double f = law(2 * (h[i] - floorY), 2 * r[i], 2 * vy[i], 0.5 * m[i]);
        fy[i] += f, mag[i] += std::fabs(f);
      }
      if (h[i] < yb + band) {
        const double k = M_PI / p.grain.radius, phase = k * (x[i] - p.grain.radius);
        const double u = std::max(0.0, (h[i] - yb) / band);
        const double w = 1 - 3 * u * u + 2 * u * u * u, dw = (-6 * u + 6 * u * u) / band;
        const double v0 = p.base.cosineAmplitude;
        fx[i] -= v0 * k * std::sin(phase) * w;
        fy[i] -= v0 * (1 - std::cos(phase)) * dw;
        mag[i] += std::fabs(v0 * k * std::sin(phase) * w) + std::fabs(v0 * (1 - std::cos(phase)) * dw);
      }
    }
  }
  const double gx = p.gravity * std::sin(sys.tilt()), gy = -p.gravity * std::cos(sys.tilt());
  acc.assign(2 * n, 0.0);
  scale.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    acc[i] = fx[i] / m[i] + gx - sys.dragRate() * vx[i];
    acc[n + i] = fy[i] / m[i] + gy - sys.dragRate() * vy[i];
    scale[i] = mag[i] / m[i] + p.gravity + sys.dragRate() * std::hypot(vx[i], vy[i]);
  }
}

struct Case {
  ModelType type;
  BaseType base;
  bool tsuji;
  double sizeSpread;
};

void compare(const Case& c, std::uint64_t seed) {
  PileParams pp;
  pp.layerCounts = {14, 13, 14, 13};
  pp.displacementAmplitude = 8e-6;  // overlaps up to ~1% of sigma
  pp.velocityAmplitude = 0.05;      // dashpots and wall hysteresis act
  pp.vacancyFraction = 0.1;
  pp.sizeSpread = c.sizeSpread;     // unequal radii: the non-uniform loop
  pp.maxInitialOverlap = 0.2;
  pp.seed = seed;
  model::Pile pile = model::buildPile(pp, GrainParams{});
  ModelParams p = test::modelParams(c.type, 0.5, 0.75);
  p.hertz.tsujiDamping = c.tsuji;
  p.base.type = c.base;
  p.base.cosineAmplitude = 5e-6;
  p.maxOverlapFraction = 0.5;
  // Press the jostled lattice into the base and against the left wall: compress it to
  // touching spacing, bottom layer 2 um into the base pockets, outermost grains 5 um into
  // the walls.
  const double sigma = 2 * p.grain.radius;
  const double compress = 1.0 / (1.0 + c.sizeSpread);
  State s = pile.initial;
  const std::size_t n = s.grainCount;
  double y0 = 0.0, bottom = 0.0;
  for (std::size_t i = 0; i < n; ++i)
    if (pile.layer[i] == 0) y0 += s.posY()[long(i)], bottom += 1;
  y0 /= bottom;
  for (long i = 0; i < long(n); ++i) {
    s.posX()[i] *= compress;
    s.posY()[i] = 0.5 * std::sqrt(3.0) * sigma + (s.posY()[i] - y0) * compress - 2e-6;
  }
  long left = 0, right = 0;
  for (long i = 0; i < long(n); ++i) {
    if (s.posX()[i] < s.posX()[left]) left = i;
    if (s.posX()[i] > s.posX()[right]) right = i;
  }
  s.posX()[left] = pile.radius[std::size_t(left)] - 5e-6;
  s.posX()[right] = pile.boxWidth - pile.radius[std::size_t(right)] + 5e-6;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  model::System sys(p, pile);
  sys.setTilt(0.3);
  sys.setDragRate(20.0);
  engine::ForceEngine engine(sys);

  for (int pass = 0; pass < 2; ++pass) {
    // Pass 2: the state moved by less than half the skin: the lists are reused, not rebuilt.
    if (pass == 1)
      for (std::size_t i = 0; i < 2 * n; ++i) s.values[i] += 2e-5 * unit(rng);
    std::vector<double> acc(2 * n), ref, scale;
    engine.accelerations(0.0, s.data(), acc.data());
    reference(sys, p, s, ref, scale);
    double worst = 0.0, largest = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double err = std::max(std::fabs(acc[i] - ref[i]), std::fabs(acc[n + i] - ref[n + i]));
      worst = std::max(worst, err / scale[i]);
      largest = std::max(largest, scale[i]);
    }
    INFO("model " << (c.type == ModelType::A ? "A" : "B") << ", base "
                  << (c.base == BaseType::ImmobileRow ? "row" : "cosine") << ", tsuji " << c.tsuji
                  << ", spread " << c.sizeSpread << ", seed " << seed << ", pass " << pass
                  << ": worst error / scale " << worst);
    REQUIRE(largest > 10 * p.gravity);  // contact forces well above gravity: real contacts
    // The bound: 1e-12 of the summed magnitudes (the two sides differ by the order
    // of the sums and by a few ulp in exp, pow and division).
    CHECK(worst < 1e-12);
  }
}

}  // namespace

TEST_CASE("The optimised force routine matches a plain O(N^2) reference on random piles", "[model]") {
  const Case cases[] = {
      {ModelType::A, BaseType::ImmobileRow, false, 0.0}, {ModelType::A, BaseType::ImmobileRow, false, 0.05},
      {ModelType::A, BaseType::Cosine, false, 0.0},      {ModelType::A, BaseType::Cosine, false, 0.05},
      {ModelType::B, BaseType::ImmobileRow, false, 0.0}, {ModelType::B, BaseType::ImmobileRow, false, 0.05},
      {ModelType::B, BaseType::ImmobileRow, true, 0.0},  {ModelType::B, BaseType::Cosine, false, 0.0},
      {ModelType::B, BaseType::Cosine, true, 0.05},
  };
  for (const Case& c : cases)
    for (std::uint64_t seed : {3u, 17u}) compare(c, seed);
}

TEST_CASE("The loop's exponential agrees with std::exp to 5e-16 relative", "[model]") {
  double worst = 0.0;
  for (double x = -700.0; x <= 700.0; x += 0.0137) {
    worst = std::max(worst, std::fabs(model::detail::exp(x) - std::exp(x)) / std::exp(x));
  }
  for (double x = -40.0; x <= 40.0; x += 1.3e-4) {  // the range the exp-6 law uses, finely
    worst = std::max(worst, std::fabs(model::detail::exp(x) - std::exp(x)) / std::exp(x));
  }
  CHECK(worst < 5e-16);  // the bound in contact_law.hpp (about 2 ulp)
  CHECK(model::detail::exp(0.0) == 1.0);
  CHECK(std::isfinite(model::detail::exp(1e6)));  // clamped, never inf
}
