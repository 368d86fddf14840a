/**
 * grainpile_profile: a fixed amount of work on a settled bench pile, for profilers
 * (valgrind --tool=callgrind, perf) where a time-based benchmark loop does not fit.
 *
 *   grainpile_profile force  A|B paper|wide COUNT          COUNT force evaluations
 *     (A-exact for A: model A with model.pair_evaluation = "exact", on the same pile)
 *   grainpile_profile verlet A|B paper|wide COUNT [THREADS] COUNT Verlet steps, dt 1e-7 s;
 *                                                          with THREADS (1 or 2): the pile
 *                                                          numbered along x, integrator.threads
 *   grainpile_profile arkode A|B paper|wide SIMTIME [TABLE [stock]]
 *                                                          ARKODE rtol 1e-6 for SIMTIME s
 *
 * The work runs inside profiledWork() (never inlined): with
 *   valgrind --tool=callgrind --toggle-collect=profiledWork ./grainpile_profile ...
 * only it is counted (the pile is settled or loaded from the cache before). It prints the
 * work done (steps, force evaluations), so instruction counts can be taken per unit.
 */
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "bench_fixture.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"

using namespace grainpile;

namespace {

struct Work {
  std::size_t steps = 0, rhs = 0;
};

__attribute__((noinline)) Work profiledWork(const std::string& what, engine::ForceEngine& eng,
                                           State& s, double amount, int threads,
                                           integrate::ArkodeIntegrator* ark) {
  Work w;
  integrate::SystemDynamics dyn(eng);
  if (what == "force") {
    std::vector<double> acc(2 * eng.grainCount());
    const long count = long(amount);
    for (long k = 0; k < count; ++k) eng.accelerations(0.0, s.data(), acc.data());
    w.rhs = std::size_t(count);
  } else if (what == "verlet") {
    integrate::VerletIntegrator verlet({1e-7, threads > 0 ? threads : 1});
    const auto r = verlet.advance(dyn, s, s.time + amount * 1e-7, nullptr, nullptr);
    w.steps = r.work.steps;
    w.rhs = r.work.rhsEvaluations;
  } else {
    const auto r = ark->advance(dyn, s, s.time + amount, nullptr, nullptr);
    w.steps = r.work.steps;
    w.rhs = r.work.rhsEvaluations;
  }
  return w;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: %s force|verlet|arkode A|A-exact|B paper|wide AMOUNT [TABLE [stock] | THREADS]\n", argv[0]);
    return 2;
  }
  const std::string what = argv[1];
  const ModelType type = argv[2][0] == 'A' ? ModelType::A : ModelType::B;
  const bench::PileSize size = std::strcmp(argv[3], "wide") == 0 ? bench::PileSize::Wide
                                                                 : bench::PileSize::Paper;
  const double amount = std::atof(argv[4]);
  const int threads = what == "verlet" && argc > 5 ? std::atoi(argv[5]) : 0;
  bench::SettledPile sp = threads > 0 ? bench::settledPileAlongX(type, size) : bench::settledPile(type, size);
  if (std::strcmp(argv[2], "A-exact") == 0) sp.params.exp6.evaluation = PairEvaluation::Exact;
  auto sys = bench::makeSystem(sp);
  engine::ForceEngine eng(*sys);
  State s = sp.settled;
  std::vector<double> acc(2 * sys->grainCount());
  eng.accelerations(0.0, s.data(), acc.data());  // neighbour list built outside the count
  std::unique_ptr<integrate::ArkodeIntegrator> ark;
  if (what == "arkode") {
    integrate::ArkodeParams ap;
    ap.table = argc > 5 ? argv[5] : "DORMAND_PRINCE_7_4_5";
    ap.relativeTolerance = 1e-6;
    if (argc > 6 && std::strcmp(argv[6], "stock") == 0) ap.projectVectorOps = false;
    ark = std::make_unique<integrate::ArkodeIntegrator>(ap);
    integrate::SystemDynamics dyn(eng);
    ark->advance(dyn, s, 1e-4, nullptr, nullptr);  // creation and first steps outside the count
  }
  const Work w = profiledWork(what, eng, s, amount, threads, ark.get());
  // A checksum of the final accelerations and state: the same bits under valgrind (which
  // runs the AVX2 code) and natively (AVX-512 where the CPU has it) show the instruction set
  // does not change results.
  eng.accelerations(s.time, s.data(), acc.data());
  std::uint64_t hash = 1469598103934665603ull;
  auto mix = [&](double v) {
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    hash = (hash ^ bits) * 1099511628211ull;
  };
  for (double v : acc) mix(v);
  for (double v : s.values) mix(v);
  std::printf("%s model %s, %zu grains: %zu steps, %zu force evaluations, %zu listed pairs, "
              "checksum %016llx\n",
              what.c_str(), grainpile::modelName(type), sys->grainCount(), w.steps, w.rhs,
              eng.neighbourPairs(), static_cast<unsigned long long>(hash));
  return 0;
}
