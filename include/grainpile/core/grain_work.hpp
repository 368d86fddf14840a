#pragma once
/**
 * Per-grain work that an integrator does around one force evaluation, handed to a force
 * routine that splits the grains over threads (numerics.threads = 2), so that it runs on the
 * thread that evaluates those grains: their positions, velocities and accelerations then
 * stay in that core's cache through the whole step. Each grain is passed to before() once,
 * then to after() once, in index ranges [lo, hi), possibly on different threads for the two.
 * Between the last before() and the first after(), serial() runs once on the calling
 * thread (work on the whole state: e.g. the auxiliary components). before() and after()
 * may not throw; serial() may (the force routine then throws it, after every before()).
 */
#include <cstddef>

namespace grainpile {

class GrainWork {
 public:
  virtual ~GrainWork() = default;
  /// Before the forces read grains [lo, hi): may change their positions and velocities.
  virtual void before(std::size_t lo, std::size_t hi) const = 0;
  /// After the accelerations of grains [lo, hi) are final: may change their velocities.
  virtual void after(std::size_t lo, std::size_t hi) const = 0;
  /// Once all grains are through before() and none through after(), on the calling thread.
  virtual void serial() const {}
};

}  // namespace grainpile
