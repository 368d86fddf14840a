// Case:     three grains of model A built against an installed grainpile
// Question: do two overlapping grains feel equal and opposite pair forces, and does a lone
//           grain at rest fall at g (box untilted, no drag)?
// Pass if:  |F_01 + F_10| <= 1e-12 |F_01|, F_01 repulsive along the line of centres;
//           |a_lone - (0, -g)| <= 1e-12 g. Exits 1 on failure, 2 on an error.
#include <cmath>
#include <cstdio>
#include <exception>
#include <vector>

#include "grainpile/core/error.hpp"
#include "grainpile/core/params.hpp"
#include "grainpile/engine/force_engine.hpp"
#include "grainpile/model/pile.hpp"
#include "grainpile/model/system.hpp"
#include "grainpile/version.hpp"

int main() {
  using namespace grainpile;
  try {
    ModelParams params;  // model A (exp-6) with its defaults
    const double r = params.grain.radius, m = params.grain.mass, sigma = 2 * r;
    const double boxWidth = 40 * sigma;
    // Grains 0 and 1 overlap by 0.5 % of sigma along a slanted line, well above the base;
    // grain 2 is alone, far from both, the walls and the base.
    const double dx = 0.995 * sigma * std::cos(0.3), dy = 0.995 * sigma * std::sin(0.3);
    State initial(3);
    initial.posX() << 10 * sigma, 10 * sigma + dx, 30 * sigma;
    initial.posY() << 10 * sigma, 10 * sigma + dy, 10 * sigma;
    const model::Pile pile =
        model::makePile(boxWidth, params.grain, {r, r, r}, {m, m, m}, initial, 0.01);
    model::System system(params, pile);
    system.setTilt(0.0);

    engine::ForceEngine forces(system);
    std::vector<double> acc(2 * 3);
    forces.accelerations(0.0, pile.initial.data(), acc.data());
    const double g = params.gravity;
    // Pair forces: F = m (a - g_vec), g_vec = (0, -g).
    const double f0x = m * acc[0], f0y = m * (acc[3] + g);
    const double f1x = m * acc[1], f1y = m * (acc[4] + g);
    const double size = std::hypot(f0x, f0y);
    const double imbalance = std::hypot(f0x + f1x, f0y + f1y);
    // Repulsive: grain 0 is pushed away from grain 1, along the line of centres.
    const double along = -(f0x * dx + f0y * dy) / (size * std::hypot(dx, dy));
    const double lone = std::hypot(acc[2], acc[5] + g);

    std::printf("grainpile %s (%s)\n", kVersion, kGitRevision);
    std::printf("pair force %.6e N, imbalance %.3e N, cos(force, -line) %.15f\n", size,
                imbalance, along);
    std::printf("lone grain acceleration (%.15g, %.15g) m/s^2, g = %g\n", acc[2], acc[5], g);
    // 1e-12: the two forces are one value with opposite signs up to round-off of a few
    // additions; the lone grain's acceleration is exactly -g unless a force leaked in.
    const bool ok = size > 0 && imbalance <= 1e-12 * size && along > 1 - 1e-12 &&
                    lone <= 1e-12 * g;
    std::printf("%s\n", ok ? "pass" : "FAIL");
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
