#pragma once
/**
 * The second thread of a two-thread Verlet step (VerletParams::threads = 2, from
 * integrator.threads), internal to the library.
 *
 * run() executes a list of phases in order, with a barrier after each: a parallel phase
 * runs fn(0) on the caller and fn(1) on the helper; a serial phase runs fn(0) on the caller
 * while the helper waits. The hand-offs spin: on this project's 2-core virtual machine a
 * spinning hand-off costs 0.1-0.4 us and a run of 4 phases 0.2-1.6 us (the placement of
 * the virtual cores on the host varies), where OpenMP's (libgomp) fork-join costs 3 us and
 * its barrier 1.45 us, against a Verlet step of 13-15 us on the paper's pile. After about
 * 0.2 ms without work the helper sleeps (std::atomic wait).
 * The phase functions must not throw.
 */
#include <atomic>
#include <cstdint>
#include <thread>

namespace grainpile::integrate::detail {

class HelperThread {
 public:
  struct Phase {
    void (*fn)(const void* context, int chunk);
    const void* context;
    bool serial;
  };
  /// A phase that calls f(chunk); f must outlive run().
  template <class F>
  static Phase phase(const F& f, bool serial = false) {
    return {[](const void* context, int chunk) { (*static_cast<const F*>(context))(chunk); }, &f,
            serial};
  }

  HelperThread();
  ~HelperThread();
  HelperThread(const HelperThread&) = delete;
  HelperThread& operator=(const HelperThread&) = delete;

  /// Runs count phases (see above); returns when both threads are done with the last.
  void run(const Phase* phases, int count);

 private:
  void loop();

  // Written by the caller before a generation is published, read by the helper after.
  const Phase* phases_ = nullptr;
  int count_ = 0;
  bool stop_ = false;
  alignas(64) std::atomic<std::uint64_t> generation_{0};  ///< one per run(), or stop
  alignas(64) std::atomic<int> helperDone_{0};  ///< phases the helper has finished
  alignas(64) std::atomic<int> callerDone_{0};  ///< phases the caller has finished
  std::thread thread_;
};

}  // namespace grainpile::integrate::detail
