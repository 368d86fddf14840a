// grainpile's errors as Python exceptions carrying the library's message:
//   grainpile.Error (RuntimeError)
//     ConfigError (also ValueError)        a bad configuration value or input (exit 2 on the command line)
//     NumericalError, IntegrationError     a blow-up, an integrator failure (exit 1); with .time (and .grain)
#include "common.hpp"
#include "grainpile/core/error.hpp"
#include "run_session.hpp"

namespace grainpile::python {

void bindErrors(py::module_& m) {
  static PyObject* error = PyErr_NewExceptionWithDoc("grainpile.Error", "Base of grainpile's errors", PyExc_RuntimeError, nullptr);
  py::tuple configBases = py::make_tuple(py::handle(error), py::handle(PyExc_ValueError));
  static PyObject* configError = PyErr_NewExceptionWithDoc(
      "grainpile.ConfigError", "A configuration value or input outside its allowed range (the message names the key)",
      configBases.ptr(), nullptr);
  static PyObject* numericalError = PyErr_NewExceptionWithDoc(
      "grainpile.NumericalError", "The simulated state became unphysical (.time [s], .grain: None or the grain)", error, nullptr);
  static PyObject* integrationError = PyErr_NewExceptionWithDoc(
      "grainpile.IntegrationError", "An integrator could not advance (.time [s])", error, nullptr);
  m.add_object("Error", py::handle(error));
  m.add_object("ConfigError", py::handle(configError));
  m.add_object("NumericalError", py::handle(numericalError));
  m.add_object("IntegrationError", py::handle(integrationError));
  py::register_exception_translator([](std::exception_ptr p) {
    auto raise = [](PyObject* type, const std::string& message, py::dict attributes) {
      py::object exc = py::reinterpret_steal<py::object>(PyObject_CallFunction(type, "s", message.c_str()));
      if (!exc) throw py::error_already_set();
      for (const auto& [k, v] : attributes) exc.attr(k) = v;
      PyErr_SetObject(type, exc.ptr());
    };
    try {
      if (p) std::rethrow_exception(p);
    } catch (const app::RunInterrupted& e) {
      // The run stopped at a checkpoint on SIGINT (Ctrl-C), as the command does.
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    } catch (const ConfigError& e) {
      raise(configError, e.what(), {});
    } catch (const NumericalError& e) {
      py::dict a;
      a["time"] = e.time();
      a["grain"] = e.grain() == NumericalError::kNoGrain ? py::object(py::none()) : py::object(py::int_(e.grain()));
      raise(numericalError, e.what(), a);
    } catch (const IntegrationError& e) {
      py::dict a;
      a["time"] = e.time();
      raise(integrationError, e.what(), a);
    } catch (const Error& e) {
      raise(error, e.what(), {});
    }
  });
}

}  // namespace grainpile::python
