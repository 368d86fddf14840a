#include "grainpile/integrate/verlet_integrator.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "grainpile/core/error.hpp"
#include "../core/simd_clones.hpp"
#include "integrator_support.hpp"
#include "verlet_kernels.hpp"
#include "verlet_two_threads.hpp"

// External linkage on purpose (simd_clones.hpp).
namespace grainpile::integrate::verlet_kernels {

GRAINPILE_CLONES void drift(double* x, double* v, const double* acc, double* x0, double* v0,
                            double* vHalf, double h, std::size_t n) {
  const double halfH = 0.5 * h;
  const double halfH2 = 0.5 * h * h;
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) {
    x0[i] = x[i];
    v0[i] = v[i];
    x[i] += h * v[i] + halfH2 * acc[i];
    vHalf[i] = v[i] + halfH * acc[i];
    v[i] = vHalf[i] + halfH * acc[i];  // predictor v~ for the force evaluation
  }
}

GRAINPILE_CLONES void kick(double* v, const double* vHalf, const double* acc, double h,
                           std::size_t n) {
  const double halfH = 0.5 * h;
#pragma omp simd
  for (std::size_t i = 0; i < n; ++i) v[i] = vHalf[i] + halfH * acc[i];
}

}  // namespace grainpile::integrate::verlet_kernels

namespace grainpile::integrate {

namespace {

/// A remainder of an advance within this fraction of dt is taken as one full step dt.
constexpr double kLandingSlack = 1e-9;
/// Bisections of the step interpolant before the final linear interpolation of g.
constexpr int kBisections = 10;

/// +1 for a crossing from negative to >= 0, -1 from positive to <= 0, 0 for none.
int signChange(double gStart, double gEnd) {
  if (gStart < 0.0 && gEnd >= 0.0) return +1;
  if (gStart > 0.0 && gEnd <= 0.0) return -1;
  return 0;
}

/// Adds the work of one advance() to the totals however the advance() ends.
class WorkRecorder {
 public:
  WorkRecorder(IntegratorStats& total, const IntegratorStats& work)
      : total_(total), work_(work) {}
  ~WorkRecorder() { detail::addWork(total_, work_); }
  WorkRecorder(const WorkRecorder&) = delete;
  WorkRecorder& operator=(const WorkRecorder&) = delete;

 private:
  IntegratorStats& total_;
  const IntegratorStats& work_;
};

}  // namespace

VerletIntegrator::VerletIntegrator(VerletParams params) : params_(params) {
  requireParam(std::isfinite(params_.timeStep) && params_.timeStep > 0.0, "integrator.dt",
               params_.timeStep, "finite and > 0 s");
  requireParam(params_.threads == 1 || params_.threads == 2, "integrator.threads", params_.threads,
               "1 or 2");
  if (params_.threads == 2) threads_ = std::make_unique<TwoThreads>();
}

VerletIntegrator::~VerletIntegrator() = default;

void VerletIntegrator::reset() {
  cacheValid_ = false;
  haveLeft_ = false;
  cacheData_ = nullptr;
  cacheDynamics_ = nullptr;
  firedAtStop_.clear();
}

std::string VerletIntegrator::describe() const {
  std::ostringstream out;
  out.precision(6);
  out << "verlet dt=" << params_.timeStep;
  return out.str();
}

void VerletIntegrator::step(const Dynamics& dynamics, State& state, double h, double tNew) {
  const std::size_t p = 2 * state.grainCount;
  const std::size_t a = state.auxCount;
  double* y = state.data();
  double* aux = y + 2 * p;
  const double* auxStart = stepStart_.data() + 2 * p;
  const double* auxRateNew = scratch_.data() + p;
  std::copy(aux, aux + a, stepStart_.begin() + long(2 * p));
  try {
    if (threads_ && threads_->choice.twoThreads()) {
      stepTwoThreads(dynamics, state, h, tNew);
    } else {
      double* x = y;
      double* v = y + p;
      double* vHalf = scratch_.data();
      // One pass: keep the start of the step, then drift and kick.
      verlet_kernels::drift(x, v, acc_.data(), stepStart_.data(), stepStart_.data() + p, vHalf,
                            h, p);
      for (std::size_t j = 0; j < a; ++j) aux[j] += h * auxRate_[j];  // Euler predictor
      dynamics.accelerations(tNew, y, acc_.data());
      if (a > 0) dynamics.auxRates(tNew, y, scratch_.data() + p);
      verlet_kernels::kick(v, vHalf, acc_.data(), h, p);
    }
  } catch (...) {
    std::copy(stepStart_.begin(), stepStart_.end(), state.values.begin());
    detail::rethrowWithHint(kBlowUpHint);
  }
  const double halfH = 0.5 * h;
  for (std::size_t j = 0; j < a; ++j) {
    aux[j] = auxStart[j] + halfH * (auxRate_[j] + auxRateNew[j]);
    auxRate_[j] = auxRateNew[j];
  }
  state.time = tNew;
}

void VerletIntegrator::interpolate(const State& end, double tStart, double h, double t) {
  const std::size_t p = 2 * end.grainCount;
  const std::size_t a = end.auxCount;
  const double s = std::clamp((t - tStart) / h, 0.0, 1.0);
  const double s2 = s * s;
  const double s3 = s2 * s;
  const double h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
  const double h10 = (s3 - 2.0 * s2 + s) * h;
  const double h01 = -2.0 * s3 + 3.0 * s2;
  const double h11 = (s3 - s2) * h;
  const double* x0 = stepStart_.data();
  const double* v0 = x0 + p;
  const double* aux0 = x0 + 2 * p;
  const double* x1 = end.data();
  const double* v1 = x1 + p;
  const double* aux1 = x1 + 2 * p;
  double* out = sample_.data();
  for (std::size_t i = 0; i < p; ++i) {
    out[i] = h00 * x0[i] + h10 * v0[i] + h01 * x1[i] + h11 * v1[i];
    out[p + i] = (1.0 - s) * v0[i] + s * v1[i];
  }
  for (std::size_t j = 0; j < a; ++j) out[2 * p + j] = (1.0 - s) * aux0[j] + s * aux1[j];
  sample_.time = t;
}

double VerletIntegrator::locateCrossing(const EventFunction& f, const State& end, double tStart,
                                        double h, double tEnd, double gStart, double gEnd) {
  // Bracket [sa, sb] of the step fraction: g has the sign of gStart at sa, not at sb.
  double sa = 0.0, sb = 1.0, ga = gStart, gb = gEnd;
  const bool startPositive = gStart > 0.0;
  for (int i = 0; i < kBisections; ++i) {
    const double sm = 0.5 * (sa + sb);
    const double tm = tStart + sm * h;
    interpolate(end, tStart, h, tm);
    const double gm = f.g(tm, sample_.data());
    if (gm != 0.0 && (gm > 0.0) == startPositive) {
      sa = sm;
      ga = gm;
    } else {
      sb = sm;
      gb = gm;
    }
  }
  const double s = sa + (sb - sa) * ga / (ga - gb);
  if (s >= 1.0) return tEnd;
  return std::min(tStart + s * h, tEnd);
}

AdvanceResult VerletIntegrator::advance(const Dynamics& dynamics, State& state, double tEnd,
                                        const EventDetector* events,
                                        observe::Observer* observer) {
  detail::checkAdvanceArguments(dynamics, state, tEnd);
  AdvanceResult result;
  WorkRecorder recorder(stats_, result.work);

  // Samples due at the start time come from the given state itself.
  double pending = detail::nextSample(observer, state.time, false);
  while (pending <= state.time) {
    observer->observe(state);
    pending = detail::nextSample(observer, pending, true);
  }
  if (state.time >= tEnd) return result;

  const bool resumed = haveLeft_ && cacheData_ == state.data() && cacheTime_ == state.time &&
                       cacheDynamics_ == &dynamics && cacheValues_ == state.values;
  const bool reuseAccelerations = resumed && cacheValid_;
  std::vector<std::size_t> suppressed;
  if (resumed) suppressed.swap(firedAtStop_);
  haveLeft_ = false;
  cacheValid_ = false;
  firedAtStop_.clear();

  const std::size_t p = 2 * state.grainCount;
  const std::size_t a = state.auxCount;
  acc_.resize(p);
  auxRate_.resize(a);
  scratch_.resize(p + a);
  stepStart_.resize(state.size());
  sample_.grainCount = state.grainCount;
  sample_.auxCount = state.auxCount;
  sample_.values.resize(state.size());

  if (!reuseAccelerations) {
    ++result.work.rhsEvaluations;
    try {
      dynamics.accelerations(state.time, state.data(), acc_.data());
      if (a > 0) dynamics.auxRates(state.time, state.data(), auxRate_.data());
    } catch (...) {
      detail::rethrowWithHint(kBlowUpHint);
    }
  }

  const std::size_t eventCount = events != nullptr ? events->size() : 0;
  if (eventCount > 0) {
    gStart_.resize(eventCount);
    gEnd_.resize(eventCount);
    events->evaluate(state.time, state.data(), gStart_.data());
    for (std::size_t k : suppressed) {
      if (k < eventCount) gStart_[k] = 0.0;
    }
  }

  const double dt = params_.timeStep;
  const double tFirst = state.time;
  long long stepIndex = 0;
  while (state.time < tEnd) {
    const double tOld = state.time;
    const double remaining = tEnd - tOld;
    double h = dt;
    double tNew;
    if (remaining <= dt * (1.0 + kLandingSlack)) {
      if (remaining < dt * (1.0 - kLandingSlack)) h = remaining;
      tNew = tEnd;
    } else {
      ++stepIndex;
      tNew = tFirst + static_cast<double>(stepIndex) * dt;
    }
    if (!(tNew > tOld)) {
      std::ostringstream out;
      out.precision(17);
      out << "integrator.dt = " << dt << " s does not advance the time " << tOld << " s";
      throw IntegrationError(out.str(), tOld);
    }

    ++result.work.rhsEvaluations;
    step(dynamics, state, h, tNew);
    ++result.work.steps;

    double tReached = tNew;
    bool stop = false;
    if (eventCount > 0) {
      events->evaluate(tNew, state.data(), gEnd_.data());
      crossings_.clear();
      const auto& functions = events->functions();
      for (std::size_t k = 0; k < eventCount; ++k) {
        const int direction = signChange(gStart_[k], gEnd_[k]);
        if (direction == 0) continue;
        if (functions[k].direction != 0 && functions[k].direction != direction) continue;
        const double tCross =
            locateCrossing(functions[k], state, tOld, h, tNew, gStart_[k], gEnd_[k]);
        crossings_.push_back({tCross, k, direction});
      }
      std::stable_sort(crossings_.begin(), crossings_.end(),
                       [](const Crossing& l, const Crossing& r) { return l.time < r.time; });
      for (const Crossing& c : crossings_) {
        if (functions[c.index].stopsAdvance) {
          stop = true;
          tReached = c.time;
          break;
        }
      }
      for (const Crossing& c : crossings_) {
        if (c.time > tReached) break;
        result.events.push_back({c.time, c.index, c.direction});
        if (stop && c.time == tReached) firedAtStop_.push_back(c.index);
      }
      gStart_.swap(gEnd_);
    }

    while (pending <= tReached) {
      interpolate(state, tOld, h, pending);
      observer->observe(sample_);
      pending = detail::nextSample(observer, pending, true);
    }

    if (stop) {
      interpolate(state, tOld, h, tReached);
      std::copy(sample_.values.begin(), sample_.values.end(), state.values.begin());
      state.time = tReached;
      result.reason = StopReason::Event;
      break;
    }
  }

  haveLeft_ = true;
  cacheValid_ = result.reason == StopReason::ReachedEnd;
  cacheTime_ = state.time;
  cacheData_ = state.data();
  cacheDynamics_ = &dynamics;
  cacheValues_ = state.values;
  return result;
}

}  // namespace grainpile::integrate
