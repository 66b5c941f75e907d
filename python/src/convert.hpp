#pragma once
/// Python ↔ C++ conversions of the bindings, never a crash: a value of the wrong type raises
/// TypeError, a value of the right type that is out of range or of the wrong shape InvalidInput
/// (dyntraj.InvalidInput, a ValueError); each message names the field ("position: ...").

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dyntraj/error.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/state.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj::python {

namespace py = pybind11;

/// A float64, C-contiguous numpy array.
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// A Waypoint as Python sees it: the id is optional (None: its index in the list it is passed in).
struct PyWaypoint {
  Waypoint waypoint;
  std::optional<WaypointId> id;
};

/// Short description of a Python value for messages: its repr, cut to 60 characters.
std::string describe(py::handle value);

/// TypeError "`field`: `what`".
[[noreturn]] void wrong_type(std::string_view field, const std::string& what);

/// `value` as a float64 array of one or more dimensions: a sequence (list, tuple, array) of ints
/// and floats (numpy's included; None is NaN, numpy's rule). TypeError for anything else (a str,
/// bools, a scalar, None), naming the item of a list where one is to blame ("speeds[1]: ...");
/// InvalidInput for a ragged nesting.
DoubleArray to_double_array(py::handle value, std::string_view field);

/// Three numbers (list, tuple or array of shape (3,)); non-finite values pass (the C++ checks name
/// them).
Eigen::Vector3d to_vec3(py::handle value, std::string_view field);
/// None → empty, else to_vec3.
std::optional<Eigen::Vector3d> to_optional_vec3(py::handle value, std::string_view field);

/// A 1-D array of finite times [s] (shape (N,), N ≥ 0); InvalidInput "times[i] is not finite".
DoubleArray to_times(py::handle value, std::string_view field);
/// A 1-D sequence of numbers as a vector (non-finite values pass: the C++ checks name them).
std::vector<double> to_doubles(py::handle value, std::string_view field);

/// A number: int or float, numpy scalars and 0-d arrays included, not a bool, a str or an array.
double to_double(py::handle value, std::string_view field);
/// to_double of a finite time [s]; InvalidInput "t must be finite, got nan" otherwise.
double to_time(py::handle value, std::string_view field);
/// None → empty, else to_double (non-finite values pass: the C++ checks name them).
std::optional<double> to_optional_double(py::handle value, std::string_view field);
/// None → no bound on any axis, else a sequence of 3 entries, each None (unbounded) or a float:
/// a corner of the position box (DynamicLimits::position_min / position_max).
std::array<std::optional<double>, 3> to_box_corner(py::handle value, std::string_view field);
/// True or False (numpy's bool too).
bool to_bool(py::handle value, std::string_view field);
/// A whole number (an int, numpy's too, not a bool); InvalidInput outside [low, high].
long long to_integer(py::handle value, std::string_view field, long long low, long long high);
/// A str.
std::string to_text(py::handle value, std::string_view field);
/// A list or tuple of str (not a str itself); TypeError naming the item otherwise.
std::vector<std::string> to_strings(py::handle value, std::string_view field);

/// The optional heading fields of a Waypoint, by their Python (and C++) names.
struct HeadingField {
  const char* name;
  std::optional<double> Waypoint::*member;
  const char* doc;
};
inline constexpr HeadingField kHeadingFields[3] = {
    {"yaw", &Waypoint::yaw, "Heading ψ [rad], met modulo 2π (each turn the short way), or None"},
    {"yaw_rate", &Waypoint::yaw_rate, "ψ̇ [rad/s], only with a yaw, or None (free)"},
    {"yaw_acceleration", &Waypoint::yaw_acceleration,
     "ψ̈ [rad/s²], only with a yaw, or None (free)"}};

/// A sequence of dyntraj.Waypoint (TypeError otherwise); a waypoint without id gets `first_id + its
/// index`. A non-finite yaw, yaw_rate or yaw_acceleration is refused here (InvalidInput), naming it
/// ("waypoints[1].yaw is not finite").
std::vector<Waypoint> to_waypoints(py::handle value, std::string_view field,
                                   WaypointId first_id = 0);

/// "acceleration" | "jerk" | "snap".
Minimize to_minimize(py::handle value, std::string_view field = "minimize");

py::array_t<double> to_numpy(const Eigen::Vector3d& v);
py::object to_numpy_or_none(const std::optional<Eigen::Vector3d>& v);

/// The names of sample()'s arrays: (N, 3) for derivative order 0..4, then (N,) for the heading.
inline constexpr int kVectorSamples = 5;
inline constexpr int kSampleCount = 8;
inline constexpr const char* kSampleNames[kSampleCount] = {
    "position", "velocity", "acceleration", "jerk", "snap", "yaw", "yaw_rate", "yaw_acceleration"};

/// The output arrays of sample(): new ones, or those of `out` (a dict from an earlier sample call:
/// each a writable, C-contiguous float64 array of shape (n, 3) or (n,); TypeError for what is not a
/// dict of arrays, InvalidInput for a missing key or an array of the wrong kind).
void sample_outputs(py::handle out, py::ssize_t n, py::array_t<double> (&arrays)[kSampleCount]);

/// Evaluates `evaluate(t)` at every time in `times` (GIL released for the loop) into a dict of
/// (N, 3) arrays position … snap and (N,) arrays yaw, yaw_rate, yaw_acceleration, plus "t" (the
/// times as float64, shape (N,)); into the arrays of `out` when it is not None.
template <class Evaluate>
py::dict sample_states(py::handle times, py::handle out, const Evaluate& evaluate) {
  const DoubleArray t = to_times(times, "times");
  const py::ssize_t n = t.shape(0);
  py::array_t<double> arrays[kSampleCount];
  sample_outputs(out, n, arrays);
  double* o[kSampleCount];
  for (int k = 0; k < kSampleCount; ++k) o[k] = arrays[k].mutable_data();
  const double* in = t.data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) {
      const State s = evaluate(in[i]);
      for (int k = 0; k < kVectorSamples; ++k) {
        const Eigen::Vector3d& d = s.derivative(k);
        o[k][3 * i] = d[0];
        o[k][3 * i + 1] = d[1];
        o[k][3 * i + 2] = d[2];
      }
      o[5][i] = s.yaw;
      o[6][i] = s.yaw_rate;
      o[7][i] = s.yaw_acceleration;
    }
  }
  py::dict result;
  result["t"] = t;
  for (int k = 0; k < kSampleCount; ++k) result[kSampleNames[k]] = arrays[k];
  return result;
}

}  // namespace dyntraj::python
