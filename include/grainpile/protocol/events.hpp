#pragma once
/**
 * The two events of a tilt, as functions of the state y (State layout) alone.
 *
 * Layer-sliding onset: g(y) = Q_q{ x_i - x_i(t0) : i surface } - d, the q-quantile of the
 * surface grains' downslope displacements since the tilt began minus the onset distance d.
 * An upward zero crossing means that a fraction 1 - q of the surface grains has moved more
 * than d downslope; with q = 1/2 and d = sigma: more than half of the surface layer moved
 * more than a diameter. Collective by construction: a few dozen grains collapsing at a wall
 * cannot move the median. g is continuous in y (the quantile of continuous functions).
 *
 * Roughness minimum: a filtered roughness z, carried as the aux component y[4N], obeys
 *   dz/dt = (R(y) - z) / tau_f,
 * so z is R smoothed over tau_f. z has a minimum where dz/dt crosses zero upward, i.e. where
 * g(y) = R(y) - z crosses zero upward. R is the surface width of the surface grains or
 * Eq. 6 from one snapshot of the top three layers (observe/roughness_observer.hpp). Its
 * minima are recorded (t_W_filtered_s is the lowest); t_W itself is the minimum rule on the
 * tilt's roughness record (analysis/roughness_minimum.hpp), applied at the tilt's end.
 *
 * Both are watched as named functions of one EventDetector ("onset", "roughness_minimum"),
 * upward crossings, each stopping advance() at its crossing. The detector reads every g of
 * magnitude below kEventFloor = 1e-150, exact zeros included, as +-kEventFloor with its sign
 * (+ for a zero; awayFromZero). That moves no crossing (an upward crossing is a change from
 * < 0 to >= 0 either way) and does two things. It keeps the functions from being exactly
 * zero: R - z is zero at a tilt's start by z(t0) = R(y(t0)), and near a crossing it is
 * resolved only to the last bit of R, so it can be 0 at a root and a hundred ulps of t past
 * it, which ARKODE's rootfinding refuses ("Root found at and very near t") and, at the start,
 * reports as an inactive root function. And it keeps ARKODE's bracketing test glo * ghi < 0
 * from underflowing: with a zero read as the smallest denormal (as before) the product of
 * 5e-324 and the 1e-19 of R - z's rounding noise is -0, the sign change is missed, the
 * Illinois weight doubles without bound and the rootfinding loops forever at t = +-inf (a
 * 1118-grain model B pile under ARKODE hung so in its 17-degree tilt). With the floor every
 * product of two values is at least 1e-300 in magnitude.
 * The protocol tells the events
 * of an advance() apart by those names (EventRoutes), never by the order of the functions.
 */
#include <cstddef>
#include <vector>

#include "grainpile/core/state.hpp"
#include "grainpile/integrate/event_detector.hpp"
#include "grainpile/observe/surface.hpp"

namespace grainpile::protocol {

/// R(y) of the filtered roughness: the surface width over SurfaceSets::surface, or Eq. 6
/// from one snapshot over SurfaceSets::topLayers.
enum class RoughnessSignal { SurfaceWidth, Eq6 };

class OnsetCriterion {
 public:
  /// @param grains the surface grains; @param start the state at the tilt's start
  /// @param distance d [m]; @param quantile q in (0, 1)
  OnsetCriterion(std::vector<std::size_t> grains, const State& start, double distance, double quantile);
  /// g(y) [m]. Not thread-safe (uses a scratch buffer).
  double operator()(const double* y) const;

 private:
  std::vector<std::size_t> grains_;
  std::vector<double> x0_;
  double distance_;
  std::size_t rank_;
  mutable std::vector<double> scratch_;
};

/**
 * Commencement: g(y) = Q_q{ vx_i : i surface } - v_c, the q-quantile of the surface grains'
 * downslope velocities minus the commencement speed. Its upward crossings are the times the
 * surface layer left rest; the last one before the onset's detection is t_aval.
 */
class CommencementCriterion {
 public:
  /// @param grains the surface grains; @param grainCount N of the states y
  /// @param speed v_c [m/s]; @param quantile q in (0, 1)
  CommencementCriterion(std::vector<std::size_t> grains, std::size_t grainCount, double speed, double quantile);
  /// g(y) [m/s]. Not thread-safe (uses a scratch buffer).
  double operator()(const double* y) const;

 private:
  std::vector<std::size_t> grains_;
  std::size_t grainCount_;
  double speed_;
  std::size_t rank_;
  mutable std::vector<double> scratch_;
};

class FilteredRoughness {
 public:
  /// @param sets the grains: surface for SurfaceWidth, topLayers for Eq6
  /// @param grainCount N of the states y
  /// @param filterTime tau_f [s]
  /// @param modelAux the model's components before z (System::modelAuxCount(); 0 for A, B)
  /// @throws ConfigError if the set the signal reads is empty or filterTime is not > 0
  FilteredRoughness(const observe::SurfaceSets& sets, std::size_t grainCount, RoughnessSignal signal,
                    double filterTime, std::size_t modelAux = 0);
  /// R(y) [m]
  double signal(const double* y) const;
  /// dz/dt for the state y, z = y[4N + modelAux].
  double rate(const double* y) const { return (signal(y) - y[zIndex_]) / filterTime_; }
  /// g(y) = R(y) - z: its upward zero crossings are the minima of z.
  double minimumFunction(const double* y) const { return signal(y) - y[zIndex_]; }

 private:
  std::vector<std::size_t> grains_;
  std::size_t grainCount_;
  RoughnessSignal signal_;
  double filterTime_;
  std::size_t zIndex_;
};

/// The events of a tilt.
enum class TiltEvent { Onset, RoughnessMinimum, Commencement };

/// The name of the event's function in an EventDetector: "onset", "roughness_minimum",
/// "commencement".
const char* eventName(TiltEvent event);

/// Magnitude below which an event function's value is read as +-kEventFloor.
inline constexpr double kEventFloor = 1e-150;

/// g where |g| >= kEventFloor; else kEventFloor with g's sign (+ for +0 and -0). NaN stays NaN.
double awayFromZero(double g);

/**
 * The detector of a tilt: onset and roughness minimum (through awayFromZero), upward crossings,
 * each stopping advance(); and commencement, upward crossings reported without stopping.
 * The functions refer to onset, filtered and commencement, which must outlive the detector.
 */
integrate::EventDetector tiltEvents(const OnsetCriterion& onset, const FilteredRoughness& filtered,
                                    const CommencementCriterion& commencement);

/// Which TiltEvent each function of an EventDetector is, looked up once by name.
class EventRoutes {
 public:
  /// @throws ConfigError if a function's name is not a TiltEvent's, or a TiltEvent has no
  ///   function or more than one
  explicit EventRoutes(const integrate::EventDetector& events);
  /// The event whose function located e. @throws Error if e.index is not a function of the
  ///   detector the routes were built from
  TiltEvent operator()(const integrate::Event& e) const;

 private:
  std::vector<TiltEvent> byIndex_;
};

}  // namespace grainpile::protocol
