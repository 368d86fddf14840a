// ARKODE with the project's vector operations against SUNDIALS' stock serial ones.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "grainpile/model/pile.hpp"
#include "grainpile/model/system.hpp"
#include "integrate/vector_ops.hpp"
#include "test_problems.hpp"

using namespace grainpile;
using namespace grainpile::integrate;

namespace {

/// A jostled, moving model B pile: contacts with the base, the walls and between grains.
struct MovingPile {
  MovingPile() : pile(makePile()), system(params(), pile) { system.setTilt(0.3); }
  static model::Pile makePile() {
    PileParams p;
    p.layerCounts = {12, 11, 12};
    p.displacementAmplitude = 4e-6;
    p.velocityAmplitude = 0.05;
    p.maxInitialOverlap = 0.2;
    p.seed = 9;
    return model::buildPile(p, GrainParams{});
  }
  static ModelParams params() {
    ModelParams p;
    p.type = ModelType::B;
    p.wallEta = 0.5;
    return p;
  }
  model::Pile pile;
  model::System system;
};

struct Run {
  State state;
  IntegratorStats work;
};

/// Each run on a fresh System: the force sums follow the neighbour list, which depends on
/// where it was last built, so a shared System would make the runs differ in the last bits.
Run run(ArkodeParams p, bool projectOps, double tEnd) {
  const MovingPile mp;
  p.projectVectorOps = projectOps;
  ArkodeIntegrator arkode(p);
  SystemDynamics dyn(mp.system);
  Run r{mp.pile.initial, {}};
  // Several advances: resumes and the stop-time landing go through the vector operations too.
  for (int k = 1; k <= 4; ++k) arkode.advance(dyn, r.state, tEnd * k / 4, nullptr, nullptr);
  r.work = arkode.stats();
  return r;
}

const char* const kTables[] = {"BOGACKI_SHAMPINE_4_2_3", "DORMAND_PRINCE_7_4_5", "VERNER_8_5_6"};

}  // namespace

TEST_CASE("At a fixed step the project's vector operations give ARKODE's stock results bitwise",
          "[integrate]") {
  // Without error control no norm decides anything; every other operation rounds as the
  // stock one does, so the trajectories must agree to the last bit.
  for (const char* table : kTables) {
    INFO(table);
    ArkodeParams p;
    p.table = table;
    p.fixedStep = 2e-6;
    const Run stock = run(p, false, 4e-4);
    const Run project = run(p, true, 4e-4);
    CHECK(stock.work.steps == project.work.steps);
    CHECK(stock.state.time == project.state.time);
    CHECK(stock.state.values == project.state.values);
  }
}

TEST_CASE("The project's norms equal the stock ones to rounding, its weights bitwise",
          "[integrate]") {
  // Partial sums instead of one index-order sum: the norms differ from the stock ones in
  // the last bits only. The error weights and every element-wise operation round as the
  // stock ones do.
  SUNContext context = nullptr;
  REQUIRE(SUNContext_Create(nullptr, &context) == 0);
  for (sunindextype n : {1, 15, 16, 17, 1001, 4784}) {
    INFO("length " << n);
    N_Vector x = N_VNew_Serial(n, context), w = N_VNew_Serial(n, context);
    N_Vector id = N_VNew_Serial(n, context), a = N_VNew_Serial(n, context);
    double *xd = N_VGetArrayPointer(x), *wd = N_VGetArrayPointer(w);
    double *idd = N_VGetArrayPointer(id), *ad = N_VGetArrayPointer(a);
    for (sunindextype i = 0; i < n; ++i) {
      xd[i] = std::sin(0.37 * double(i) + 0.1) * std::pow(10.0, double(i % 7) - 3.0);
      wd[i] = 1.0 + 0.5 * std::cos(1.3 * double(i));
      idd[i] = i % 3 == 0 ? 0.0 : 1.0;
      ad[i] = i % 2 == 0 ? 1e-9 : 1e-7;
    }
    const double stock = N_VWrmsNorm_Serial(x, w);
    const double stockMasked = N_VWrmsNormMask_Serial(x, w, id);
    N_Vector y = N_VClone(x);  // a clone carries the project's operations once installed
    detail::installVectorOps(y);
    std::copy(xd, xd + n, N_VGetArrayPointer(y));
    const double project = N_VWrmsNorm(y, w);
    const double projectMasked = N_VWrmsNormMask(y, w, id);
    CHECK(std::abs(project - stock) <= 4e-16 * std::sqrt(double(n)) * stock);
    CHECK(std::abs(projectMasked - stockMasked) <= 4e-16 * std::sqrt(double(n)) * stockMasked);
    if (n > 1) CHECK(projectMasked < project);  // the mask drops elements

    // Error weights 1 / (rtol |y| + atol): the stock chain of ARKODE's own weight function.
    N_Vector stockW = N_VClone(x), projectW = N_VClone(x);
    N_VAbs_Serial(x, stockW);
    N_VLinearSum_Serial(1e-6, stockW, 1.0, a, stockW);
    N_VInv_Serial(stockW, stockW);
    REQUIRE(detail::errorWeights(1e-6, x, ad, projectW));
    const double* sw = N_VGetArrayPointer(stockW);
    const double* pw = N_VGetArrayPointer(projectW);
    CHECK(std::vector<double>(sw, sw + n) == std::vector<double>(pw, pw + n));
    ad[n - 1] = -1.0;  // a weight that is not positive is refused
    CHECK_FALSE(detail::errorWeights(0.0, x, ad, projectW));
    for (N_Vector v : {x, w, id, a, y, stockW, projectW}) N_VDestroy(v);
  }
  SUNContext_Free(&context);
}

TEST_CASE("With error control the project's vector operations follow the stock trajectories",
          "[integrate]") {
  // The norms round differently (above), so a step-size decision on a knife edge may go
  // the other way; the trajectories then agree to the tolerance, not bitwise. Runs with the
  // project's operations are bitwise reproducible.
  // A moving pile (contacts switching on and off amplify any difference) and damped
  // oscillators of unequal masses with auxiliary components (4 x 61 + 2 = 246 values).
  for (const char* table : kTables) {
    INFO(table);
    ArkodeParams p;
    p.table = table;
    p.relativeTolerance = 1e-6;
    const Run stock = run(p, false, 1e-3);
    const Run project = run(p, true, 1e-3);
    const Run again = run(p, true, 1e-3);
    REQUIRE(stock.work.steps > 20);
    CHECK(again.state.values == project.state.values);
    CHECK(again.work.steps == project.work.steps);
    CHECK(std::abs(double(stock.work.steps) - double(project.work.steps)) <=
          0.05 * double(stock.work.steps) + 2.0);
    CHECK(project.state.time == stock.state.time);
    const std::size_t n = project.state.grainCount;
    for (std::size_t i = 0; i < 2 * n; ++i) {  // positions [m]: grains of 1 mm
      CHECK(std::abs(project.state.values[i] - stock.state.values[i]) < 1e-8);
    }
  }
  std::vector<double> masses;
  for (int i = 0; i < 61; ++i) masses.push_back(1.0 + 0.05 * i);
  const testing::Oscillators problem(masses, 3.0, 0.1, true);
  for (const char* table : kTables) {
    INFO(table << ", oscillators");
    std::vector<State> states;
    std::vector<IntegratorStats> work;
    for (bool projectOps : {false, true}) {
      ArkodeParams p;
      p.table = table;
      p.relativeTolerance = 1e-8;
      p.absoluteTolerancePosition = p.absoluteToleranceVelocity = p.absoluteToleranceAux = 1e-10;
      p.maxStep = 1.0;
      p.projectVectorOps = projectOps;
      ArkodeIntegrator arkode(p);
      State s = problem.initialState();
      for (int k = 1; k <= 4; ++k) arkode.advance(problem, s, 2.5 * k, nullptr, nullptr);
      states.push_back(s);
      work.push_back(arkode.stats());
    }
    REQUIRE(work[0].steps > 50);
    CHECK(std::abs(double(work[0].steps) - double(work[1].steps)) <= 0.02 * double(work[0].steps) + 1.0);
    const State exact = problem.exact(problem.initialState(), 10.0);
    const double stockError = testing::maxError(states[0], exact);
    CHECK(testing::maxError(states[1], exact) < 2.0 * stockError + 1e-12);
    CHECK(testing::maxError(states[1], states[0]) < 1e-6);
  }
}
