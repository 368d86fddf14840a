#pragma once
/**
 * The grain-pile model: N disks in the box of a Pile, with one pair law (model A exp-6 or
 * model B Hertz, contact_law.hpp), side walls, the corrugated base and tilted gravity.
 *
 *   m_i a_i = sum_j F_ij + F_wall,i + F_base,i + m_i g (sin Theta, -cos Theta) - m_i b v_i
 *
 * with b the settling drag rate (0 during tilts).
 * Walls: a grain within r_i of a wall meets its mirror image: the pair law at d = 2 dist,
 * sigma = 2 r_i, v_n = 2 v_normal, m_eff = m_i / 2 (wall potential V(2 dist) / 2).
 * Wall dissipation eta: while the grain moves away from the wall the wall force is scaled by
 * (1 - eta), so an isolated wall collision returns exactly (1 - eta) of the normal kinetic
 * energy (normal restitution sqrt(1 - eta)) for any law and speed. The force is continuous
 * in position and jumps with the sign of the normal velocity.
 * Base, immobile row: virtual grains of radius r at (baseX_j, 0), the pair law with
 * m_eff = m_i. Base, cosine: U = V0 (1 - cos(2 pi (x - r) / sigma)) w(y), w = 1 below the
 * bottom layer height y_b, falling smoothly (cubic) to 0 at y_b + sigma/2, plus a flat floor
 * at y_b - r acting like a wall.
 * Energies: potentialEnergy() is the sum of the elastic pair, wall and base energies and
 * -m g.r; with eta = 0, e = 1 and no drag the total energy is conserved.
 * Blow-ups throw NumericalError with the time and grain: non-finite state or force, a pair
 * closer than the exp-6 core, a Hertz overlap above numerics.max_overlap, a grain outside the
 * box (more than sigma beyond a wall or below the base); the protocol adds a kinetic energy
 * check against the energy budget (checkKineticEnergy, lowestPotentialEnergy).
 * accelerations() is const but updates a cached neighbour list and scratch space: do not
 * call it concurrently on one System.
 * Evaluation: the pair forces of the neighbour list are computed first, pair by pair
 * (vectorised), then summed onto the grains in the list's order, then the side walls and the
 * base; the grain order of the State is never changed. The result depends only on the
 * state and on the positions at the last neighbour-list build, not on the instruction set
 * (no fused multiply-add, no library call in the loop) or the number of threads.
 */
#include <cstdint>
#include <memory>
#include <vector>

#include "grainpile/core/grain_work.hpp"
#include "grainpile/core/params.hpp"
#include "grainpile/model/cell_grid.hpp"
#include "grainpile/model/contact_law.hpp"
#include "grainpile/model/pile.hpp"

namespace grainpile::model {

namespace detail {
class HelperThread;
}

class System {
 public:
  /// @throws ConfigError for invalid parameters
  System(const ModelParams& params, const Pile& pile);
  ~System();
  System(const System&) = delete;
  System& operator=(const System&) = delete;

  std::size_t grainCount() const { return radius_.size(); }
  const ModelParams& params() const { return params_; }
  double boxWidth() const { return boxWidth_; }
  double bottomLayerHeight() const { return bottomLayerHeight_; }
  const std::vector<double>& radius() const { return radius_; }
  const std::vector<double>& mass() const { return mass_; }

  /// Tilt of the box [rad]; gravity in the box frame is g (sin Theta, -cos Theta).
  void setTilt(double theta);
  double tilt() const { return tilt_; }
  /// Global viscous drag rate [1/s] (settling only).
  void setDragRate(double rate);
  double dragRate() const { return drag_; }
  /// Model B: the calibrated normal damping rate gamma_n [1/s] (0 for model A).
  double dampingRate() const;
  /// Model B with Tsuji damping: the coefficient a_T.
  double tsujiCoefficient() const;

  /**
   * Accelerations for the state y (State layout, 4N values used).
   * @param acc 2N values: ax..., ay... [m/s^2]
   * @throws NumericalError on a blow-up, with time t and the grain
   */
  void accelerations(double t, const double* y, double* acc) const;
  /**
   * With numerics.threads = 2: accelerations() on two threads, the grains split at the
   * median x of the last neighbour-list build; each grain goes through work.before() before
   * its forces are computed and work.after() once its acceleration is final, on the thread
   * that owns it. Bitwise the accelerations of accelerations(). Throws as accelerations()
   * does, after every grain's before(). Returns false, having done nothing, with 1 thread,
   * and in the steps it gives to one thread: every kChoicePeriod calls it times
   * kChoiceProbe steps on two threads, then kChoiceProbe on one (the time between calls is
   * the step), and takes the faster for the rest of the period.
   */
  bool accelerationsSplit(double t, double* y, double* acc, const GrainWork& work) const;
  bool velocityDependent() const;

  double kineticEnergy(const double* y) const;
  /// Pair, wall, base and gravitational potential energy [J].
  double potentialEnergy(const double* y) const;
  double totalEnergy(const double* y) const { return kineticEnergy(y) + potentialEnergy(y); }
  /**
   * A lower bound on potentialEnergy() over every state the blow-up checks allow, at the
   * current tilt [J]: elastic energies are >= 0 there, and the gravitational -m g.r is
   * smallest at the box corner x = L + sigma (downslope) or -sigma, y = -sigma.
   */
  double lowestPotentialEnergy() const;
  /// Throws NumericalError "kinetic energy ... exceeds ..." with the time and the grain of
  /// largest kinetic energy if kineticEnergy(y) > limit [J].
  void checkKineticEnergy(double t, const double* y, double limit) const;

  std::size_t neighbourRebuilds() const { return neighbours_->rebuilds(); }
  /// Pairs in the neighbour list as last built (listed pairs, touching or not).
  std::size_t neighbourPairs() const { return neighbours_->pairCount(); }

 private:
  struct Workspace;
  struct Share;
  /// Sums every force on the grains into the workspace (interleaved x, y) [N].
  template <class Law> void accumulate(const Law& law, double t, const double* y) const;
  /// The pair and base-row loops over the pairs of grains [lo, hi); nonzero on an overlap
  /// past the safe core (bit 1: grain pairs, bit 2: the base row).
  template <class Law> int pairLoops(const Law& law, const double* y, const Share& s) const;
  /// Throws the overlap error pairLoops() flagged (the first pair in list order).
  void throwOverlap(double t, const double* y, int flags) const;
  /// Sums the pair, wall and base forces onto grains [lo, hi) (after pairLoops()).
  template <class Law> void sumForces(const Law& law, const double* y, const Share& s) const;
  template <class Law>
  void evaluateSplit(const Law& law, double t, double* y, double* acc, const GrainWork& work) const;
  /// The grains of each thread, in runs of indices, from the positions of the last build.
  void splitGrains(const double* x) const;
  /// Thread 0 grains [0, N/2), thread 1 the rest.
  void splitByIndex() const;
  void refreshContactLists(const double* x, const double* h) const;
  /// refreshContactLists() if the neighbour list was (re)built since the last refresh.
  void syncContactLists() const;
  template <class Law> double elasticEnergy(const Law& law, const double* y) const;
  void checkState(double t, const double* y) const;

  ModelParams params_;
  double boxWidth_, bottomLayerHeight_, sigma_;
  std::vector<double> radius_, mass_, invMass_, baseX_;
  double baseRadius_;
  double tilt_ = 0.0, gx_ = 0.0, gy_ = 0.0, drag_ = 0.0;
  std::unique_ptr<Exp6Law> exp6_;
  std::unique_ptr<HertzLaw> hertz_;
  std::unique_ptr<NeighbourList> neighbours_;
  // Monodisperse pile (all radii and masses equal): contact distances and reduced masses
  // are constants of the force loop.
  bool uniform_ = false;
  double skin_ = 0.0;
  /// A touching pair closer than this fraction of its contact distance is a blow-up.
  double minFraction_ = 0.0;
  std::unique_ptr<Workspace> work_;  ///< per-pair scratch and contact candidate lists
  std::unique_ptr<detail::HelperThread> helper_;  ///< the second thread (numerics.threads = 2)
  /// Two threads or one, chosen by timing both now and then (the results are the same
  /// bits either way; on a virtual machine the second core does not always pay).
  struct ThreadChoice {
    std::uint64_t calls = 0;
    double last = 0.0;                ///< steady clock at the previous call [s]
    std::vector<double> two, one;     ///< step times of the probes [s]
    bool useTwo = true;
  };
  mutable ThreadChoice choice_;
};

}  // namespace grainpile::model
