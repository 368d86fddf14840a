#pragma once
// Shared by the binding files of the module _grainpile: conversions and the pieces each file binds.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config.hpp"
#include "grainpile/core/state.hpp"
#include "grainpile/engine/force_engine.hpp"
#include "grainpile/model/pile.hpp"
#include "grainpile/model/system.hpp"

namespace grainpile::python {

namespace py = pybind11;

/// A JSON value as Python objects (dict, list, str, int, float, bool, None); numbers exactly.
py::object toPython(const nlohmann::json& j);
/// A Python object of those types as JSON. @throws py::type_error for any other type
nlohmann::json toJson(py::handle h);

/// A read-only (or writable) NumPy view of n doubles at data, kept alive by owner.
py::array_t<double> view(const double* data, std::size_t n, py::handle owner, bool writable = false);
/// A view of 2N doubles [x_0..x_{N-1} | y_0..y_{N-1}] as an (N, 2) array (no copy).
py::array_t<double> pairView(const double* data, std::size_t n, py::handle owner, bool writable);
/// A new array holding a copy of v.
template <class T>
py::array_t<T> copyOf(const std::vector<T>& v) {
  py::array_t<T> out(py::ssize_t(v.size()));
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

/// A validated configuration, as Config holds it.
struct Config {
  app::RunConfig run;
};

/// A pile (the lattice of a configuration, or explicit grains).
struct Pile {
  model::Pile pile;
  GrainParams grain;
};

/// A System with a force engine of its own (for the forces and energies of states).
struct System {
  System(const ModelParams& params, const model::Pile& pile)
      : system(std::make_unique<model::System>(params, pile)),
        engine(std::make_unique<engine::ForceEngine>(*system)) {}
  std::unique_ptr<model::System> system;
  std::unique_ptr<engine::ForceEngine> engine;
};

void bindErrors(py::module_& m);
void bindConfig(py::module_& m);
void bindModel(py::module_& m);
void bindIntegrate(py::module_& m);
void bindProtocol(py::module_& m);
void bindAnalysis(py::module_& m);
void bindReader(py::module_& m);

}  // namespace grainpile::python
