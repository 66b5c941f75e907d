/// DynamicTrajectory: the reference that keeps changing while it is flown.

#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>

#include "bindings.hpp"
#include "convert.hpp"
#include "dyntraj/dynamic_trajectory.hpp"

namespace dyntraj::python {

namespace {

DynamicLimits to_limits(py::handle value) {
  if (!py::isinstance<py::dict>(value))
    throw InvalidInput("limits: expected a dict(velocity=..., acceleration=..., jerk=...), got " +
                       describe(value));
  DynamicLimits limits;
  bool velocity = false, acceleration = false;
  for (const auto& [key, item] : py::reinterpret_borrow<py::dict>(value)) {
    const std::string name = py::str(key);
    if (name == "velocity") {
      limits.velocity = to_double(item, "limits.velocity");
      velocity = true;
    } else if (name == "acceleration") {
      limits.acceleration = to_double(item, "limits.acceleration");
      acceleration = true;
    } else if (name == "jerk") {
      if (!item.is_none()) limits.jerk = to_double(item, "limits.jerk");
    } else if (name == "yaw_rate") {
      limits.yaw_rate = to_optional_double(item, "limits.yaw_rate");
    } else if (name == "yaw_acceleration") {
      limits.yaw_acceleration = to_optional_double(item, "limits.yaw_acceleration");
    } else if (name == "thrust_min") {
      limits.thrust_min = to_optional_double(item, "limits.thrust_min");
    } else if (name == "thrust_max") {
      limits.thrust_max = to_optional_double(item, "limits.thrust_max");
    } else if (name == "body_rate") {
      limits.body_rate = to_optional_double(item, "limits.body_rate");
    } else if (name == "gravity") {
      limits.gravity = to_double(item, "limits.gravity");
    } else {
      throw InvalidInput("limits: unknown key \"" + name +
                         "\" (expected velocity, acceleration, jerk, yaw_rate, yaw_acceleration, "
                         "thrust_min, thrust_max, body_rate, gravity)");
    }
  }
  if (!velocity || !acceleration)
    throw InvalidInput("limits: velocity and acceleration are required");
  // The options' own check leaves the heading's limits to the allocation: name them here.
  for (const auto& [limit, name] : {std::pair{limits.yaw_rate, "limits.yaw_rate"},
                                    std::pair{limits.yaw_acceleration, "limits.yaw_acceleration"}})
    if (limit && !(std::isfinite(*limit) && *limit > 0.0))
      throw InvalidInput(std::string(name) + ": must be finite and > 0, got " +
                         std::to_string(*limit));
  return limits;
}

ModificationPolicy to_policy(py::handle value) {
  const std::string name = to_text(value, "policy");
  for (ModificationPolicy p : {ModificationPolicy::full, ModificationPolicy::regenerate_only,
                               ModificationPolicy::modifiers_only})
    if (name == to_string(p)) return p;
  throw InvalidInput("policy: unknown policy \"" + name +
                     "\" (expected full, regenerate_only or modifiers_only)");
}

ModifierKind to_modifier(py::handle value) {
  const std::string name = to_text(value, "modifier");
  for (ModifierKind k : {ModifierKind::gaussian, ModifierKind::bump})
    if (name == to_string(k)) return k;
  throw InvalidInput("modifier: unknown modifier \"" + name + "\" (expected gaussian or bump)");
}

/// The one place Python keywords become DynamicTrajectoryOptions (docs/python.md lists them).
/// Unknown keywords raise InvalidInput naming them; the C++ constructor checks the values.
DynamicTrajectoryOptions dynamic_options(const py::kwargs& kwargs) {
  DynamicTrajectoryOptions o;
  o.mode = RegenerationMode::simulated_clock;
  bool has_limits = false;
  for (const auto& [key, value] : kwargs) {
    const std::string name = py::str(key);
    if (name == "limits") {
      o.limits = to_limits(value);
      has_limits = true;
    } else if (name == "clock") {
      const std::string clock = to_text(value, "clock");
      if (clock == "simulated")
        o.mode = RegenerationMode::simulated_clock;
      else if (clock == "steady")
        o.mode = RegenerationMode::worker_thread;
      else
        throw InvalidInput("clock: expected \"simulated\" or \"steady\", got \"" + clock + "\"");
    } else if (name == "computation_time") {
      if (!value.is_none()) o.simulated_computation_time = to_double(value, "computation_time");
    } else if (name == "minimize") {
      o.minimize = to_minimize(value);
    } else if (name == "aggressiveness") {
      o.aggressiveness = to_double(value, "aggressiveness");
    } else if (name == "time_weight") {
      o.tuning.time_weight = to_double(value, "time_weight");
    } else if (name == "max_evaluations") {
      o.tuning.max_evaluations =
          static_cast<int>(to_integer(value, "max_evaluations", 0, 1'000'000'000));
    } else if (name == "max_wall_time") {
      o.tuning.max_wall_time = to_double(value, "max_wall_time");
    } else if (name == "policy") {
      o.policy = to_policy(value);
    } else if (name == "modifier") {
      o.modifier_kind = to_modifier(value);
    } else if (name == "security_factor") {
      o.security_factor = to_double(value, "security_factor");
    } else if (name == "n_smooth") {
      o.n_smooth = static_cast<int>(to_integer(value, "n_smooth", -1000, 1000));
    } else if (name == "alpha") {
      o.alpha = to_double(value, "alpha");
    } else if (name == "added_delay") {
      o.added_delay = to_double(value, "added_delay");
    } else if (name == "initial_computation_time") {
      o.tuning.initial_computation_time = to_double(value, "initial_computation_time");
    } else if (name == "limit_margin") {
      o.tuning.limit_margin = to_double(value, "limit_margin");
    } else if (name == "modifier_limit_factor") {
      o.tuning.modifier_limit_factor = to_double(value, "modifier_limit_factor");
    } else if (name == "modifier_neighbour_leak") {
      o.tuning.modifier_neighbour_leak = to_double(value, "modifier_neighbour_leak");
    } else if (name == "warm_start") {
      o.tuning.warm_start = to_bool(value, "warm_start");
    } else if (name == "max_regeneration_attempts") {
      o.tuning.max_regeneration_attempts =
          static_cast<int>(to_integer(value, "max_regeneration_attempts", -1000, 1000));
    } else if (name == "regeneration_hold") {
      o.tuning.regeneration_hold = to_double(value, "regeneration_hold");
    } else if (name == "bump_rescue") {
      o.tuning.bump.rescue = to_bool(value, "bump_rescue");
    } else if (name == "bump_start_back") {
      o.tuning.bump.start_back =
          static_cast<int>(to_integer(value, "bump_start_back", -1000, 1000));
    } else {
      throw InvalidInput("DynamicTrajectory: unknown option \"" + name + "\" (docs/python.md)");
    }
  }
  if (!has_limits) throw InvalidInput("limits: required, e.g. dict(velocity=5, acceleration=5)");
  return o;
}

py::dict stats_dict(const DynamicTrajectoryStats& s) {
  py::dict d;
  d["modifiers_added"] = s.modifiers_added;
  d["regenerations"] = s.regenerations;
  d["swaps"] = s.swaps;
  d["discarded"] = s.discarded;
  d["failed"] = s.failed;
  d["rejected"] = s.rejected;
  d["modifiers_widened"] = s.modifiers_widened;
  d["modifiers_reshaped"] = s.modifiers_reshaped;
  d["modifiers_scaled"] = s.modifiers_scaled;
  d["bump_rescues"] = s.bump_rescues;
  d["carried_over"] = s.carried_over;
  d["retries"] = s.retries;
  d["deferred"] = s.deferred;
  d["fallbacks"] = s.fallbacks;
  d["changes_dropped"] = s.changes_dropped;
  d["events_lost"] = s.events_lost;
  d["last_failure"] = s.last_failure;
  return d;
}

/// One event as a dict: the keys its kind uses (docs/python.md).
py::dict event_dict(const DynamicEvent& e) {
  py::dict d;
  d["kind"] = std::string(to_string(e.kind));
  d["time"] = e.time;
  if (e.request != 0) d["request"] = e.request;
  if (e.regeneration != 0) d["regeneration"] = e.regeneration;
  if (e.waypoint >= 0) d["waypoint"] = e.waypoint;
  switch (e.kind) {
    case EventKind::modifier_added:
    case EventKind::swap:
    case EventKind::waypoint_passed:
    case EventKind::regeneration_finished:
      d["at"] = e.at;
      break;
    default:
      break;
  }
  if (e.kind == EventKind::modifier_added || e.kind == EventKind::waypoint_passed ||
      e.kind == EventKind::change_dropped)
    d["miss"] = e.miss;
  if (e.attempt != 0) d["attempt"] = e.attempt;
  if (e.by != 0) d["by"] = e.by;
  if (e.modifier) d["modifier"] = std::string(to_string(*e.modifier));
  if (e.limit_action) d["limit_action"] = std::string(to_string(*e.limit_action));
  if (!e.reason.empty()) d["reason"] = e.reason;
  return d;
}

py::list waypoint_times_list(const std::vector<WaypointTime>& times) {
  py::list list;
  for (const WaypointTime& w : times) list.append(py::make_tuple(w.id, w.time));
  return list;
}

/// Ids for waypoints appended without one: after every id the trajectory has seen.
WaypointId next_free_id(DynamicTrajectory& d) {
  WaypointId next = 0;
  for (const Waypoint& w : d.waypoints()) next = std::max(next, w.id + 1);
  for (const WaypointTime& w : d.passed_waypoints()) next = std::max(next, w.id + 1);
  return next;
}

using Writer = ModificationResult (DynamicTrajectory::*)(std::span<const Waypoint>);

template <Writer write>
ModificationResult write_waypoints(DynamicTrajectory& d, py::handle waypoints, WaypointId first) {
  const std::vector<Waypoint> w = to_waypoints(waypoints, "waypoints", first);
  py::gil_scoped_release release;
  return (d.*write)(w);
}

}  // namespace

void bind_dynamic(py::module_& m) {
  py::class_<ModificationResult>(m, "ModificationResult",
                                 "What a set / append / modify / remove call did.")
      .def_property_readonly(
          "outcome", [](const ModificationResult& r) { return std::string(to_string(r.outcome)); },
          "'modifier' | 'regenerate' | 'rejected'")
      .def_property_readonly("accepted", &ModificationResult::accepted)
      .def_readonly("reason", &ModificationResult::reason, "Why it was rejected ('' otherwise)")
      .def_readonly("time", &ModificationResult::time, "[s] the trajectory's time at the call")
      .def_readonly("security_time", &ModificationResult::security_time, "[s] T_security")
      .def_readonly("waypoint_time", &ModificationResult::waypoint_time,
                    "[s] when the live reference reaches the waypoint, or None")
      .def_readonly("request_id", &ModificationResult::request_id,
                    "The request's number in events() (0 when rejected)")
      .def_readonly("regeneration", &ModificationResult::regeneration,
                    "The regeneration answering it (outcome 'regenerate'), else 0")
      .def_property_readonly(
          "limit_action",
          [](const ModificationResult& r) -> py::object {
            if (!r.limit_action) return py::none();
            return py::str(std::string(to_string(*r.limit_action)));
          },
          "Bump modifiers: 'within_limits' | 'widened' | 'reshaped' | 'scaled' | 'rejected'; "
          "else None")
      .def_readonly("residual_miss", &ModificationResult::residual_miss,
                    "[m] how far F(t_w) stays from the target (limit_action 'scaled')")
      .def("__repr__", [](const ModificationResult& r) {
        return "ModificationResult(outcome='" + std::string(to_string(r.outcome)) + "'" +
               (r.reason.empty() ? "" : ", reason='" + r.reason + "'") + ")";
      });

  py::class_<DynamicTrajectory>(
      m, "DynamicTrajectory",
      "The reference F(t) a controller samples while waypoints keep moving. Time is seconds on "
      "the trajectory's clock (the largest t given to evaluate or set_time). Keywords: see "
      "docs/python.md (limits=dict(velocity=, acceleration=[, jerk=]) is required).")
      .def(py::init([](py::handle start, const py::kwargs& kwargs) {
             if (!start.is_none() && !py::isinstance<State>(start))
               throw InvalidInput("start: expected a dyntraj.State, got " + describe(start));
             const State s = start.is_none() ? State{} : start.cast<State>();
             DynamicTrajectoryOptions options = dynamic_options(kwargs);
             return std::make_unique<DynamicTrajectory>(s, std::move(options));
           }),
           py::arg("start") = py::none())
      .def(
          "set_waypoints",
          [](DynamicTrajectory& d, py::handle w) {
            return write_waypoints<&DynamicTrajectory::set_waypoints>(d, w, 0);
          },
          py::arg("waypoints"),
          "Replaces every waypoint (a waypoint without id gets its index). The first call "
          "generates the first trajectory.")
      .def(
          "append_waypoints",
          [](DynamicTrajectory& d, py::handle w) {
            return write_waypoints<&DynamicTrajectory::append_waypoints>(d, w, next_free_id(d));
          },
          py::arg("waypoints"),
          "Appends after the last waypoint; a waypoint without id gets the next unused one.")
      .def(
          "modify_waypoint",
          [](DynamicTrajectory& d, py::handle id, py::handle position, py::handle velocity,
             py::handle acceleration, py::handle yaw) {
            const WaypointId w = to_integer(id, "id", std::numeric_limits<WaypointId>::min(),
                                            std::numeric_limits<WaypointId>::max());
            const Eigen::Vector3d p = to_vec3(position, "position");
            const auto v = to_optional_vec3(velocity, "velocity");
            const auto a = to_optional_vec3(acceleration, "acceleration");
            const auto heading = to_optional_double(yaw, "yaw");
            py::gil_scoped_release release;
            return d.modify_waypoint(w, p, v, a, heading);
          },
          py::arg("id"), py::arg("position"), py::arg("velocity") = py::none(),
          py::arg("acceleration") = py::none(), py::arg("yaw") = py::none(),
          "Moves waypoint `id` to position [m] (velocity [m/s], acceleration [m/s²] replace the "
          "fixed ones; yaw [rad] the heading there). A modifier inside the security zone, a "
          "regeneration outside it.")
      .def(
          "remove_waypoint",
          [](DynamicTrajectory& d, py::handle id) {
            const WaypointId w = to_integer(id, "id", std::numeric_limits<WaypointId>::min(),
                                            std::numeric_limits<WaypointId>::max());
            py::gil_scoped_release release;
            return d.remove_waypoint(w);
          },
          py::arg("id"))
      .def(
          "set_time",
          [](DynamicTrajectory& d, py::handle t) {
            const double time = to_double(t, "t");
            py::gil_scoped_release release;
            d.set_time(time);
          },
          py::arg("t"), "Advances the clock to t [s]; simulated clock: processes what became due.")
      .def(
          "evaluate",
          [](DynamicTrajectory& d, py::handle t) { return d.evaluate(to_double(t, "t")); },
          py::arg("t"), "F(t) [s → State]; advances the clock to t. Lock-free: any thread.")
      .def(
          "preview",
          [](const DynamicTrajectory& d, py::handle t) { return d.preview(to_double(t, "t")); },
          py::arg("t"), "F(t) without advancing the clock.")
      .def(
          "sample",
          [](const DynamicTrajectory& d, py::handle times, py::handle out) {
            PiecewisePolynomial::SegmentHint hint;  // sorted times skip the segment lookup
            return sample_states(times, out,
                                 [&d, &hint](double t) noexcept { return d.preview(t, hint); });
          },
          py::arg("times"), py::kw_only(), py::arg("out") = py::none(),
          "preview() at every time [s] of a 1-D array in one C++ loop without the GIL (does not "
          "advance the clock): dict of (N, 3) arrays 'position' … 'snap', and 't'; out: as "
          "Trajectory.sample.")
      .def("wait_idle", &DynamicTrajectory::wait_idle, py::call_guard<py::gil_scoped_release>(),
           "Steady clock: blocks until no regeneration runs or is wanted.")
      .def_property_readonly("now", &DynamicTrajectory::now, "The trajectory's time [s]")
      .def_property_readonly("has_trajectory", &DynamicTrajectory::has_trajectory)
      .def("stats", [](DynamicTrajectory& d) { return stats_dict(d.stats()); })
      .def(
          "events",
          [](DynamicTrajectory& d) {
            std::vector<DynamicEvent> events;
            {
              py::gil_scoped_release release;
              events = d.drain_events();
            }
            py::list list;
            for (const DynamicEvent& e : events) list.append(event_dict(e));
            return list;
          },
          "The events since the last call, oldest first, as dicts (kind, time, and the keys the "
          "kind uses: request, regeneration, waypoint, at, miss, attempt, by, modifier, "
          "limit_action, reason). Every accepted request ends with one of request_flown, "
          "request_superseded, change_dropped.")
      .def(
          "waypoints",
          [](DynamicTrajectory& d) {
            py::list list;
            for (const Waypoint& w : d.waypoints()) list.append(py::cast(PyWaypoint{w, w.id}));
            return list;
          },
          "The active waypoints (targets after every accepted modification), in flight order.")
      .def(
          "waypoint_times",
          [](DynamicTrajectory& d) { return waypoint_times_list(d.waypoint_times()); },
          "[(id, time [s])] of the active waypoints in the live reference.")
      .def(
          "passed_waypoints",
          [](DynamicTrajectory& d) { return waypoint_times_list(d.passed_waypoints()); },
          "[(id, time [s])] of the waypoints passed so far.")
      .def("security_time", &DynamicTrajectory::security_time, "T_security [s] now")
      .def("in_security_zone", &DynamicTrajectory::in_security_zone)
      .def("swap_times", &DynamicTrajectory::swap_times, "Times [s] the reference was swapped")
      .def("computation_time", &DynamicTrajectory::computation_time, py::arg("waypoint_count"),
           "T_computation(n) as learned so far [s]")
      .def("set_computation_time", &DynamicTrajectory::set_computation_time,
           py::arg("waypoint_count"), py::arg("seconds"));
}

}  // namespace dyntraj::python
