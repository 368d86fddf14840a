#pragma once
/**
 * Model C's tangential contact law and its contact table (internal to the library; the law
 * is written out in docs/physics.md "Model C").
 *
 * Each grain i owns kSlots contact slots in the state (model::System's layout): the partner
 * code and the tangential spring elongation xi [m] along the contact's tangent
 * t = (-n_y, n_x), n the unit normal from the partner towards grain i. A slot is an ODE
 * component: while its contact touches,
 *   xi' = v_t                unless k_t |xi| >= mu F_n and xi v_t > 0 (then xi' = 0),
 * v_t the tangential velocity of grain i's contact point relative to the partner's. The
 * force on grain i along t is
 *   F_t = -sign(xi) mu F_n                      if k_t |xi| >= mu F_n   (sliding)
 *   F_t = clamp(-(k_t xi + c_t v_t), +-mu F_n)  otherwise
 * and its partner gets -F_t t; each grain gets the torque -a F_t, a the lever arm from its
 * centre to the contact point (the middle of the overlap, so that a_i + a_j = d and a pair
 * conserves angular momentum). Not touching: no force, xi' = 0.
 * Between steps (updateSlots, which integrators call at their start and at every step end)
 * the table changes only where no force depends on it: a slot whose contact does not touch
 * has xi set to 0, one whose partner is beyond the slot margin is freed, and a partner
 * within the margin without a slot gets one (xi = 0). A contact that touches without a slot
 * (it came from beyond the margin within one step: a late onset, counted) has F_t from the
 * dashpot alone until the next step end gives it a slot.
 */
#include <cstddef>
#include <cstdint>
#include <vector>

#include "grainpile/engine/neighbour_list.hpp"
#include "grainpile/model/system.hpp"

namespace grainpile::engine::detail {

struct ContactLists;

class Friction {
 public:
  explicit Friction(const model::System& system);

  /**
   * The tangential forces of every touching contact of model C, added onto force (2N
   * interleaved, [N]); the torques [N m] into torque (N) and the slot rates xi' into rate
   * (kSlots N). Touching pairs without a slot are found in the neighbour list.
   */
  void forces(const double* y, const NeighbourList& list, const ContactLists& lists, double* force,
              double* torque, double* rate) const;
  /// The tangential springs' energy sum (1/2) k_t xi^2 over the touching slots [J].
  double springEnergy(const double* y) const;
  /**
   * The step-end table update described above, on y in place.
   * @return the number of slots given to contacts that already touch (late onsets)
   * @throws NumericalError (time t, the grain) when a grain needs more than kSlots slots
   */
  std::size_t updateSlots(double t, double* y, const NeighbourList& list, const ContactLists& lists) const;

 private:
  /// One contact's geometry and velocities: unit normal n (partner to grain), overlap,
  /// lever arms, the normal force and its parameters.
  struct Contact {
    bool touching = false;
    double nx = 0, ny = 0;
    double tx = 0, ty = 0;
    double fn = 0;       ///< normal force magnitude (>= 0) [N]
    double kt = 0;       ///< tangential stiffness [N/m]
    double ct = 0;       ///< tangential dashpot [N s/m]
    double vt = 0;       ///< tangential velocity of the contact point, grain relative to partner [m/s]
    double armI = 0, armJ = 0;
    long partner = -1;   ///< grain index, or -1 for a base disk, wall or floor
  };
  /// The partner code c of a slot of grain i as it must be read: c rounded to the nearest
  /// integer if that names a partner grain i may have (a grain j > i, a base disk of the
  /// row base, a wall, the floor of the cosine base), else kEmpty. A state an integrator
  /// hands the forces may hold codes between two step ends' values (ARKODE evaluates the
  /// right-hand side at interpolated states for its dense output): those read as empty or as
  /// the nearest valid partner, and touch only the output's interpolant, never the steps.
  double decode(double c, std::size_t i) const;
  /// The contact of grain i with the partner of (decoded) code c; gap (the distance to
  /// touching [m], < 0 touching) into gap.
  Contact contact(const double* y, std::size_t i, double code, double& gap) const;
  /// F_t on grain i along t, and xi' of the slot (elongation xi).
  void law(const Contact& c, double xi, double& ft, double& rate) const;
  /// The gap of grain i to the partner of (decoded, not empty) code c [m] (< 0 touching):
  /// the geometry of contact() alone.
  double gap(const double* y, std::size_t i, double c) const;

  const model::System& system_;
  double mu_, kappa_, zeta_;
  mutable std::vector<double> decoded_;  ///< forces(): every slot's decoded code
};

}  // namespace grainpile::engine::detail
