#include "convert.hpp"

#include <cmath>
#include <utility>

namespace dyntraj::python {

namespace {

[[noreturn]] void fail(std::string_view field, const std::string& what) {
  throw InvalidInput(std::string(field) + ": " + what);
}

std::string shape_of(const py::array& a) {
  std::string text = "(";
  for (py::ssize_t k = 0; k < a.ndim(); ++k)
    text += std::to_string(a.shape(k)) + (a.ndim() == 1 ? "," : k + 1 < a.ndim() ? ", " : "");
  return text + ")";
}

}  // namespace

std::string describe(py::handle value) {
  std::string text;
  try {
    text = py::repr(value).cast<std::string>();
  } catch (const py::error_already_set&) {
    text = "<unprintable " + std::string(py::str(value.get_type().attr("__name__"))) + ">";
  }
  return text.size() > 60 ? text.substr(0, 57) + "..." : text;
}

void wrong_type(std::string_view field, const std::string& what) {
  throw py::type_error(std::string(field) + ": " + what);
}

namespace {

/// A number as an item of a vector: int or float (numpy's too) or None (NaN), not a bool or str.
bool is_number_item(py::handle item) {
  if (item.is_none()) return true;
  if (py::isinstance<py::bool_>(item) || py::isinstance<py::str>(item) ||
      py::isinstance<py::bytes>(item))
    return false;
  return py::isinstance<py::int_>(item) || py::isinstance<py::float_>(item) ||
         py::hasattr(item, "__float__") || py::hasattr(item, "__index__");
}

/// TypeError for a value numpy cannot read as numbers: naming the first item of a list or tuple
/// that is no number when there is one, else the field.
[[noreturn]] void not_numbers(py::handle value, std::string_view field) {
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    const auto items = py::reinterpret_borrow<py::sequence>(value);
    for (std::size_t i = 0; i < items.size(); ++i) {
      const py::object item = items[i];
      if (!is_number_item(item) && !py::isinstance<py::list>(item) &&
          !py::isinstance<py::tuple>(item) && !py::isinstance<py::array>(item))
        wrong_type(std::string(field) + "[" + std::to_string(i) + "]",
                   "expected a number, got " + describe(item));
    }
  }
  wrong_type(field, "expected a sequence of numbers, got " + describe(value));
}

}  // namespace

DoubleArray to_double_array(py::handle value, std::string_view field) {
  if (value.is_none() || py::isinstance<py::str>(value) || py::isinstance<py::bytes>(value))
    not_numbers(value, field);
  // numpy's reading first, whatever the dtype: strings, bools and objects are told apart from
  // numbers before anything is cast (a cast would read "1" as 1).
  const py::array raw = py::array::ensure(value);  // null (error cleared): ragged nesting
  if (!raw) fail(field, "expected a sequence of numbers (not ragged), got " + describe(value));
  if (raw.ndim() == 0) not_numbers(value, field);
  switch (raw.dtype().kind()) {
    case 'f':
    case 'i':
    case 'u':
      break;
    case 'O': {
      const py::object flat = raw.attr("flat");
      for (const py::handle item : flat)
        if (!is_number_item(item)) not_numbers(value, field);
      break;
    }
    default:
      not_numbers(value, field);
  }
  DoubleArray a = DoubleArray::ensure(raw);  // null (error cleared): an item without a value
  if (!a) not_numbers(value, field);
  return a;
}

Eigen::Vector3d to_vec3(py::handle value, std::string_view field) {
  const DoubleArray a = to_double_array(value, field);
  if (a.ndim() != 1 || a.shape(0) != 3)
    fail(field, "expected 3 numbers (shape (3,)), got shape " + shape_of(a));
  return {a.at(0), a.at(1), a.at(2)};
}

std::optional<Eigen::Vector3d> to_optional_vec3(py::handle value, std::string_view field) {
  if (value.is_none()) return std::nullopt;
  return to_vec3(value, field);
}

DoubleArray to_times(py::handle value, std::string_view field) {
  DoubleArray a = to_double_array(value, field);
  if (a.ndim() != 1) fail(field, "expected a 1-D array of times, got shape " + shape_of(a));
  const double* t = a.data();
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    if (!std::isfinite(t[i]))
      throw InvalidInput(std::string(field) + "[" + std::to_string(i) + "] is not finite");
  return a;
}

std::vector<double> to_doubles(py::handle value, std::string_view field) {
  const DoubleArray a = to_double_array(value, field);
  if (a.ndim() != 1) fail(field, "expected a 1-D sequence of numbers, got shape " + shape_of(a));
  return {a.data(), a.data() + a.shape(0)};
}

double to_double(py::handle value, std::string_view field) {
  // bool is an int in Python; a flag passed as a number is a mistake worth naming. An array of
  // one or more dimensions is not a number either, even of size 1.
  const bool array =
      py::isinstance<py::array>(value) && py::reinterpret_borrow<py::array>(value).ndim() > 0;
  if (py::isinstance<py::bool_>(value) || array ||
      !(py::isinstance<py::int_>(value) || py::isinstance<py::float_>(value) ||
        py::hasattr(value, "__float__")))
    wrong_type(field, "expected a number, got " + describe(value));
  try {
    return py::cast<double>(py::float_(py::reinterpret_borrow<py::object>(value)));
  } catch (const py::error_already_set&) {
    wrong_type(field, "expected a number, got " + describe(value));
  }
}

double to_time(py::handle value, std::string_view field) {
  if (py::isinstance<py::array>(value) && py::reinterpret_borrow<py::array>(value).ndim() > 0)
    wrong_type(field, "expected one time, got " + describe(value) + " (sample() takes an array)");
  const double t = to_double(value, field);
  if (!std::isfinite(t))
    throw InvalidInput(std::string(field) + " must be finite, got " + describe(value));
  return t;
}

std::optional<double> to_optional_double(py::handle value, std::string_view field) {
  if (value.is_none()) return std::nullopt;
  return to_double(value, field);
}

std::array<std::optional<double>, 3> to_box_corner(py::handle value, std::string_view field) {
  std::array<std::optional<double>, 3> corner;
  if (value.is_none()) return corner;
  if (!py::isinstance<py::sequence>(value) || py::isinstance<py::str>(value) || py::len(value) != 3)
    wrong_type(field, "expected 3 entries, each a float or None, got " + describe(value));
  const py::sequence items = py::reinterpret_borrow<py::sequence>(value);
  for (int axis = 0; axis < 3; ++axis)
    corner[axis] =
        to_optional_double(items[axis], std::string(field) + "[" + std::to_string(axis) + "]");
  return corner;
}

bool to_bool(py::handle value, std::string_view field) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>();
  if (py::isinstance(value, py::module_::import("numpy").attr("bool_")))
    return py::reinterpret_borrow<py::object>(value).attr("__bool__")().cast<bool>();
  wrong_type(field, "expected True or False, got " + describe(value));
}

long long to_integer(py::handle value, std::string_view field, long long low, long long high) {
  if (py::isinstance<py::bool_>(value) || !py::hasattr(value, "__index__"))
    wrong_type(field, "expected an integer, got " + describe(value));
  const std::string range = "[" + std::to_string(low) + ", " + std::to_string(high) + "]";
  long long x = 0;
  try {
    x = py::cast<long long>(py::reinterpret_borrow<py::object>(value));
  } catch (const py::cast_error&) {
    fail(field, "expected an integer in " + range + ", got " + describe(value));
  }
  if (x < low || x > high)
    fail(field, "expected an integer in " + range + ", got " + std::to_string(x));
  return x;
}

std::string to_text(py::handle value, std::string_view field) {
  if (!py::isinstance<py::str>(value))
    wrong_type(field, "expected a string, got " + describe(value));
  return value.cast<std::string>();
}

std::vector<std::string> to_strings(py::handle value, std::string_view field) {
  if (!(py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)))
    wrong_type(field, "expected a list of strings, got " + describe(value));
  std::vector<std::string> out;
  const auto list = py::reinterpret_borrow<py::sequence>(value);
  for (std::size_t i = 0; i < list.size(); ++i)
    out.push_back(to_text(list[i], std::string(field) + "[" + std::to_string(i) + "]"));
  return out;
}

std::vector<Waypoint> to_waypoints(py::handle value, std::string_view field, WaypointId first_id) {
  if (!py::isinstance<py::sequence>(value) || py::isinstance<py::str>(value) ||
      py::isinstance<py::bytes>(value))
    wrong_type(field, "expected a list of dyntraj.Waypoint, got " + describe(value));
  const auto list = py::reinterpret_borrow<py::sequence>(value);
  std::vector<Waypoint> waypoints;
  waypoints.reserve(list.size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    const py::object item = list[i];
    if (!py::isinstance<PyWaypoint>(item))
      wrong_type(std::string(field) + "[" + std::to_string(i) + "]",
                 "expected a dyntraj.Waypoint, got " + describe(item));
    const auto& w = item.cast<const PyWaypoint&>();
    waypoints.push_back(w.waypoint);
    waypoints.back().id = w.id.value_or(first_id + static_cast<WaypointId>(i));
    // The same words as plan_yaw's check, which a DynamicTrajectory reaches only when it generates.
    for (const auto& [name, member, doc] : kHeadingFields)
      if (const auto& value = w.waypoint.*member; value && !std::isfinite(*value))
        throw InvalidInput(std::string(field) + "[" + std::to_string(i) + "]." + name +
                           " is not finite");
  }
  return waypoints;
}

Minimize to_minimize(py::handle value, std::string_view field) {
  const std::string name = to_text(value, field);
  const std::optional<Minimize> m = minimize_from_string(name);
  if (!m) fail(field, "must be \"acceleration\", \"jerk\" or \"snap\", got \"" + name + "\"");
  return *m;
}

void sample_outputs(py::handle out, py::ssize_t n, py::array_t<double> (&arrays)[kSampleCount]) {
  if (out.is_none()) {
    for (int k = 0; k < kSampleCount; ++k)
      arrays[k] =
          k < kVectorSamples ? py::array_t<double>({n, py::ssize_t{3}}) : py::array_t<double>(n);
    return;
  }
  if (!py::isinstance<py::dict>(out))
    wrong_type("out", "expected the dict of an earlier sample() call, got " + describe(out));
  const auto dict = py::reinterpret_borrow<py::dict>(out);
  for (int k = 0; k < kSampleCount; ++k) {
    const std::string field = std::string("out[\"") + kSampleNames[k] + "\"]";
    if (!dict.contains(kSampleNames[k])) fail(field, "missing");
    const py::object a = dict[kSampleNames[k]];
    if (!py::isinstance<py::array>(a))
      wrong_type(field, "expected a numpy array, got " + describe(a));
    constexpr int kFlags = py::array::c_style | py::array::forcecast;
    if (!py::isinstance<py::array_t<double, kFlags>>(a))
      fail(field, "expected a C-contiguous float64 array, got " + describe(a));
    arrays[k] = a.cast<py::array_t<double>>();
    const bool vector = k < kVectorSamples;
    if (arrays[k].ndim() != (vector ? 2 : 1) || arrays[k].shape(0) != n ||
        (vector && arrays[k].shape(1) != 3))
      fail(field, "expected shape (" + std::to_string(n) + (vector ? ", 3), got " : ",), got ") +
                      shape_of(arrays[k]));
    if (!arrays[k].writeable()) fail(field, "is read-only");
  }
}

py::array_t<double> to_numpy(const Eigen::Vector3d& v) {
  py::array_t<double> a(3);
  double* d = a.mutable_data();
  d[0] = v[0];
  d[1] = v[1];
  d[2] = v[2];
  return a;
}

py::object to_numpy_or_none(const std::optional<Eigen::Vector3d>& v) {
  return v ? py::object(to_numpy(*v)) : py::none();
}

}  // namespace dyntraj::python
