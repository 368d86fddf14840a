// The integrators over a system and a state: Verlet, ARKODE (tables by name), or the one a
// configuration describes; advance(t), the work counters.
#include <pybind11/stl.h>

#include "common.hpp"
#include "grainpile/integrate/arkode_integrator.hpp"
#include "grainpile/integrate/system_dynamics.hpp"
#include "grainpile/integrate/verlet_integrator.hpp"
#include "grainpile/protocol/tilt_protocol.hpp"

namespace grainpile::python {

namespace {

/// An integrator advancing one State under the forces of one System, through an engine of its
/// own (so that two integrators never share a neighbour list).
struct Integrator {
  Integrator(py::object systemObject, py::object stateObject, std::unique_ptr<integrate::Integrator> method)
      : systemRef(std::move(systemObject)), stateRef(std::move(stateObject)),
        state(&stateRef.cast<State&>()),
        dynamics(std::make_unique<integrate::SystemDynamics>(*systemRef.cast<System&>().system)),
        integrator(std::move(method)) {}
  py::object systemRef, stateRef;
  State* state;
  std::unique_ptr<integrate::SystemDynamics> dynamics;
  std::unique_ptr<integrate::Integrator> integrator;
};

py::dict statsDict(const integrate::IntegratorStats& s) {
  py::dict d;
  d["steps"] = s.steps;
  d["rhs_evaluations"] = s.rhsEvaluations;
  d["rejected_steps"] = s.rejectedSteps;
  return d;
}

}  // namespace

void bindIntegrate(py::module_& m) {
  const integrate::VerletParams verlet;
  const integrate::ArkodeParams arkode;
  py::class_<Integrator>(m, "Integrator",
                         "An integrator over a system and a state (the state object is advanced in place)")
      .def(
          "advance",
          [](Integrator& self, double t) {
            integrate::AdvanceResult r;
            {
              py::gil_scoped_release release;
              r = self.integrator->advance(*self.dynamics, *self.state, t, nullptr, nullptr);
            }
            py::dict d;
            d["reason"] = r.reason == integrate::StopReason::ReachedEnd ? "end" : "event";
            d["work"] = statsDict(r.work);
            return d;
          },
          py::arg("t"), "advances the state to time t [s] (GIL released); returns the work of this call")
      .def("reset", [](Integrator& self) { self.integrator->reset(); })
      .def_property_readonly("stats", [](const Integrator& self) { return statsDict(self.integrator->stats()); },
                             "work since construction: steps, rhs_evaluations, rejected_steps")
      .def_property_readonly("state", [](const Integrator& self) { return self.stateRef; })
      .def_property_readonly("system", [](const Integrator& self) { return self.systemRef; })
      .def("describe", [](const Integrator& self) { return self.integrator->describe(); })
      .def_property_readonly("order", [](const Integrator& self) -> py::object {
        if (const auto* a = dynamic_cast<const integrate::ArkodeIntegrator*>(self.integrator.get())) return py::int_(a->order());
        return py::int_(2);
      }, "order of the method (Verlet: 2; ARKODE: the table's)")
      .def("__repr__", [](const Integrator& self) { return "<grainpile.Integrator " + self.integrator->describe() + ">"; });

  m.def(
      "verlet",
      [](py::object system, py::object state, double dt, int threads) {
        return Integrator(system, state, std::make_unique<integrate::VerletIntegrator>(integrate::VerletParams{dt, threads}));
      },
      py::arg("system"), py::arg("state"), py::arg("dt") = verlet.timeStep, py::arg("threads") = verlet.threads);
  m.def(
      "arkode",
      [](py::object system, py::object state, const std::string& table, double rtol, double atolPosition,
         double atolVelocity, double maxStep, double fixedStep) {
        integrate::ArkodeParams p;
        p.table = table;
        p.relativeTolerance = rtol;
        p.absoluteTolerancePosition = atolPosition;
        p.absoluteToleranceVelocity = atolVelocity;
        p.maxStep = maxStep;
        p.fixedStep = fixedStep;
        return Integrator(system, state, std::make_unique<integrate::ArkodeIntegrator>(p));
      },
      py::arg("system"), py::arg("state"), py::arg("table") = arkode.table, py::arg("rtol") = arkode.relativeTolerance,
      py::arg("atol_position") = arkode.absoluteTolerancePosition,
      py::arg("atol_velocity") = arkode.absoluteToleranceVelocity, py::arg("max_step") = arkode.maxStep,
      py::arg("fixed_step") = arkode.fixedStep);
  m.def(
      "integrator_from_config",
      [](const Config& c, py::object system, py::object state) {
        return Integrator(system, state, protocol::makeIntegrator(c.run.integrator));
      },
      py::arg("config"), py::arg("system"), py::arg("state"), "the integrator the configuration's [integrator] describes");
  m.def("arkode_tables", &integrate::ArkodeIntegrator::availableTables,
        "names of the explicit ARKODE tables this SUNDIALS provides");
}

}  // namespace grainpile::python
