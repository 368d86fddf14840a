/*
Case:        energy conservation without dissipation: symplectic Verlet against explicit RK
Question:    with every dissipation off, does Verlet's energy error stay bounded (an
             oscillation of amplitude ~ dt^2) while ARKODE's explicit Runge-Kutta tables drift
             secularly, and how large is each over the run?
Reference:   exact conservation, E(t) = E(0) (ForceEngine::totalEnergy: kinetic, pair, wall,
             base and gravitational energy)
Integrators: Verlet dt = 5e-7, 1e-6, 2e-6, 5e-6 s; ARKODE BOGACKI_SHAMPINE_4_2_3 rtol 1e-6,
             DORMAND_PRINCE_7_4_5 rtol 1e-6 and 1e-8, FEHLBERG_13_7_8 rtol 1e-8
             (atol = rtol x (1 mm, 1 m/s))
Problems:    model A with eta = 0 and model B with e = 1, eta = 0; touching lattice with
             random velocities in [-0.02, 0.02] m/s, tilt 15 deg; 1 s on the 4 x 40 pile
             (40/39/40/39 grains, the quick preset's size) in full mode, 0.1 s on the 3 x 20
             pile in quick mode; E sampled every 1 ms (quick: 0.5 ms)
Metric:      |E(t) - E(0)| / K(0), K(0) the initial kinetic energy: its maximum, the slope of a
             least-squares line through it against t [1/s], and the growth ratio, the mean of
             |E - E0| over the last quarter of the run over its mean over the second quarter
             (about 1 for a bounded oscillation, about 7/3 for a linear drift from zero)
Pass if:     every run completes; for model B Verlet's max |E - E0| / K0 scales as dt^2
             (order fitted over dt = 5e-7, 1e-6, 2e-6 s within 0.3 of 2) and stays < 1e-2
             (model A's order is reported only: it is sensitive to round-off); model B
             (Hertz, a force with a
             continuous derivative): Verlet's growth ratio < 1.5 (bounded). Reported, not
             asserted: model A's Verlet growth ratio (the exp-6 force has a kink at
             d = sigma, outside the smoothness the bounded-error argument needs) and every
             RK drift (the slope and growth ratio are the finding)
Runtime:     quick about 4 s; full about 1.5 to 3.5 min (machine load)
*/
#include <cmath>
#include <iostream>
#include <memory>
#include <vector>

#include "grainpile/core/error.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "validation_support.hpp"

using namespace grainpile;
using namespace grainpile::validation;

namespace {

struct Series {
  std::vector<double> t, relError;  ///< |E - E0| / K0
};

/// Advances to each sample time in turn (Verlet lands on its step grid; ARKODE stops there).
RunOutcome sampledRun(integrate::Integrator& integrator, const model::System& system,
                      const State& initial, double duration, double every, Series& series) {
  engine::ForceEngine engine(system);
  integrate::SystemDynamics dynamics(engine);
  RunOutcome out;
  out.final = initial;
  const double e0 = engine.totalEnergy(initial.data());
  const double k0 = system.kineticEnergy(initial.data());
  const Stopwatch watch;
  const long samples = std::lround(duration / every);
  try {
    for (long k = 1; k <= samples; ++k) {
      integrator.advance(dynamics, out.final, double(k) * every, nullptr, nullptr);
      series.t.push_back(out.final.time);
      series.relError.push_back(std::fabs(engine.totalEnergy(out.final.data()) - e0) / k0);
    }
  } catch (const Error& e) {
    out.failed = true;
    out.failure = e.what();
  }
  out.wallSeconds = watch.seconds();
  out.work = integrator.stats();
  return out;
}

double meanOver(const Series& s, double from, double to) {
  double sum = 0;
  int count = 0;
  for (std::size_t k = 0; k < s.t.size(); ++k) {
    if (s.t[k] > from && s.t[k] <= to) sum += s.relError[k], ++count;
  }
  return count ? sum / count : NAN;
}

}  // namespace

int main(int argc, char** argv) {
  return guardedMain([&] {
    const Options options = parseOptions(argc, argv, "energy_drift");
    const double duration = options.quick ? 0.1 : 1.0;
    const double every = options.quick ? 5e-4 : 1e-3;
    const std::vector<int> layers =
        options.quick ? std::vector<int>{20, 19, 20} : std::vector<int>{40, 39, 40, 39};
    const std::string pileLabel = options.quick ? "pile 3x20" : "pile 4x40";

    struct Config {
      std::string integrator, setting;
      std::function<std::unique_ptr<integrate::Integrator>()> make;
      bool verlet;
    };
    std::vector<Config> configs;
    for (double dt : {5e-7, 1e-6, 2e-6, 5e-6})
      configs.push_back({"verlet", "dt=" + fmt(dt),
                         [dt] { return std::make_unique<integrate::VerletIntegrator>(integrate::VerletParams{dt}); },
                         true});
    struct Ark {
      std::string table;
      double rtol;
    };
    for (const Ark& a : {Ark{"BOGACKI_SHAMPINE_4_2_3", 1e-6}, Ark{"DORMAND_PRINCE_7_4_5", 1e-6},
                         Ark{"DORMAND_PRINCE_7_4_5", 1e-8}, Ark{"FEHLBERG_13_7_8", 1e-8}})
      configs.push_back({"arkode " + a.table, "rtol=" + fmt(a.rtol),
                         [a] { return std::make_unique<integrate::ArkodeIntegrator>(arkodeParams(a.table, a.rtol)); },
                         false});

    Table table("energy_drift: |E - E0| / K0 without dissipation (metric: max over the run)",
                {"problem", "integrator", "setting", "metric", "steps", "rhs_evals", "wall_s",
                 "slope_per_s", "growth_ratio", "mean_last_quarter"});
    Table series("energy_drift series: |E - E0| / K0 against t", {"problem", "integrator", "setting", "t_s", "rel_error"}, false);
    bool ok = true;
    std::vector<std::string> verdicts;
    for (const auto& [label, params] :
         std::vector<std::pair<std::string, ModelParams>>{{"A eta=0", modelA(0.0)}, {"B e=1", modelB(1.0)}}) {
      Problem problem;
      problem.name = pileLabel + " " + label;
      problem.model = params;
      problem.pile = perturbedLattice(layers, 0.02, 11);
      problem.tiltDeg = 15.0;
      problem.duration = duration;
      const auto system = problem.makeSystem();
      std::vector<double> verletSteps, verletWorst;
      for (const Config& c : configs) {
        auto integrator = c.make();
        Series s;
        const RunOutcome r = sampledRun(*integrator, *system, problem.pile.initial, duration, every, s);
        if (r.failed) {
          table.add({problem.name, c.integrator, c.setting, "failed: " + r.failure});
          ok = false;
          continue;
        }
        double worst = 0;
        for (double e : s.relError) worst = std::max(worst, e);
        const double slope = linearSlope(s.t, s.relError);
        const double last = meanOver(s, 0.75 * duration, duration);
        const double growth = last / meanOver(s, 0.25 * duration, 0.5 * duration);
        table.add({problem.name, c.integrator, c.setting, fmt(worst), fmtInt(r.work.steps),
                   fmtInt(r.work.rhsEvaluations), fmt(r.wallSeconds), fmt(slope), fmt(growth),
                   fmt(last)});
        for (std::size_t k = 0; k < s.t.size(); ++k)
          series.add({problem.name, c.integrator, c.setting, fmt(s.t[k], 6), fmt(s.relError[k], 4)});
        if (c.verlet) {
          verletSteps.push_back(std::stod(c.setting.substr(3)));
          verletWorst.push_back(worst);
          const bool bounded = growth < 1.5;
          const bool asserted = params.type == ModelType::B;
          if (asserted) ok &= bounded && worst < 1e-2;
          verdicts.push_back(std::string(asserted ? (bounded && worst < 1e-2 ? "PASS" : "FAIL") : "REPORT") +
                             ": " + problem.name + " verlet " + c.setting + ": growth ratio " +
                             fmt(growth) + (bounded ? " < 1.5" : " >= 1.5") + ", max " + fmt(worst));
        }
      }
      // The order from the three smallest steps: at 5e-6 s model A's stiffest (exp-6)
      // collisions are outside the asymptotic range.
      const double order = logLogSlope({verletSteps.begin(), verletSteps.begin() + 3},
                                       {verletWorst.begin(), verletWorst.begin() + 3});
      const bool orderOk = std::fabs(order - 2.0) <= 0.3;
      // Model A's order is reported, not asserted: its max |E - E0| wanders (the exp-6 force
      // has a kink at d = sigma) and the fitted order moved from 1.87 to 1.21 when only the
      // round-off of the force sums changed; the unit test of tests/unit/model measures it
      // on the rms error instead.
      const bool orderAsserted = params.type == ModelType::B;
      if (orderAsserted) ok &= orderOk;
      verdicts.push_back(std::string(!orderAsserted ? "REPORT" : orderOk ? "PASS" : "FAIL") + ": " + problem.name +
                         " verlet energy error ~ dt^" + fmt(order) + " (within 0.3 of 2)");
    }
    std::cout << "\n";
    for (const std::string& v : verdicts) std::cout << v << "\n";
    table.writeCsv(options.outDir, "energy_drift.csv");
    series.writeCsv(options.outDir, "energy_drift_series.csv");
    return ok ? 0 : 1;
  });
}
