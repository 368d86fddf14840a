// States, piles and systems: positions, velocities, radii and masses as NumPy arrays (views
// of the C++ buffers), the forces and energies of a state through the force engine.
#include <pybind11/stl.h>

#include <cmath>

#include "common.hpp"
#include "grainpile/core/error.hpp"
#include "run_session.hpp"
#include "state_io.hpp"

namespace grainpile::python {

namespace {

/// An (N, 2) array of doubles as the x and y halves of 2N values.
void readPairs(const py::array_t<double, py::array::forcecast>& a, std::size_t n, const char* what, double* out) {
  if (a.ndim() != 2 || std::size_t(a.shape(0)) != n || a.shape(1) != 2)
    throw py::value_error(std::string(what) + " must have shape (" + std::to_string(n) + ", 2)");
  const auto r = a.unchecked<2>();
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = r(py::ssize_t(i), 0);
    out[n + i] = r(py::ssize_t(i), 1);
  }
}

std::vector<double> readVector(const py::array_t<double, py::array::forcecast>& a, const char* what) {
  if (a.ndim() != 1) throw py::value_error(std::string(what) + " must be one-dimensional");
  return std::vector<double>(a.data(), a.data() + a.size());
}

void requireGrains(const State& s, const model::System& system) {
  if (s.grainCount != system.grainCount())
    throw ConfigError("the state has " + std::to_string(s.grainCount) + " grains, the system " +
                      std::to_string(system.grainCount()));
  if (s.auxCount < system.modelAuxCount())
    throw ConfigError("model C needs the state's angles, spins and contact table (" +
                      std::to_string(system.modelAuxCount()) + " components after the grains; the state has " +
                      std::to_string(s.auxCount) + "): use system.model_state(state)");
}


/// The engine's accelerations at the state as an (N, 2) array; timesMass: the forces m_i a_i.
py::array_t<double> accelerations(System& s, const State& st, bool timesMass) {
  requireGrains(st, *s.system);
  const std::size_t n = st.grainCount;
  std::vector<double> acc(2 * n);
  s.engine->accelerations(st.time, st.data(), acc.data());
  const std::vector<double>& mass = s.system->mass();
  py::array_t<double> out({py::ssize_t(n), py::ssize_t(2)});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < n; ++i) {
    const double f = timesMass ? mass[i] : 1.0;
    w(py::ssize_t(i), 0) = f * acc[i];
    w(py::ssize_t(i), 1) = f * acc[n + i];
  }
  return out;
}

}  // namespace

void bindModel(py::module_& m) {
  py::class_<State>(m, "State",
                    "A mechanical state: time and the flat buffer [x | y | vx | vy | aux] (State layout);\n"
                    "positions, velocities and aux are writable views of it")
      .def(py::init<std::size_t, std::size_t>(), py::arg("grains"), py::arg("aux") = 0)
      .def_static(
          "from_arrays",
          [](const py::array_t<double, py::array::forcecast>& positions,
             const py::array_t<double, py::array::forcecast>& velocities, double time) {
            if (positions.ndim() != 2) throw py::value_error("positions must have shape (N, 2)");
            State s(std::size_t(positions.shape(0)));
            readPairs(positions, s.grainCount, "positions", s.data());
            readPairs(velocities, s.grainCount, "velocities", s.data() + 2 * s.grainCount);
            s.time = time;
            return s;
          },
          py::arg("positions"), py::arg("velocities"), py::arg("time") = 0.0)
      .def_readwrite("time", &State::time, "[s]")
      .def_readonly("grain_count", &State::grainCount)
      .def_readonly("aux_count", &State::auxCount)
      .def_property_readonly("values", [](py::object self) {
        State& s = self.cast<State&>();
        return view(s.data(), s.size(), self, true);
      })
      .def_property_readonly("positions", [](py::object self) {
        State& s = self.cast<State&>();
        return pairView(s.data(), s.grainCount, self, true);
      }, "(N, 2) view: x, y [m] in the box frame")
      .def_property_readonly("velocities", [](py::object self) {
        State& s = self.cast<State&>();
        return pairView(s.data() + 2 * s.grainCount, s.grainCount, self, true);
      }, "(N, 2) view [m/s]")
      .def_property_readonly("aux", [](py::object self) {
        State& s = self.cast<State&>();
        return view(s.data() + 4 * s.grainCount, s.auxCount, self, true);
      })
      .def("copy", [](const State& s) { return State(s); })
      .def("__copy__", [](const State& s) { return State(s); })
      .def("__deepcopy__", [](const State& s, py::dict) { return State(s); })
      .def("__repr__", [](const State& s) {
        return "<grainpile.State: " + std::to_string(s.grainCount) + " grains, t = " + std::to_string(s.time) + " s>";
      });

  py::class_<Pile>(m, "Pile", "A pile: the grains' radii, masses, layers and prepared initial state (read-only views)")
      .def_property_readonly("grain_count", [](const Pile& p) { return p.pile.grainCount(); })
      .def_property_readonly("box_width", [](const Pile& p) { return p.pile.boxWidth; }, "L [m]")
      .def_property_readonly("bottom_layer_height", [](const Pile& p) { return p.pile.bottomLayerHeight; }, "[m]")
      .def_property_readonly("perfect_lattice", [](const Pile& p) { return p.pile.perfectLattice; })
      .def_property_readonly("radii", [](py::object self) {
        const Pile& p = self.cast<const Pile&>();
        return view(p.pile.radius.data(), p.pile.radius.size(), self);
      }, "[m], read-only view")
      .def_property_readonly("masses", [](py::object self) {
        const Pile& p = self.cast<const Pile&>();
        return view(p.pile.mass.data(), p.pile.mass.size(), self);
      }, "[kg], read-only view")
      .def_property_readonly("base_x", [](py::object self) {
        const Pile& p = self.cast<const Pile&>();
        return view(p.pile.baseX.data(), p.pile.baseX.size(), self);
      }, "x of the immobile base-row disks [m], read-only view")
      .def_property_readonly("layers", [](const Pile& p) { return copyOf(p.pile.layer); },
                             "the lattice layer each grain was built in (-1: none), a copy")
      .def_property_readonly("positions", [](py::object self) {
        const Pile& p = self.cast<const Pile&>();
        return pairView(p.pile.initial.data(), p.pile.grainCount(), self, false);
      }, "(N, 2) read-only view of the initial positions [m]")
      .def_property_readonly("velocities", [](py::object self) {
        const Pile& p = self.cast<const Pile&>();
        return pairView(p.pile.initial.data() + 2 * p.pile.grainCount(), p.pile.grainCount(), self, false);
      }, "(N, 2) read-only view of the initial velocities [m/s]")
      .def("initial_state", [](const Pile& p) { return State(p.pile.initial); }, "a copy of the prepared state")
      .def("__repr__", [](const Pile& p) {
        return "<grainpile.Pile: " + std::to_string(p.pile.grainCount()) + " grains, L = " + std::to_string(p.pile.boxWidth) + " m>";
      });

  m.def("build_pile", [](const Config& c) { return Pile{app::buildRunPile(c.run), c.run.model.grain}; }, py::arg("config"),
        "the pile a run of config starts from (the lattice, or pile.initial_state)");
  m.def(
      "make_pile",
      [](const Config& c, double boxWidth, const py::array_t<double, py::array::forcecast>& positions,
         const py::array_t<double, py::array::forcecast>& velocities, const py::array_t<double, py::array::forcecast>& radii,
         const py::array_t<double, py::array::forcecast>& masses, std::optional<double> maxOverlap) {
        std::vector<double> r = readVector(radii, "radii"), mass = readVector(masses, "masses");
        State s(r.size());
        readPairs(positions, s.grainCount, "positions", s.data());
        readPairs(velocities, s.grainCount, "velocities", s.data() + 2 * s.grainCount);
        return Pile{model::makePile(boxWidth, c.run.model.grain, std::move(r), std::move(mass), s,
                                    maxOverlap.value_or(c.run.pile.maxInitialOverlap)),
                    c.run.model.grain};
      },
      py::arg("config"), py::arg("box_width"), py::arg("positions"), py::arg("velocities"), py::arg("radii"),
      py::arg("masses"), py::arg("max_overlap") = py::none());
  m.def(
      "read_state_csv",
      [](const Config& c, const std::string& path) {
        return Pile{app::readStateCsv(path, c.run.model.grain, c.run.pile.maxInitialOverlap), c.run.model.grain};
      },
      py::arg("config"), py::arg("path"));

  py::class_<System>(m, "NativeSystem")
      .def(py::init([](const Config& c, const Pile& p) { return new System(c.run.model, p.pile); }), py::arg("config"),
           py::arg("pile"))
      .def_property_readonly("grain_count", [](const System& s) { return s.system->grainCount(); })
      .def_property_readonly("box_width", [](const System& s) { return s.system->boxWidth(); })
      .def_property_readonly("sigma", [](const System& s) { return s.system->sigma(); })
      .def_property_readonly("radii", [](py::object self) {
        const System& s = self.cast<const System&>();
        return view(s.system->radius().data(), s.system->grainCount(), self);
      })
      .def_property_readonly("masses", [](py::object self) {
        const System& s = self.cast<const System&>();
        return view(s.system->mass().data(), s.system->grainCount(), self);
      })
      .def_property("tilt", [](const System& s) { return s.system->tilt(); },
                    [](System& s, double theta) { s.system->setTilt(theta); }, "Theta [rad]")
      .def_property("drag_rate", [](const System& s) { return s.system->dragRate(); },
                    [](System& s, double b) { s.system->setDragRate(b); }, "settling drag b [1/s]")
      .def_property_readonly("gravity", [](const System& s) { return py::make_tuple(s.system->gravityX(), s.system->gravityY()); })
      .def_property_readonly("damping_rate", [](const System& s) { return s.system->dampingRate(); })
      .def_property_readonly("tsuji_coefficient", [](const System& s) { return s.system->tsujiCoefficient(); })
      .def_property_readonly("velocity_dependent", [](const System& s) { return s.system->velocityDependent(); })
      .def("lowest_potential_energy", [](const System& s) { return s.system->lowestPotentialEnergy(); })
      .def_property_readonly("model", [](const System& s) { return modelName(s.system->params().type); }, "A, B or C")
      .def("model_state", [](const System& s, const State& st) { return s.system->withModelComponents(st); }, py::arg("state"),
           "the state with the model's own components (model C: angles and spins 0, no contact recorded; "
           "A and B: the state itself), what the integrators and the forces of model C need")
      .def("spins", [](const System& s, const State& st) {
        requireGrains(st, *s.system);
        const std::size_t n = st.grainCount;
        std::vector<double> w(n, 0.0);
        if (s.system->frictional()) std::copy_n(st.data() + s.system->spinOffset(), n, w.begin());
        return py::array_t<double>(py::ssize_t(n), w.data());
      }, py::arg("state"), "angular velocities omega_i [rad/s] (0 for models A and B)")
      .def("accelerations", [](System& s, const State& st) { return accelerations(s, st, false); }, py::arg("state"),
           "(N, 2) accelerations [m/s^2] at the state (all forces over m_i)")
      .def("forces", [](System& s, const State& st) { return accelerations(s, st, true); }, py::arg("state"),
           "(N, 2) total forces m_i a_i [N]: pairs, walls, base, gravity and drag")
      .def("kinetic_energy", [](const System& s, const State& st) {
        requireGrains(st, *s.system);
        return s.system->kineticEnergy(st.data());
      }, py::arg("state"))
      .def("potential_energy", [](System& s, const State& st) {
        requireGrains(st, *s.system);
        return s.engine->potentialEnergy(st.data());
      }, py::arg("state"), "pair, wall, base and gravitational energy [J]")
      .def("energies", [](System& s, const State& st) {
        requireGrains(st, *s.system);
        py::dict d;
        const double k = s.system->kineticEnergy(st.data()), u = s.engine->potentialEnergy(st.data());
        d["kinetic"] = k;
        d["potential"] = u;
        d["total"] = k + u;
        return d;
      }, py::arg("state"))
      .def_property_readonly("neighbour_pairs", [](const System& s) { return s.engine->neighbourPairs(); })
      .def_property_readonly("neighbour_rebuilds", [](const System& s) { return s.engine->neighbourRebuilds(); });
}

}  // namespace grainpile::python
