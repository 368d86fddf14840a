#pragma once
/**
 * Model A's exp-6 law as piecewise polynomials (docs/physics.md "Model A", "How the pair law
 * is evaluated"), so that the force loop needs neither exp() nor a square root.
 *
 * The variable is s = 1 - (d / sigma)^2 = 1 - d^2 / sigma^2 (exact in floating point from
 * d^2 / sigma^2 in [1/2, 1]), over the fitted range 0 <= s <= sFit(). With x = d / sigma and
 * f(x) = exp(alpha (1 - x)) - x^-7, v(x) = V / eps:
 *   F / d = forceFactor(s) s / sigma^2,    forceFactor = 6 eps / (1 - 6/alpha) f(x) / (x s)
 *   V     = energyFactor(s) s^2,           energyFactor = eps v(x) / s^2
 * Both factors are smooth and nonzero on the range (F and V vanish at s = 0, once and twice),
 * so their relative error is that of the factors. The range is cut into N segments of width
 * h = sFit / N; on each a polynomial of degree 5 in y = s / h - k in [0, 1] interpolates the
 * factor at Chebyshev nodes, computed in long double from cancellation-free formulas. N is
 * doubled from 8 until both factors are within 1e-13 (relative) of the long-double law at
 * every node of a check grid (6 points per segment, the segment ends included), at most
 * kMaxSegments; beyond that no table is built (valid() false; the law is then evaluated
 * exactly).
 * Near contact (s up to nearS(), a few percent of overlap) the force factor is also one
 * polynomial of degree kNearDegree: the vectorised force loop evaluates that one (no table
 * look-up, whose gathers cost more than exp()), and the segments only for the rare pairs
 * beyond it.
 * Evaluation: IEEE +, -, * and integer bit operations only, the same bits on every
 * instruction set.
 */
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace grainpile::model {

class Exp6Table {
 public:
  static constexpr int kDegree = 5;
  static constexpr int kMaxSegments = 1 << 16;
  static constexpr double kBuildTolerance = 1e-13;

  Exp6Table() = default;
  /// Fits [0, sFit] with sFit = 1 - lowFraction^2 (lowFraction in (0, 1), d / sigma at the
  /// lower end of the range).
  Exp6Table(double epsilon, double alpha, double lowFraction);

  static constexpr int kNearDegree = 9;

  bool valid() const { return !force_.empty(); }
  double sFit() const { return sFit_; }
  double lowFraction() const { return lowFraction_; }
  int segments() const { return segments_; }
  /// Largest relative error of either factor found on the build's check grid.
  double buildError() const { return buildError_; }

  /// What a vectorised loop reads (copied into locals there).
  struct View {
    const double* force;  ///< coefficient j of segment k at [j N + k]
    std::size_t n;        ///< N
    double invH;          ///< N / sFit
    double top;           ///< N - 1/2
    double sFit;
  };
  View view() const { return {force_.data(), std::size_t(segments_), invH_, top(), sFit_}; }

  /// Polynomial k at y = s / h - k, k = s / h rounded down and clamped to [0, N - 1]; for s
  /// in [0, sFit] the factor. Coefficient j of segment k at coef[j n + k] (separate arrays
  /// per coefficient: GCC vectorises the loads as independent gathers). k by adding 1.5 2^52
  /// to s / h - 1/2 (rounding to an integer), as in detail::exp.
  static double evaluate(const double* coef, std::size_t n, double invH, double top, double s) {
    constexpr double kShift = 6755399441055744.0;  // 1.5 * 2^52
    const double w = s * invH;
    double wc = w > 0.0 ? w : 0.0;  // NaN -> 0
    wc = wc < top ? wc : top;
    const double kd = (wc - 0.5) + kShift;
    const std::uint64_t k = std::bit_cast<std::uint64_t>(kd) - std::bit_cast<std::uint64_t>(kShift);
    const double y = w - (kd - kShift);
    const double* c = coef + k;
    return c[0] + y * (c[n] + y * (c[2 * n] + y * (c[3 * n] + y * (c[4 * n] + y * c[5 * n]))));
  }
  double forceFactor(double s) const { return evaluate(force_.data(), segments_, invH_, top(), s); }
  double energyFactor(double s) const { return evaluate(energy_.data(), segments_, invH_, top(), s); }

  /// The near-contact polynomial: forceFactor on [0, nearS()] as one polynomial of degree
  /// kNearDegree in y = s / nearS (no table look-up: the vectorised loop's form). nearS is
  /// min(sFit, 4 / alpha), shrunk by 0.8 until the polynomial is within kBuildTolerance on
  /// its check grid (4097 points).
  double nearS() const { return nearS_; }
  const double* nearCoefficients() const { return near_; }
  double nearForceFactor(double s) const {
    static_assert(kNearDegree == 9);
    const double* c = near_;
    const double y = s * invNearS_;
    const double y2 = y * y, y4 = y2 * y2, y8 = y4 * y4;
    const double p01 = c[0] + c[1] * y, p23 = c[2] + c[3] * y, p45 = c[4] + c[5] * y;
    const double p67 = c[6] + c[7] * y, p89 = c[8] + c[9] * y;
    const double p03 = p01 + y2 * p23, p47 = p45 + y2 * p67;
    return (p03 + y4 * p47) + y8 * p89;
  }
  double invNearS() const { return invNearS_; }

  /// The factors from the law itself, in long double (the build's and the tests' reference).
  static long double exactForceFactor(double epsilon, double alpha, double s);
  static long double exactEnergyFactor(double epsilon, double alpha, double s);

 private:
  bool build(double epsilon, double alpha, int segments);
  bool buildNear(double epsilon, double alpha, double nearS);
  double top() const { return double(segments_) - 0.5; }

  double sFit_ = 0, lowFraction_ = 0, invH_ = 0, buildError_ = 0;
  int segments_ = 0;
  std::vector<double> force_, energy_;
  double near_[kNearDegree + 1] = {};
  double nearS_ = 0, invNearS_ = 0;
};

}  // namespace grainpile::model
