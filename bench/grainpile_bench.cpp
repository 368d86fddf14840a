/**
 * grainpile_bench: Google Benchmark suite of the force loop, the integrators and the tilt
 * protocol on the settled piles of bench_fixture.hpp (1196 and 11996 grains, 15 degrees).
 *
 * Arguments of each benchmark: model (0 = A exp-6, 1 = B Hertz), pile (0 = 1196 grains,
 * 1 = 11996 grains); ArkodeStep first takes the table (0 = BOGACKI_SHAMPINE_4_2_3,
 * 1 = DORMAND_PRINCE_7_4_5, 2 = VERNER_8_5_6) and last the vector operations (1 = the
 * project's, 0 = SUNDIALS' stock serial ones); Protocol takes the setup (0 = Verlet
 * dt 1e-7 s, 1 = Verlet dt 2e-6 s, 2 = ARKODE DP45 rtol 1e-6).
 * Counters:
 *   particle_steps_per_s  grains x steps (force evaluations for Force) per second
 *   ns_per_pair           time per listed neighbour pair and force evaluation
 *   pairs, contacts       listed pairs; of those, pairs that overlap (contact distance)
 *   us_per_step           CPU time of the thread per step
 *   rhs_per_step          force evaluations per accepted ARKODE step (rejected included)
 *   force_us              CPU time of one right-hand side evaluation (Dynamics::rhs), min
 *                         of 5 batches
 *   overhead_us           ARKODE per step beyond its force evaluations:
 *                         us_per_step - rhs_per_step x force_us
 *   overhead_in_forces    overhead_us / force_us
 *   inside_force_us       wall time of one force evaluation as ARKODE calls it (its
 *                         accelerations, timed around each call: the cache as the stages
 *                         leave it)
 *   outside_us            wall time per step outside the force evaluations (everything
 *                         ARKODE does, the velocity copy of the first-order right-hand side
 *                         included); outside_in_forces = outside_us / inside_force_us
 *   GB_per_s              LinearCombination: bytes read and written per second by the
 *                         project's N_VLinearCombination of `nvec` vectors of 4784 doubles
 *                         (the 1196-grain state) into one of 20 vectors (an ARKODE-sized
 *                         working set)
 *   wall_s_per_sim_s      Protocol: wall seconds per simulated second of a tilt (as the
 *                         protocol times itself), cpu_s_per_sim_s the same in CPU time
 * Rates (particle_steps_per_s, ns_per_pair) use Google Benchmark's CPU time; us_per_step,
 * force_us and overhead_us the thread's CPU time (clock_gettime(CLOCK_THREAD_CPUTIME_ID)).
 * On a shared machine wall time also counts other jobs holding the core: compare CPU times.
 * Each benchmark adds "min" and "max" aggregates over --benchmark_repetitions: quote min for
 * times, max for rates (both belong to the fastest repetition).
 */
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "bench_fixture.hpp"
#include "integrate/vector_ops.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/protocol/tilt_protocol.hpp"

using namespace grainpile;
using grainpile::bench::PileSize;

namespace {

/// CPU time of this thread [s]: on a machine shared with other jobs, wall time also counts
/// the time other processes hold the core.
double cpuNow() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

const char* kTables[] = {"BOGACKI_SHAMPINE_4_2_3", "DORMAND_PRINCE_7_4_5", "VERNER_8_5_6"};

ModelType modelArg(const benchmark::State& st, int k) { return st.range(k) == 0 ? ModelType::A : ModelType::B; }
PileSize sizeArg(const benchmark::State& st, int k) { return st.range(k) == 0 ? PileSize::Paper : PileSize::Wide; }

double wallNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Dynamics that times each whole-range force evaluation of the one it wraps (wall clock,
/// about 20 ns per reading): from the first phase to the end of the range accelerations.
class TimedDynamics final : public integrate::Dynamics {
 public:
  explicit TimedDynamics(const integrate::Dynamics& inner) : inner_(inner) {}
  std::size_t grainCount() const override { return inner_.grainCount(); }
  std::size_t auxCount() const override { return inner_.auxCount(); }
  bool needsCheck(const double* y, std::size_t lo, std::size_t hi) const override {
    start_ = wallNow();
    return inner_.needsCheck(y, lo, hi);
  }
  void prepare(double t, const double* y, bool check) const override { inner_.prepare(t, y, check); }
  unsigned pairForces(const double* y, std::size_t lo, std::size_t hi) const override {
    return inner_.pairForces(y, lo, hi);
  }
  unsigned rangeAccelerations(double t, const double* y, std::size_t lo, std::size_t hi,
                              double* acc) const override {
    const unsigned faults = inner_.rangeAccelerations(t, y, lo, hi, acc);
    seconds += wallNow() - start_;
    ++calls;
    return faults;
  }
  void raiseFaults(double t, const double* y, const double* acc, unsigned faults) const override {
    inner_.raiseFaults(t, y, acc, faults);
  }
  void auxRates(double t, const double* y, double* auxDot) const override { inner_.auxRates(t, y, auxDot); }
  bool velocityDependent() const override { return inner_.velocityDependent(); }
  mutable double seconds = 0.0;
  mutable std::size_t calls = 0;

 private:
  const integrate::Dynamics& inner_;
  mutable double start_ = 0.0;
};

/// Wall time of one Dynamics::rhs at state s: minimum over 5 batches of `batch` calls [s].
double timeRhs(const integrate::Dynamics& dyn, const State& s, int batch) {
  std::vector<double> ydot(s.size());
  double best = std::numeric_limits<double>::infinity();
  dyn.rhs(s.time, s.data(), ydot.data());
  for (int b = 0; b < 5; ++b) {
    const double t0 = cpuNow();
    for (int k = 0; k < batch; ++k) {
      dyn.rhs(s.time, s.data(), ydot.data());
      benchmark::DoNotOptimize(ydot.data());
      benchmark::ClobberMemory();
    }
    best = std::min(best, (cpuNow() - t0) / batch);
  }
  return best;
}

void setPairCounters(benchmark::State& st, const engine::ForceEngine& eng, const State& s,
                     double evalsPerIter) {
  const model::System& sys = eng.system();
  const double pairs = double(eng.neighbourPairs());
  st.counters["pairs"] = pairs;
  st.counters["contacts"] = double(bench::touchingPairs(sys, s));
  st.counters["ns_per_pair"] =
      benchmark::Counter(pairs * evalsPerIter * 1e-9, benchmark::Counter::kIsIterationInvariantRate |
                                                          benchmark::Counter::kInvert);
  st.counters["particle_steps_per_s"] = benchmark::Counter(
      double(sys.grainCount()) * evalsPerIter, benchmark::Counter::kIsIterationInvariantRate);
}

// ---------------------------------------------------------------------------------------
void BM_Force(benchmark::State& st) {
  const auto& sp = bench::settledPile(modelArg(st, 0), sizeArg(st, 1));
  auto sys = bench::makeSystem(sp);
  engine::ForceEngine eng(*sys);
  const std::size_t n = sys->grainCount();
  std::vector<double> acc(2 * n);
  const double* y = sp.settled.data();
  eng.accelerations(0.0, y, acc.data());  // builds the neighbour list
  for (auto _ : st) {
    eng.accelerations(0.0, y, acc.data());
    benchmark::DoNotOptimize(acc.data());
    benchmark::ClobberMemory();
  }
  setPairCounters(st, eng, sp.settled, 1.0);
  st.counters["rebuilds"] = double(eng.neighbourRebuilds());
}

// ---------------------------------------------------------------------------------------
constexpr int kVerletStepsPerIteration = 100;

void BM_VerletStep(benchmark::State& st) {
  const bool alongX = st.range(2) == 1;
  const int threads = int(st.range(3));
  const auto& sp = alongX ? bench::settledPileAlongX(modelArg(st, 0), sizeArg(st, 1))
                          : bench::settledPile(modelArg(st, 0), sizeArg(st, 1));
  auto sys = bench::makeSystem(sp);
  engine::ForceEngine eng(*sys);
  integrate::SystemDynamics dyn(eng);
  const double dt = 1e-7;
  integrate::VerletIntegrator verlet({dt, threads});
  State s = sp.settled;
  verlet.advance(dyn, s, dt, nullptr, nullptr);
  std::size_t steps = 0;
  double cpu = 0.0, wall = 0.0;
  for (auto _ : st) {
    const double t0 = cpuNow();
    const auto w0 = std::chrono::steady_clock::now();
    const auto r = verlet.advance(dyn, s, s.time + kVerletStepsPerIteration * dt, nullptr, nullptr);
    cpu += cpuNow() - t0;
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    steps += r.work.steps;
  }
  setPairCounters(st, eng, s, kVerletStepsPerIteration);
  // One thread: CPU time of the benchmark thread (as every other figure); two: wall time
  // (the helper thread's CPU time is not the calling thread's).
  st.counters["us_per_step"] = steps > 0 ? 1e6 * (threads > 1 ? wall : cpu) / double(steps) : 0.0;
  st.counters["rebuilds"] = double(eng.neighbourRebuilds());
}

// ---------------------------------------------------------------------------------------
void BM_LinearCombination(benchmark::State& st) {
  const int nvec = int(st.range(0));
  constexpr sunindextype kLength = 4 * 1196;
  constexpr int kVectors = 20;
  SUNContext context = nullptr;
  SUNContext_Create(nullptr, &context);
  std::vector<N_Vector> v;
  for (int k = 0; k < kVectors; ++k) {
    v.push_back(N_VNew_Serial(kLength, context));
    integrate::detail::installVectorOps(v.back());
    N_VConst(1.0 + 0.01 * k, v.back());
  }
  std::vector<double> c(static_cast<std::size_t>(nvec));
  for (int k = 0; k < nvec; ++k) c[std::size_t(k)] = 0.1 * (k + 1);
  int target = nvec;
  for (auto _ : st) {
    N_VLinearCombination(nvec, c.data(), v.data(), v[std::size_t(target)]);
    target = target + 1 < kVectors ? target + 1 : nvec;  // z is never one of the inputs
    benchmark::ClobberMemory();
  }
  st.counters["GB_per_s"] = benchmark::Counter(double((nvec + 1) * kLength) * sizeof(double) * 1e-9,
                                               benchmark::Counter::kIsIterationInvariantRate);
  for (N_Vector x : v) N_VDestroy(x);
  SUNContext_Free(&context);
}

// ---------------------------------------------------------------------------------------
void BM_ArkodeStep(benchmark::State& st) {
  const char* table = kTables[st.range(0)];
  const auto& sp = bench::settledPile(modelArg(st, 1), sizeArg(st, 2));
  const bool projectOps = st.range(3) != 0;
  auto sys = bench::makeSystem(sp);
  integrate::SystemDynamics dyn(*sys);
  integrate::ArkodeParams ap;
  ap.table = table;
  ap.relativeTolerance = 1e-6;
  ap.projectVectorOps = projectOps;
  integrate::ArkodeIntegrator ark(ap);
  State s = sp.settled;
  // The first call creates the ERKStep memory and estimates the first step.
  const double chunk = 1e-3;  // [s] simulated per iteration: 10 to 50 steps
  ark.advance(dyn, s, chunk, nullptr, nullptr);
  const int batch = sys->grainCount() > 5000 ? 5 : 20;
  const double force = timeRhs(dyn, s, batch);
  std::size_t steps = 0, rhs = 0;
  double cpu = 0.0, wall = 0.0;
  const TimedDynamics timed(dyn);
  for (auto _ : st) {
    const double t0 = cpuNow(), w0 = wallNow();
    const auto r = ark.advance(timed, s, s.time + chunk, nullptr, nullptr);
    wall += wallNow() - w0;
    cpu += cpuNow() - t0;
    steps += r.work.steps;
    rhs += r.work.rhsEvaluations;
  }
  if (steps > 0 && timed.calls > 0) {
    const double inside = timed.seconds / double(timed.calls);
    const double outside = (wall - timed.seconds) / double(steps);
    st.counters["inside_force_us"] = 1e6 * inside;
    st.counters["outside_us"] = 1e6 * outside;
    st.counters["outside_in_forces"] = outside / inside;
  }
  const double perStep = steps > 0 ? cpu / double(steps) : 0.0;
  const double rhsPerStep = steps > 0 ? double(rhs) / double(steps) : 0.0;
  const double overhead = perStep - rhsPerStep * force;
  st.counters["steps_per_iter"] = benchmark::Counter(double(steps), benchmark::Counter::kAvgIterations);
  st.counters["us_per_step"] = 1e6 * perStep;
  st.counters["rhs_per_step"] = rhsPerStep;
  st.counters["force_us"] = 1e6 * force;
  st.counters["overhead_us"] = 1e6 * overhead;
  st.counters["overhead_in_forces"] = overhead / force;
  st.counters["particle_steps_per_s"] = perStep > 0 ? double(sys->grainCount()) / perStep : 0.0;
  st.SetLabel(std::string(table) + (projectOps ? "" : " stock vector ops"));
}

// ---------------------------------------------------------------------------------------
class NullSink final : public protocol::ProtocolSink {};

void BM_Protocol(benchmark::State& st) {
  const ModelType type = modelArg(st, 0);
  const int setup = int(st.range(1));
  // Setup 3: the paper's step on two threads (integrator.threads = 2, pile.order = "x").
  const auto& sp = setup == 3 ? bench::settledPileAlongX(type, PileSize::Paper)
                              : bench::settledPile(type, PileSize::Paper);
  const ModelParams& params = sp.params;
  protocol::ProtocolParams pp;
  pp.tiltStartDeg = bench::kSettleTiltDeg;
  pp.tiltStepDeg = 1.0;
  pp.tiltMaxDeg = bench::kSettleTiltDeg + 1.0;
  pp.tiltDuration = 2e-3;
  pp.minTiltDuration = 0.0;
  pp.arrestSpeed = 0.0;  // never arrested: always the full tilt duration
  pp.checkInterval = 1e-3;
  pp.settleTime = 0.0;
  protocol::IntegratorParams ip;
  if (setup == 2) {
    ip.kind = protocol::IntegratorKind::Arkode;
    ip.arkode.table = "DORMAND_PRINCE_7_4_5";
    ip.arkode.relativeTolerance = 1e-6;
  } else {
    ip.kind = protocol::IntegratorKind::Verlet;
    ip.verlet.timeStep = setup == 1 ? 2e-6 : 1e-7;
    ip.verlet.threads = setup == 3 ? 2 : 1;
  }
  double wall = 0.0, cpu = 0.0, simulated = 0.0;
  std::size_t steps = 0, rhs = 0;
  for (auto _ : st) {
    st.PauseTiming();
    protocol::TiltProtocol run(params, sp.pile, pp, protocol::ObserveParams{}, ip);
    NullSink sink;
    st.ResumeTiming();
    const double t0 = cpuNow();
    const protocol::RunResult r = run.run(sink);
    cpu += cpuNow() - t0;
    for (const auto& t : r.tilts) {
      wall += t.wallSeconds;
      simulated += t.duration;
      steps += t.work.steps;
      rhs += t.work.rhsEvaluations;
    }
  }
  st.counters["wall_s_per_sim_s"] = simulated > 0 ? wall / simulated : 0.0;
  st.counters["cpu_s_per_sim_s"] = simulated > 0 ? cpu / simulated : 0.0;
  st.counters["steps"] = benchmark::Counter(double(steps), benchmark::Counter::kAvgIterations);
  st.counters["rhs"] = benchmark::Counter(double(rhs), benchmark::Counter::kAvgIterations);
  static const char* kSetups[] = {"verlet dt=1e-7", "verlet dt=2e-6", "arkode DP45 rtol=1e-6",
                                  "verlet dt=1e-7 threads=2 order=x"};
  st.SetLabel(kSetups[setup]);
}

double minOf(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
double maxOf(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }

template <class B>
B* withStats(B* b) {
  return b->ComputeStatistics("min", minOf)->ComputeStatistics("max", maxOf);
}

}  // namespace

BENCHMARK(BM_Force)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"model", "pile"})
    ->Unit(benchmark::kMicrosecond)
    ->Apply([](benchmark::internal::Benchmark* b) { withStats(b); });
// order 0: numbered layer by layer (the default), 1: along x (pile.order = "x"), which two
// threads need; the same pile.
BENCHMARK(BM_VerletStep)
    ->ArgsProduct({{0, 1}, {0, 1}, {0}, {1}})
    ->ArgsProduct({{0, 1}, {0, 1}, {1}, {1, 2}})
    ->ArgNames({"model", "pile", "order", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->Apply([](benchmark::internal::Benchmark* b) { withStats(b); });
BENCHMARK(BM_LinearCombination)
    ->DenseRange(2, 8)
    ->ArgNames({"nvec"})
    ->Unit(benchmark::kMicrosecond)
    ->Apply([](benchmark::internal::Benchmark* b) { withStats(b); });
BENCHMARK(BM_ArkodeStep)
    ->ArgsProduct({{0, 1, 2}, {0, 1}, {0, 1}, {1}})
    ->ArgNames({"table", "model", "pile", "ops"})
    ->Unit(benchmark::kMillisecond)
    ->Apply([](benchmark::internal::Benchmark* b) { withStats(b); });
// The same with SUNDIALS' stock serial vector operations (DP45): the before/after of them.
BENCHMARK(BM_ArkodeStep)
    ->ArgsProduct({{1}, {0, 1}, {0, 1}, {0}})
    ->ArgNames({"table", "model", "pile", "ops"})
    ->Unit(benchmark::kMillisecond)
    ->Apply([](benchmark::internal::Benchmark* b) { withStats(b); });
BENCHMARK(BM_Protocol)
    ->ArgsProduct({{0, 1}, {0, 1, 2, 3}})
    ->ArgNames({"model", "setup"})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1)
    ->Apply([](benchmark::internal::Benchmark* b) { withStats(b); });

BENCHMARK_MAIN();
