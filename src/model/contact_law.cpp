#include "grainpile/model/contact_law.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "grainpile/core/error.hpp"

namespace grainpile::model {

Exp6Law::Exp6Law(double epsilon, double alpha)
    : epsilon_(epsilon),
      alpha_(alpha),
      prefactor_(epsilon / (1.0 - 6.0 / alpha)),
      force6_(6.0 * epsilon / (1.0 - 6.0 / alpha)) {
  requireParam(epsilon > 0, "model.epsilon", epsilon, "> 0 J");
  requireParam(alpha > 6, "model.alpha", alpha, "> 6");
  // Root of h(x) = alpha (1 - x) + 7 ln x in (0, 1): h -> -inf at 0, h(1) = 0 with h'(1) =
  // 7 - alpha < 0, so the sign change we want is between tiny x and the maximum of h at 7/alpha.
  double lo = 1e-300, hi = 7.0 / alpha;
  for (int it = 0; it < 200; ++it) {
    const double mid = std::sqrt(lo * hi);
    if (alpha * (1 - mid) + 7 * std::log(mid) < 0) lo = mid;
    else hi = mid;
  }
  coreFraction_ = hi;
}

Exp6Law::Exp6Law(double epsilon, double alpha, double lowestFraction) : Exp6Law(epsilon, alpha) {
  // Just above the core the force is tiny against its two terms; there, and below 1/2,
  // the law is evaluated exactly.
  const double from =
      std::max({lowestFraction, 0.5, coreFraction_ + 0.01 * (1.0 - coreFraction_)});
  if (from < 1.0) table_ = Exp6Table(epsilon, alpha, from);
}

namespace {

// Relative-coordinate collision, RK4 with a step that resolves the contact time finely.
double collide(double k, double meff, double v, double c0, bool tsuji) {
  const double tc = hertzContactTime(k, meff, v);
  const double h = tc / 20000.0;
  // In contact while delta > 0, and at delta = 0 while approaching (the first stage of the
  // first step: the dashpot acts from first contact, c v at delta = 0).
  auto accel = [&](double delta, double rate) {
    if (delta < 0 || (delta == 0 && rate <= 0)) return 0.0;
    const double root = std::sqrt(delta);
    const double c = tsuji ? c0 * std::sqrt(meff * k) * std::sqrt(root) : c0;
    const double f = k * delta * root + c * rate;  // rate = d delta/dt = -v_n
    return f > 0 ? -f / meff : 0.0;
  };
  double delta = 0, rate = v;
  for (long step = 0; step < 2000000; ++step) {
    const double k1x = rate, k1v = accel(delta, rate);
    const double k2x = rate + 0.5 * h * k1v, k2v = accel(delta + 0.5 * h * k1x, k2x);
    const double k3x = rate + 0.5 * h * k2v, k3v = accel(delta + 0.5 * h * k2x, k3x);
    const double k4x = rate + h * k3v, k4v = accel(delta + h * k3x, k4x);
    const double nd = delta + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
    const double nr = rate + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (nd <= 0 && step > 0) {
      // Contact ends inside this step; the force is tiny there, interpolate the rate.
      const double frac = delta / (delta - nd);
      return -(rate + frac * (nr - rate)) / v;
    }
    delta = nd;
    rate = nr;
    if (delta > 0 && rate <= 0 && accel(delta, rate) == 0.0) return -rate / v;  // clamped: free flight out
  }
  throw Error("hertzRestitution: collision did not end (damping too strong?)");
}

double brent(const std::function<double(double)>& f, double lo, double hi) {
  struct Ctx { const std::function<double(double)>* f; } ctx{&f};
  gsl_function fn;
  fn.function = [](double x, void* p) { return (*static_cast<Ctx*>(p)->f)(x); };
  fn.params = &ctx;
  gsl_root_fsolver* s = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
  gsl_root_fsolver_set(s, &fn, lo, hi);
  double root = lo;
  for (int it = 0; it < 200; ++it) {
    gsl_root_fsolver_iterate(s);
    root = gsl_root_fsolver_root(s);
    if (gsl_root_test_interval(gsl_root_fsolver_x_lower(s), gsl_root_fsolver_x_upper(s), 0,
                               1e-12) == GSL_SUCCESS)
      break;
  }
  gsl_root_fsolver_free(s);
  return root;
}

}  // namespace

double hertzContactTime(double k, double meff, double v) {
  // Energy conservation gives t_c = 2 (delta_max / v) int_0^1 du / sqrt(1 - u^{5/2})
  //   = 2 (5/4)^{2/5} (2/5) B(2/5, 1/2) (m/k)^{2/5} v^{-1/5} = 3.2181 (m/k)^{2/5} v^{-1/5}.
  const double coef =
      2.0 * std::pow(1.25, 0.4) * 0.4 * std::sqrt(M_PI) * std::tgamma(0.4) / std::tgamma(0.9);
  return coef * std::pow(meff * meff / (k * k * v), 0.2);
}

double hertzPeakOverlap(double k, double meff, double v) {
  return std::pow(1.25 * meff * v * v / k, 0.4);
}

double hertzRestitution(double k, double meff, double v, double c0, bool tsuji) {
  return collide(k, meff, v, c0, tsuji);
}

double calibrateHertzDampingRate(double k, double meff, double v, double e) {
  requireParam(e > 0 && e <= 1, "model.restitution", e, "in (0, 1]");
  if (e == 1.0) return 0.0;
  // c in units of the natural scale G = c m^{-3/5} k^{-2/5} v^{-1/5}; e = 0.75 near G = 0.17.
  const double scale = std::pow(meff, 0.6) * std::pow(k, 0.4) * std::pow(v, 0.2);
  double hi = 0.2;
  while (hertzRestitution(k, meff, v, hi * scale, false) > e) hi *= 2;
  const double g = brent([&](double x) { return hertzRestitution(k, meff, v, x * scale, false) - e; },
                         0.0, hi);
  return g * scale / meff;
}

double calibrateTsujiCoefficient(double e) {
  requireParam(e > 0 && e <= 1, "model.restitution", e, "in (0, 1]");
  if (e == 1.0) return 0.0;
  // e does not depend on k, m or v for Tsuji damping: calibrate on unit values.
  double hi = 0.5;
  while (hertzRestitution(1, 1, 1, hi, true) > e) hi *= 2;
  return brent([&](double a) { return hertzRestitution(1, 1, 1, a, true) - e; }, 0.0, hi);
}

}  // namespace grainpile::model
