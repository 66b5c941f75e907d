/// Waypoint, State, Trajectory, solve and allocate_times.

#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <limits>
#include <memory>
#include <utility>

#include "bindings.hpp"
#include "convert.hpp"
#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/time_allocation.hpp"
#include "dyntraj/yaw.hpp"
#include "signature.hpp"

namespace dyntraj::python {

namespace {

using Trajectory = std::shared_ptr<PiecewisePolynomial>;  ///< immutable once built

/// An allocation result with its trajectory shared (one Python object however often it is read).
struct Allocation {
  TimeAllocationResult result;
  Trajectory trajectory;  ///< null when infeasible
};

State make_state(py::handle position, py::handle velocity, py::handle acceleration, py::handle jerk,
                 py::handle snap, py::handle yaw, py::handle yaw_rate,
                 py::handle yaw_acceleration) {
  State s;
  const py::handle given[5] = {position, velocity, acceleration, jerk, snap};
  static constexpr const char* kNames[5] = {"position", "velocity", "acceleration", "jerk", "snap"};
  for (int k = 0; k < 5; ++k)
    if (!given[k].is_none()) s.derivative(k) = to_vec3(given[k], kNames[k]);
  s.yaw = to_optional_double(yaw, "yaw").value_or(0.0);
  s.yaw_rate = to_optional_double(yaw_rate, "yaw_rate").value_or(0.0);
  s.yaw_acceleration = to_optional_double(yaw_acceleration, "yaw_acceleration").value_or(0.0);
  return s;
}

/// Sets a waypoint's heading fields (None: free).
void set_heading(Waypoint& w, py::handle yaw, py::handle yaw_rate, py::handle yaw_acceleration) {
  const py::handle given[3] = {yaw, yaw_rate, yaw_acceleration};
  for (int k = 0; k < 3; ++k)
    w.*kHeadingFields[k].member = to_optional_double(given[k], kHeadingFields[k].name);
}

py::object optional_number(const std::optional<double>& x) {
  return x ? py::object(py::float_(*x)) : py::none();
}

std::string number_text(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", x);
  return text;
}

std::string vec3_text(const Eigen::Vector3d& v) {
  char text[96];
  std::snprintf(text, sizeof text, "[%g, %g, %g]", v[0], v[1], v[2]);
  return text;
}

/// (segments, yaw_coefficient_count) copy of ψ's coefficients; (segments, 0) without a heading.
py::array_t<double> yaw_coefficient_array(const PiecewisePolynomial& p) {
  const py::ssize_t segments = p.segment_count(), count = p.yaw_coefficient_count();
  py::array_t<double> a({segments, count});
  std::copy(p.yaw_coefficients().begin(), p.yaw_coefficients().end(), a.mutable_data());
  return a;
}

/// (segments, 3, coefficient_count) copy of the coefficients.
py::array_t<double> coefficient_array(const PiecewisePolynomial& p) {
  const py::ssize_t segments = p.segment_count(), count = p.coefficient_count();
  py::array_t<double> a({segments, py::ssize_t{3}, count});
  std::copy(p.coefficients().begin(), p.coefficients().end(), a.mutable_data());
  return a;
}

Trajectory trajectory_from_arrays(py::handle segment_times, py::handle coefficients,
                                  py::handle yaw_coefficients) {
  std::vector<double> T = to_doubles(segment_times, "segment_times");
  const DoubleArray c = to_double_array(coefficients, "coefficients");
  if (c.ndim() != 3 || c.shape(0) != static_cast<py::ssize_t>(T.size()) || c.shape(1) != 3)
    throw InvalidInput("coefficients: expected shape (" + std::to_string(T.size()) +
                       ", 3, coefficient_count)");
  PiecewisePolynomial p(T, static_cast<int>(c.shape(2)),
                        std::vector<double>(c.data(), c.data() + c.size()));
  if (!yaw_coefficients.is_none()) {
    const DoubleArray y = to_double_array(yaw_coefficients, "yaw_coefficients");
    if (y.ndim() != 2 || y.shape(0) != static_cast<py::ssize_t>(T.size()))
      throw InvalidInput("yaw_coefficients: expected shape (" + std::to_string(T.size()) +
                         ", yaw_coefficient_count)");
    if (y.shape(1) > 0)
      p = p.with_yaw(static_cast<int>(y.shape(1)),
                     std::vector<double>(y.data(), y.data() + y.size()));
  }
  return std::make_shared<PiecewisePolynomial>(std::move(p));
}

py::array_t<double> to_numpy(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

/// The position's optimum, then the heading on its segments with free ends (as `dyntraj solve`).
Trajectory solve(const Arguments& a) {
  const std::vector<Waypoint> w = to_waypoints(a["waypoints"], "waypoints");
  const std::vector<double> T = to_doubles(a["segment_times"], "segment_times");
  const Minimize m = to_minimize(a["minimize"]);
  const YawPlanningOptions yaw{to_minimize(a["yaw_minimize"], "yaw_minimize"), false};
  py::gil_scoped_release release;
  return std::make_shared<PiecewisePolynomial>(
      plan_yaw(solve_minimum_derivative(w, T, m).trajectory, w, yaw));
}

Signature solve_signature() {
  return Signature("", "solve", "Trajectory")
      .arg("waypoints", "Sequence[Waypoint]")
      .arg("segment_times", "ArrayLike")
      .arg("minimize", "Minimize", py::str("snap"))
      .arg("yaw_minimize", "Minimize", py::str("jerk"));
}

py::object optional_default(const std::optional<double>& x) {
  return x ? py::object(py::float_(*x)) : py::object(py::none());
}

/// The defaults shown and used are those of TimeAllocationOptions and KinematicLimits.
Signature allocate_signature() {
  const TimeAllocationOptions d;
  return Signature("", "allocate_times", "AllocationResult")
      .arg("waypoints", "Sequence[Waypoint]")
      .keyword_only()
      .arg("velocity", "float")
      .arg("acceleration", "float")
      .arg("jerk", "Optional[float]", py::none())
      .arg("minimize", "Minimize", py::str(std::string(to_string(d.minimize))))
      .arg("time_weight", "float", py::float_(d.time_weight))
      .arg("rest_to_rest", "bool", py::bool_(d.rest_to_rest))
      .arg("fixed_segment_times", "Optional[ArrayLike]", py::none())
      .arg("initial_segment_times", "Optional[ArrayLike]", py::none())
      .arg("max_evaluations", "int", py::int_(d.max_evaluations))
      .arg("max_wall_time", "float", py::float_(d.max_wall_time))
      .arg("yaw_rate", "Optional[float]", optional_default(d.limits.yaw_rate))
      .arg("yaw_acceleration", "Optional[float]", optional_default(d.limits.yaw_acceleration))
      .arg("yaw_minimize", "Minimize", py::str(std::string(to_string(d.yaw_minimize))))
      .arg("aggressiveness", "float", py::float_(d.aggressiveness))
      .arg("thrust_min", "Optional[float]", optional_default(d.limits.thrust_min))
      .arg("thrust_max", "Optional[float]", optional_default(d.limits.thrust_max))
      .arg("body_rate", "Optional[float]", optional_default(d.limits.body_rate))
      .arg("gravity", "float", py::float_(d.limits.gravity))
      .arg("position_min", "Optional[Sequence[Optional[float]]]", py::none())
      .arg("position_max", "Optional[Sequence[Optional[float]]]", py::none());
}

Allocation allocate(const Arguments& a) {
  const std::vector<Waypoint> w = to_waypoints(a["waypoints"], "waypoints");
  TimeAllocationOptions o;
  o.limits.velocity = to_double(a["velocity"], "velocity");
  o.limits.acceleration = to_double(a["acceleration"], "acceleration");
  if (!a["jerk"].is_none()) o.limits.jerk = to_double(a["jerk"], "jerk");
  o.minimize = to_minimize(a["minimize"]);
  o.time_weight = to_double(a["time_weight"], "time_weight");
  o.rest_to_rest = to_bool(a["rest_to_rest"], "rest_to_rest");
  if (!a["fixed_segment_times"].is_none())
    o.fixed_segment_times = to_doubles(a["fixed_segment_times"], "fixed_segment_times");
  if (!a["initial_segment_times"].is_none())
    o.initial_segment_times = to_doubles(a["initial_segment_times"], "initial_segment_times");
  o.max_evaluations =
      static_cast<int>(to_integer(a["max_evaluations"], "max_evaluations", 0, 1'000'000'000));
  o.max_wall_time = to_double(a["max_wall_time"], "max_wall_time");
  o.limits.yaw_rate = to_optional_double(a["yaw_rate"], "yaw_rate");
  o.limits.yaw_acceleration = to_optional_double(a["yaw_acceleration"], "yaw_acceleration");
  o.yaw_minimize = to_minimize(a["yaw_minimize"], "yaw_minimize");
  o.aggressiveness = to_double(a["aggressiveness"], "aggressiveness");
  o.limits.thrust_min = to_optional_double(a["thrust_min"], "thrust_min");
  o.limits.thrust_max = to_optional_double(a["thrust_max"], "thrust_max");
  o.limits.body_rate = to_optional_double(a["body_rate"], "body_rate");
  o.limits.gravity = to_double(a["gravity"], "gravity");
  o.limits.position_min = to_box_corner(a["position_min"], "position_min");
  o.limits.position_max = to_box_corner(a["position_max"], "position_max");
  Allocation result;
  {
    py::gil_scoped_release release;
    result.result = allocate_times(w, o);
  }
  if (result.result.ok())
    result.trajectory = std::make_shared<PiecewisePolynomial>(std::move(result.result.trajectory));
  result.result.trajectory = PiecewisePolynomial();
  return result;
}

/// Best-of-`repeats` wall time [s] of the plain C++ loop `out[i] = trajectory.evaluate(t[i])`:
/// the reference side of the sample benchmark (benchmarks/python/bench_sample.py). `fresh_output`:
/// `out` is a new std::vector<State> each repeat (the same work as sample(), which returns new
/// arrays), else one vector reused across repeats (its pages already mapped).
double sample_loop_seconds(const PiecewisePolynomial& trajectory, py::handle times, int repeats,
                           bool fresh_output) {
  const DoubleArray t = to_times(times, "times");
  const auto n = static_cast<std::size_t>(t.shape(0));
  const double* in = t.data();
  double best = 1e300;
  py::gil_scoped_release release;
  std::vector<State> reused(fresh_output ? 0 : n);
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    std::vector<State> fresh(fresh_output ? n : 0);
    std::vector<State>& out = fresh_output ? fresh : reused;
    for (std::size_t i = 0; i < n; ++i) out[i] = trajectory.evaluate(in[i]);
    const auto stop = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double>(stop - start).count());
    // Keeps the stores observable so the loop is not optimised away.
    volatile double sink = n > 0 ? out[n / 2].position[0] : 0.0;
    (void)sink;
  }
  return best;
}

}  // namespace

void bind_trajectory(py::module_& m) {
  py::class_<PyWaypoint> waypoint(
      m, "Waypoint",
      "A point the trajectory passes: position fixed, each derivative given is "
      "fixed too, each one left None is free.");
  for (const auto& [name, member, doc] : kHeadingFields)
    waypoint.def_property(
        name, [member](const PyWaypoint& w) { return optional_number(w.waypoint.*member); },
        [member, name](PyWaypoint& w, py::handle v) {
          w.waypoint.*member = to_optional_double(v, name);
        },
        doc);
  def_init(waypoint,
           Signature("Waypoint", "__init__", "None")
               .arg("position", "ArrayLike")
               .arg("velocity", "Optional[ArrayLike]", py::none())
               .arg("acceleration", "Optional[ArrayLike]", py::none())
               .arg("jerk", "Optional[ArrayLike]", py::none())
               .arg("id", "Optional[int]", py::none())
               .arg("yaw", "Optional[float]", py::none())
               .arg("yaw_rate", "Optional[float]", py::none())
               .arg("yaw_acceleration", "Optional[float]", py::none()),
           "Position [m], velocity [m/s], acceleration [m/s²], jerk [m/s³]: 3 numbers each, None "
           "free; yaw [rad] (met modulo 2π), yaw_rate [rad/s], yaw_acceleration [rad/s²]: None "
           "free; id: None is the index in the list it is passed in.",
           [](const Arguments& a) {
             PyWaypoint w;
             set_heading(w.waypoint, a["yaw"], a["yaw_rate"], a["yaw_acceleration"]);
             w.waypoint.position = to_vec3(a["position"], "position");
             w.waypoint.velocity = to_optional_vec3(a["velocity"], "velocity");
             w.waypoint.acceleration = to_optional_vec3(a["acceleration"], "acceleration");
             w.waypoint.jerk = to_optional_vec3(a["jerk"], "jerk");
             if (!a["id"].is_none()) {
               w.id = to_integer(a["id"], "id", std::numeric_limits<WaypointId>::min(),
                                 std::numeric_limits<WaypointId>::max());
               w.waypoint.id = *w.id;
             }
             return w;
           });
  waypoint
      .def_property(
          "position", [](const PyWaypoint& w) { return to_numpy(w.waypoint.position); },
          [](PyWaypoint& w, py::handle v) { w.waypoint.position = to_vec3(v, "position"); },
          "[m], shape (3,)")
      .def_property(
          "velocity", [](const PyWaypoint& w) { return to_numpy_or_none(w.waypoint.velocity); },
          [](PyWaypoint& w, py::handle v) {
            w.waypoint.velocity = to_optional_vec3(v, "velocity");
          },
          "[m/s], shape (3,), or None (free)")
      .def_property(
          "acceleration",
          [](const PyWaypoint& w) { return to_numpy_or_none(w.waypoint.acceleration); },
          [](PyWaypoint& w, py::handle v) {
            w.waypoint.acceleration = to_optional_vec3(v, "acceleration");
          },
          "[m/s²], shape (3,), or None (free)")
      .def_property(
          "jerk", [](const PyWaypoint& w) { return to_numpy_or_none(w.waypoint.jerk); },
          [](PyWaypoint& w, py::handle v) { w.waypoint.jerk = to_optional_vec3(v, "jerk"); },
          "[m/s³], shape (3,), or None (free)")
      .def_property_readonly(
          "id", [](const PyWaypoint& w) { return w.id; },
          "The caller's name for it, or None: its index in the list it is passed in")
      .def(py::pickle(
          [](const PyWaypoint& w) {
            return py::make_tuple(
                to_numpy(w.waypoint.position), to_numpy_or_none(w.waypoint.velocity),
                to_numpy_or_none(w.waypoint.acceleration), to_numpy_or_none(w.waypoint.jerk), w.id,
                optional_number(w.waypoint.yaw), optional_number(w.waypoint.yaw_rate),
                optional_number(w.waypoint.yaw_acceleration));
          },
          [](const py::tuple& t) {
            // 5 items: pickled before the heading existed.
            if (t.size() != 5 && t.size() != 8)
              throw InvalidInput("Waypoint state: expected 8 items");
            PyWaypoint w;
            w.waypoint.position = to_vec3(t[0], "position");
            w.waypoint.velocity = to_optional_vec3(t[1], "velocity");
            w.waypoint.acceleration = to_optional_vec3(t[2], "acceleration");
            w.waypoint.jerk = to_optional_vec3(t[3], "jerk");
            if (!t[4].is_none()) w.waypoint.id = *(w.id = t[4].cast<WaypointId>());
            if (t.size() == 8) set_heading(w.waypoint, t[5], t[6], t[7]);
            return w;
          }))
      .def("__repr__", [](const PyWaypoint& w) {
        std::string text = "Waypoint(position=" + vec3_text(w.waypoint.position);
        if (w.waypoint.velocity) text += ", velocity=" + vec3_text(*w.waypoint.velocity);
        if (w.waypoint.acceleration)
          text += ", acceleration=" + vec3_text(*w.waypoint.acceleration);
        if (w.waypoint.jerk) text += ", jerk=" + vec3_text(*w.waypoint.jerk);
        for (const auto& [name, member, doc] : kHeadingFields)
          if (const auto& value = w.waypoint.*member)
            text += std::string(", ") + name + "=" + number_text(*value);
        if (w.id) text += ", id=" + std::to_string(*w.id);
        return text + ")";
      });

  py::class_<State> state(m, "State",
                          "Position and derivatives up to snap, and the heading, at one instant.");
  def_init(state,
           Signature("State", "__init__", "None")
               .arg("position", "Optional[ArrayLike]", py::none())
               .arg("velocity", "Optional[ArrayLike]", py::none())
               .arg("acceleration", "Optional[ArrayLike]", py::none())
               .arg("jerk", "Optional[ArrayLike]", py::none())
               .arg("snap", "Optional[ArrayLike]", py::none())
               .arg("yaw", "Optional[float]", py::none())
               .arg("yaw_rate", "Optional[float]", py::none())
               .arg("yaw_acceleration", "Optional[float]", py::none()),
           "Each derivative 3 numbers [m/s^k], None zero; yaw [rad], yaw_rate [rad/s], "
           "yaw_acceleration [rad/s²], None zero.",
           [](const Arguments& a) {
             return make_state(a["position"], a["velocity"], a["acceleration"], a["jerk"],
                               a["snap"], a["yaw"], a["yaw_rate"], a["yaw_acceleration"]);
           });
  state
      .def_property_readonly(
          "position", [](const State& s) { return to_numpy(s.position); }, "[m], shape (3,)")
      .def_property_readonly(
          "velocity", [](const State& s) { return to_numpy(s.velocity); }, "[m/s], shape (3,)")
      .def_property_readonly(
          "acceleration", [](const State& s) { return to_numpy(s.acceleration); },
          "[m/s²], shape (3,)")
      .def_property_readonly(
          "jerk", [](const State& s) { return to_numpy(s.jerk); }, "[m/s³], shape (3,)")
      .def_property_readonly(
          "snap", [](const State& s) { return to_numpy(s.snap); }, "[m/s⁴], shape (3,)")
      .def_readonly("yaw", &State::yaw, "Heading ψ [rad], unwrapped (may leave [−π, π])")
      .def_readonly("yaw_rate", &State::yaw_rate, "ψ̇ [rad/s]")
      .def_readonly("yaw_acceleration", &State::yaw_acceleration, "ψ̈ [rad/s²]")
      .def(py::pickle(
          [](const State& s) {
            return py::make_tuple(to_numpy(s.position), to_numpy(s.velocity),
                                  to_numpy(s.acceleration), to_numpy(s.jerk), to_numpy(s.snap),
                                  s.yaw, s.yaw_rate, s.yaw_acceleration);
          },
          [](const py::tuple& t) {
            // 5 items: pickled before the heading existed.
            if (t.size() == 5)
              return make_state(t[0], t[1], t[2], t[3], t[4], py::none(), py::none(), py::none());
            if (t.size() != 8) throw InvalidInput("State state: expected 8 items");
            return make_state(t[0], t[1], t[2], t[3], t[4], t[5], t[6], t[7]);
          }))
      .def("__repr__", [](const State& s) {
        return "State(position=" + vec3_text(s.position) + ", velocity=" + vec3_text(s.velocity) +
               ", acceleration=" + vec3_text(s.acceleration) + ", yaw=" + number_text(s.yaw) + ")";
      });

  py::class_<PiecewisePolynomial, std::shared_ptr<PiecewisePolynomial>> trajectory(
      m, "Trajectory",
      "A piecewise polynomial from t = 0 [s]; clamped outside [0, duration] (start state before, "
      "final position at rest after). Immutable: safe to share between threads.");
  def_init(trajectory,
           Signature("Trajectory", "__init__", "None")
               .arg("segment_times", "ArrayLike")
               .arg("coefficients", "ArrayLike")
               .arg("yaw_coefficients", "Optional[ArrayLike]", py::none()),
           "From segment durations [s] and coefficients of shape (segments, 3, count), ascending "
           "powers of the local time; the heading's of shape (segments, yaw_count), or None.",
           [](const Arguments& a) {
             return trajectory_from_arrays(a["segment_times"], a["coefficients"],
                                           a["yaw_coefficients"]);
           });
  def_sample_method<const PiecewisePolynomial>(
      trajectory, Signature("Trajectory", "evaluate", "State").arg("t", "float"),
      "State at time t [s] (clamped outside [0, duration]); a non-finite t raises InvalidInput.",
      [](const PiecewisePolynomial& p, py::handle t) { return p.evaluate(to_time(t, "t")); });
  def_method<const PiecewisePolynomial>(
      trajectory,
      Signature("Trajectory", "sample", "Samples")
          .arg("times", "ArrayLike")
          .keyword_only()
          .arg("out", "Optional[Samples]", py::none()),
      "States at every time [s] of a 1-D array, in one C++ loop without the GIL: dict of "
      "(N, 3) float64 arrays 'position' … 'snap', (N,) 'yaw', 'yaw_rate', "
      "'yaw_acceleration', and 't' (N,). out: the dict of an earlier "
      "call with as many times, whose arrays are filled instead of new ones.",
      [](const PiecewisePolynomial& p, const Arguments& a) {
        PiecewisePolynomial::SegmentHint hint;  // sorted times skip the segment lookup
        return sample_states(a["times"], a["out"],
                             [&p, &hint](double t) noexcept { return p.evaluate(t, hint); });
      });
  def_method<const PiecewisePolynomial>(
      trajectory, Signature("Trajectory", "max_norm", "tuple[float, float]").arg("order", "int"),
      "Exact max of ‖p^(order)‖ (order 1..4) over the trajectory and the time it is reached: "
      "(value [m/s^order], time [s]).",
      [](const PiecewisePolynomial& p, const Arguments& a) {
        const NormMaximum peak =
            max_norm(p, static_cast<int>(to_integer(a["order"], "order", 1, 4)));
        return py::make_tuple(peak.value, peak.time);
      });
  trajectory.def_property_readonly("duration", &PiecewisePolynomial::duration, "Σ T_i [s]")
      .def_property_readonly("segment_count", &PiecewisePolynomial::segment_count)
      .def_property_readonly("coefficient_count", &PiecewisePolynomial::coefficient_count)
      .def_property_readonly(
          "segment_times",
          [](const PiecewisePolynomial& p) { return to_numpy(p.segment_durations()); },
          "T_i [s], shape (segments,)")
      .def_property_readonly("coefficients", &coefficient_array,
                             "Shape (segments, 3, coefficient_count), ascending powers of τ = t − "
                             "t_i [m/s^j]")
      .def_property_readonly("has_yaw", &PiecewisePolynomial::has_yaw,
                             "A heading ψ is planned (some waypoint gave a yaw)")
      .def_property_readonly("yaw_coefficients", &yaw_coefficient_array,
                             "ψ's coefficients, shape (segments, yaw_coefficient_count), ascending "
                             "powers of τ [rad/s^j]; (segments, 0) without a heading")
      .def(py::pickle(
          [](const PiecewisePolynomial& p) {
            return py::make_tuple(to_numpy(p.segment_durations()), coefficient_array(p),
                                  yaw_coefficient_array(p));
          },
          [](const py::tuple& state) {
            // 2 items: pickled before the heading existed.
            if (state.size() != 2 && state.size() != 3)
              throw InvalidInput("Trajectory state: expected 3 items");
            return trajectory_from_arrays(
                state[0], state[1],
                state.size() == 3 ? py::object(state[2]) : py::object(py::none()));
          }))
      .def("__repr__", [](const PiecewisePolynomial& p) {
        return "Trajectory(segments=" + std::to_string(p.segment_count()) +
               ", duration=" + std::to_string(p.duration()) + ")";
      });

  py::class_<Allocation>(m, "AllocationResult", "What allocate_times returns.")
      .def_property_readonly(
          "trajectory", [](const Allocation& a) { return a.trajectory; },
          "The trajectory (within the limits on its free segments), or None when infeasible")
      .def_property_readonly(
          "segment_times", [](const Allocation& a) { return to_numpy(a.result.segment_times); },
          "T_i [s]")
      .def_property_readonly(
          "status", [](const Allocation& a) { return std::string(to_string(a.result.status)); },
          "'converged' | 'evaluation_limit' | 'time_limit' | 'optimizer_failed' | 'infeasible'")
      .def_property_readonly(
          "ok", [](const Allocation& a) { return a.result.ok(); }, "A trajectory was returned")
      .def_property_readonly(
          "message", [](const Allocation& a) { return a.result.message; }, "Why it stopped")
      .def_property_readonly(
          "duration", [](const Allocation& a) { return a.result.duration; }, "[s]")
      .def_property_readonly(
          "cost", [](const Allocation& a) { return a.result.cost; }, "J of the trajectory")
      .def_property_readonly(
          "max_speed", [](const Allocation& a) { return a.result.max_speed; }, "[m/s], exact")
      .def_property_readonly(
          "max_acceleration", [](const Allocation& a) { return a.result.max_acceleration; },
          "[m/s²], exact")
      .def_property_readonly(
          "max_jerk", [](const Allocation& a) { return a.result.max_jerk; }, "[m/s³], exact")
      .def_property_readonly(
          "max_yaw_rate", [](const Allocation& a) { return a.result.max_yaw_rate; },
          "[rad/s], exact; 0 without a heading")
      .def_property_readonly(
          "max_yaw_acceleration", [](const Allocation& a) { return a.result.max_yaw_acceleration; },
          "[rad/s²], exact")
      .def_property_readonly(
          "min_thrust", [](const Allocation& a) { return a.result.min_thrust; },
          "[m/s²], exact min of the collective thrust ‖a + g e3‖")
      .def_property_readonly(
          "max_thrust", [](const Allocation& a) { return a.result.max_thrust; },
          "[m/s²], exact max of the collective thrust")
      .def_property_readonly(
          "max_body_rate", [](const Allocation& a) { return a.result.max_body_rate; },
          "[rad/s], proven upper bound on ‖Ω‖; 0 unless body_rate is given")
      .def_property_readonly(
          "min_position", [](const Allocation& a) { return to_numpy(a.result.min_position); },
          "[m], exact per-axis minimum of the position")
      .def_property_readonly(
          "max_position", [](const Allocation& a) { return to_numpy(a.result.max_position); },
          "[m], exact per-axis maximum of the position")
      .def_property_readonly(
          "evaluations", [](const Allocation& a) { return a.result.evaluations; },
          "Objective evaluations used")
      .def_property_readonly(
          "time_scale", [](const Allocation& a) { return a.result.time_scale; },
          "Final stretch that enforced the limits")
      .def_property_readonly(
          "wall_time", [](const Allocation& a) { return a.result.wall_time; }, "[s] whole call")
      .def("__repr__", [](const Allocation& a) {
        return "AllocationResult(status='" + std::string(to_string(a.result.status)) +
               "', duration=" + std::to_string(a.result.duration) + ")";
      });

  def_function(m, solve_signature(),
               "Minimum-derivative trajectory through the waypoints for fixed segment times [s] "
               "(one per segment); minimize: 'acceleration' | 'jerk' | 'snap'. Where waypoints "
               "give a yaw, the heading is planned on the same segments (docs/heading.md), "
               "minimising yaw_minimize. Raises InvalidInput (ValueError) naming the field.",
               &solve);
  def_function(
      m, allocate_signature(),
      "Segment times under speed [m/s], acceleration [m/s²] (and jerk [m/s³], yaw rate [rad/s], "
      "yaw acceleration [rad/s²], collective thrust range [m/s²] under gravity [m/s²], body rate "
      "[rad/s]) limits, and the trajectory through them. rest_to_rest fixes zero derivatives at "
      "both ends where the waypoints leave them free. aggressiveness in [0, 1]: above 0 the "
      "waypoint derivatives move too, for a shorter trajectory within the same exact limits "
      "(docs/time-allocation.md). An infeasible problem returns status 'infeasible' and "
      "trajectory None; malformed input raises InvalidInput (ValueError).",
      &allocate);
  def_function(m,
               Signature("", "_sample_loop_seconds", "float")
                   .arg("trajectory", "Trajectory")
                   .arg("times", "ArrayLike")
                   .arg("repeats", "int", py::int_(5))
                   .arg("fresh_output", "bool", py::bool_(true)),
               "Best-of-repeats wall time [s] of the plain C++ evaluate loop over `times`.",
               [](const Arguments& a) {
                 if (!py::isinstance<PiecewisePolynomial>(a["trajectory"]))
                   wrong_type("trajectory",
                              "expected a dyntraj.Trajectory, got " + describe(a["trajectory"]));
                 return sample_loop_seconds(
                     a["trajectory"].cast<const PiecewisePolynomial&>(), a["times"],
                     static_cast<int>(to_integer(a["repeats"], "repeats", 1, 1'000'000)),
                     to_bool(a["fresh_output"], "fresh_output"));
               });
}

}  // namespace dyntraj::python
