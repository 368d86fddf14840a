#pragma once
/**
 * Test problems of known solution for the integrators.
 *
 * Oscillators: grain i (mass m_i [kg]) on an isotropic spring k [N/m] to the origin with a
 * linear dashpot c [N s/m]:  r_i'' = -(k/m_i) r_i - (c/m_i) r_i'.  With w0 = sqrt(k/m_i),
 * g = c/(2 m_i) < w0 and wd = sqrt(w0^2 - g^2), each component obeys
 *   x(t) = e^{-g t} (x0 cos(wd t) + (v0 + g x0)/wd sin(wd t))
 *   v(t) = e^{-g t} (v0 cos(wd t) - (w0^2 x0 + g v0)/wd sin(wd t)).
 * Optional aux components follow grain 0's x component:
 *   z0' = x_0(t) - z0,   z1' = vx_0(t) - z1.
 * For a forcing u(t) = e^{-g t}(A cos(wd t) + B sin(wd t)) the solution of z' = u - z is
 *   z(t) = e^{-g t}(C cos(wd t) + D sin(wd t)) + (z(0) - C) e^{-t},
 *   C = (mu A - wd B)/(mu^2 + wd^2),  D = (wd A + mu B)/(mu^2 + wd^2),  mu = 1 - g.
 * Energy (undamped): E = sum_i m_i |v_i|^2 / 2 + k |r_i|^2 / 2.
 */
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "grainpile/core/error.hpp"
#include "grainpile/core/state.hpp"
#include "grainpile/integrate/dynamics.hpp"
#include "grainpile/observe/observer.hpp"

namespace grainpile::testing {

inline constexpr double kPi = 3.14159265358979323846;

class Oscillators final : public integrate::Dynamics {
 public:
  Oscillators(std::vector<double> masses, double stiffness, double damping, bool withAux)
      : masses_(std::move(masses)), stiffness_(stiffness), damping_(damping), withAux_(withAux) {}

  std::size_t grainCount() const override { return masses_.size(); }
  std::size_t auxCount() const override { return withAux_ ? 2 : 0; }
  bool velocityDependent() const override { return damping_ != 0.0; }

  unsigned rangeAccelerations(double /*t*/, const double* y, std::size_t lo, std::size_t hi,
                              double* acc) const override {
    const std::size_t n = masses_.size();
    for (std::size_t c = 0; c < 2; ++c) {
      for (std::size_t i = lo; i < hi; ++i) {
        const double x = y[c * n + i];
        const double v = y[2 * n + c * n + i];
        acc[c * n + i] = -(stiffness_ * x + damping_ * v) / masses_[i];
      }
    }
    return 0;
  }

  void auxRates(double /*t*/, const double* y, double* auxDot) const override {
    if (!withAux_) return;
    const std::size_t n = masses_.size();
    const double* z = y + 4 * n;
    auxDot[0] = y[0] - z[0];
    auxDot[1] = y[2 * n] - z[1];
  }

  /// A generic start: every grain off centre and moving, aux components nonzero.
  State initialState() const {
    const std::size_t n = masses_.size();
    State s(n, auxCount());
    for (std::size_t i = 0; i < n; ++i) {
      s.posX()[long(i)] = 1.0 + 0.1 * double(i);
      s.posY()[long(i)] = -0.5 + 0.2 * double(i);
      s.velX()[long(i)] = 0.3 - 0.1 * double(i);
      s.velY()[long(i)] = 0.7 + 0.05 * double(i);
    }
    const double aux0[] = {0.2, -0.1};
    for (std::size_t j = 0; j < s.auxCount && j < 2; ++j) s.values[4 * n + j] = aux0[j];
    return s;
  }

  /// The exact solution at time t from initial at initial.time.
  State exact(const State& initial, double t) const {
    const std::size_t n = masses_.size();
    State out = initial;
    out.time = t;
    const double tau = t - initial.time;
    for (std::size_t i = 0; i < n; ++i) {
      const Modes m = modes(i);
      for (std::size_t c = 0; c < 2; ++c) {
        const double x0 = initial.values[c * n + i];
        const double v0 = initial.values[2 * n + c * n + i];
        out.values[c * n + i] = m.position(x0, v0, tau);
        out.values[2 * n + c * n + i] = m.velocity(x0, v0, tau);
      }
    }
    if (withAux_) {
      const Modes m = modes(0);
      const double x0 = initial.values[0];
      const double v0 = initial.values[2 * n];
      // x_0 and vx_0 as e^{-g t}(A cos + B sin).
      const double ax = x0, bx = (v0 + m.g * x0) / m.wd;
      const double av = v0, bv = -(m.w0 * m.w0 * x0 + m.g * v0) / m.wd;
      out.values[4 * n] = filtered(m, ax, bx, initial.values[4 * n], tau);
      out.values[4 * n + 1] = filtered(m, av, bv, initial.values[4 * n + 1], tau);
    }
    return out;
  }

  double energy(const State& s) const {
    const std::size_t n = masses_.size();
    double e = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double vx = s.values[2 * n + i], vy = s.values[3 * n + i];
      const double x = s.values[i], y = s.values[n + i];
      e += 0.5 * masses_[i] * (vx * vx + vy * vy) + 0.5 * stiffness_ * (x * x + y * y);
    }
    return e;
  }

 private:
  struct Modes {
    double w0, g, wd;
    double position(double x0, double v0, double t) const {
      return std::exp(-g * t) * (x0 * std::cos(wd * t) + (v0 + g * x0) / wd * std::sin(wd * t));
    }
    double velocity(double x0, double v0, double t) const {
      return std::exp(-g * t) *
             (v0 * std::cos(wd * t) - (w0 * w0 * x0 + g * v0) / wd * std::sin(wd * t));
    }
  };

  Modes modes(std::size_t i) const {
    const double w0 = std::sqrt(stiffness_ / masses_[i]);
    const double g = damping_ / (2.0 * masses_[i]);
    return {w0, g, std::sqrt(w0 * w0 - g * g)};
  }

  static double filtered(const Modes& m, double a, double b, double z0, double t) {
    const double mu = 1.0 - m.g;
    const double det = mu * mu + m.wd * m.wd;
    const double c = (mu * a - m.wd * b) / det;
    const double d = (m.wd * a + mu * b) / det;
    return std::exp(-m.g * t) * (c * std::cos(m.wd * t) + d * std::sin(m.wd * t)) +
           (z0 - c) * std::exp(-t);
  }

  std::vector<double> masses_;
  double stiffness_;
  double damping_;
  bool withAux_;
};

/// Three grains of different mass (w0 = 2, sqrt 2, 1 rad/s), no dashpot.
inline Oscillators undampedOscillators(bool withAux = false) {
  return Oscillators({1.0, 2.0, 4.0}, 4.0, 0.0, withAux);
}
/// The same with a dashpot c = 0.4 N s/m (decay rates 0.2, 0.1, 0.05 1/s).
inline Oscillators dampedOscillators(bool withAux = false) {
  return Oscillators({1.0, 2.0, 4.0}, 4.0, 0.4, withAux);
}

/// One grain on a circle of period 1 s: x = cos(2 pi t), y = sin(2 pi t).
inline Oscillators circularOrbit() { return Oscillators({1.0}, 4.0 * kPi * kPi, 0.0, false); }
inline State circularStart() {
  State s(1, 0);
  s.posX()[0] = 1.0;
  s.velY()[0] = 2.0 * kPi;
  return s;
}

/// Largest absolute difference of the values in [begin, end) of two states.
inline double maxError(const State& a, const State& b, std::size_t begin = 0,
                       std::size_t end = std::numeric_limits<std::size_t>::max()) {
  end = std::min(end, a.size());
  double e = 0.0;
  for (std::size_t i = begin; i < end; ++i) e = std::max(e, std::abs(a.values[i] - b.values[i]));
  return e;
}

/// Observed orders log2(e_k / e_{k+1}) of errors at steps halved each time.
inline std::vector<double> observedOrders(const std::vector<double>& errors, double ratio = 2.0) {
  std::vector<double> orders;
  for (std::size_t k = 0; k + 1 < errors.size(); ++k) {
    orders.push_back(std::log(errors[k] / errors[k + 1]) / std::log(ratio));
  }
  return orders;
}

/// Prints a measured figure when GRAINPILE_TEST_REPORT is set (for reports; never a verdict).
inline void report(const std::string& what, const std::vector<double>& numbers) {
  if (std::getenv("GRAINPILE_TEST_REPORT") == nullptr) return;
  std::printf("%s:", what.c_str());
  for (double x : numbers) std::printf(" %.4g", x);
  std::printf("\n");
}

/// Wraps a Dynamics and throws NumericalError from its evaluation (prepare()) once
/// t > failTime.
class FailingDynamics final : public integrate::Dynamics {
 public:
  FailingDynamics(const integrate::Dynamics& inner, double failTime)
      : inner_(inner), failTime_(failTime) {}
  std::size_t grainCount() const override { return inner_.grainCount(); }
  std::size_t auxCount() const override { return inner_.auxCount(); }
  void prepare(double t, const double* y, bool check) const override {
    if (t > failTime_) throw NumericalError("test force failure", t, 0);
    inner_.prepare(t, y, check);
  }
  unsigned rangeAccelerations(double t, const double* y, std::size_t lo, std::size_t hi,
                              double* acc) const override {
    return inner_.rangeAccelerations(t, y, lo, hi, acc);
  }
  void auxRates(double t, const double* y, double* auxDot) const override {
    inner_.auxRates(t, y, auxDot);
  }

 private:
  const integrate::Dynamics& inner_;
  double failTime_;
};

/// Samples at a given list of times and keeps copies of what it was handed.
class RecordingObserver final : public observe::Observer {
 public:
  explicit RecordingObserver(std::vector<double> times) : times_(std::move(times)) {}
  double nextSampleTime() const override {
    return next_ < times_.size() ? times_[next_] : std::numeric_limits<double>::infinity();
  }
  void observe(const State& sampled) override {
    ++next_;
    samples.push_back(sampled);
  }
  std::vector<State> samples;

 private:
  std::vector<double> times_;
  std::size_t next_ = 0;
};

/// Samples every interval seconds from 0 and records a function of the state.
template <class F>
class GridObserver final : public observe::Observer {
 public:
  GridObserver(double interval, F f) : interval_(interval), f_(std::move(f)) {}
  double nextSampleTime() const override { return double(count_) * interval_; }
  void observe(const State& sampled) override {
    ++count_;
    times.push_back(sampled.time);
    values.push_back(f_(sampled));
  }
  std::vector<double> times, values;

 private:
  double interval_;
  F f_;
  long count_ = 0;
};

}  // namespace grainpile::testing
