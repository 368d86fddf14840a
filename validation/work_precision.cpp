/*
Case:        work-precision of the integrators, and their measured orders of convergence
Question:    what final-state accuracy does each integrator buy per force evaluation and per
             second of wall time on a short pile run, and does each converge at its order?
Reference:   GSL rk8pd (gsl_reference.hpp) at rtol 1e-13 (3 x 20 pile, chain) or 1e-12
             (1196 grains), validated by reference_crosscheck to < 1e-10 sigma (model A with
             eta = 0.95 at the default wall switch speed too: its C2 ramp leaves the force
             continuous in velocity); model A eta = 0.95 with the literal switch
             (model.wall_switch_speed = 0): Verlet dt = 1e-9 s (its own error about 1e-7 sigma)
Integrators: Verlet dt = 1e-5 ... 1e-8 s (chain: 1.6e-5 ... 1.25e-7 s in steps of sqrt 2);
             ARKODE BOGACKI_SHAMPINE_4_2_3,
             DORMAND_PRINCE_7_4_5, VERNER_8_5_6, FEHLBERG_13_7_8 at rtol = 1e-3 ... 1e-10
             (model C: Verlet 1e-5 ... 3e-8 s, rtol 1e-3 ... 1e-9, against Verlet at 1e-9 s)
             (atol = rtol x (1 mm, 1 m/s)); each table also at fixed steps h (error control
             off) for the orders (chain: h = 4e-4 ... 1e-6 s in steps of sqrt 2; pile:
             1.6e-5 s halved 5 times). Quick mode: fewer pile points, the 3 x 20 pile only
Problems:    pile: touching lattice, tilt 15 deg, random velocities in [-0.02, 0.02] m/s,
             2 ms (within the predictability time of reference_crosscheck), 3 x 20 pile and
             (full) 1196 grains; model A eta = 0, model B e = 1, model B e = 0.75, model A
             eta = 0.95 (default switch speed), (full, 3 x 20) model A eta = 0.95 with
             the literal switch, and (3 x 20) model C at mu 0.3, e 0.75.
             smooth chain: 20 grains in a row between the walls compressed to 0.97 sigma,
             gravity off, random x velocities in [-0.1, 0.1] m/s, 5 ms: no contact opens or
             closes, every force is analytic along the path; model A eta = 0, model B e = 1,
             model B e = 0.75 (a smooth velocity-dependent force). Over 2 ms the errors of
             the 8th-order table reach round-off before the asymptotic range (F78 then
             showed 8.3 on B e = 0.75); 5 ms lifts them above it
Metric:      max over grains of |r_i - r_i,ref| / sigma at the end; observed order = slope of
             log(error) against log(h): chain, the 4 smallest h with error in [3e-13, 1e-6]
             sigma (the asymptotic end above round-off, ~2e-14 sigma); pile, every point with
             error in [1e-9, 1e-3] sigma (above the reference's error; [1e-6, 1e-2] for
             the literal switch)
Pass if:     on the smooth chain every method's observed order is within 0.3 of its
             theoretical order (Verlet 2; tables 3, 5, 6, 8). On the pile the orders are
             reported, not asserted: Hertz delta^{3/2} onsets, the exp-6 force's kink at
             d = sigma, the dashpot's jump at first contact and the wall's literal eta
             switch limit the smoothness, and the observed order may fall below q
Runtime:     quick about 6 s; full 4 to 7 min on 2 shared cores
*/
#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <memory>
#include <vector>

#include "gsl_reference.hpp"
#include "grainpile/core/error.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "validation_support.hpp"

using namespace grainpile;
using namespace grainpile::validation;

namespace {

const std::vector<std::string> kTables = {"BOGACKI_SHAMPINE_4_2_3", "DORMAND_PRINCE_7_4_5",
                                          "VERNER_8_5_6", "FEHLBERG_13_7_8"};

/// One run of a sweep.
struct Point {
  double param;  ///< dt, h or rtol
  double error;  ///< vs the reference [sigma]; NaN if failed
};

struct OrderRow {
  std::string problem, method;
  int theory;
  double measured;
  std::string used;
  bool asserted;
};

/// Slope of log error vs log param over the points with error in [lo, hi]; with tail > 0 only
/// the tail points of smallest param among them (the asymptotic end of the sweep).
double fitOrder(const std::vector<Point>& points, double lo, double hi, const std::string& name,
                std::string& used, std::size_t tail = 0) {
  std::vector<Point> sorted = points;
  std::sort(sorted.begin(), sorted.end(), [](const Point& a, const Point& b) { return a.param < b.param; });
  std::vector<double> x, y;
  for (const Point& p : sorted) {
    if (std::isfinite(p.error) && p.error >= lo && p.error <= hi && (tail == 0 || x.size() < tail)) {
      x.push_back(p.param);
      y.push_back(p.error);
    }
  }
  if (x.size() < 3) {
    used = fmtInt(x.size()) + " points in range";
    return NAN;
  }
  used = name + " " + fmt(*std::min_element(x.begin(), x.end()), 2) + ".." +
         fmt(*std::max_element(x.begin(), x.end()), 2) + " (" + fmtInt(x.size()) + " pts)";
  return logLogSlope(x, y);
}

/// first, first / r, first / r^2, ... (count values).
std::vector<double> steps(double first, double r, int count) {
  std::vector<double> v;
  for (int k = 0; k < count; ++k) v.push_back(first / std::pow(r, k));
  return v;
}
std::vector<double> halving(double first, int count) { return steps(first, 2.0, count); }
std::vector<double> decades(double first, double last) {
  std::vector<double> v;
  for (double x = first; x >= last * (1 - 1e-9); x /= 10) v.push_back(x);
  return v;
}

/// A problem with its sweeps.
struct Study {
  Problem problem;
  std::function<RunOutcome(const model::System&)> reference;
  std::string referenceName;
  std::vector<double> verletSteps, rtols, fixedSteps;
  double fitLo, fitHi;
  std::size_t fitTail;  ///< fit only this many smallest-h points in range (0: all)
  bool asserted;
};

class Runner {
 public:
  explicit Runner(Table& runs) : runs_(runs) {}

  void runStudy(const Study& study, std::vector<OrderRow>& orders) {
    const Problem& problem = study.problem;
    const auto system = problem.makeSystem();
    const RunOutcome ref = study.reference(*system);
    if (ref.failed) throw Error("reference run failed for " + problem.name + ": " + ref.failure);
    runs_.add({problem.name, study.referenceName, "reference", "0", fmtInt(ref.work.steps),
               fmtInt(ref.work.rhsEvaluations), fmt(ref.wallSeconds),
               fmtInt(ref.work.rejectedSteps), "reference", "0"});
    std::string used;
    std::vector<Point> verlet;
    for (double dt : study.verletSteps) {
      integrate::VerletIntegrator v({dt});
      verlet.push_back(point(problem, *system, ref.final, v, "verlet", "dt", dt));
    }
    if (!verlet.empty()) {
      const double q = fitOrder(verlet, study.fitLo, study.fitHi, "dt", used, study.fitTail);
      orders.push_back({problem.name, "verlet", 2, q, used, study.asserted});
    }
    for (const std::string& table : kTables) {
      const int order = integrate::ArkodeIntegrator(arkodeParams(table, 1e-6)).order();
      std::vector<Point> adaptive, fixed;
      for (double rtol : study.rtols) {
        integrate::ArkodeIntegrator ark(arkodeParams(table, rtol));
        adaptive.push_back(point(problem, *system, ref.final, ark, "arkode " + table, "rtol", rtol));
      }
      if (!adaptive.empty()) {
        const double slope = fitOrder(adaptive, study.fitLo, 1e-1, "rtol", used);
        orders.push_back({problem.name, table + " (error vs rtol)", 1, slope, used, false});
      }
      for (double h : study.fixedSteps) {
        integrate::ArkodeIntegrator ark(arkodeParams(table, 1e-6, h));
        fixed.push_back(point(problem, *system, ref.final, ark, "arkode " + table, "h", h));
      }
      if (!fixed.empty()) {
        const double q = fitOrder(fixed, study.fitLo, study.fitHi, "h", used, study.fitTail);
        orders.push_back({problem.name, table, order, q, used, study.asserted});
      }
    }
  }

 private:
  Point point(const Problem& problem, const model::System& system, const State& ref,
              integrate::Integrator& integrator, const std::string& method,
              const std::string& sweep, double param) {
    const RunOutcome r = run(integrator, system, problem.pile.initial, problem.duration);
    const double error = r.failed ? NAN : maxPositionDifference(r.final, ref);
    runs_.add({problem.name, method, sweep + "=" + fmt(param, 3), r.failed ? "failed" : fmt(error),
               fmtInt(r.work.steps), fmtInt(r.work.rhsEvaluations), fmt(r.wallSeconds),
               fmtInt(r.work.rejectedSteps), sweep, fmt(param, 6)});
    if (r.failed) std::cout << "  (" << r.failure << ")\n";
    return {param, error};
  }

  Table& runs_;
};

}  // namespace

int main(int argc, char** argv) {
  return guardedMain([&] {
    const Options options = parseOptions(argc, argv, "work_precision");
    const bool full = !options.quick;
    constexpr double kDuration = 2e-3;

    std::vector<Study> studies;
    // The smooth chain: orders asserted. Steps from where the error leaves the asymptotic
    // range down to round-off; the fit keeps the points in [3e-13, 1e-4] sigma.
    const std::vector<std::pair<std::string, ModelParams>> chainModels = {
        {"A eta=0", modelA(0.0)}, {"B e=1", modelB(1.0)}, {"B e=0.75", modelB(0.75)}};
    for (const auto& [label, params] : chainModels) {
      Study s;
      s.problem = compressedChain(params, 20, 0.03, 0.1, 5, 5e-3);
      s.problem.name = "chain " + label;
      s.reference = [p = s.problem](const model::System& sys) {
        return runGslRk8pd(sys, p.pile.initial, p.duration, 1e-13);
      };
      s.referenceName = "gsl rk8pd rtol=1e-13";
      s.verletSteps = steps(1.6e-5, std::sqrt(2.0), 15);
      s.fixedSteps = steps(4e-4, std::sqrt(2.0), 19);
      s.fitLo = 3e-13;
      s.fitHi = 1e-6;
      s.fitTail = 4;
      s.asserted = true;
      studies.push_back(s);
    }

    // The pile: work-precision, orders reported.
    struct PileSize {
      std::string label;
      std::vector<int> layers;
      double referenceRtol;
    };
    std::vector<PileSize> sizes = {{"3x20", {20, 19, 20}, 1e-13}};
    if (full) sizes.push_back({"1196", {300, 298, 300, 298}, 1e-12});
    // Model A with eta = 0.95 at the default wall switch speed (the C2 ramp of
    // docs/physics.md "Walls"): the force is continuous in velocity, so GSL converges.
    const std::vector<std::pair<std::string, ModelParams>> pileModels = {
        {"A eta=0", modelA(0.0)}, {"B e=1", modelB(1.0)}, {"B e=0.75", modelB(0.75)}, {"A eta=0.95", modelA(0.95)}};
    for (const PileSize& size : sizes) {
      for (const auto& [label, params] : pileModels) {
        Study s;
        s.problem.name = "pile " + size.label + " " + label;
        s.problem.model = params;
        s.problem.pile = perturbedLattice(size.layers, 0.02, 11);
        s.problem.tiltDeg = 15.0;
        s.problem.duration = kDuration;
        const double rtol = size.referenceRtol;
        s.reference = [p = s.problem, rtol](const model::System& sys) {
          return runGslRk8pd(sys, p.pile.initial, p.duration, rtol);
        };
        s.referenceName = "gsl rk8pd rtol=" + fmt(rtol);
        s.verletSteps = full ? std::vector<double>{1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8}
                             : std::vector<double>{1e-5, 1e-6, 1e-7, 1e-8};
        s.rtols = full ? decades(1e-3, 1e-10) : std::vector<double>{1e-4, 1e-6, 1e-8};
        s.fixedSteps = halving(1.6e-5, full ? 6 : 3);
        s.fitLo = 1e-9;
        s.fitHi = 1e-3;
        s.fitTail = 0;
        s.asserted = false;
        studies.push_back(s);
      }
    }
    if (full) {
      // Model A with the literal eta switch (model.wall_switch_speed = 0): error control
      // grinds (cost ~ 1/rtol), so the sweeps stop at rtol 1e-7, and the reference is
      // Verlet at 1e-9 s.
      Study s;
      s.problem.name = "pile 3x20 A eta=0.95 literal switch";
      s.problem.model = modelA(0.95);
      s.problem.model.wallSwitchSpeed = 0.0;
      s.problem.pile = perturbedLattice({20, 19, 20}, 0.02, 11);
      s.problem.tiltDeg = 15.0;
      s.problem.duration = kDuration;
      s.reference = [p = s.problem](const model::System& sys) {
        integrate::VerletIntegrator fine({1e-9});
        return run(fine, sys, p.pile.initial, p.duration);
      };
      s.referenceName = "verlet dt=1e-9";
      s.verletSteps = {1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8};
      s.rtols = decades(1e-3, 1e-7);
      s.fixedSteps = halving(1.6e-5, 4);
      s.fitLo = 1e-6;
      s.fitHi = 1e-2;
      s.fitTail = 0;
      s.asserted = false;
      studies.push_back(s);
    }

    // Model C (friction mu 0.3 and rotation): its contact table changes between steps, which
    // GSL's integrator cannot do; the reference is Verlet at dt = 1e-9 s. With e 0.75 and the
    // default tangential dashpot (forces that jump at first contact, like model B's e 0.75),
    // and (full) with e 1 and no tangential dashpot (what is left: the Coulomb switch).
    for (const bool damped : {true, false}) {
      if (!damped && !full) continue;
      Study s;
      s.problem.name = damped ? "pile 3x20 C mu=0.3" : "pile 3x20 C mu=0.3 e=1 zeta=0";
      s.problem.model = modelB(damped ? 0.75 : 1.0);
      s.problem.model.type = ModelType::C;
      s.problem.model.friction.friction = 0.3;
      if (!damped) s.problem.model.friction.tangentialDamping = 0.0;
      s.problem.pile = perturbedLattice({20, 19, 20}, 0.02, 11);
      s.problem.tiltDeg = 15.0;
      s.problem.duration = kDuration;
      const double refDt = full ? 1e-9 : 1e-8;
      s.reference = [p = s.problem, refDt](const model::System& sys) {
        integrate::VerletIntegrator fine({refDt});
        return run(fine, sys, p.pile.initial, p.duration);
      };
      s.referenceName = "verlet dt=" + fmt(refDt);
      s.verletSteps = full ? std::vector<double>{1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8} : std::vector<double>{1e-5, 1e-6, 1e-7};
      s.rtols = full ? decades(1e-3, 1e-9) : std::vector<double>{1e-4, 1e-6};
      s.fixedSteps = halving(1.6e-5, full ? 5 : 2);
      s.fitLo = full ? 1e-7 : 1e-6;
      s.fitHi = 1e-2;
      s.fitTail = 0;
      s.asserted = false;
      studies.push_back(s);
    }
    if (!options.only.empty()) {
      std::vector<Study> chosen;
      for (const Study& s : studies)
        if (s.problem.name.find(options.only) != std::string::npos) chosen.push_back(s);
      if (chosen.empty()) throw Error("--only " + options.only + ": no problem of that name");
      studies = chosen;
    }

    Table runs("work_precision: final-state error against the reference (metric: max |r - r_ref| / sigma)",
               {"problem", "integrator", "setting", "metric", "steps", "rhs_evals", "wall_s",
                "rejected", "sweep", "value"});
    std::vector<OrderRow> orders;
    Runner runner(runs);
    for (const Study& s : studies) runner.runStudy(s, orders);

    Table orderTable("work_precision: observed orders (slope of log error vs log h; 'error vs "
                     "rtol': slope vs rtol, 1 = error proportional to the tolerance)",
                     {"problem", "method", "theory", "measured", "fit_range", "asserted", "verdict"});
    bool ok = true;
    for (const OrderRow& o : orders) {
      std::string verdictText = "reported";
      if (o.asserted) {
        const bool pass = std::isfinite(o.measured) && std::fabs(o.measured - o.theory) <= 0.3;
        ok &= pass;
        verdictText = pass ? "pass" : "FAIL";
      }
      orderTable.add({o.problem, o.method, fmtInt(std::size_t(o.theory)), fmt(o.measured),
                      o.used, o.asserted ? "yes" : "no", verdictText});
    }
    runs.writeCsv(options.outDir, "work_precision.csv");
    orderTable.writeCsv(options.outDir, "work_precision_orders.csv");
    verdict(ok, "observed orders on the smooth chain within 0.3 of theory");
    return ok ? 0 : 1;
  });
}
