#pragma once
/**
 * The side walls at x = 0 and x = L (docs/physics.md "Walls").
 *
 * A grain of radius r within r of a wall meets its mirror image: the pair law at the centre
 * distance d = 2 dist (dist the grain's distance from the wall [m]), contact distance
 * 2 r, normal velocity 2 v_normal and reduced mass m / 2, so that the wall force is that
 * of the pair and the wall energy is V(2 dist) / 2 [J].
 *
 * Dissipation eta > 0: the wall force is the law's elastic force (velocity 0: model B's
 * dashpot does not act at the wall, the eta law replaces it) times the factor
 *   k(u) = 1 - eta S(u / u_s),   u the grain's speed away from the wall [m/s],
 * S(s) = s^3 (10 - 15 s + 6 s^2) on [0, 1], 0 below, 1 above (C2), u_s the switch speed.
 * While the grain approaches (u <= 0) k = 1, once it leaves faster than u_s k = 1 - eta.
 * An isolated collision at normal speed v then keeps the fraction
 *   (1 - eta) + 2 (u_s / v)^2 I(eta),   I(eta) = int_0^1 (1 - (1 - eta)/k(s)) s ds
 * of its normal kinetic energy, for any law, as long as the grain leaves faster than u_s
 * (wallKeptFraction). u_s = 0 is the literal switch: k jumps from 1 to 1 - eta at u = 0,
 * and the kept fraction is exactly 1 - eta.
 * eta = 0: the mirror grain with the full pair law (model B: its dashpot too).
 * The force is continuous in position, and in velocity when u_s > 0.
 */
namespace grainpile::model {

class Walls {
 public:
  /// @param width L [m]; @param eta dissipation, in [0, 1]; @param switchSpeed u_s >= 0 [m/s]
  Walls(double width, double eta, double switchSpeed)
      : width_(width),
        eta_(eta),
        keep_(1.0 - eta),
        switchSpeed_(switchSpeed),
        invSwitchSpeed_(switchSpeed > 0 ? 1.0 / switchSpeed : 0.0) {}

  double width() const { return width_; }
  double eta() const { return eta_; }
  double switchSpeed() const { return switchSpeed_; }

  /// The factor k(u) on the elastic wall force for a grain leaving the wall at speed u [m/s]
  /// (u < 0: approaching).
  double factor(double u) const {
    if (eta_ == 0.0 || u <= 0.0) return 1.0;
    if (switchSpeed_ == 0.0) return keep_;
    const double s = u * invSwitchSpeed_;
    if (s >= 1.0) return keep_;
    return 1.0 - eta_ * (s * s * s * (10.0 + s * (-15.0 + 6.0 * s)));
  }

  /**
   * The x force of the walls on a grain at x moving with vx [N], into fx.
   * @param radius r [m]; @param mass m [kg]
   * @return false, leaving fx, if the grain touches neither wall
   */
  template <class Law>
  bool force(const Law& law, double x, double vx, double radius, double mass, double& fx) const {
    const bool elastic = eta_ > 0.0;  // eta replaces the law's own damping
    if (x < radius) {
      fx = law.force(2 * x, 2 * radius, elastic ? 0.0 : 2 * vx, 0.5 * mass) * factor(vx);
      return true;
    }
    if (x > width_ - radius) {
      fx = -law.force(2 * (width_ - x), 2 * radius, elastic ? 0.0 : -2 * vx, 0.5 * mass) *
           factor(-vx);
      return true;
    }
    return false;
  }

  /// The elastic energy of a grain at x against the walls [J], into e; false if it touches
  /// neither wall.
  template <class Law>
  bool energy(const Law& law, double x, double radius, double& e) const {
    if (x < radius) {
      e = 0.5 * law.energy(2 * x, 2 * radius);
      return true;
    }
    if (x > width_ - radius) {
      e = 0.5 * law.energy(2 * (width_ - x), 2 * radius);
      return true;
    }
    return false;
  }

 private:
  double width_;
  double eta_;
  double keep_;  ///< 1 - eta
  double switchSpeed_, invSwitchSpeed_;
};

/**
 * The fraction of its normal kinetic energy that a grain keeps in an isolated collision with
 * a wall of dissipation eta and switch speed u_s, hitting it at normal speed v > 0 (the
 * formula above; exact while sqrt(kept) v > u_s). Integrated by Simpson's rule on 2000
 * intervals (error below 1e-12).
 */
double wallKeptFraction(double eta, double switchSpeed, double speed);

}  // namespace grainpile::model
