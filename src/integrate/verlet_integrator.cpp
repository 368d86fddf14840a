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

/// Bisections of the step interpolant before the final linear interpolation of g.
constexpr int kBisections = 10;
/// First word of a saved memory (its layout version).
constexpr std::uint64_t kMemoryLayout = 1;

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
  running_ = false;
  outData_ = nullptr;
  outDynamics_ = nullptr;
  anyDynamics_ = false;
  pending_.clear();
  eventsSeen_ = nullptr;
  eventsKnown_ = false;
}

std::string VerletIntegrator::describe() const {
  std::ostringstream out;
  out.precision(6);
  out << "verlet dt=" << params_.timeStep;
  return out.str();
}

void VerletIntegrator::size(const State& state) {
  const std::size_t p = 2 * state.grainCount;
  const std::size_t a = state.auxCount;
  acc_.resize(p);
  auxRate_.resize(a);
  scratch_.resize(p + a);
  stepStart_.resize(state.size());
  sample_.grainCount = state.grainCount;
  sample_.auxCount = state.auxCount;
  sample_.values.resize(state.size());
}

void VerletIntegrator::start(const Dynamics& dynamics, const State& state, AdvanceResult& result) {
  running_ = false;
  size(state);
  cur_ = state;
  if (betweenSteps_) {
    try {
      dynamics.betweenSteps(cur_.time, cur_.data());
    } catch (...) {
      detail::rethrowWithHint(kBlowUpHint);
    }
  }
  std::copy(cur_.values.begin(), cur_.values.end(), stepStart_.begin());
  prevTime_ = state.time;
  anchor_ = state.time;
  index_ = 0;
  pending_.clear();
  eventsSeen_ = nullptr;
  eventsKnown_ = false;
  ++result.work.rhsEvaluations;
  try {
    dynamics.accelerations(cur_.time, cur_.data(), acc_.data());
    if (cur_.auxCount > 0) dynamics.auxRates(cur_.time, cur_.data(), auxRate_.data());
  } catch (...) {
    detail::rethrowWithHint(kBlowUpHint);
  }
  running_ = true;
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
  if (betweenSteps_) {
    try {
      dynamics.betweenSteps(tNew, y);
    } catch (...) {
      std::copy(stepStart_.begin(), stepStart_.end(), state.values.begin());
      detail::rethrowWithHint(kBlowUpHint);
    }
  }
  prevTime_ = state.time;
  state.time = tNew;
}

void VerletIntegrator::interpolate(double t, State& out) const {
  out.time = t;
  if (t == cur_.time) {
    std::copy(cur_.values.begin(), cur_.values.end(), out.values.begin());
    return;
  }
  const std::size_t p = 2 * cur_.grainCount;
  const std::size_t a = cur_.auxCount;
  const double h = params_.timeStep;
  const double s = std::clamp((t - prevTime_) / (cur_.time - prevTime_), 0.0, 1.0);
  const double s2 = s * s;
  const double s3 = s2 * s;
  const double h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
  const double h10 = (s3 - 2.0 * s2 + s) * h;
  const double h01 = -2.0 * s3 + 3.0 * s2;
  const double h11 = (s3 - s2) * h;
  const double* x0 = stepStart_.data();
  const double* v0 = x0 + p;
  const double* aux0 = x0 + 2 * p;
  const double* x1 = cur_.data();
  const double* v1 = x1 + p;
  const double* aux1 = x1 + 2 * p;
  double* o = out.data();
  for (std::size_t i = 0; i < p; ++i) {
    o[i] = h00 * x0[i] + h10 * v0[i] + h01 * x1[i] + h11 * v1[i];
    o[p + i] = (1.0 - s) * v0[i] + s * v1[i];
  }
  for (std::size_t j = 0; j < a; ++j) o[2 * p + j] = (1.0 - s) * aux0[j] + s * aux1[j];
  std::copy(x1 + held_.first, x1 + held_.second, o + held_.first);  // the step end's
}

double VerletIntegrator::locateCrossing(const EventFunction& f, double gStart, double gEnd) {
  // Bracket [ta, tb] of the step: g has the sign of gStart at ta, not at tb.
  const double tStart = prevTime_, tEnd = cur_.time;
  double sa = 0.0, sb = 1.0, ga = gStart, gb = gEnd;
  const bool startPositive = gStart > 0.0;
  for (int i = 0; i < kBisections; ++i) {
    const double sm = 0.5 * (sa + sb);
    const double tm = tStart + sm * (tEnd - tStart);
    interpolate(tm, sample_);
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
  return std::min(tStart + s * (tEnd - tStart), tEnd);
}

void VerletIntegrator::findCrossings(const EventDetector& events) {
  const std::size_t count = events.size();
  gNew_.resize(count);
  events.evaluate(cur_.time, cur_.data(), gNew_.data());
  crossings_.clear();
  const auto& functions = events.functions();
  for (std::size_t k = 0; k < count; ++k) {
    const int direction = signChange(gCur_[k], gNew_[k]);
    if (direction == 0) continue;
    if (functions[k].direction != 0 && functions[k].direction != direction) continue;
    crossings_.push_back({locateCrossing(functions[k], gCur_[k], gNew_[k]), k, direction});
  }
  std::stable_sort(crossings_.begin(), crossings_.end(),
                   [](const Crossing& l, const Crossing& r) { return l.time < r.time; });
  pending_.insert(pending_.end(), crossings_.begin(), crossings_.end());
  gCur_.swap(gNew_);
}

void VerletIntegrator::rememberOutput(const State& state, const Dynamics* dynamics) {
  outData_ = state.data();
  outTime_ = state.time;
  outValues_ = state.values;
  outDynamics_ = dynamics;
  anyDynamics_ = false;
}

AdvanceResult VerletIntegrator::advance(const Dynamics& dynamics, State& state, double tEnd,
                                        const EventDetector* events,
                                        observe::Observer* observer) {
  detail::checkAdvanceArguments(dynamics, state, tEnd);
  AdvanceResult result;
  WorkRecorder recorder(stats_, result.work);
  held_ = dynamics.heldComponents();  // also after a restore()
  betweenSteps_ = dynamics.updatesBetweenSteps();

  // Samples due at the start time come from the given state itself.
  double pending = detail::nextSample(observer, state.time, false);
  while (pending <= state.time) {
    observer->observe(state);
    pending = detail::nextSample(observer, pending, true);
  }
  if (state.time >= tEnd) return result;

  const bool continuing = running_ && outData_ == state.data() && outTime_ == state.time &&
                          (anyDynamics_ || outDynamics_ == &dynamics) &&
                          cur_.size() == state.size() && outValues_ == state.values;
  if (!continuing) start(dynamics, state, result);
  outData_ = nullptr;  // until this call returns normally

  const std::size_t eventCount = events != nullptr ? events->size() : 0;
  if (!eventsKnown_ || events != eventsSeen_) {
    // Another detector than the one the pending crossings belong to (after a restore: the
    // one they were saved with, unknown until now).
    if (eventsKnown_ || std::any_of(pending_.begin(), pending_.end(),
                                    [&](const Crossing& c) { return c.index >= eventCount; }))
      pending_.clear();
    gCur_.resize(eventCount);
    if (eventCount > 0) events->evaluate(cur_.time, cur_.data(), gCur_.data());
    eventsSeen_ = events;
    eventsKnown_ = true;
  }

  const double dt = params_.timeStep;
  while (true) {
    // The part of the current step up to tEnd: its crossings, up to the first stopping
    // one, and the samples up to that time.
    double reached = std::min(cur_.time, tEnd);
    bool stop = false;
    std::size_t reported = 0;
    for (; reported < pending_.size() && pending_[reported].time <= reached; ++reported) {
      const Crossing& c = pending_[reported];
      result.events.push_back({c.time, c.index, c.direction});
      if (!stop && events->functions()[c.index].stopsAdvance) {
        stop = true;
        reached = c.time;
      }
    }
    pending_.erase(pending_.begin(), pending_.begin() + long(reported));
    while (pending <= reached) {
      interpolate(pending, sample_);
      observer->observe(sample_);
      pending = detail::nextSample(observer, pending, true);
    }
    if (stop || cur_.time >= tEnd) {
      interpolate(reached, state);
      result.reason = stop ? StopReason::Event : StopReason::ReachedEnd;
      break;
    }

    const double tOld = cur_.time;
    const double tNew = anchor_ + static_cast<double>(index_ + 1) * dt;
    if (!(tNew > tOld)) {
      std::ostringstream out;
      out.precision(17);
      out << "integrator.dt = " << dt << " s does not advance the time " << tOld << " s";
      throw IntegrationError(out.str(), tOld);
    }
    ++result.work.rhsEvaluations;
    try {
      step(dynamics, cur_, dt, tNew);
    } catch (...) {
      // The last completed step, as the state returned; the next advance() starts afresh.
      running_ = false;
      state.values = cur_.values;
      state.time = cur_.time;
      throw;
    }
    ++index_;
    ++result.work.steps;
    if (eventCount > 0) findCrossings(*events);
  }
  rememberOutput(state, &dynamics);
  return result;
}

IntegratorMemory VerletIntegrator::save(const State& output) const {
  IntegratorMemory m;
  if (!running_ || outData_ != output.data() || outTime_ != output.time || outValues_ != output.values)
    return m;  // nothing to continue from output: a restore starts afresh
  m.integers = {kMemoryLayout, index_, pending_.size()};
  for (const Crossing& c : pending_) {
    m.integers.push_back(c.index);
    m.integers.push_back(c.direction > 0 ? 1 : 0);
  }
  m.reals = {anchor_, prevTime_, cur_.time};
  m.reals.insert(m.reals.end(), cur_.values.begin(), cur_.values.end());
  m.reals.insert(m.reals.end(), stepStart_.begin(), stepStart_.end());
  m.reals.insert(m.reals.end(), acc_.begin(), acc_.end());
  m.reals.insert(m.reals.end(), auxRate_.begin(), auxRate_.end());
  for (const Crossing& c : pending_) m.reals.push_back(c.time);
  return m;
}

void VerletIntegrator::restore(const IntegratorMemory& memory, const State& output) {
  reset();
  if (memory.empty()) return;
  const auto refuse = [](const std::string& why) {
    throw ConfigError("the saved Verlet step state does not fit: " + why);
  };
  const std::size_t n = output.size(), p = 2 * output.grainCount, a = output.auxCount;
  const auto& in = memory.integers;
  if (in.size() < 3 || in[0] != kMemoryLayout) refuse("unknown layout");
  const std::size_t crossings = std::size_t(in[2]);
  if (crossings > n || in.size() != 3 + 2 * crossings) refuse("its crossings are malformed");
  if (memory.reals.size() != 3 + 2 * n + p + a + crossings)
    refuse("it has " + std::to_string(memory.reals.size()) + " values for a state of " + std::to_string(n));
  size(output);
  const double* r = memory.reals.data();
  anchor_ = r[0];
  prevTime_ = r[1];
  cur_ = output;
  cur_.time = r[2];
  r += 3;
  std::copy(r, r + n, cur_.values.begin());
  std::copy(r + n, r + 2 * n, stepStart_.begin());
  std::copy(r + 2 * n, r + 2 * n + p, acc_.begin());
  std::copy(r + 2 * n + p, r + 2 * n + p + a, auxRate_.begin());
  r += 2 * n + p + a;
  index_ = in[1];
  for (std::size_t k = 0; k < crossings; ++k) {
    pending_.push_back({r[k], std::size_t(in[3 + 2 * k]), in[4 + 2 * k] == 1 ? +1 : -1});
  }
  if (!(output.time <= cur_.time && prevTime_ <= cur_.time)) refuse("its times are out of order");
  running_ = true;
  outData_ = output.data();
  outTime_ = output.time;
  outValues_ = output.values;
  anyDynamics_ = true;
  eventsKnown_ = false;  // the pending crossings belong to the detector of the next advance()
}

}  // namespace grainpile::integrate
