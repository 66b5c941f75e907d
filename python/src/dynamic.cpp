/// DynamicTrajectory: the reference that keeps changing while it is flown.

#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "bindings.hpp"
#include "convert.hpp"
#include "dyntraj/dynamic_trajectory.hpp"
#include "signature.hpp"

namespace dyntraj::python {

namespace {

DynamicLimits to_limits(py::handle value) {
  if (!py::isinstance<py::dict>(value))
    wrong_type("limits",
               "expected a dict(velocity=..., acceleration=..., jerk=...), got " + describe(value));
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
    } else if (name == "position_min") {
      limits.position_min = to_box_corner(item, "limits.position_min");
    } else if (name == "position_max") {
      limits.position_max = to_box_corner(item, "limits.position_max");
    } else {
      throw InvalidInput("limits: unknown key \"" + name +
                         "\" (expected velocity, acceleration, jerk, yaw_rate, yaw_acceleration, "
                         "thrust_min, thrust_max, body_rate, gravity, position_min, position_max)");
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

/// The keywords DynamicTrajectory takes besides start, limits, clock and computation_time.
const char* const kDynamicOptions[] = {
    "minimize",
    "aggressiveness",
    "policy",
    "modifier",
    "security_factor",
    "n_smooth",
    "alpha",
    "added_delay",
    "time_weight",
    "max_evaluations",
    "max_wall_time",
    "initial_computation_time",
    "limit_margin",
    "modifier_limit_factor",
    "modifier_neighbour_leak",
    "warm_start",
    "max_regeneration_attempts",
    "regeneration_hold",
    "bump_rescue",
    "bump_start_back",
};

Signature dynamic_signature() {
  return Signature("DynamicTrajectory", "__init__", "None")
      .arg("start", "Optional[State]", py::none())
      .keyword_only()
      .arg("limits", "dict[str, float]")
      .arg("clock", "Literal['simulated', 'steady']", py::str("simulated"))
      .arg("computation_time", "Optional[float]", py::none())
      .options("options", {std::begin(kDynamicOptions), std::end(kDynamicOptions)});
}

/// The one place Python keywords become DynamicTrajectoryOptions (docs/python.md lists them); the
/// signature has refused unknown ones, the C++ constructor checks the values.
DynamicTrajectoryOptions dynamic_options(const Arguments& a) {
  DynamicTrajectoryOptions o;
  o.limits = to_limits(a["limits"]);
  const std::string clock = to_text(a["clock"], "clock");
  if (clock == "simulated")
    o.mode = RegenerationMode::simulated_clock;
  else if (clock == "steady")
    o.mode = RegenerationMode::worker_thread;
  else
    throw InvalidInput("clock: expected \"simulated\" or \"steady\", got \"" + clock + "\"");
  if (!a["computation_time"].is_none())
    o.simulated_computation_time = to_double(a["computation_time"], "computation_time");
  for (const auto& [key, value] : a.options()) {
    const std::string name = py::str(key);
    if (name == "minimize") {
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
      throw std::logic_error("DynamicTrajectory: option " + name + " is accepted but not read");
    }
  }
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
  d["extensions"] = s.extensions;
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
    case EventKind::plan_extended:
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

  py::class_<DynamicTrajectory> cls(
      m, "DynamicTrajectory",
      "The reference F(t) a controller samples while waypoints keep moving. Time is seconds on "
      "the trajectory's clock (the largest t given to evaluate or set_time). Keywords: see "
      "docs/python.md (limits=dict(velocity=, acceleration=[, jerk=]) is required).");
  def_init(cls, dynamic_signature(),
           "limits: dict of velocity [m/s] and acceleration [m/s²] (required), jerk, yaw_rate, "
           "yaw_acceleration, thrust_min, thrust_max, body_rate, gravity, position_min and "
           "position_max (3 entries, each a float or None). clock 'simulated': "
           "regenerations run inline, charged computation_time [s] (None: the measured time); "
           "'steady': a worker thread. options: docs/python.md.",
           [](const Arguments& a) {
             const py::handle start = a["start"];
             if (!start.is_none() && !py::isinstance<State>(start))
               wrong_type("start", "expected a dyntraj.State, got " + describe(start));
             const State s = start.is_none() ? State{} : start.cast<State>();
             DynamicTrajectoryOptions options = dynamic_options(a);
             return std::make_unique<DynamicTrajectory>(s, std::move(options));
           });
  const auto method = [&cls](Signature signature, std::string_view text, auto f) {
    def_method<DynamicTrajectory>(cls, std::move(signature), text, f);
  };
  const auto writer = [](const char* name) {
    return Signature("DynamicTrajectory", name, "ModificationResult")
        .arg("waypoints", "Sequence[Waypoint]");
  };
  method(writer("set_waypoints"),
         "Replaces every waypoint (a waypoint without id gets its index). The first call "
         "generates the first trajectory.",
         [](DynamicTrajectory& d, const Arguments& a) {
           return write_waypoints<&DynamicTrajectory::set_waypoints>(d, a["waypoints"], 0);
         });
  method(writer("append_waypoints"),
         "Appends after the last waypoint; a waypoint without id gets the next unused one.",
         [](DynamicTrajectory& d, const Arguments& a) {
           return write_waypoints<&DynamicTrajectory::append_waypoints>(d, a["waypoints"],
                                                                        next_free_id(d));
         });
  method(Signature("DynamicTrajectory", "modify_waypoint", "ModificationResult")
             .arg("id", "int")
             .arg("position", "ArrayLike")
             .arg("velocity", "Optional[ArrayLike]", py::none())
             .arg("acceleration", "Optional[ArrayLike]", py::none())
             .arg("yaw", "Optional[float]", py::none()),
         "Moves waypoint `id` to position [m] (velocity [m/s], acceleration [m/s²] replace the "
         "fixed ones; yaw [rad] the heading there). A modifier inside the security zone, a "
         "regeneration outside it.",
         [](DynamicTrajectory& d, const Arguments& a) {
           const WaypointId w = to_integer(a["id"], "id", std::numeric_limits<WaypointId>::min(),
                                           std::numeric_limits<WaypointId>::max());
           const Eigen::Vector3d p = to_vec3(a["position"], "position");
           const auto v = to_optional_vec3(a["velocity"], "velocity");
           const auto acc = to_optional_vec3(a["acceleration"], "acceleration");
           const auto heading = to_optional_double(a["yaw"], "yaw");
           py::gil_scoped_release release;
           return d.modify_waypoint(w, p, v, acc, heading);
         });
  method(Signature("DynamicTrajectory", "remove_waypoint", "ModificationResult").arg("id", "int"),
         "Removes waypoint `id` (a regeneration).", [](DynamicTrajectory& d, const Arguments& a) {
           const WaypointId w = to_integer(a["id"], "id", std::numeric_limits<WaypointId>::min(),
                                           std::numeric_limits<WaypointId>::max());
           py::gil_scoped_release release;
           return d.remove_waypoint(w);
         });
  method(Signature("DynamicTrajectory", "set_time", "None").arg("t", "float"),
         "Advances the clock to t [s]; simulated clock: processes what became due. A non-finite "
         "t raises InvalidInput.",
         [](DynamicTrajectory& d, const Arguments& a) {
           const double time = to_time(a["t"], "t");
           py::gil_scoped_release release;
           d.set_time(time);
         });
  def_sample_method<DynamicTrajectory>(
      cls, Signature("DynamicTrajectory", "evaluate", "State").arg("t", "float"),
      "F(t) [s → State]; advances the clock to t. Lock-free: any thread. A non-finite t raises "
      "InvalidInput.",
      [](DynamicTrajectory& d, py::handle t) { return d.evaluate(to_time(t, "t")); });
  def_sample_method<DynamicTrajectory>(
      cls, Signature("DynamicTrajectory", "preview", "State").arg("t", "float"),
      "F(t) without advancing the clock; a non-finite t raises InvalidInput.",
      [](DynamicTrajectory& d, py::handle t) { return d.preview(to_time(t, "t")); });
  method(Signature("DynamicTrajectory", "sample", "Samples")
             .arg("times", "ArrayLike")
             .keyword_only()
             .arg("out", "Optional[Samples]", py::none()),
         "preview() at every time [s] of a 1-D array in one C++ loop without the GIL (does not "
         "advance the clock): dict of (N, 3) arrays 'position' … 'snap', and 't'; out: as "
         "Trajectory.sample.",
         [](DynamicTrajectory& d, const Arguments& a) {
           PiecewisePolynomial::SegmentHint hint;  // sorted times skip the segment lookup
           return sample_states(a["times"], a["out"],
                                [&d, &hint](double t) noexcept { return d.preview(t, hint); });
         });
  const auto query = [](const char* name, const char* returns) {
    return Signature("DynamicTrajectory", name, returns);
  };
  method(query("wait_idle", "None"),
         "Steady clock: blocks until no regeneration runs or is wanted.",
         [](DynamicTrajectory& d, const Arguments&) {
           py::gil_scoped_release release;
           d.wait_idle();
         });
  method(query("stats", "dict[str, Union[int, str]]"), "The C++ DynamicTrajectoryStats as a dict.",
         [](DynamicTrajectory& d, const Arguments&) { return stats_dict(d.stats()); });
  method(query("events", "list[dict[str, Union[int, float, str]]]"),
         "The events since the last call, oldest first, as dicts (kind, time, and the keys the "
         "kind uses: request, regeneration, waypoint, at, miss, attempt, by, modifier, "
         "limit_action, reason). Every accepted request ends with one of request_flown, "
         "request_superseded, change_dropped.",
         [](DynamicTrajectory& d, const Arguments&) {
           std::vector<DynamicEvent> events;
           {
             py::gil_scoped_release release;
             events = d.drain_events();
           }
           py::list list;
           for (const DynamicEvent& e : events) list.append(event_dict(e));
           return list;
         });
  method(query("waypoints", "list[Waypoint]"),
         "The active waypoints (targets after every accepted modification), in flight order.",
         [](DynamicTrajectory& d, const Arguments&) {
           py::list list;
           for (const Waypoint& w : d.waypoints()) list.append(py::cast(PyWaypoint{w, w.id}));
           return list;
         });
  method(query("waypoint_times", "list[tuple[int, float]]"),
         "[(id, time [s])] of the active waypoints in the live reference.",
         [](DynamicTrajectory& d, const Arguments&) {
           return waypoint_times_list(d.waypoint_times());
         });
  method(query("passed_waypoints", "list[tuple[int, float]]"),
         "[(id, time [s])] of the waypoints passed so far.",
         [](DynamicTrajectory& d, const Arguments&) {
           return waypoint_times_list(d.passed_waypoints());
         });
  method(query("security_time", "float"), "T_security [s] now",
         [](DynamicTrajectory& d, const Arguments&) { return d.security_time(); });
  method(query("in_security_zone", "bool"),
         "True when the next waypoint is reached in less than T_security.",
         [](DynamicTrajectory& d, const Arguments&) { return d.in_security_zone(); });
  method(query("swap_time", "Optional[float]").arg("regeneration", "int"),
         "When regeneration `regeneration` (ModificationResult.regeneration) went (or goes) live "
         "[s]; None while pending, or if it was superseded before going live.",
         [](DynamicTrajectory& d, const Arguments& a) -> py::object {
           const auto n = static_cast<std::uint64_t>(
               to_integer(a["regeneration"], "regeneration", 0, (1LL << 62)));
           const std::optional<double> t = d.swap_time(n);
           return t ? py::object(py::float_(*t)) : py::object(py::none());
         });
  method(query("swap_times", "list[float]"), "Times [s] the reference was swapped",
         [](DynamicTrajectory& d, const Arguments&) { return d.swap_times(); });
  method(query("computation_time", "float").arg("waypoint_count", "int"),
         "T_computation(n) as learned so far [s]", [](DynamicTrajectory& d, const Arguments& a) {
           return d.computation_time(static_cast<std::size_t>(
               to_integer(a["waypoint_count"], "waypoint_count", 0, 1'000'000'000)));
         });
  method(query("set_computation_time", "None").arg("waypoint_count", "int").arg("seconds", "float"),
         "Sets T_computation(n) [s] (e.g. from a calibration).",
         [](DynamicTrajectory& d, const Arguments& a) {
           d.set_computation_time(static_cast<std::size_t>(to_integer(
                                      a["waypoint_count"], "waypoint_count", 0, 1'000'000'000)),
                                  to_double(a["seconds"], "seconds"));
         });
  cls.def_property_readonly("now", &DynamicTrajectory::now, "The trajectory's time [s]")
      .def_property_readonly("has_trajectory", &DynamicTrajectory::has_trajectory);
}

}  // namespace dyntraj::python
