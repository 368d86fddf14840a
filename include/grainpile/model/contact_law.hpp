#pragma once
/**
 * Normal contact laws between two disks (and between a disk and its mirror image in a wall,
 * or a disk of the immobile base row). A law returns the magnitude of the normal force
 * along n = (r_i - r_j)/d, positive = repulsive, for one contact; it never loops.
 * Symbols: d centre distance [m], sigma contact distance r_i + r_j [m], delta = sigma - d
 * overlap [m], v_n = (v_i - v_j).n normal relative velocity [m/s] (< 0 approaching),
 * m_eff = m_i m_j / (m_i + m_j) reduced mass [kg].
 *
 * Model A (Exp6Law), for d < sigma, zero beyond:
 *   V(d) = eps/(1 - 6/alpha) [ (6/alpha) exp(alpha (1 - d/sigma)) - (sigma/d)^6 ] + eps
 *   F(d) = -dV/dd = eps/(1 - 6/alpha) [ (6/sigma) exp(alpha (1 - d/sigma)) - 6 sigma^6/d^7 ]
 * V(sigma) = F(sigma) = 0. F turns negative (attractive) below the core distance
 * d_core = x_c sigma, x_c the root of alpha (1 - x) = -7 ln x: a blow-up. Evaluated exactly or
 * from polynomials fitted to it (Exp6Table, exp6_table.hpp; docs/physics.md "How the pair
 * law is evaluated").
 *
 * Model B (HertzLaw), for delta > 0:
 *   F = max(0, k_n delta^{3/2} - c v_n),   V_elastic = (2/5) k_n delta^{5/2}
 * with the constant dashpot c = gamma_n m_eff (gamma_n a rate [1/s]) or the Tsuji-type
 * c = a_T sqrt(m_eff k_n) delta^{1/4}. The clamp at zero: contacts push, never pull.
 */
#include <bit>
#include <cmath>
#include <cstdint>

#include "grainpile/model/exp6_table.hpp"

namespace grainpile::model {

namespace detail {

/**
 * e^x without a library call, so that loops calling it vectorise. Range reduction
 * x = k ln2 + r, |r| <= ln2/2 (Cody-Waite, ln2 split so that k ln2_hi is exact), e^r by its
 * Taylor polynomial of degree 13 (truncation < 1e-17 relative) evaluated by Estrin's scheme,
 * 2^k assembled in the exponent bits. Relative error below 5e-16, about 2 ulp (checked
 * against std::exp by a test). The argument is clamped to [-700, 700]: beyond, the result
 * is that of the clamp (finite).
 * Only IEEE +, -, * in a fixed order: the same bits on every instruction set.
 */
inline double exp(double x) {
  constexpr double kInvLn2 = 1.4426950408889634074;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // low bits zero
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52: rounds to an integer
  x = x < -700.0 ? -700.0 : x;
  x = x > 700.0 ? 700.0 : x;
  double kd = x * kInvLn2 + kShift;
  const std::uint64_t ki = std::bit_cast<std::uint64_t>(kd);  // low bits: k, two's complement
  kd -= kShift;
  const double r = (x - kd * kLn2Hi) - kd * kLn2Lo;
  // Estrin's scheme: short dependency chains, so that consecutive pairs overlap.
  constexpr double c2 = 1.0 / 2, c3 = 1.0 / 6, c4 = 1.0 / 24, c5 = 1.0 / 120, c6 = 1.0 / 720,
                   c7 = 1.0 / 5040, c8 = 1.0 / 40320, c9 = 1.0 / 362880, c10 = 1.0 / 3628800,
                   c11 = 1.0 / 39916800, c12 = 1.0 / 479001600, c13 = 1.0 / 6227020800;
  const double r2 = r * r;
  const double r4 = r2 * r2;
  const double r8 = r4 * r4;
  const double p01 = 1.0 + r, p23 = c2 + c3 * r, p45 = c4 + c5 * r, p67 = c6 + c7 * r;
  const double p89 = c8 + c9 * r, p1011 = c10 + c11 * r, p1213 = c12 + c13 * r;
  const double p03 = p01 + r2 * p23, p47 = p45 + r2 * p67, p811 = p89 + r2 * p1011;
  const double p813 = p811 + r4 * p1213;
  const double p = (p03 + r4 * p47) + r8 * p813;
  const double scale = std::bit_cast<double>((ki + 1023u) << 52);
  return p * scale;
}

}  // namespace detail

class Exp6Law {
 public:
  /// The law evaluated exactly (exp and powers, no table).
  Exp6Law(double epsilon, double alpha);
  /// The law from its piecewise-polynomial table (exp6_table.hpp) for d / sigma from
  /// tableFrom() to 1, exactly below: tableFrom() = max(lowestFraction, 1/2, just above the
  /// core, x_c + (1 - x_c) / 100, where the force changes sign). Exact everywhere if no
  /// table reaches the build tolerance (tabulated() false).
  Exp6Law(double epsilon, double alpha, double lowestFraction);
  /// Elastic energy of a pair at distance d < sigma [J].
  double energy(double d, double sigma) const {
    if (tabulated()) {
      const double x = d / sigma;
      const double s = (1.0 - x) * (1.0 + x);
      if (s <= table_.sFit()) return table_.energyFactor(s) * s * s;
    }
    return exactEnergy(d, sigma);
  }
  double exactEnergy(double d, double sigma) const {
    const double s6 = std::pow(sigma / d, 6);
    return prefactor_ * (6.0 / alpha_ * std::exp(alpha_ * (1.0 - d / sigma)) - s6) + epsilon_;
  }
  /// Normal force magnitude (repulsive > 0) at distance d < sigma [N].
  double force(double d, double sigma, double vn, double meff) const {
    if (tabulated()) {
      const double x = d / sigma;
      const double s = (1.0 - x) * (1.0 + x);
      if (s <= table_.sFit()) return table_.forceFactor(s) * s * x / sigma;
    }
    return force(d, 1.0 / d, sigma, 1.0 / sigma, vn, meff);
  }
  /// The exact law with the reciprocals 1/d and 1/sigma supplied (no division, no library
  /// call: the form the vectorised force loop calls when the law is not tabulated).
  double force(double d, double invD, double sigma, double invSigma, double /*vn*/,
               double /*meff*/) const {
    const double inv = sigma * invD;
    const double inv2 = inv * inv;
    const double inv6 = inv2 * inv2 * inv2;
    return force6_ * invSigma * (detail::exp(alpha_ * (1.0 - d * invSigma)) - inv6 * inv);
  }
  /// d_core / sigma: below it the force is attractive.
  double coreFraction() const { return coreFraction_; }
  double epsilon() const { return epsilon_; }
  double alpha() const { return alpha_; }
  bool tabulated() const { return table_.valid(); }
  /// The table (valid() false when the law is exact).
  const Exp6Table& table() const { return table_; }
  /// d / sigma from which the table is used (1 if it is not).
  double tableFrom() const { return tabulated() ? table_.lowFraction() : 1.0; }
  static constexpr bool kVelocityDependent = false;

 private:
  double epsilon_, alpha_, prefactor_, coreFraction_;
  double force6_;  ///< 6 eps / (1 - 6/alpha) [J]
  Exp6Table table_;
};

class HertzLaw {
 public:
  /// @param dampingRate gamma_n [1/s] (constant dashpot; ignored when tsuji)
  /// @param tsujiCoefficient a_T, dimensionless (used when tsuji)
  HertzLaw(double stiffness, double dampingRate, bool tsuji, double tsujiCoefficient)
      : k_(stiffness), gamma_(dampingRate), tsuji_(tsuji), tsujiA_(tsujiCoefficient) {}
  double energy(double d, double sigma) const {
    const double delta = sigma - d;
    return 0.4 * k_ * delta * delta * std::sqrt(delta);
  }
  double force(double d, double sigma, double vn, double meff) const {
    return force(d, 1.0 / d, sigma, 1.0 / sigma, vn, meff);
  }
  /// The same in the form of Exp6Law's (the reciprocals are not needed here).
  double force(double d, double /*invD*/, double sigma, double /*invSigma*/, double vn,
               double meff) const {
    return tsuji_ ? forceAs<true>(d, sigma, vn, meff) : forceAs<false>(d, sigma, vn, meff);
  }
  /// force() with the damping form fixed at compile time (Tsuji or constant dashpot), so
  /// that a loop calling it has no branch on it. Meaningful for d < sigma only (finite for
  /// any d).
  template <bool Tsuji>
  double forceAs(double d, double sigma, double vn, double meff) const {
    const double delta = sigma - d;
    const double root = std::sqrt(delta > 0.0 ? delta : 0.0);
    const double c = Tsuji ? tsujiA_ * std::sqrt(meff * k_) * std::sqrt(root) : gamma_ * meff;
    const double f = k_ * delta * root - c * vn;
    return f > 0.0 ? f : 0.0;
  }
  double stiffness() const { return k_; }
  double dampingRate() const { return gamma_; }
  bool tsuji() const { return tsuji_; }
  double tsujiCoefficient() const { return tsujiA_; }
  static constexpr bool kVelocityDependent = true;

 private:
  double k_, gamma_;
  bool tsuji_;
  double tsujiA_;
};

/**
 * Head-on collision of a Hertz contact with damping, integrated in the relative coordinate:
 * m_eff delta'' = -max(0, k delta^{3/2} + c(delta) delta') from delta = 0, delta' = v.
 * Returns the restitution e = -delta'_end / v (the force clamp included).
 * @param c0 dashpot: c = c0 (constant) or c = c0 sqrt(m_eff k) delta^{1/4} (tsuji)
 */
double hertzRestitution(double stiffness, double meff, double speed, double c0, bool tsuji);

/// gamma_n [1/s] such that a constant-dashpot collision at relative speed v has restitution e.
/// @throws ConfigError if e is not in (0, 1]
double calibrateHertzDampingRate(double stiffness, double meff, double speed, double restitution);

/// Tsuji coefficient a_T such that the restitution is e (independent of speed).
double calibrateTsujiCoefficient(double restitution);

/// Elastic Hertz collision: contact duration [s] and peak overlap [m] (analytic).
double hertzContactTime(double stiffness, double meff, double speed);
double hertzPeakOverlap(double stiffness, double meff, double speed);

}  // namespace grainpile::model
