#include "gsl_reference.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <exception>
#include <string>
#include <vector>

#include "grainpile/core/error.hpp"
#include "grainpile/engine/force_engine.hpp"

namespace grainpile::validation {

namespace {

struct RhsContext {
  engine::ForceEngine* engine;
  std::size_t grains;
  std::size_t evaluations = 0;
  std::exception_ptr error;
};

/// dy/dt = (vx, vy, ax, ay); no exception crosses into GSL.
int rhs(double t, const double y[], double dydt[], void* params) {
  auto* ctx = static_cast<RhsContext*>(params);
  ++ctx->evaluations;
  const std::size_t n2 = 2 * ctx->grains;
  try {
    for (std::size_t k = 0; k < n2; ++k) dydt[k] = y[n2 + k];
    ctx->engine->accelerations(t, y, dydt + n2);
  } catch (...) {
    ctx->error = std::current_exception();
    return GSL_EBADFUNC;
  }
  return GSL_SUCCESS;
}

struct DriverDeleter {
  void operator()(gsl_odeiv2_driver* d) const { gsl_odeiv2_driver_free(d); }
};

}  // namespace

RunOutcome runGslRk8pd(const model::System& system, const State& initial, double tEnd,
                       double rtol, double maxStep) {
  gsl_set_error_handler_off();  // failures come back as status codes
  const std::size_t n = initial.grainCount;
  engine::ForceEngine engine(system);
  RhsContext ctx{&engine, n, 0, nullptr};
  gsl_odeiv2_system sys{&rhs, nullptr, 4 * n, &ctx};
  std::vector<double> scale(4 * n, 1e-3);  // 1 mm for positions
  std::fill(scale.begin() + long(2 * n), scale.end(), 1.0);  // 1 m/s for velocities
  const double firstStep = 1e-7;
  std::unique_ptr<gsl_odeiv2_driver, DriverDeleter> driver(gsl_odeiv2_driver_alloc_scaled_new(
      &sys, gsl_odeiv2_step_rk8pd, firstStep, rtol, rtol, 1.0, 0.0, scale.data()));
  if (!driver) throw Error("gsl_odeiv2_driver_alloc_scaled_new failed");
  gsl_odeiv2_driver_set_hmax(driver.get(), maxStep);

  RunOutcome out;
  out.final = initial;
  out.final.values.resize(4 * n);
  out.final.auxCount = 0;
  double t = initial.time;
  const Stopwatch watch;
  const int status = gsl_odeiv2_driver_apply(driver.get(), &t, tEnd, out.final.data());
  out.wallSeconds = watch.seconds();
  out.final.time = t;
  out.work.steps = driver->n;
  out.work.rejectedSteps = driver->e->failed_steps;
  out.work.rhsEvaluations = ctx.evaluations;
  if (ctx.error) {
    out.failed = true;
    try {
      std::rethrow_exception(ctx.error);
    } catch (const std::exception& e) {
      out.failure = e.what();
    }
  } else if (status != GSL_SUCCESS) {
    out.failed = true;
    out.failure = std::string("gsl_odeiv2_driver_apply failed: ") + gsl_strerror(status);
  }
  return out;
}

}  // namespace grainpile::validation
