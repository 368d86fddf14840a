#include "helper_thread.hpp"

#if defined(__x86_64__)
#include <immintrin.h>
#endif

namespace grainpile::integrate::detail {

namespace {

inline void relax() {
#if defined(__x86_64__)
  _mm_pause();
#endif
}

/// Spins before the helper sleeps: about 0.2 ms (a pause is 30-60 ns on Zen).
constexpr int kSpins = 5000;

}  // namespace

HelperThread::HelperThread() : thread_([this] { loop(); }) {}

HelperThread::~HelperThread() {
  stop_ = true;
  generation_.fetch_add(1, std::memory_order_seq_cst);
  generation_.notify_one();
  thread_.join();
}

void HelperThread::run(const Phase* phases, int count) {
  phases_ = phases;
  count_ = count;
  helperDone_.store(0, std::memory_order_relaxed);
  callerDone_.store(0, std::memory_order_relaxed);
  generation_.fetch_add(1, std::memory_order_seq_cst);  // publishes the fields above
  generation_.notify_one();
  for (int k = 0; k < count; ++k) {
    phases[k].fn(phases[k].context, 0);
    callerDone_.store(k + 1, std::memory_order_release);
    while (helperDone_.load(std::memory_order_acquire) < k + 1) relax();
  }
}

void HelperThread::loop() {
  std::uint64_t seen = 0;
  for (;;) {
    std::uint64_t now = generation_.load(std::memory_order_acquire);
    for (int spin = 0; now == seen && spin < kSpins; ++spin) {
      relax();
      now = generation_.load(std::memory_order_acquire);
    }
    if (now == seen) {
      generation_.wait(seen, std::memory_order_acquire);
      continue;
    }
    seen = now;
    if (stop_) return;
    const int count = count_;
    for (int k = 0; k < count; ++k) {
      if (!phases_[k].serial) phases_[k].fn(phases_[k].context, 1);
      helperDone_.store(k + 1, std::memory_order_release);
      // The next phase may read what the caller wrote in this one (not after the last:
      // the caller may already be resetting the counters for its next run).
      if (k + 1 < count) {
        while (callerDone_.load(std::memory_order_acquire) < k + 1) relax();
      }
    }
  }
}

}  // namespace grainpile::integrate::detail
