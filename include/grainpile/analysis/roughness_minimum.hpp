#pragma once
/**
 * The roughness minimum t_W by a rule fixed before any run used it (docs/physics.md,
 * "Events", the roughness minimum). A tilted pile rings elastically, so a roughness signal
 * w(t) (W of Eq. 6-7 or the surface width) has a minimum every cycle; a meaningful t_W must
 * stand out of that ringing, and must not be the transient of the tilt step itself.
 *
 * - Candidates: the interior local minima w_{k-1} > w_k < w_{k+1} (ties: the first sample of
 *   a flat bottom) at t_k >= skipTime, over the finite samples (W of Eq. 6-7 is NaN until
 *   its window is full).
 * - Prominence of a candidate: walk left until a sample lower than w_k (or the first
 *   finite sample), and right likewise; the prominence is the lower of the two highest
 *   samples met, minus w_k (topographic prominence; a side that reaches the end of the
 *   record counts with its highest sample).
 * - Breathing amplitude at a candidate: the median prominence of the other candidates within
 *   +- breathingWindow of it (at least minBreathingMinima of them, else the candidate
 *   cannot be judged).
 * - A real minimum: prominence >= prominenceFactor x its breathing amplitude. t_W is the
 *   real minimum of largest prominence (ties: the earliest); none if there is none.
 *
 * A signal that only rises has candidates only from its ringing, all of about the same
 * prominence, and so no real minimum; a search window that starts where such a signal is
 * lowest is never used (the start of the record is not a candidate).
 */
#include <cstddef>
#include <limits>
#include <span>

namespace grainpile::analysis {

struct MinimumRule {
  double skipTime = 0.02;          ///< candidates from this time on [s]: the tilt step's transient
  double breathingWindow = 0.05;   ///< half-width of the window the breathing is measured in [s]
  std::size_t minBreathingMinima = 3;
  double prominenceFactor = 3.0;
};

struct ProminentMinimum {
  bool found = false;
  double time = std::numeric_limits<double>::quiet_NaN();        ///< t_W [s]
  double value = std::numeric_limits<double>::quiet_NaN();       ///< w(t_W)
  double prominence = std::numeric_limits<double>::quiet_NaN();  ///< of that minimum
  double breathing = std::numeric_limits<double>::quiet_NaN();   ///< its breathing amplitude
  std::size_t candidates = 0;  ///< interior local minima after skipTime
  std::size_t judged = 0;      ///< candidates with enough neighbours to be judged
};

/**
 * @param time sample times [s], increasing
 * @param signal w at those times (NaN samples are left out)
 * @throws ConfigError if the spans differ in length, the times do not increase, or a rule
 *         value is out of range (skipTime >= 0, breathingWindow > 0, prominenceFactor >= 1,
 *         minBreathingMinima >= 1)
 */
ProminentMinimum prominentMinimum(std::span<const double> time, std::span<const double> signal,
                                  const MinimumRule& rule = {});

}  // namespace grainpile::analysis
