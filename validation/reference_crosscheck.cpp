/*
Case:        reference solutions for short pile runs, cross-checked by two independent codes
Question:    can a final state be computed to 1e-9 sigma, so that it serves as the reference
             of work_precision, and do two integrators with independent error control agree
             on it? Over what time does a trajectory stay predictable at all?
Reference:   GSL gsl_odeiv2 rk8pd (Prince-Dormand 8(7), gsl_odeiv2_driver, max-norm control)
             at rtol 1e-13 on the same System::accelerations, D_i = rtol (|y_i| + 1 mm or
             1 m/s); its own error is estimated from the rtol 1e-12 solution
Integrators: GSL rk8pd rtol 1e-13 and 1e-12; ARKODE VERNER_8_5_6 rtol 1e-14 and 1e-12,
             ARKODE FEHLBERG_13_7_8 rtol 1e-13 (atol = rtol x (1 mm, 1 m/s), max step 1e-4 s);
             model A with eta = 0.95 and the literal wall switch (model.wall_switch_speed =
             0): Verlet dt = 1e-9 s (reference) and 2e-9 s, GSL rk8pd rtol 1e-4, ARKODE
             DORMAND_PRINCE_7_4_5 rtol 1e-6;
             predictability: two Verlet runs (dt = 1e-7 s) from starts 1e-10 sigma apart
Problems:    touching lattice, tilt 15 deg, random velocities in [-0.02, 0.02] m/s per axis
             (seed 11), 2 ms: the 3 x 20 pile (20/19/20) and, in full mode, the 1196-grain
             pile (300/298/300/298); model A with eta = 0 (the exp-6 law alone), model B e = 1
             and e = 0.75 (velocity-dependent, force jump at first contact), model A with
             eta = 0.95 at the default wall switch speed (the C2 ramp); full mode adds model A
             with eta = 0.95 and the literal switch (3 x 20)
Metric:      max over grains of |r_i - r_i,ref| / sigma at 2 ms; predictability: the growth
             rate lambda of the twin distance d(t) (fit of ln d against t over t >= 1 ms,
             d < 1e-3 sigma; negative: nearby trajectories converge, the pile settles)
Pass if:     for A eta = 0, B e = 1, B e = 0.75, A eta = 0.95 (ramp) on each pile: |GSL(1e-12) - GSL(1e-13)| and
             |ARKODE Verner(1e-14) - GSL(1e-13)| are both < 1e-9 sigma. Why 1e-9: GSL bounds
             each component's local error per step by rtol (|y_i| + 1 mm), at 1e-13 and
             |x| <= 0.6 m at most 3e-11 sigma; over ~1e4-1e5 steps adding at random and
             amplified by e^{lambda T} ~ e^2 over 2 ms this gives a few 1e-10 sigma. ARKODE's
             WRMS norm averages the local error over the 4N components (one grain's error can
             exceed rtol by up to sqrt(4N) ~ 15-70), hence one decade tighter. Reported, not
             asserted: F78 (its error estimate misses errors at contact onsets), Verner at
             1e-12, model A with eta = 0.95 and the literal switch (no reference to 1e-9
             sigma is affordable: see README), the growth rates
Runtime:     quick about 6 s; full about 18 min on 2 shared cores (the 1196-grain GSL
             references dominate)
*/
#include <cmath>
#include <iostream>
#include <vector>

#include "gsl_reference.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "validation_support.hpp"

using namespace grainpile;
using namespace grainpile::validation;

namespace {

constexpr double kDuration = 2e-3;  ///< [s]

double maxVelocityDifference(const State& a, const State& b) {
  double worst = 0.0;
  for (long i = 0; i < long(a.grainCount); ++i)
    worst = std::max(worst, std::hypot(a.velX()[i] - b.velX()[i], a.velY()[i] - b.velY()[i]));
  return worst;
}

Problem pileProblem(const std::string& pileLabel, const std::vector<int>& layers,
                    const std::string& modelLabel, const ModelParams& params, double duration) {
  Problem p;
  p.name = "pile " + pileLabel + " " + modelLabel;
  p.model = params;
  p.pile = perturbedLattice(layers, 0.02, 11);
  p.tiltDeg = 15.0;
  p.duration = duration;
  return p;
}

/// Two Verlet runs from starts 1e-10 sigma apart (grain 0 moved along x); their distance d(t)
/// sampled every `every`. Returns lambda [1/s], the least-squares slope of ln d against t
/// over t >= 1 ms (past the first transient) while d < 1e-3 sigma (before saturation).
double divergenceRate(const Problem& problem, const model::System& system, double tEnd,
                      double every, Table& series, RunOutcome& cost) {
  integrate::SystemDynamics dynamics(system);
  integrate::VerletIntegrator a({1e-7}), b({1e-7});
  State sa = problem.pile.initial, sb = problem.pile.initial;
  sb.posX()[0] += 1e-10 * kSigma;
  std::vector<double> t, logD;
  const Stopwatch watch;
  const long samples = std::lround(tEnd / every);
  for (long k = 1; k <= samples; ++k) {
    const double tk = double(k) * every;
    a.advance(dynamics, sa, tk, nullptr, nullptr);
    b.advance(dynamics, sb, tk, nullptr, nullptr);
    const double d = maxPositionDifference(sa, sb);
    series.add({problem.name, fmt(tk, 6), fmt(d, 4)});
    if (tk >= 1e-3 && d < 1e-3) {
      t.push_back(tk);
      logD.push_back(std::log(d));
    }
  }
  cost.wallSeconds = watch.seconds();
  cost.work = a.stats();
  cost.work.steps += b.stats().steps;
  cost.work.rhsEvaluations += b.stats().rhsEvaluations;
  cost.final = sa;
  return t.size() >= 3 ? linearSlope(t, logD) : NAN;
}

}  // namespace

int main(int argc, char** argv) {
  return guardedMain([&] {
    const Options options = parseOptions(argc, argv, "reference_crosscheck");
    struct ModelCase {
      std::string label;
      ModelParams params;
    };
    // Model A with eta = 0.95 at the default wall switch speed: the C2 ramp leaves the force
    // continuous in velocity, so it is cross-checked like the others.
    const std::vector<ModelCase> models = {
        {"A eta=0", modelA(0.0)}, {"B e=1", modelB(1.0)}, {"B e=0.75", modelB(0.75)}, {"A eta=0.95", modelA(0.95)}};
    ModelParams literalSwitch = modelA(0.95);
    literalSwitch.wallSwitchSpeed = 0.0;
    struct PileCase {
      std::string label;
      std::vector<int> layers;
      double divergenceTime;
    };
    std::vector<PileCase> piles = {{"3x20", {20, 19, 20}, 0.02}};
    if (!options.quick) piles.push_back({"1196", {300, 298, 300, 298}, 0.01});

    Table table("reference_crosscheck: final positions at 2 ms (metric: max |r - r_ref| / sigma; "
                "dv_m_s: max |v - v_ref|)",
                {"problem", "integrator", "setting", "metric", "steps", "rhs_evals", "wall_s",
                 "rejected", "dv_m_s", "against", "role"});
    auto addRow = [&](const Problem& problem, const std::string& integrator,
                      const std::string& setting, const RunOutcome& r, const RunOutcome* ref,
                      const std::string& against, const std::string& role) -> double {
      if (r.failed) {
        table.add({problem.name, integrator, setting, "failed", fmtInt(r.work.steps),
                   fmtInt(r.work.rhsEvaluations), fmt(r.wallSeconds), fmtInt(r.work.rejectedSteps),
                   "-", against, role});
        std::cout << "  (" << r.failure << ")\n";
        return NAN;
      }
      const double metric = ref ? maxPositionDifference(r.final, ref->final) : NAN;
      table.add({problem.name, integrator, setting, ref ? fmt(metric) : "0",
                 fmtInt(r.work.steps), fmtInt(r.work.rhsEvaluations), fmt(r.wallSeconds),
                 fmtInt(r.work.rejectedSteps), ref ? fmt(maxVelocityDifference(r.final, ref->final)) : "0",
                 against, role});
      return metric;
    };
    auto arkode = [](const Problem& p, const model::System& s, const std::string& t, double rtol) {
      integrate::ArkodeIntegrator integrator(arkodeParams(t, rtol));
      return run(integrator, s, p.pile.initial, p.duration);
    };

    bool ok = true;
    std::vector<std::pair<std::string, std::string>> verdicts;
    for (const PileCase& pc : piles) {
      for (const ModelCase& mc : models) {
        const Problem problem = pileProblem(pc.label, pc.layers, mc.label, mc.params, kDuration);
        const auto system = problem.makeSystem();
        const RunOutcome ref = runGslRk8pd(*system, problem.pile.initial, kDuration, 1e-13);
        addRow(problem, "gsl rk8pd", "rtol=1e-13", ref, nullptr, "-", "reference");
        if (ref.failed) {
          ok = verdict(false, problem.name + ": the reference run failed");
          continue;
        }
        const double self = addRow(problem, "gsl rk8pd", "rtol=1e-12",
                                   runGslRk8pd(*system, problem.pile.initial, kDuration, 1e-12),
                                   &ref, "gsl 1e-13", "reference error (asserted)");
        const double cross = addRow(problem, "arkode VERNER_8_5_6", "rtol=1e-14",
                                    arkode(problem, *system, "VERNER_8_5_6", 1e-14), &ref,
                                    "gsl 1e-13", "cross-check (asserted)");
        addRow(problem, "arkode VERNER_8_5_6", "rtol=1e-12",
               arkode(problem, *system, "VERNER_8_5_6", 1e-12), &ref, "gsl 1e-13", "reported");
        addRow(problem, "arkode FEHLBERG_13_7_8", "rtol=1e-13",
               arkode(problem, *system, "FEHLBERG_13_7_8", 1e-13), &ref, "gsl 1e-13", "reported");
        const bool pass = self < 1e-9 && cross < 1e-9;
        ok &= pass;
        verdicts.push_back({problem.name + ": reference error " + fmt(self) +
                                " sigma, ARKODE Verner 1e-14 vs GSL " + fmt(cross) +
                                " sigma (both < 1e-9)",
                            pass ? "PASS" : "FAIL"});
      }
    }

    if (!options.quick) {
      // Model A with the literal eta switch: the error-controlled integrators grind (README),
      // so the reference is Verlet at a tiny step, and its error is only ~1e-7 sigma.
      const Problem problem = pileProblem("3x20", {20, 19, 20}, "A eta=0.95 literal switch", literalSwitch, kDuration);
      const auto system = problem.makeSystem();
      integrate::VerletIntegrator fine({1e-9}), coarser({2e-9});
      const RunOutcome ref = run(fine, *system, problem.pile.initial, kDuration);
      addRow(problem, "verlet", "dt=1e-09", ref, nullptr, "-", "reference");
      addRow(problem, "verlet", "dt=2e-09", run(coarser, *system, problem.pile.initial, kDuration),
             &ref, "verlet 1e-9", "reference error (reported)");
      addRow(problem, "gsl rk8pd", "rtol=1e-04",
             runGslRk8pd(*system, problem.pile.initial, kDuration, 1e-4), &ref, "verlet 1e-9",
             "reported");
      addRow(problem, "arkode DORMAND_PRINCE_7_4_5", "rtol=1e-06",
             arkode(problem, *system, "DORMAND_PRINCE_7_4_5", 1e-6), &ref, "verlet 1e-9",
             "reported");
    }

    // Predictability: how fast two nearby trajectories separate.
    Table growth("reference_crosscheck: growth of a 1e-10 sigma difference between two Verlet "
                 "runs, dt = 1e-7 s (metric: lambda [1/s])",
                 {"problem", "integrator", "setting", "metric", "steps", "rhs_evals", "wall_s",
                  "amplification_2ms", "time_to_1e9_s"});
    Table series("reference_crosscheck: twin distance d(t) / sigma", {"problem", "t_s", "d_sigma"},
                 false);
    std::vector<ModelCase> divergenceModels = models;
    if (!options.quick) divergenceModels.push_back({"A eta=0.95 literal switch", literalSwitch});
    for (const PileCase& pc : piles) {
      for (const ModelCase& mc : divergenceModels) {
        if (pc.label != "3x20" && mc.label.rfind("A eta=0.95", 0) == 0) continue;
        const Problem problem = pileProblem(pc.label, pc.layers, mc.label, mc.params, pc.divergenceTime);
        const auto system = problem.makeSystem();
        RunOutcome cost;
        const double lambda = divergenceRate(problem, *system, pc.divergenceTime, 2.5e-4, series, cost);
        growth.add({problem.name, "verlet twins", "dt=1e-07", fmt(lambda), fmtInt(cost.work.steps),
                    fmtInt(cost.work.rhsEvaluations), fmt(cost.wallSeconds),
                    fmt(std::exp(lambda * kDuration)), lambda > 0 ? fmt(std::log(1e9) / lambda) : "never"});
      }
    }

    std::cout << "\n";
    for (const auto& [text, result] : verdicts) std::cout << result << ": " << text << "\n";
    table.writeCsv(options.outDir, "reference_crosscheck.csv");
    growth.writeCsv(options.outDir, "reference_growth.csv");
    series.writeCsv(options.outDir, "reference_growth_series.csv");
    return ok ? 0 : 1;
  });
}
