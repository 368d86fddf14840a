#include "grainpile/model/exp6_table.hpp"

#include <algorithm>
#include <cmath>

namespace grainpile::model {

namespace {

using ld = long double;

/// Below this t = 1 - x the factors come from their Taylor series in t (no cancellation);
/// above it from exp, pow and expm1 (the cancellation there costs at most a few bits).
constexpr ld kSeriesBelow = 0.05L;

/// f(x) / t and, times (1 - 6/alpha), v(x) / t^2, with t = 1 - x (see the header).
void factors(ld alpha, ld t, ld x, ld& fOverT, ld& vOverT2) {
  if (t < kSeriesBelow) {
    // f = sum_{n>=1} (alpha^n / n! - C(n+6, 6)) t^n,
    // v (1 - 6/alpha) = sum_{n>=2} (6 alpha^(n-1) / n! - C(n+5, 5)) t^n.
    ld e = alpha, p = 7;      // n = 1: alpha^n t^(n-1) / n!, C(n+6, 6) t^(n-1)
    ld q = 3 * alpha, r = 21;  // n = 2: 6 alpha^(n-1) t^(n-2) / n!, C(n+5, 5) t^(n-2)
    ld f = e - p, v = q - r;
    for (int n = 2; n < 100000; ++n) {
      e *= alpha * t / n;
      p *= t * (n + 6) / n;
      f += e - p;
      if (n >= 3) {
        q *= alpha * t / n;
        r *= t * (n + 5) / n;
        v += q - r;
      }
      if (n > alpha * t + 2 && e + p <= 1e-22L * std::fabs(f) && q + r <= 1e-22L * std::fabs(v)) break;
    }
    fOverT = f;
    vOverT2 = v;
    return;
  }
  fOverT = (std::exp(alpha * t) - std::pow(x, -7.0L)) / t;
  vOverT2 = (6 / alpha * std::expm1(alpha * t) - std::expm1(-6 * std::log1p(-t))) / (t * t);
}

/// x = d / sigma and t / s = 1 / (1 + x) from s = 1 - x^2.
void fromS(ld s, ld& x, ld& t, ld& tOverS) {
  x = std::sqrt(1 - s);
  tOverS = 1 / (1 + x);
  t = s * tOverS;
}

ld forceFactorLd(ld epsilon, ld alpha, ld s) {
  ld x, t, tOverS, f, v;
  fromS(s, x, t, tOverS);
  factors(alpha, t, x, f, v);
  // F / d = 6 eps / (1 - 6/alpha) f / (sigma^2 x) = forceFactor s / sigma^2
  return 6 * epsilon / (1 - 6 / alpha) * f * tOverS / x;
}

ld energyFactorLd(ld epsilon, ld alpha, ld s) {
  ld x, t, tOverS, f, v;
  fromS(s, x, t, tOverS);
  factors(alpha, t, x, f, v);
  return epsilon / (1 - 6 / alpha) * v * tOverS * tOverS;
}

/// Coefficients in y in [0, 1] of the degree-5 interpolant at Chebyshev nodes of one segment,
/// written to out[j stride].
template <int Degree = Exp6Table::kDegree, class Fn>
void fitSegment(const Fn& fn, ld s0, ld h, double* out, std::size_t stride) {
  constexpr int n = Degree + 1;
  ld z[n], val[n];
  for (int j = 0; j < n; ++j) {
    z[j] = std::cos(M_PIl * (j + 0.5L) / n);
    val[j] = fn(s0 + h * (z[j] + 1) / 2);
  }
  // Chebyshev coefficients a_m, then sum a_m T_m(2y - 1) in powers of y.
  ld coef[n] = {};
  ld tPrev[n] = {1}, tCur[n] = {-1, 2};  // T_0, T_1 = 2y - 1
  for (int m = 0; m < n; ++m) {
    ld a = 0;
    for (int j = 0; j < n; ++j) a += val[j] * std::cos(M_PIl * m * (j + 0.5L) / n);
    a *= (m == 0 ? 1.0L : 2.0L) / n;
    const ld* tm = m == 0 ? tPrev : tCur;
    for (int k = 0; k < n; ++k) coef[k] += a * tm[k];
    if (m >= 1) {
      ld next[n] = {};  // T_{m+1} = 2 (2y - 1) T_m - T_{m-1}
      for (int k = 0; k < n; ++k) {
        next[k] = -2 * tCur[k] - tPrev[k];
        if (k > 0) next[k] += 4 * tCur[k - 1];
      }
      std::copy(tCur, tCur + n, tPrev);
      std::copy(next, next + n, tCur);
    }
  }
  for (int k = 0; k < n; ++k) out[k * stride] = double(coef[k]);
}

}  // namespace

long double Exp6Table::exactForceFactor(double epsilon, double alpha, double s) {
  return forceFactorLd(epsilon, alpha, s);
}

long double Exp6Table::exactEnergyFactor(double epsilon, double alpha, double s) {
  return energyFactorLd(epsilon, alpha, s);
}

Exp6Table::Exp6Table(double epsilon, double alpha, double lowFraction)
    : sFit_((1.0 - lowFraction) * (1.0 + lowFraction)), lowFraction_(lowFraction) {
  if (!(lowFraction > 0 && lowFraction < 1)) return;
  for (int n = 8; n <= kMaxSegments; n *= 2) {
    if (!build(epsilon, alpha, n)) continue;
    for (double near = std::min(sFit_, 4.0 / alpha); near > 1e-6 * sFit_; near *= 0.8)
      if (buildNear(epsilon, alpha, near)) return;
    break;
  }
  force_.clear();
  energy_.clear();
  segments_ = 0;
}

bool Exp6Table::build(double epsilon, double alpha, int segments) {
  segments_ = segments;
  const ld h = ld(sFit_) / segments;
  invH_ = double(segments / ld(sFit_));
  force_.assign(std::size_t(segments) * (kDegree + 1), 0.0);
  energy_.assign(std::size_t(segments) * (kDegree + 1), 0.0);
  const auto force = [&](ld s) { return forceFactorLd(epsilon, alpha, s); };
  const auto energy = [&](ld s) { return energyFactorLd(epsilon, alpha, s); };
  for (int k = 0; k < segments; ++k) {
    fitSegment(force, k * h, h, force_.data() + k, std::size_t(segments));
    fitSegment(energy, k * h, h, energy_.data() + k, std::size_t(segments));
  }
  // Check grid: 6 points per segment, both ends included, as the evaluation sees them.
  double worst = 0;
  const double hd = sFit_ / segments;
  for (int k = 0; k < segments; ++k) {
    for (int j = 0; j <= 5; ++j) {
      const double s = std::min(sFit_, (k + 0.2 * j) * hd);
      const ld ef = force(s), ee = energy(s);
      worst = std::max(worst, double(std::fabs((forceFactor(s) - ef) / ef)));
      worst = std::max(worst, double(std::fabs((energyFactor(s) - ee) / ee)));
      if (!(worst <= kBuildTolerance)) {
        buildError_ = worst;
        return false;
      }
    }
  }
  buildError_ = worst;
  return true;
}

bool Exp6Table::buildNear(double epsilon, double alpha, double nearS) {
  nearS_ = nearS;
  invNearS_ = 1.0 / nearS;
  fitSegment<kNearDegree>([&](ld s) { return forceFactorLd(epsilon, alpha, s); }, 0, nearS, near_, 1);
  constexpr int kPoints = 4096;
  for (int j = 0; j <= kPoints; ++j) {
    const double s = std::min(nearS, nearS * j / kPoints);
    const ld e = forceFactorLd(epsilon, alpha, s);
    if (!(std::fabs((nearForceFactor(s) - e) / e) <= kBuildTolerance)) return false;
  }
  return true;
}

}  // namespace grainpile::model
