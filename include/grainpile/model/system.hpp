#pragma once
/**
 * The grain-pile model (docs/physics.md): N disks in the box of a Pile, with one pair law
 * (model A Exp6Law or model B HertzLaw), the side walls (Walls), the corrugated base
 * (BaseRow or CosineBase) and tilted gravity:
 *
 *   m_i a_i = sum_j F_ij + F_wall,i + F_base,i + m_i g (sin Theta, -cos Theta) - m_i b v_i
 *
 * with b the settling drag rate [1/s] (0 during tilts) and Theta the tilt [rad].
 * The potential energy is the sum of the elastic pair, wall and base energies and -m g.r;
 * with eta = 0, e = 1 and no drag the total energy is conserved.
 * A state is unphysical (a blow-up) when a position, velocity or force is not finite, a pair
 * is closer than minContactFraction() of its contact distance (the exp-6 core, or a Hertz
 * overlap above model.max_overlap), or a grain is more than sigma beyond a wall or below
 * the base; the kinetic energy is checked against an energy budget (checkKineticEnergy,
 * lowestPotentialEnergy).
 * The System describes; evaluating its forces over a state is the force engine's work
 * (engine::ForceEngine).
 *
 * Model C (friction and rotation, docs/physics.md "Model C") carries more than positions and
 * velocities: after the 4N mechanical values, its model components (modelAuxCount()) are
 *   [ phi_0..phi_{N-1} | omega_0..omega_{N-1} | xi (kSlots per grain) | code (kSlots per grain) ]
 * the angle [rad] and the angular velocity [rad/s] of each grain, and its table of contact
 * slots: the tangential spring elongation xi [m] of each slot and the code of its partner
 * (ContactCode, a small integer held as a double, constant between step ends). Any
 * auxiliary components of observers follow them.
 */
#include <cstddef>
#include <memory>
#include <vector>

#include "grainpile/core/params.hpp"
#include "grainpile/core/state.hpp"
#include "grainpile/model/base.hpp"
#include "grainpile/model/contact_law.hpp"
#include "grainpile/model/pile.hpp"
#include "grainpile/model/walls.hpp"

namespace grainpile::model {

/// The partner of a model C contact slot, as stored in its code component.
struct ContactCode {
  static constexpr double kEmpty = -1.0;
  static constexpr double kLeftWall = -2.0;
  static constexpr double kRightWall = -3.0;
  static constexpr double kFloor = -4.0;  ///< the cosine base's floor
  // >= 0: a grain j (< N, the slot's owner i < j), or N + b: base disk b.
};

class System {
 public:
  /// Model C: contact slots per grain (grain pairs it owns, i.e. whose other grain has the
  /// larger index, base disks, walls, the floor), all within the slot margin of it. More is a
  /// blow-up naming the grain.
  static constexpr std::size_t kSlots = 10;

  /// @throws ConfigError for invalid parameters
  System(const ModelParams& params, const Pile& pile);
  System(const System&) = delete;
  System& operator=(const System&) = delete;

  std::size_t grainCount() const { return radius_.size(); }
  const ModelParams& params() const { return params_; }
  double boxWidth() const { return walls_.width(); }
  double bottomLayerHeight() const { return bottomLayerHeight_; }
  /// sigma = 2 r, r the grain radius of the parameters [m].
  double sigma() const { return sigma_; }
  const std::vector<double>& radius() const { return radius_; }
  const std::vector<double>& mass() const { return mass_; }
  const std::vector<double>& inverseMass() const { return invMass_; }
  /// All radii equal and all masses equal.
  bool monodisperse() const { return monodisperse_; }
  /// The largest contact distance of two grains, 2 max r_i [m].
  double largestContact() const { return largestContact_; }
  /// A touching pair (or grain and base disk) closer than this fraction of its contact
  /// distance is a blow-up.
  double minContactFraction() const { return minFraction_; }

  const Walls& walls() const { return walls_; }
  BaseType baseType() const { return params_.base.type; }
  /// The immobile base row (the disks exist for either base type; only ImmobileRow uses them).
  const BaseRow& baseRow() const { return baseRow_; }
  const CosineBase& cosineBase() const { return cosine_; }

  /// Calls f(law) with the model's pair law (Exp6Law or HertzLaw) and returns its result.
  template <class F>
  decltype(auto) withLaw(F&& f) const {
    return exp6_ ? f(*exp6_) : f(*hertz_);
  }

  /// Models B and C: the Hertz normal law (null for model A).
  const HertzLaw* hertzLaw() const { return hertz_.get(); }

  /// Tilt of the box [rad]; gravity in the box frame is g (sin Theta, -cos Theta).
  /// @throws ConfigError unless |theta| < pi/2
  void setTilt(double theta);
  double tilt() const { return tilt_; }
  /// Gravity in the box frame [m/s^2].
  double gravityX() const { return gx_; }
  double gravityY() const { return gy_; }
  /// Global viscous drag rate [1/s] (settling only).
  void setDragRate(double rate);
  double dragRate() const { return drag_; }
  /// Model B: the calibrated normal damping rate gamma_n [1/s] (0 for model A).
  double dampingRate() const;
  /// Model B with Tsuji damping: the coefficient a_T.
  double tsujiCoefficient() const;
  /// Whether the accelerations depend on the velocities (dashpots, wall eta, drag).
  bool velocityDependent() const;

  /// Model C: friction and rotation.
  bool frictional() const { return params_.type == ModelType::C; }
  /// Model components after the 4N mechanical ones (layout above): (2 + 2 kSlots) N for
  /// model C, 0 for A and B.
  std::size_t modelAuxCount() const { return frictional() ? (2 + 2 * kSlots) * grainCount() : 0; }
  /// Offsets into y of the model C blocks.
  std::size_t angleOffset() const { return 4 * grainCount(); }
  std::size_t spinOffset() const { return 5 * grainCount(); }
  std::size_t elongationOffset() const { return 6 * grainCount(); }
  std::size_t codeOffset() const { return (6 + kSlots) * grainCount(); }
  /// Moment of inertia of each grain, m r^2 / 2 (a disk) [kg m^2].
  const std::vector<double>& inertia() const { return inertia_; }
  /// The model components of a state at rest with no contact recorded (modelAuxCount()
  /// values: angles and spins 0, every slot empty).
  std::vector<double> initialModelAux() const;
  /// mech (its 4N mechanical values) with the model's components after them
  /// (initialModelAux()), unless it already has at least modelAuxCount() auxiliary ones (then
  /// mech itself). @throws ConfigError if its grain count is not this system's
  State withModelComponents(const State& mech) const;
  /// A contact slot's margin: a partner closer than this gap gets a slot [m] (half the
  /// neighbour-list skin).
  double slotMargin() const { return 0.5 * params_.neighbourSkin * sigma_; }

  /// Translational plus (model C) rotational kinetic energy [J].
  double kineticEnergy(const double* y) const;
  /**
   * A lower bound on the potential energy over every state the blow-up checks allow, at the
   * current tilt [J]: elastic energies are >= 0 there, and the gravitational -m g.r is
   * smallest at the box corner x = L + sigma (downslope) or -sigma, y = -sigma.
   */
  double lowestPotentialEnergy() const;
  /// Throws NumericalError "kinetic energy ... exceeds ..." with the time and the grain of
  /// largest kinetic energy if kineticEnergy(y) > limit [J].
  void checkKineticEnergy(double t, const double* y, double limit) const;

 private:
  ModelParams params_;
  double bottomLayerHeight_, sigma_;
  std::vector<double> radius_, mass_, invMass_, inertia_;
  Walls walls_;
  BaseRow baseRow_;
  CosineBase cosine_;
  bool monodisperse_ = false;
  double largestContact_ = 0.0;
  double minFraction_ = 0.0;
  double tilt_ = 0.0, gx_ = 0.0, gy_ = 0.0, drag_ = 0.0;
  std::unique_ptr<Exp6Law> exp6_;
  std::unique_ptr<HertzLaw> hertz_;
};

}  // namespace grainpile::model
