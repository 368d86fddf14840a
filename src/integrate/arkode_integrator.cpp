#include "grainpile/integrate/arkode_integrator.hpp"

#include <arkode/arkode.h>
#include <arkode/arkode_butcher.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <algorithm>
#include <limits>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <type_traits>
#include <utility>

#include "grainpile/core/error.hpp"
#include "arkode_tables.hpp"
#include "integrator_support.hpp"
#include "vector_ops.hpp"

namespace grainpile::integrate {

namespace {

std::string flagName(long flag) {
  char* name = ERKStepGetReturnFlagName(flag);
  std::string result = name != nullptr ? name : "unknown flag";
  std::free(name);
  return result;
}

/**
 * Throws IntegrationError "<function> failed with <FLAG> (<flag>) at t = <time> s[: detail]"
 * for a negative SUNDIALS return flag.
 */
void checkArkode(int flag, const char* function, double time, const std::string& detail = {}) {
  if (flag >= 0) return;
  std::ostringstream out;
  out.precision(10);
  out << function << " failed with " << flagName(flag) << " (" << flag << ") at t = " << time
      << " s";
  if (!detail.empty()) out << ": " << detail;
  throw IntegrationError(out.str(), time);
}

/// Deleter for N_Vectors this file creates.
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;

/// A first output time closer than this many ulps of t to the start is not handed to ARKODE.
constexpr double kTooCloseUlps = 4.0;

}  // namespace

struct ArkodeIntegrator::Impl {
  Impl() = default;
  ~Impl() {
    destroyStepper();
    if (context != nullptr) SUNContext_Free(&context);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  // SUNDIALS objects.
  SUNContext context = nullptr;
  void* memory = nullptr;  ///< ERKStep memory
  N_Vector y = nullptr;    ///< wraps the State buffer
  std::size_t grainCount = 0, auxCount = 0;

  // The chosen table.
  std::string tableName;
  int order = 0;

  // What the C callbacks need during one advance().
  const Dynamics* dynamics = nullptr;
  const EventDetector* events = nullptr;
  std::exception_ptr callbackError;
  std::string lastMessage;  ///< last error message ARKODE reported
  MessageSink messages;     ///< where ARKODE's warnings go (stderr when empty)
  double landing = std::numeric_limits<double>::quiet_NaN();  ///< landAt(), NaN: none
  bool landingSet = false;  ///< handed to ARKODE as its stop time since the last (re)start

  // The state the last successful advance() left, to recognise a resume.
  bool needsReinit = true;
  const State* leftState = nullptr;
  const double* leftData = nullptr;
  double leftTime = 0.0;
  std::vector<double> leftValues;
  const Dynamics* leftDynamics = nullptr;
  const EventDetector* leftEvents = nullptr;
  std::size_t rootCount = 0;  ///< root functions ARKODE was given
  std::vector<int> rootDirections, rootsFound;
  double lastGoodTime = 0.0;  ///< of the last finite root-function evaluation [s]
  std::vector<double> evolveStart;  ///< state before an Evolve call, restored on failure
  double relativeTolerance = 0.0;
  std::vector<double> absoluteTolerances;  ///< per component, for errorWeights()
  /// Per auxiliary component: 1 if in the error test (Dynamics::auxTolerances > 0), else 0;
  /// empty when none is.
  std::vector<double> auxWeighted;
  bool postprocessSet = false;  ///< ERKStepSetPostprocessStepFn given (Dynamics::betweenSteps)
  std::pair<std::size_t, std::size_t> held{0, 0};  ///< Dynamics::heldComponents()
  std::vector<double> heldValues;  ///< the held components at ARKODE's last step end

  IntegratorStats totals;

  void destroyStepper() {
    if (memory != nullptr) ERKStepFree(&memory);
    if (y != nullptr) N_VDestroy(y);
    memory = nullptr;
    y = nullptr;
    rootCount = 0;
  }

  double currentTime(double fallback) const {
    double t = fallback;
    if (memory != nullptr && ERKStepGetCurrentTime(memory, &t) < 0) t = fallback;
    return t;
  }

  void check(int flag, const char* function, double time) const {
    checkArkode(flag, function, time, lastMessage);
  }

  /// Cumulative ARKODE counters since the last ERKStepCreate or ReInit.
  IntegratorStats counters() const {
    long steps = 0, rhs = 0, fails = 0;
    if (memory != nullptr) {
      ERKStepGetNumSteps(memory, &steps);
      ERKStepGetNumRhsEvals(memory, &rhs);
      ERKStepGetNumErrTestFails(memory, &fails);
    }
    return {static_cast<std::size_t>(steps), static_cast<std::size_t>(rhs),
            static_cast<std::size_t>(fails)};
  }

  /// New ERKStep memory for the layout of state, with every option of params.
  void create(const ArkodeParams& params, State& state) {
    destroyStepper();
    const auto length = static_cast<sunindextype>(state.size());
    y = N_VMake_Serial(length, state.data(), context);
    if (y == nullptr) throw IntegrationError("N_VMake_Serial failed", state.time);
    // ARKODE clones y for its work vectors: the clones copy the operations table.
    if (params.projectVectorOps) detail::installVectorOps(y);
    memory = ERKStepCreate(&Impl::rhs, state.time, y, context);
    if (memory == nullptr) throw IntegrationError("ERKStepCreate failed", state.time);
    grainCount = state.grainCount;
    auxCount = state.auxCount;
    const double t = state.time;
    check(ERKStepSetErrHandlerFn(memory, &Impl::errorHandler, this), "ERKStepSetErrHandlerFn", t);
    check(ERKStepSetUserData(memory, this), "ERKStepSetUserData", t);
    {
      detail::LoadedTable loaded(tableName);
      detail::LoadedTable repaired(detail::fsalRepairedTable(loaded.table));
      if (repaired.table != nullptr) {
        check(ERKStepSetTable(memory, repaired.table), "ERKStepSetTable", t);
      } else {
        check(ERKStepSetTableName(memory, tableName.c_str()), "ERKStepSetTableName", t);
      }
    }

    relativeTolerance = params.relativeTolerance;
    postprocessSet = false;
    // w_i = 1 / (rtol |y_i| + atol_i) for the grains, 0 for the auxiliary components: what an
    // observer integrates along (the filtered roughness) never steers the steps.
    check(ERKStepWFtolerances(memory, &Impl::errorWeights), "ERKStepWFtolerances", t);
    check(ERKStepSetMaxNumSteps(memory, params.maxStepsPerCall), "ERKStepSetMaxNumSteps", t);
    check(ERKStepSetMaxStep(memory, params.maxStep), "ERKStepSetMaxStep", t);
    if (params.fixedStep > 0.0) {
      check(ERKStepSetFixedStep(memory, params.fixedStep), "ERKStepSetFixedStep", t);
    } else if (params.initialStep > 0.0) {
      check(ERKStepSetInitStep(memory, params.initialStep), "ERKStepSetInitStep", t);
    }
  }

  /// Hands ARKODE the root functions of detector (none if null).
  void configureRoots(const EventDetector* detector, double t) {
    const std::size_t count = detector != nullptr ? detector->size() : 0;
    if (count > 0 || rootCount > 0) {
      check(ERKStepRootInit(memory, static_cast<int>(count), count > 0 ? &Impl::roots : nullptr),
            "ERKStepRootInit", t);
    }
    rootCount = count;
    rootsFound.assign(count, 0);
    rootDirections.resize(count);
    for (std::size_t k = 0; k < count; ++k) {
      rootDirections[k] = detector->functions()[k].direction;
    }
    if (count > 0) {
      check(ERKStepSetRootDirection(memory, rootDirections.data()), "ERKStepSetRootDirection", t);
    }
  }

  /// The tolerances, the step-end update and the held components of dyn, for a (re)start at
  /// state; with update, Dynamics::betweenSteps() is applied to state first.
  void startWith(const ArkodeParams& params, const Dynamics& dyn, State& state, bool update) {
    const std::size_t p = 2 * state.grainCount, a = state.auxCount;
    absoluteTolerances.assign(state.size(), params.absoluteToleranceAux);
    std::fill_n(absoluteTolerances.begin(), p, params.absoluteTolerancePosition);
    std::fill_n(absoluteTolerances.begin() + p, p, params.absoluteToleranceVelocity);
    std::vector<double> aux(a, 0.0);
    dyn.auxTolerances(params.absoluteTolerancePosition, params.absoluteToleranceVelocity, aux.data());
    auxWeighted.clear();
    if (std::any_of(aux.begin(), aux.end(), [](double v) { return v > 0.0; })) {
      auxWeighted.assign(a, 0.0);
      for (std::size_t k = 0; k < a; ++k) {
        if (!(aux[k] > 0.0)) continue;
        absoluteTolerances[2 * p + k] = aux[k];
        auxWeighted[k] = 1.0;
      }
    }
    const bool wants = dyn.updatesBetweenSteps();
    if (wants != postprocessSet) {
      check(ERKStepSetPostprocessStepFn(memory, wants ? &Impl::postprocess : nullptr),
            "ERKStepSetPostprocessStepFn", state.time);
      postprocessSet = wants;
    }
    if (wants && update) dyn.betweenSteps(state.time, state.data());
    held = dyn.heldComponents();
    heldValues.assign(state.values.begin() + long(held.first), state.values.begin() + long(held.second));
  }

  /// The held components of the last step end into state.
  void restoreHeld(State& state) const {
    std::copy(heldValues.begin(), heldValues.end(), state.values.begin() + long(held.first));
  }

  /// Creates or re-initialises ARKODE at state unless this call resumes the previous one.
  /// @return true if ARKODE starts afresh at state
  bool prepare(const ArkodeParams& params, const Dynamics& dyn, State& state,
               const EventDetector* detector) {
    const std::size_t count = detector != nullptr ? detector->size() : 0;
    if (memory == nullptr || N_VGetLength(y) != static_cast<sunindextype>(state.size()) ||
        grainCount != state.grainCount || auxCount != state.auxCount) {
      // ARKODE starts from the state after the update (ERKStepCreate copies it).
      if (dyn.updatesBetweenSteps()) dyn.betweenSteps(state.time, state.data());
      create(params, state);
      startWith(params, dyn, state, false);
      configureRoots(detector, state.time);
      return true;
    }
    const bool resumed = !needsReinit && leftState == &state && leftData == state.data() &&
                         leftTime == state.time && leftDynamics == &dyn &&
                         leftEvents == detector && rootCount == count &&
                         leftValues == state.values;
    if (resumed) return false;
    if (N_VGetArrayPointer(y) != state.data()) N_VSetArrayPointer(state.data(), y);
    startWith(params, dyn, state, true);
    check(ERKStepReset(memory, state.time, y), "ERKStepReset", state.time);
    configureRoots(detector, state.time);
    return true;
  }

  void rememberLeft(const State& state, const Dynamics& dyn, const EventDetector* detector) {
    leftState = &state;
    leftData = state.data();
    leftTime = state.time;
    leftValues = state.values;
    leftDynamics = &dyn;
    leftEvents = detector;
    needsReinit = false;
  }

  // C callbacks: no exception leaves them.
  static int errorWeights(N_Vector y, N_Vector w, void* userData) {
    const auto* self = static_cast<const Impl*>(userData);
    if (!detail::errorWeights(self->relativeTolerance, y, self->absoluteTolerances.data(), w))
      return -1;
    double* weights = N_VGetArrayPointer(w);
    double* aux = weights + 4 * self->grainCount;
    if (self->auxWeighted.empty()) {
      std::fill(aux, weights + N_VGetLength(w), 0.0);
    } else {
      for (std::size_t k = 0; k < self->auxWeighted.size(); ++k) aux[k] *= self->auxWeighted[k];
    }
    return 0;
  }

  static int postprocess(sunrealtype t, N_Vector y, void* userData) {
    auto* self = static_cast<Impl*>(userData);
    try {
      double* values = N_VGetArrayPointer(y);
      self->dynamics->betweenSteps(t, values);
      std::copy(values + self->held.first, values + self->held.second, self->heldValues.begin());
      return 0;
    } catch (...) {
      self->callbackError = std::current_exception();
      return -1;
    }
  }

  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* userData) {
    auto* self = static_cast<Impl*>(userData);
    try {
      self->dynamics->rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
      return 0;
    } catch (...) {
      self->callbackError = std::current_exception();
      return -1;  // unrecoverable
    }
  }

  static int roots(sunrealtype t, N_Vector y, sunrealtype* gout, void* userData) {
    auto* self = static_cast<Impl*>(userData);
    try {
      // ARKODE's Illinois iteration can leave the step when a root function's values
      // underflow its bracketing test; stop there rather than loop (protocol/events.hpp).
      if (!std::isfinite(t))
        throw IntegrationError("ARKODE's rootfinding left the step (root function asked at t = " +
                                   std::to_string(t) + "): an event function with values too close to 0",
                               self->lastGoodTime);
      self->events->evaluate(t, N_VGetArrayPointer(y), gout);
      self->lastGoodTime = t;
      return 0;
    } catch (...) {
      self->callbackError = std::current_exception();
      return -1;
    }
  }

  static void errorHandler(int code, const char* module, const char* function, char* message,
                           void* data) {
    auto* self = static_cast<Impl*>(data);
    if (code == ARK_WARNING) {
      try {
        const std::string line = std::string(module) + " warning in " + function + ": " + message;
        if (self->messages) {
          self->messages(line);
        } else {
          std::fprintf(stderr, "[%s]\n", line.c_str());
        }
      } catch (...) {
        // A message that cannot be delivered is dropped; the flags report failures.
      }
      return;
    }
    try {
      self->lastMessage = std::string(function) + ": " + message;
    } catch (...) {
      // Out of memory while keeping a message: the flag still reports the failure.
    }
  }
};

ArkodeIntegrator::ArkodeIntegrator(ArkodeParams params)
    : params_(std::move(params)), impl_(std::make_unique<Impl>()) {
  const ArkodeParams& p = params_;
  requireParam(p.relativeTolerance > 0.0 && p.relativeTolerance < 1.0, "integrator.rtol",
               p.relativeTolerance, "in (0, 1)");
  requireParam(std::isfinite(p.absoluteTolerancePosition) && p.absoluteTolerancePosition > 0.0,
               "integrator.atol_position", p.absoluteTolerancePosition, "finite and > 0 m");
  requireParam(std::isfinite(p.absoluteToleranceVelocity) && p.absoluteToleranceVelocity > 0.0,
               "integrator.atol_velocity", p.absoluteToleranceVelocity, "finite and > 0 m/s");
  requireParam(std::isfinite(p.absoluteToleranceAux) && p.absoluteToleranceAux > 0.0,
               "ArkodeParams::absoluteToleranceAux", p.absoluteToleranceAux, "finite and > 0");
  requireParam(std::isfinite(p.maxStep) && p.maxStep > 0.0, "integrator.max_step", p.maxStep,
               "finite and > 0 s");
  requireParam(std::isfinite(p.initialStep) && p.initialStep >= 0.0, "ArkodeParams::initialStep",
               p.initialStep, "finite and >= 0 s");
  requireParam(p.maxStepsPerCall > 0, "ArkodeParams::maxStepsPerCall",
               static_cast<double>(p.maxStepsPerCall), "> 0");
  std::ostringstream fixedRange;
  fixedRange.precision(10);
  fixedRange << "in [0, integrator.max_step = " << p.maxStep << "] s";
  requireParam(std::isfinite(p.fixedStep) && p.fixedStep >= 0.0 && p.fixedStep <= p.maxStep,
               "integrator.fixed_step", p.fixedStep, fixedRange.str());

  const std::string name = detail::withTablePrefix(p.table);
  const std::vector<std::string>& tables = availableTables();
  if (std::find(tables.begin(), tables.end(), name) == tables.end()) {
    std::ostringstream out;
    out << "integrator.table must be an explicit Butcher table with an embedding (got '" << p.table
        << "'); available:";
    for (const std::string& t : tables) out << ' ' << t;
    throw ConfigError(out.str());
  }
  impl_->tableName = name;
  impl_->order = detail::LoadedTable(name).table->q;

  if (SUNContext_Create(nullptr, &impl_->context) != 0 || impl_->context == nullptr) {
    throw IntegrationError("SUNContext_Create failed", 0.0);
  }
}

ArkodeIntegrator::~ArkodeIntegrator() = default;

std::vector<std::string> ArkodeIntegrator::availableTables() {
  static const std::vector<std::string> tables = detail::embeddedErkTables();
  return tables;
}

int ArkodeIntegrator::order() const { return impl_->order; }

void ArkodeIntegrator::reset() { impl_->needsReinit = true; }

void ArkodeIntegrator::setMessageSink(MessageSink sink) { impl_->messages = std::move(sink); }

void ArkodeIntegrator::landAt(double t) {
  impl_->landing = t;
  impl_->landingSet = false;
}

IntegratorStats ArkodeIntegrator::stats() const { return impl_->totals; }

std::string ArkodeIntegrator::describe() const {
  std::ostringstream out;
  out.precision(6);
  out << "arkode erk " << impl_->tableName << " (order " << impl_->order << ")";
  if (params_.fixedStep > 0.0) {
    out << " fixedStep=" << params_.fixedStep;
  } else {
    out << " rtol=" << params_.relativeTolerance << " atol=" << params_.absoluteTolerancePosition
        << "/" << params_.absoluteToleranceVelocity << "/" << params_.absoluteToleranceAux
        << " maxStep=" << params_.maxStep;
  }
  if (!params_.projectVectorOps) out << " stockVectorOps";
  return out.str();
}

AdvanceResult ArkodeIntegrator::advance(const Dynamics& dynamics, State& state, double tEnd,
                                        const EventDetector* events,
                                        observe::Observer* observer) {
  detail::checkAdvanceArguments(dynamics, state, tEnd);
  Impl& im = *impl_;
  AdvanceResult result;

  double pending = detail::nextSample(observer, state.time, false);
  while (pending <= state.time) {
    observer->observe(state);
    pending = detail::nextSample(observer, pending, true);
  }
  if (state.time >= tEnd) return result;

  im.dynamics = &dynamics;
  im.events = events;
  im.callbackError = nullptr;
  im.lastMessage.clear();
  bool fresh = false;
  try {
    fresh = im.prepare(params_, dynamics, state, events);
  } catch (...) {
    im.needsReinit = true;
    throw;
  }
  im.needsReinit = true;  // until this call succeeds

  // The work of this call, added to the totals however the call ends.
  const IntegratorStats before = im.counters();
  struct WorkRecorder {
    Impl& im;
    const IntegratorStats& before;
    IntegratorStats& work;
    ~WorkRecorder() {
      const IntegratorStats after = im.counters();
      work.steps = after.steps - before.steps;
      work.rhsEvaluations = after.rhsEvaluations - before.rhsEvaluations;
      work.rejectedSteps = after.rejectedSteps - before.rejectedSteps;
      detail::addWork(im.totals, work);
    }
  } recorder{im, before, result.work};

  // No stop time: ARKODE steps past the output times and interpolates (ARK_NORMAL), so the
  // output times (tEnd, samples, stopping roots) do not change its steps. Right after a
  // (re-)initialisation the first step is taken in ARK_ONE_STEP mode toward state.time +
  // max_step, so that ARKODE's first-step estimate (bounded by a tenth of the distance to
  // the output time) does not depend on the first output time either.
  bool firstStep = fresh && params_.initialStep == 0.0 && params_.fixedStep == 0.0;
  if (fresh) im.landingSet = false;  // ERKStepReset clears the stop time
  if (!im.landingSet && im.landing > im.currentTime(state.time)) {
    im.check(ERKStepSetStopTime(im.memory, im.landing), "ERKStepSetStopTime", state.time);
    im.landingSet = true;
  }
  while (true) {
    while (pending <= state.time) {
      observer->observe(state);
      pending = detail::nextSample(observer, pending, true);
    }
    if (state.time >= tEnd) break;

    const double tout = firstStep ? state.time + params_.maxStep : std::min(pending, tEnd);
    if (fresh && !firstStep &&
        tout - state.time < kTooCloseUlps * std::numeric_limits<double>::epsilon() *
                                std::max(std::abs(state.time), std::abs(tout))) {
      // ARKODE refuses to start toward a tout this close (ARK_TOO_CLOSE): a sample due there
      // is the state itself, and an end this close counts as reached.
      if (tout == pending) {
        observer->observe(state);
        pending = detail::nextSample(observer, pending, true);
        continue;
      }
      state.time = tEnd;
      break;
    }
    im.evolveStart = state.values;
    const double tStart = state.time;
    double tReturned = tStart;
    const int flag =
        ERKStepEvolve(im.memory, tout, im.y, &tReturned, firstStep ? ARK_ONE_STEP : ARK_NORMAL);
    if (flag < 0) {
      if (flag != ARK_TOO_MUCH_WORK && flag != ARK_TOO_MUCH_ACC) {
        // A failure inside a step returns the stage time with the solution of the last
        // accepted step (or rootfinding scratch): go back to where this call started.
        state.values = im.evolveStart;
        state.time = tStart;
      } else {
        state.time = tReturned;  // between steps: ARKODE's last accepted step
      }
      if (im.callbackError) {
        try {
          std::rethrow_exception(std::exchange(im.callbackError, nullptr));
        } catch (...) {
          detail::rethrowWithHint(kBlowUpHint);
        }
      }
      im.check(flag, "ERKStepEvolve", tReturned);
    }
    fresh = false;
    if (firstStep && flag != ARK_ROOT_RETURN) {
      // The output stays where it was; the samples and tEnd within the step come from the
      // dense output of the next calls.
      firstStep = false;
      state.values = im.evolveStart;
      im.restoreHeld(state);
      continue;
    }
    im.restoreHeld(state);  // the interpolant's held components: the step end's
    firstStep = false;
    state.time = tReturned;

    if (flag == ARK_ROOT_RETURN) {
      im.check(ERKStepGetRootInfo(im.memory, im.rootsFound.data()), "ERKStepGetRootInfo",
               state.time);
      bool stop = false;
      for (std::size_t k = 0; k < im.rootCount; ++k) {
        if (im.rootsFound[k] == 0) continue;
        result.events.push_back({state.time, k, im.rootsFound[k] > 0 ? +1 : -1});
        stop = stop || events->functions()[k].stopsAdvance;
      }
      if (stop) {
        while (pending <= state.time) {
          observer->observe(state);
          pending = detail::nextSample(observer, pending, true);
        }
        result.reason = StopReason::Event;
        break;
      }
    }
  }

  // ARKODE continues from its own step after a stopping root too: the next call looks for
  // the remaining roots of the same step.
  im.rememberLeft(state, dynamics, events);
  return result;
}

}  // namespace grainpile::integrate
