#pragma once
/**
 * The corrugated base under the pile (docs/physics.md "Base"), one of two kinds.
 *
 * Immobile row (BaseRow): virtual grains of radius r_b at (x_j, 0); a grain of radius r meets
 * each with the pair law at contact distance r + r_b and reduced mass m (the base disk does
 * not move).
 *
 * Cosine (CosineBase): the potential
 *   U(x, y) = V0 (1 - cos(k (x - r))) w(y),  k = 2 pi / sigma,
 * with w = 1 below the bottom layer height y_b, falling as the cubic 1 - 3u^2 + 2u^3,
 * u = (y - y_b) / (sigma / 2), to 0 at y_b + sigma / 2 (the band), plus a flat floor at
 * y_f = y_b - r that acts like a wall (the pair law against the mirror image: d = 2 (y - y_f),
 * contact 2 r, v_n = 2 v_y, m_eff = m / 2; energy V(d) / 2). r is the grain radius of the
 * parameters, sigma = 2 r; V0 [J].
 */
#include <cmath>
#include <utility>
#include <vector>

namespace grainpile::model {

class BaseRow {
 public:
  /// @param x centres of the base disks, spaced by sigma from 0 [m]; @param radius r_b [m]
  BaseRow(std::vector<double> x, double radius) : x_(std::move(x)), radius_(radius) {}
  const std::vector<double>& x() const { return x_; }
  double radius() const { return radius_; }

  /// Adds the elastic energy of a grain at (x, y) of radius r against each base disk it
  /// touches to e [J], disk by disk.
  template <class Law>
  void addEnergy(const Law& law, double x, double y, double r, double& e) const {
    const double contact = r + radius_;
    if (y >= contact) return;
    for (double bx : x_) {
      const double d = std::hypot(x - bx, y);
      if (d < contact) e += law.energy(d, contact);
    }
  }

 private:
  std::vector<double> x_;
  double radius_;
};

class CosineBase {
 public:
  /// @param amplitude V0 [J]; @param sigma [m]; @param bottomLayerHeight y_b [m];
  /// @param grainRadius r [m]
  CosineBase(double amplitude, double sigma, double bottomLayerHeight, double grainRadius)
      : v0_(amplitude),
        k_(2 * M_PI / sigma),
        yb_(bottomLayerHeight),
        band_(0.5 * sigma),
        radius_(grainRadius),
        floorY_(bottomLayerHeight - grainRadius) {}

  double floorHeight() const { return floorY_; }
  /// Top of the corrugation band, y_b + sigma / 2 [m].
  double bandTop() const { return yb_ + band_; }

  /// The floor's y force on a grain at height y moving with vy, radius r, mass m [N], into
  /// fy; false if it does not touch the floor.
  template <class Law>
  bool floorForce(const Law& law, double y, double vy, double r, double m, double& fy) const {
    if (!(y - floorY_ < r)) return false;
    fy = law.force(2 * (y - floorY_), 2 * r, 2 * vy, 0.5 * m);
    return true;
  }
  /// The floor's elastic energy of a grain at height y, radius r [J], into e; false if it
  /// does not touch the floor.
  template <class Law>
  bool floorEnergy(const Law& law, double y, double r, double& e) const {
    if (!(y - floorY_ < r)) return false;
    e = 0.5 * law.energy(2 * (y - floorY_), 2 * r);
    return true;
  }

  /// -grad U at (x, y) [N], into (fx, fy); false above the band (no force).
  bool corrugationForce(double x, double y, double& fx, double& fy) const {
    if (y >= yb_ + band_) return false;
    const double phase = k_ * (x - radius_);
    double wgt = 1.0, dw = 0.0;
    if (y > yb_) {
      const double u = (y - yb_) / band_;
      wgt = 1 - 3 * u * u + 2 * u * u * u;
      dw = (-6 * u + 6 * u * u) / band_;
    }
    fx = -(v0_ * k_ * std::sin(phase) * wgt);
    fy = -(v0_ * (1 - std::cos(phase)) * dw);
    return true;
  }
  /// U(x, y) [J], into e; false above the band (U = 0).
  bool corrugationEnergy(double x, double y, double& e) const {
    if (y >= yb_ + band_) return false;
    double wgt = 1.0;
    if (y > yb_) {
      const double u = (y - yb_) / band_;
      wgt = 1 - 3 * u * u + 2 * u * u * u;
    }
    e = v0_ * (1 - std::cos(k_ * (x - radius_))) * wgt;
    return true;
  }

 private:
  double v0_, k_, yb_, band_, radius_, floorY_;
};

}  // namespace grainpile::model
