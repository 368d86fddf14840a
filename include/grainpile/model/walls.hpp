#pragma once
/**
 * The side walls at x = 0 and x = L (docs/physics.md "Walls").
 *
 * A grain of radius r within r of a wall meets its mirror image: the pair law at the centre
 * distance d = 2 dist (dist the grain's distance from the wall [m]), contact distance
 * 2 r, normal velocity 2 v_normal and reduced mass m / 2, so that the wall force is that
 * of the pair and the wall energy is V(2 dist) / 2 [J].
 * Dissipation eta: while the grain moves away from the wall the force is scaled by
 * (1 - eta), so that an isolated wall collision returns exactly (1 - eta) of the normal
 * kinetic energy (normal restitution sqrt(1 - eta)) for any law and speed. The force is
 * continuous in position and jumps with the sign of the normal velocity.
 */
namespace grainpile::model {

class Walls {
 public:
  /// @param width L [m]; @param eta dissipation, in [0, 1]
  Walls(double width, double eta) : width_(width), keep_(1.0 - eta) {}

  double width() const { return width_; }

  /**
   * The x force of the walls on a grain at x moving with vx [N], into fx.
   * @param radius r [m]; @param mass m [kg]
   * @return false, leaving fx, if the grain touches neither wall
   */
  template <class Law>
  bool force(const Law& law, double x, double vx, double radius, double mass, double& fx) const {
    if (x < radius) {
      double fn = law.force(2 * x, 2 * radius, 2 * vx, 0.5 * mass);
      if (vx > 0) fn *= keep_;
      fx = fn;
      return true;
    }
    if (x > width_ - radius) {
      double fn = law.force(2 * (width_ - x), 2 * radius, -2 * vx, 0.5 * mass);
      if (vx < 0) fn *= keep_;
      fx = -fn;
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
  double keep_;  ///< 1 - eta
};

}  // namespace grainpile::model
