#pragma once
/**
 * The piles the benchmarks and the LAMMPS comparison run on: the literal lattice of the
 * paper (model::buildPile with default PileParams: layers 300/298/300/298, 1196 grains) and
 * a pile ten times as wide (layers 3000/2998/3000/2998, 11996 grains: the same contacts per
 * grain, so per-pair and per-grain costs compare directly), each settled once at a tilt of
 * 15 degrees under gravity with a global drag of 100 1/s (Verlet, dt = 2e-6 s, 0.02 s = two
 * drag times), then with the drag switched off. The settled lattice is compressed by
 * gravity, so every nearest-neighbour pair and every bottom-grain/base pair is a real,
 * overlapping contact.
 * The settled state is cached as raw doubles in GRAINPILE_BENCH_CACHE_DIR (the build
 * directory), so that before/after comparisons start from bitwise the same state.
 */
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "grainpile/core/params.hpp"
#include "grainpile/core/state.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "grainpile/model/pile.hpp"
#include "grainpile/model/system.hpp"

#ifndef GRAINPILE_BENCH_CACHE_DIR
#define GRAINPILE_BENCH_CACHE_DIR "."
#endif

namespace grainpile::bench {

constexpr double kSettleTiltDeg = 15.0;
constexpr double kSettleDragRate = 100.0;  // [1/s]
constexpr double kSettleTime = 0.02;       // [s]
constexpr double kSettleStep = 2e-6;       // [s]

enum class PileSize { Paper = 0, Wide = 1 };

inline std::vector<int> layersFor(PileSize size) {
  if (size == PileSize::Paper) return PileParams{}.layerCounts;
  return {3000, 2998, 3000, 2998};
}

/// Model parameters as the run command's defaults give them (eta 0.95 for A, 0 for B).
inline ModelParams modelParamsFor(ModelType type) {
  ModelParams p;
  p.type = type;
  p.wallEta = type == ModelType::A ? 0.95 : 0.0;
  return p;
}

struct SettledPile {
  ModelParams params;
  model::Pile pile;  ///< geometry; pile.initial is the settled state
  State settled;     ///< settled at 15 degrees, drag off, time 0
};


inline std::string cachePath(ModelType type, std::size_t n) {
  return std::string(GRAINPILE_BENCH_CACHE_DIR) + "/settled_" + modelName(type) + "_" +
         std::to_string(n) + "_v1.bin";
}

/// The settled pile for (model, size), built on first use and cached on disk and in memory.
inline const SettledPile& settledPile(ModelType type, PileSize size) {
  static std::map<std::pair<int, int>, std::unique_ptr<SettledPile>> cache;
  auto& slot = cache[{int(type), int(size)}];
  if (slot) return *slot;
  auto sp = std::make_unique<SettledPile>();
  sp->params = modelParamsFor(type);
  PileParams pp;
  pp.layerCounts = layersFor(size);
  sp->pile = model::buildPile(pp, sp->params.grain);
  const std::size_t n = sp->pile.grainCount();
  sp->settled = sp->pile.initial;
  const std::string path = cachePath(type, n);
  bool loaded = false;
  {
    std::ifstream in(path, std::ios::binary);
    if (in) {
      in.read(reinterpret_cast<char*>(sp->settled.values.data()),
              std::streamsize(sp->settled.values.size() * sizeof(double)));
      loaded = bool(in) && in.peek() == std::char_traits<char>::eof();
    }
  }
  if (!loaded) {
    std::fprintf(stderr, "settling model %s, %zu grains (cached in %s) ...\n", modelName(type), n,
                 path.c_str());
    ModelParams settle = sp->params;
    settle.settlingDragRate = kSettleDragRate;
    model::System sys(settle, sp->pile);
    sys.setTilt(kSettleTiltDeg * M_PI / 180.0);
    integrate::SystemDynamics dyn(sys);
    integrate::VerletIntegrator verlet({kSettleStep});
    State s = sp->pile.initial;
    verlet.advance(dyn, s, kSettleTime, nullptr, nullptr);
    sp->settled = s;
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(s.values.data()),
              std::streamsize(s.values.size() * sizeof(double)));
  }
  sp->settled.time = 0.0;
  sp->pile.initial = sp->settled;
  sp->pile.perfectLattice = false;
  slot = std::move(sp);
  return *slot;
}

/// The same settled pile numbered along x (pile.order = "x", what integrator.threads = 2 needs).
inline const SettledPile& settledPileAlongX(ModelType type, PileSize size) {
  static std::map<std::pair<int, int>, std::unique_ptr<SettledPile>> cache;
  auto& slot = cache[{int(type), int(size)}];
  if (!slot) {
    slot = std::make_unique<SettledPile>(settledPile(type, size));
    model::orderAlongX(slot->pile);
    slot->settled = slot->pile.initial;
  }
  return *slot;
}

/// A System for the settled pile at the settling tilt, drag off.
inline std::unique_ptr<model::System> makeSystem(const SettledPile& sp) {
  ModelParams params = sp.params;
  auto sys = std::make_unique<model::System>(params, sp.pile);
  sys->setTilt(kSettleTiltDeg * M_PI / 180.0);
  sys->setDragRate(0.0);
  return sys;
}

/// Pairs closer than their contact distance (overlapping), by brute force over sorted x.
inline std::size_t touchingPairs(const model::System& sys, const State& s) {
  const std::size_t n = sys.grainCount();
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  const double* x = s.data();
  const double* y = s.data() + n;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::size_t count = 0;
  for (std::size_t a = 0; a < n; ++a) {
    const std::size_t i = order[a];
    for (std::size_t b = a + 1; b < n; ++b) {
      const std::size_t j = order[b];
      const double contact = sys.radius()[i] + sys.radius()[j];
      if (x[j] - x[i] >= contact) break;
      if (std::hypot(x[i] - x[j], y[i] - y[j]) < contact) ++count;
    }
  }
  return count;
}

}  // namespace grainpile::bench
