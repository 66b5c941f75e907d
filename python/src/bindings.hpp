#pragma once
/// The parts of the _dyntraj extension module, each registered by module.cpp.

#include <pybind11/pybind11.h>

namespace dyntraj::python {

void bind_trajectory(pybind11::module_& m);  ///< Waypoint, State, Trajectory, solve, allocate_times
void bind_dynamic(pybind11::module_& m);     ///< DynamicTrajectory, ModificationResult
void bind_race(pybind11::module_& m);        ///< the race simulator's runs and sweeps
void bind_flat_outputs(pybind11::module_& m);  ///< flat_outputs

}  // namespace dyntraj::python
