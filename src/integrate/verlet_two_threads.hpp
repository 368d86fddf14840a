#pragma once
/**
 * What a two-thread Verlet step needs besides the integrator's buffers (internal to the
 * library): the helper thread, the self-timing choice between one and two threads, and the
 * two parts of the grains.
 */
#include <chrono>
#include <cstdint>
#include <vector>

#include "grainpile/core/grain_range.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "helper_thread.hpp"

namespace grainpile::integrate {

namespace detail {

/**
 * Two threads or one, chosen by timing both now and then (the results are the same bits
 * either way): every kPeriod steps it times kProbe steps on two threads, then kProbe on
 * one (the time between calls is the step), and takes the faster for the rest of the
 * period; two threads must be faster by the factor kMargin (a spinning helper costs a core).
 */
class ThreadChoice {
 public:
  static constexpr std::uint64_t kPeriod = 16384, kProbe = 64;
  static constexpr double kMargin = 0.95;
  /// Called once per step: whether this step runs on two threads.
  bool twoThreads();

 private:
  std::uint64_t calls_ = 0;
  double last_ = 0.0;              ///< steady clock at the previous call [s]
  std::vector<double> two_, one_;  ///< step times of the probes [s]
  bool useTwo_ = true;
};

}  // namespace detail

struct VerletIntegrator::TwoThreads {
  detail::HelperThread helper;
  detail::ThreadChoice choice;
  std::vector<GrainRange> parts[2];  ///< the grains of each thread (Dynamics::split())
};

}  // namespace grainpile::integrate
