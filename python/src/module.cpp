// The extension module _grainpile; python/grainpile/__init__.py is its public face.
#include "common.hpp"
#include "grainpile/version.hpp"

PYBIND11_MODULE(_grainpile, m) {
  using namespace grainpile::python;
  m.doc() = "grainpile's C++ library, bound with pybind11 (use the package grainpile)";
  m.attr("__version__") = grainpile::kVersion;
  m.attr("git_revision") = grainpile::kGitRevision;
  bindErrors(m);
  bindConfig(m);
  bindModel(m);
  bindIntegrate(m);
  bindProtocol(m);
  bindAnalysis(m);
  bindReader(m);
}
