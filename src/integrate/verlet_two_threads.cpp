#include "verlet_two_threads.hpp"

#include <algorithm>
#include <exception>

#include "verlet_kernels.hpp"

namespace grainpile::integrate {

namespace detail {

namespace {

double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double>& v) {
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

bool ThreadChoice::twoThreads() {
  const double now = steadySeconds();
  const std::uint64_t k = calls_++ % kPeriod;
  // The time since the previous call is the previous step, taken as that call chose.
  if (k >= 1 && k <= kProbe) two_.push_back(now - last_);
  else if (k > kProbe && k <= 2 * kProbe) one_.push_back(now - last_);
  if (k == 2 * kProbe) {
    useTwo_ = median(two_) < kMargin * median(one_);
    two_.clear();
    one_.clear();
  }
  last_ = now;
  return k < kProbe || (k >= 2 * kProbe && useTwo_);
}

}  // namespace detail

void VerletIntegrator::stepTwoThreads(const Dynamics& dynamics, State& state, double h,
                                      double tNew) {
  const std::size_t n = state.grainCount;
  const std::size_t a = state.auxCount;
  double* y = state.data();
  double* x = y;
  double* v = y + 2 * n;
  double* aux = y + 4 * n;
  double* x0 = stepStart_.data();
  double* v0 = x0 + 2 * n;
  double* vHalf = scratch_.data();
  double* auxRateNew = scratch_.data() + 2 * n;
  double* acc = acc_.data();
  std::vector<GrainRange>(&parts)[2] = threads_->parts;
  dynamics.split(parts);

  struct alignas(64) Flags {
    bool check = false;   ///< a range needs the full state check
    unsigned faults = 0;  ///< fault bits of the range phases
  };
  Flags flags[2];
  std::exception_ptr failure;
  // 1: drift (reads a grain's old accelerations), then the range's state test.
  const auto drift = [&](int c) {
    for (const GrainRange& r : parts[c]) {
      for (const std::size_t o : {r.lo, n + r.lo})
        verlet_kernels::drift(x + o, v + o, acc + o, x0 + o, v0 + o, vHalf + o, h, r.hi - r.lo);
      flags[c].check = dynamics.needsCheck(y, r.lo, r.hi) || flags[c].check;
    }
  };
  // 2 (the calling thread alone): what the ranges share, the auxiliary components (Euler
  // predictor and their new rates), the parts for the rest of the step.
  const auto prepare = [&](int) {
    try {
      dynamics.prepare(tNew, y, flags[0].check || flags[1].check);
      if (a > 0) {
        for (std::size_t j = 0; j < a; ++j) aux[j] += h * auxRate_[j];
        dynamics.auxRates(tNew, y, auxRateNew);
      }
      dynamics.split(parts);
    } catch (...) {
      failure = std::current_exception();
    }
  };
  // 3: the pair forces of the thread's grains.
  const auto pairs = [&](int c) {
    if (failure) return;
    for (const GrainRange& r : parts[c]) flags[c].faults |= dynamics.pairForces(y, r.lo, r.hi);
  };
  // 4: the accelerations (writing a grain's new ones over its old) and the kick.
  const auto finish = [&](int c) {
    if (failure) return;
    for (const GrainRange& r : parts[c]) {
      flags[c].faults |= dynamics.rangeAccelerations(tNew, y, r.lo, r.hi, acc);
      for (const std::size_t o : {r.lo, n + r.lo})
        verlet_kernels::kick(v + o, vHalf + o, acc + o, h, r.hi - r.lo);
    }
  };
  using detail::HelperThread;
  const HelperThread::Phase phases[] = {HelperThread::phase(drift),
                                        HelperThread::phase(prepare, true),
                                        HelperThread::phase(pairs), HelperThread::phase(finish)};
  threads_->helper.run(phases, 4);
  if (failure) std::rethrow_exception(failure);
  dynamics.raiseFaults(tNew, y, acc, flags[0].faults | flags[1].faults);
}

}  // namespace grainpile::integrate
