/// `dyntraj replay [FILE|-]`: runs a DynamicTrajectory on its simulated clock through a timed list
/// of events and prints what a controller would have sampled, each event's outcome, and when every
/// waypoint was (or will be) passed. Same input, byte-identical output (when computation_time is
/// given: otherwise the measured generation time is charged, which is not deterministic).

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <variant>
#include <vector>

#include "commands.hpp"
#include "dyntraj/dynamic_trajectory.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/input_domain.hpp"
#include "json_input.hpp"

namespace dyntraj::cli {

namespace {

using OrderedJson = nlohmann::ordered_json;

/// Samples and events one replay may ask for (the answer stays below ~60 MB of JSON).
constexpr std::int64_t kMaxSamples = 200'000;
constexpr std::size_t kMaxEvents = 100'000;

double number_within(const JsonField& field, double low, double high) {
  const double x = field.number();
  if (!(x >= low && x <= high))
    field.fail("must be within [" + std::to_string(low) + ", " + std::to_string(high) + "], got " +
               describe(field.value()));
  return x;
}

Eigen::Vector3d point(const JsonField& field) {
  Eigen::Vector3d v = field.vector3();
  for (int k = 0; k < 3; ++k) v[k] = number_within(field.element(k), -kMaxMagnitude, kMaxMagnitude);
  return v;
}

/// A heading [rad] or one of its derivatives, within ±kMaxMagnitude (as `solve`).
double heading(const JsonField& field) {
  return number_within(field, -kMaxMagnitude, kMaxMagnitude);
}

Waypoint parse_waypoint(const JsonField& field) {
  field.expect_object({"id", "position", "velocity", "acceleration", "jerk", "yaw", "yaw_rate"});
  Waypoint w;
  w.id = field.at("id").integer();
  w.position = point(field.at("position"));
  if (auto v = field.find("velocity")) w.velocity = point(*v);
  if (auto a = field.find("acceleration")) w.acceleration = point(*a);
  if (auto j = field.find("jerk")) w.jerk = point(*j);
  if (auto yaw = field.find("yaw")) w.yaw = heading(*yaw);
  if (auto rate = field.find("yaw_rate")) {
    if (!w.yaw) rate->fail("needs a yaw at the same waypoint");
    w.yaw_rate = heading(*rate);
  }
  return w;
}

/// One waypoint object, or an array of them.
std::vector<Waypoint> parse_waypoints(const JsonField& field) {
  std::vector<Waypoint> list;
  if (field.value().is_object()) {
    list.push_back(parse_waypoint(field));
    return list;
  }
  const std::size_t n = field.array_size();
  if (n > kMaxEvents) field.fail("has more than " + std::to_string(kMaxEvents) + " waypoints");
  std::unordered_map<WaypointId, std::size_t> first_index;
  for (std::size_t i = 0; i < n; ++i) {
    list.push_back(parse_waypoint(field.element(i)));
    // Ids are unique within one list: a repeat is a malformed input, not a runtime change.
    if (const auto [it, added] = first_index.emplace(list[i].id, i); !added)
      field.element(i).at("id").fail("repeats the id of " + field.element(it->second).name() +
                                     " (" + std::to_string(list[i].id) + "); ids must be unique");
  }
  return list;
}

struct SetEvent {
  std::vector<Waypoint> waypoints;
};
struct AppendEvent {
  std::vector<Waypoint> waypoints;
};
struct ModifyEvent {
  WaypointId id = 0;
  Eigen::Vector3d position;
  std::optional<Eigen::Vector3d> velocity, acceleration;
  std::optional<double> yaw;
};
struct RemoveEvent {
  WaypointId id = 0;
};
struct Event {
  double t = 0.0;
  std::variant<SetEvent, AppendEvent, ModifyEvent, RemoveEvent> action;
};

struct ReplayRequest {
  DynamicTrajectoryOptions options;
  State start;
  std::vector<Event> events;
  double dt = 0.0;
  double until = 0.0;
};

void parse_parameters(const JsonField& field, DynamicTrajectoryOptions& o) {
  field.expect_object({"minimize", "limits", "security_factor", "n_smooth", "alpha", "policy",
                       "modifier", "time_weight", "added_delay", "modifier_limit_factor",
                       "aggressiveness"});
  if (auto m = field.find("minimize")) {
    const auto parsed = minimize_from_string(m->string());
    if (!parsed)
      m->fail("must be \"acceleration\", \"jerk\" or \"snap\", got " + describe(m->value()));
    o.minimize = *parsed;
  }
  const JsonField limits = field.at("limits");
  limits.expect_object({"velocity", "acceleration", "jerk", "yaw_rate", "yaw_acceleration",
                        "position_min", "position_max"});
  o.limits.velocity = number_within(limits.at("velocity"), 1e-3, kMaxMagnitude);
  o.limits.acceleration = number_within(limits.at("acceleration"), 1e-3, kMaxMagnitude);
  if (auto j = limits.find("jerk")) o.limits.jerk = number_within(*j, 1e-3, kMaxMagnitude);
  if (auto r = limits.find("yaw_rate")) o.limits.yaw_rate = number_within(*r, 1e-3, kMaxMagnitude);
  if (auto a = limits.find("yaw_acceleration"))
    o.limits.yaw_acceleration = number_within(*a, 1e-3, kMaxMagnitude);
  if (auto low = limits.find("position_min")) o.limits.position_min = low->optional_vector3();
  if (auto high = limits.find("position_max")) o.limits.position_max = high->optional_vector3();
  if (auto c = field.find("security_factor")) o.security_factor = number_within(*c, 0.0, 1e3);
  if (auto n = field.find("n_smooth")) {
    const std::int64_t value = n->integer();
    if (value < 0 || value > 3) n->fail("must be 0, 1, 2 or 3, got " + std::to_string(value));
    o.n_smooth = static_cast<int>(value);
  }
  if (auto a = field.find("alpha")) o.alpha = number_within(*a, 1e-3, 1e3);
  if (auto a = field.find("aggressiveness")) o.aggressiveness = number_within(*a, 0.0, 1.0);
  if (auto p = field.find("policy")) {
    const std::string name = p->string();
    if (name == "full")
      o.policy = ModificationPolicy::full;
    else if (name == "regenerate_only")
      o.policy = ModificationPolicy::regenerate_only;
    else if (name == "modifiers_only")
      o.policy = ModificationPolicy::modifiers_only;
    else
      p->fail("must be \"full\", \"regenerate_only\" or \"modifiers_only\", got " +
              describe(p->value()));
  }
  if (auto k = field.find("modifier")) {
    const std::string name = k->string();
    if (name == "bump")
      o.modifier_kind = ModifierKind::bump;
    else if (name == "gaussian")
      o.modifier_kind = ModifierKind::gaussian;
    else
      k->fail("must be \"bump\" or \"gaussian\", got " + describe(k->value()));
  }
  if (auto w = field.find("time_weight")) o.tuning.time_weight = number_within(*w, 0.0, 1e6);
  if (auto d = field.find("added_delay")) o.added_delay = number_within(*d, 0.0, 1e3);
  if (auto f = field.find("modifier_limit_factor"))
    o.tuning.modifier_limit_factor = number_within(*f, 1e-3, 1e6);
}

Event parse_event(const JsonField& field, double previous_t) {
  field.expect_object({"t", "set_waypoints", "append", "modify", "remove"});
  Event e;
  e.t = number_within(field.at("t"), 0.0, 1e6);
  if (e.t < previous_t) field.at("t").fail("must not be earlier than the previous event's t");
  if (field.value().size() != 2)
    field.fail("must have \"t\" and exactly one of set_waypoints, append, modify, remove");
  if (auto s = field.find("set_waypoints")) {
    (void)s->array_size();  // fails unless it is an array, before parsing the elements
    e.action = SetEvent{parse_waypoints(*s)};
  } else if (auto a = field.find("append")) {
    e.action = AppendEvent{parse_waypoints(*a)};
  } else if (auto m = field.find("modify")) {
    m->expect_object({"id", "position", "velocity", "acceleration", "yaw"});
    ModifyEvent modify;
    modify.id = m->at("id").integer();
    modify.position = point(m->at("position"));
    if (auto v = m->find("velocity")) modify.velocity = point(*v);
    if (auto acc = m->find("acceleration")) modify.acceleration = point(*acc);
    if (auto yaw = m->find("yaw")) modify.yaw = heading(*yaw);
    e.action = modify;
  } else {
    const JsonField r = field.at("remove");
    r.expect_object({"id"});
    e.action = RemoveEvent{r.at("id").integer()};
  }
  return e;
}

ReplayRequest parse_replay_request(const Json& document) {
  const JsonField root(document, "");
  root.expect_object({"parameters", "computation_time", "start", "events", "sample"});
  ReplayRequest request;
  request.options.mode = RegenerationMode::simulated_clock;
  parse_parameters(root.at("parameters"), request.options);
  if (auto c = root.find("computation_time"))
    request.options.simulated_computation_time = number_within(*c, 1e-9, 1e3);
  const JsonField start = root.at("start");
  start.expect_object(
      {"position", "velocity", "acceleration", "yaw", "yaw_rate", "yaw_acceleration"});
  request.start.position = point(start.at("position"));
  if (auto v = start.find("velocity")) request.start.velocity = point(*v);
  if (auto a = start.find("acceleration")) request.start.acceleration = point(*a);
  if (auto yaw = start.find("yaw")) request.start.yaw = heading(*yaw);
  if (auto rate = start.find("yaw_rate")) request.start.yaw_rate = heading(*rate);
  if (auto a = start.find("yaw_acceleration")) request.start.yaw_acceleration = heading(*a);
  const JsonField events = root.at("events");
  const std::size_t n = events.array_size();
  if (n > kMaxEvents) events.fail("has more than " + std::to_string(kMaxEvents) + " events");
  double previous = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    request.events.push_back(parse_event(events.element(i), previous));
    previous = request.events.back().t;
  }
  const JsonField sample = root.at("sample");
  sample.expect_object({"dt", "until"});
  request.dt = number_within(sample.at("dt"), 1e-6, 1e6);
  request.until = number_within(sample.at("until"), 0.0, 1e6);
  if (request.until / request.dt + 1 > static_cast<double>(kMaxSamples))
    sample.fail("asks for more than " + std::to_string(kMaxSamples) + " samples (until / dt)");
  return request;
}

OrderedJson vector_json(const Eigen::Vector3d& v) { return OrderedJson::array({v[0], v[1], v[2]}); }

/// What one event did, as the contract reports it.
struct EventRecord {
  double t = 0.0;
  std::string kind;
  ModificationResult result;
};

ModificationResult apply(DynamicTrajectory& traj, const Event& event, std::string& kind) {
  // Setup calls (set, append) throw on bad input; the replay reports that as a rejection.
  const auto guarded = [&](auto&& call) {
    try {
      return call();
    } catch (const InvalidInput& e) {
      ModificationResult r;
      r.outcome = ModificationOutcome::rejected;
      r.reason = e.what();
      r.time = traj.now();
      r.security_time = traj.security_time();
      return r;
    }
  };
  if (const auto* s = std::get_if<SetEvent>(&event.action)) {
    kind = "set";
    return guarded([&] { return traj.set_waypoints(s->waypoints); });
  }
  if (const auto* a = std::get_if<AppendEvent>(&event.action)) {
    kind = "append";
    return guarded([&] { return traj.append_waypoints(a->waypoints); });
  }
  if (const auto* m = std::get_if<ModifyEvent>(&event.action)) {
    kind = "modify";
    return traj.modify_waypoint(m->id, m->position, m->velocity, m->acceleration, m->yaw);
  }
  kind = "remove";
  return traj.remove_waypoint(std::get<RemoveEvent>(event.action).id);
}

/// A library event as the "log" array reports it: kind, t, and the keys the kind uses.
OrderedJson event_json(const DynamicEvent& e) {
  OrderedJson j = {{"t", e.time}, {"kind", std::string(to_string(e.kind))}};
  if (e.request != 0) j["request"] = e.request;
  if (e.regeneration != 0) j["regeneration"] = e.regeneration;
  if (e.waypoint >= 0) j["waypoint"] = e.waypoint;
  if (e.kind == EventKind::modifier_added || e.kind == EventKind::swap ||
      e.kind == EventKind::waypoint_passed || e.kind == EventKind::regeneration_finished ||
      e.kind == EventKind::plan_extended)
    j["at"] = e.at;
  if (e.kind == EventKind::modifier_added || e.kind == EventKind::waypoint_passed ||
      e.kind == EventKind::change_dropped)
    j["miss"] = e.miss;
  if (e.attempt != 0) j["attempt"] = e.attempt;
  if (e.by != 0) j["by"] = e.by;
  if (e.modifier) j["modifier"] = std::string(to_string(*e.modifier));
  if (e.limit_action) j["limit_action"] = std::string(to_string(*e.limit_action));
  if (!e.reason.empty()) j["reason"] = e.reason;
  return j;
}

}  // namespace

int replay_document(const Json& document, std::ostream& out) {
  const ReplayRequest request = parse_replay_request(document);
  DynamicTrajectory traj(request.start, request.options);

  std::string samples;  // streamed: one replay may hold 1e5 samples
  std::vector<EventRecord> records;
  std::map<WaypointId, double> last_known;  // every id ever set or appended, with its latest time
  OrderedJson log = OrderedJson::array();   // the library's events, in order
  const auto remember_times = [&] {
    for (const WaypointTime& w : traj.waypoint_times()) last_known[w.id] = w.time;
    for (const DynamicEvent& e : traj.drain_events()) log.push_back(event_json(e));
  };
  std::size_t next_event = 0;
  const auto run_event = [&] {
    const Event& e = request.events[next_event++];
    traj.set_time(e.t);
    EventRecord record;
    record.t = e.t;
    record.result = apply(traj, e, record.kind);
    if (record.kind == "set" || record.kind == "append") {
      const auto& list = record.kind == "set" ? std::get<SetEvent>(e.action).waypoints
                                              : std::get<AppendEvent>(e.action).waypoints;
      if (record.result.accepted())
        for (const Waypoint& w : list) last_known.try_emplace(w.id, std::nan(""));
    }
    records.push_back(std::move(record));
    remember_times();
  };
  constexpr double kTimeTolerance = 1e-9;  // docs/cli.md: k·dt ≤ until + 1e-9
  PiecewisePolynomial::SegmentHint hint;   // the sampling loop's own, as a control loop's
  Eigen::Vector3d lowest = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d highest = -lowest;  // per-axis extent of the samples [m]
  for (std::int64_t k = 0;; ++k) {
    const double t = static_cast<double>(k) * request.dt;
    if (t > request.until + kTimeTolerance) break;
    while (next_event < request.events.size() && request.events[next_event].t <= t) run_event();
    traj.set_time(t);
    const State s = traj.evaluate(t, hint);
    lowest = lowest.cwiseMin(s.position);
    highest = highest.cwiseMax(s.position);
    const OrderedJson sample = {{"t", t},
                                {"position", vector_json(s.position)},
                                {"velocity", vector_json(s.velocity)},
                                {"acceleration", vector_json(s.acceleration)},
                                {"jerk", vector_json(s.jerk)},
                                {"yaw", s.yaw},
                                {"yaw_rate", s.yaw_rate},
                                {"yaw_acceleration", s.yaw_acceleration}};
    samples += k == 0 ? "" : ",";
    samples += sample.dump();
    remember_times();
  }
  while (next_event < request.events.size()) run_event();
  remember_times();

  OrderedJson events = OrderedJson::array();
  for (const EventRecord& r : records) {
    OrderedJson e = {
        {"t", r.t}, {"kind", r.kind}, {"outcome", std::string(to_string(r.result.outcome))}};
    if (!r.result.reason.empty()) e["reason"] = r.result.reason;
    e["security_time"] = r.result.security_time;
    if (r.result.outcome == ModificationOutcome::regenerate)
      if (const auto swap = traj.swap_time(r.result.regeneration)) e["swap_time"] = *swap;
    events.push_back(std::move(e));
  }
  for (const WaypointTime& w : traj.passed_waypoints()) last_known[w.id] = w.time;
  OrderedJson waypoint_times = OrderedJson::object();
  for (const auto& [id, t] : last_known)
    waypoint_times[std::to_string(id)] = std::isfinite(t) ? OrderedJson(t) : OrderedJson(nullptr);

  const auto triple = [](const Eigen::Vector3d& v) {
    return v.allFinite() ? OrderedJson{v.x(), v.y(), v.z()} : OrderedJson(nullptr);
  };
  out << "{\"status\":\"ok\",\"samples\":[" << samples << "],\"events\":" << events.dump()
      << ",\"waypoint_times\":" << waypoint_times.dump() << ",\"log\":" << log.dump()
      << ",\"min_position\":" << triple(lowest).dump()
      << ",\"max_position\":" << triple(highest).dump() << "}\n";
  return 0;
}

int run_replay(std::span<const std::string_view> args, std::ostream& out) {
  constexpr std::string_view kUsage = "usage: dyntraj replay [FILE|-]";
  if (args.size() > 1) throw InvalidInput(std::string(kUsage) + " (too many arguments)");
  const std::string_view source = args.empty() ? "-" : args[0];
  if (source == "--help" || source == "-h") {
    out << kUsage
        << "\n  runs a DynamicTrajectory on a simulated clock through the timed events of FILE "
           "(JSON, stdin for - or none) and prints the sampled reference and each event's outcome; "
           "every key: docs/cli.md\n";
    return 0;
  }
  if (source.size() > 1 && source.starts_with('-'))
    throw InvalidInput(std::string(kUsage) + " (unknown option " + std::string(source) + ")");
  return replay_document(read_json_input(source), out);
}

int replay_json_text(std::string_view json_text, std::ostream& out) {
  return replay_document(parse_json_text(json_text), out);
}

}  // namespace dyntraj::cli
