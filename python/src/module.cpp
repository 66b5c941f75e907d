/// The compiled part of the `dyntraj` Python package (python/dyntraj/__init__.py re-exports it).

#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/version.hpp"

PYBIND11_MODULE(_dyntraj, m) {
  m.doc() = "dyntraj: quadrotor trajectories that change while they are flown (C++ core).";
  // Every function's docstring opens with its own typed signature (signature.hpp), not pybind11's
  // (which would show the (*args, **kwargs) each takes).
  pybind11::options options;
  options.disable_function_signatures();
  // InvalidInput keeps the C++ message and is a ValueError, so `except ValueError` catches it.
  pybind11::register_exception<dyntraj::InvalidInput>(m, "InvalidInput", PyExc_ValueError);
  m.attr("__version__") = dyntraj::library_version();
  dyntraj::python::bind_trajectory(m);
  dyntraj::python::bind_dynamic(m);
  dyntraj::python::bind_race(m);
  dyntraj::python::bind_flat_outputs(m);
}
