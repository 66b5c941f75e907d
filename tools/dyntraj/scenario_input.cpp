#include "scenario_input.hpp"

#include <array>
#include <cmath>
#include <optional>
#include <string>

#include "dyntraj/error.hpp"

namespace dyntraj::cli {

namespace {

using race::Gate;
using race::GateProfile;
using race::RaceConfig;
using race::Track;

constexpr double kMaxCoordinate = 1e4;  ///< [m] a track fits in a few kilometres

double number_in(const JsonField& field, double low, double high) {
  const double x = field.number();
  if (!(x >= low && x <= high))
    field.fail("must be within [" + describe(low) + ", " + describe(high) + "], got " +
               describe(field.value()));
  return x;
}

Eigen::Vector3d point(const JsonField& field) {
  Eigen::Vector3d p = field.vector3();
  for (int k = 0; k < 3; ++k) p[k] = number_in(field.element(k), -kMaxCoordinate, kMaxCoordinate);
  return p;
}

Eigen::Vector3d direction(const JsonField& field) {
  const Eigen::Vector3d d = point(field);
  if (!(d.norm() > 1e-9)) field.fail("must be a nonzero direction, got " + describe(field.value()));
  return d.normalized();
}

void parse_motion(const JsonField& field, Gate& gate) {
  field.expect_object({"axis", "amplitude", "speed", "phase", "profile"});
  gate.dynamic = true;
  gate.profile = GateProfile::sine;
  if (auto a = field.find("axis")) gate.axis = direction(*a);
  if (auto a = field.find("amplitude")) gate.amplitude = number_in(*a, 1e-3, 100.0);
  if (auto s = field.find("speed")) gate.speed = number_in(*s, 0.0, 10.0);
  if (auto p = field.find("profile")) {
    const std::string name = p->string();
    if (name == "sine")
      gate.profile = GateProfile::sine;
    else if (name == "triangle")
      gate.profile = GateProfile::triangle;
    else
      p->fail("must be \"sine\" or \"triangle\", got " + describe(p->value()));
  }
  if (auto p = field.find("phase"))
    gate.phase = number_in(*p, -1e6, 1e6);
  else
    gate.random_phase = true;
}

/// The gates, with every absent normal the direction from the previous gate (the start for the
/// first) to the next one (the first again after the last: the next lap); where those two are at
/// one place, the direction from the previous gate to this one.
std::vector<Gate> parse_gates(const JsonField& field, const Eigen::Vector3d& start) {
  const std::size_t n = field.array_size();
  if (n == 0) field.fail("must hold at least one gate");
  if (n > 1000) field.fail("holds more than 1000 gates");
  std::vector<Gate> gates(n);
  std::vector<bool> has_normal(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const JsonField g = field.element(i);
    g.expect_object({"position", "normal", "size", "motion"});
    gates[i].nominal_centre = point(g.at("position"));
    if (auto d = g.find("normal")) {
      gates[i].normal = direction(*d);
      has_normal[i] = true;
    }
    if (auto s = g.find("size")) gates[i].opening = number_in(*s, 0.1, 100.0);
    if (auto m = g.find("motion")) parse_motion(*m, gates[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (has_normal[i]) continue;
    const Eigen::Vector3d previous = i == 0 ? start : gates[i - 1].nominal_centre;
    const Eigen::Vector3d next = gates[(i + 1) % n].nominal_centre;
    const Eigen::Vector3d here = gates[i].nominal_centre;
    // Previous and next at one place (two gates flown back and forth): the arrival direction,
    // else the departure direction.
    Eigen::Vector3d d = next - previous;
    if (!(d.norm() > 1e-9)) d = here - previous;
    if (!(d.norm() > 1e-9)) d = next - here;
    if (!(d.norm() > 1e-9))
      field.element(i).fail(
          "needs a \"normal\": it is at the same place as its previous and next gates");
    gates[i].normal = d.normalized();
  }
  return gates;
}

void parse_track(const JsonField& field, RaceConfig& config) {
  field.expect_object({"start", "finish", "laps", "gates"});
  Track track;
  track.start = Eigen::Vector3d(-2.0, -7.0, 2.0);  // the stadium's
  if (auto s = field.find("start")) {
    s->expect_object({"position"});
    track.start = point(s->at("position"));
  }
  track.finish = track.start;
  if (auto f = field.find("finish")) {
    f->expect_object({"position"});
    track.finish = point(f->at("position"));
  }
  if (auto l = field.find("laps")) {
    const std::int64_t laps = l->integer();
    if (laps < 1 || laps > 100) l->fail("must be between 1 and 100, got " + std::to_string(laps));
    config.laps = static_cast<int>(laps);
  }
  track.gates = parse_gates(field.at("gates"), track.start);
  track.laps = config.laps;
  config.track = std::move(track);
}

void parse_vehicle(const JsonField& field, RaceConfig& config) {
  field.expect_object({"mass", "thrust_to_weight", "min_thrust_to_weight", "drag",
                       "thrust_time_constant", "max_body_rate", "radius"});
  race::QuadrotorParams& v = config.vehicle;
  if (auto m = field.find("mass")) {
    const double mass = number_in(*m, 0.05, 100.0);
    v.inertia *= mass / v.mass;  // the same shape, scaled with the mass
    v.mass = mass;
  }
  if (auto t = field.find("thrust_to_weight")) v.thrust_to_weight = number_in(*t, 1.1, 20.0);
  if (auto t = field.find("min_thrust_to_weight")) v.min_thrust_to_weight = number_in(*t, 0.0, 0.8);
  if (auto d = field.find("drag")) v.drag = number_in(*d, 0.0, 10.0);
  if (auto t = field.find("thrust_time_constant"))
    v.thrust_time_constant = number_in(*t, 1e-3, 1.0);
  if (auto r = field.find("max_body_rate")) {
    const Eigen::Vector3d rate = r->vector3();
    for (int k = 0; k < 3; ++k) number_in(r->element(k), 0.1, 100.0);
    v.max_body_rate = rate;
  }
  if (auto r = field.find("radius")) config.body_radius = number_in(*r, 0.01, 5.0);
}

void parse_limits(const JsonField& field, RaceConfig& config) {
  field.expect_object({"velocity", "acceleration", "thrust_min", "thrust_max", "body_rate"});
  if (auto v = field.find("velocity")) config.speed_limit = number_in(*v, 0.1, 100.0);
  if (auto a = field.find("acceleration")) config.acceleration_limit = number_in(*a, 0.1, 200.0);
  const double g = config.vehicle.gravity;
  if (auto t = field.find("thrust_min")) {
    config.thrust_min_limit = number_in(*t, 0.0, 100.0);
    if (!(*config.thrust_min_limit < g))
      t->fail("must be below gravity (" + format_bound(g) + " m/s²): hover needs thrust g, got " +
              describe(t->value()));
  }
  if (auto t = field.find("thrust_max")) {
    config.thrust_max_limit = number_in(*t, 0.0, 1000.0);
    if (!(*config.thrust_max_limit > g))
      t->fail("must be above gravity (" + format_bound(g) + " m/s²): hover needs thrust g, got " +
              describe(t->value()));
  }
  if (auto r = field.find("body_rate")) config.body_rate_limit = number_in(*r, 0.1, 1000.0);
}

/// One side of the arena: 3 components, each a coordinate or null (unbounded).
std::array<std::optional<double>, 3> arena_side(const JsonField& field) {
  if (!field.value().is_array() || field.value().size() != 3)
    field.fail("must be an array of 3 numbers or nulls, got " + describe(field.value()));
  std::array<std::optional<double>, 3> side;
  for (std::size_t k = 0; k < 3; ++k) {
    const JsonField component = field.element(k);
    if (component.value().is_null()) continue;
    side[k] = number_in(component, -kMaxCoordinate, kMaxCoordinate);
  }
  return side;
}

/// The arena: each side absent keeps the default (a floor at the body radius plus
/// race::kFloorClearance; no ceiling, no walls), each null component is unbounded.
void parse_arena(const JsonField& field, RaceConfig& config) {
  field.expect_object({"min", "max"});
  race::Arena arena = race::default_arena(config.body_radius);
  const auto min = field.find("min");
  const auto max = field.find("max");
  if (min) arena.min = arena_side(*min);
  if (max) arena.max = arena_side(*max);
  for (std::size_t k = 0; k < 3; ++k) {
    if (!arena.min[k] || !arena.max[k] || *arena.min[k] < *arena.max[k]) continue;
    const std::string index = "[" + std::to_string(k) + "]";
    if (min)
      min->element(k).fail("(" + format_bound(*arena.min[k]) + " m) must be below arena.max" +
                           index + " (" + format_bound(*arena.max[k]) + " m)");
    max->element(k).fail("(" + format_bound(*arena.max[k]) + " m) must be above the default floor" +
                         " arena.min" + index + " (" + format_bound(*arena.min[k]) +
                         " m: the body radius plus " + format_bound(race::kFloorClearance) + " m)");
  }
  config.arena = arena;
}

/// The perception section: rates, noise and threshold, the map, the camera and the estimator.
void parse_perception(const JsonField& field, RaceConfig& config) {
  field.expect_object({"rate", "noise", "latency", "threshold", "map_error", "range",
                       "field_of_view", "min_distance", "dropout", "estimator"});
  race::PerceptionModel& m = config.perception;
  if (auto r = field.find("rate")) config.perception_rate = number_in(*r, 0.1, 1000.0);
  if (auto n = field.find("noise")) config.perception_noise = number_in(*n, 0.0, 10.0);
  if (auto l = field.find("latency")) config.perception_latency = number_in(*l, 0.0, 10.0);
  if (auto t = field.find("threshold")) config.perception_threshold = number_in(*t, 0.0, 10.0);
  if (auto e = field.find("map_error")) m.map_error = number_in(*e, 0.0, 10.0);
  if (auto r = field.find("range")) {
    if (r->value().is_null())
      m.range.reset();
    else
      m.range = number_in(*r, 1e-3, 1e4);
  }
  if (auto f = field.find("field_of_view")) {
    m.field_of_view = number_in(*f, 0.0, 360.0);
    if (!(m.field_of_view > 0.0)) f->fail("must be above 0 degrees, got " + describe(f->value()));
  }
  if (auto d = field.find("min_distance")) {
    m.min_distance = number_in(*d, 0.0, 1e4);
    if (m.range && !(m.min_distance < *m.range))
      d->fail("must be below perception.range (" + format_bound(*m.range) + " m), got " +
              describe(d->value()));
  }
  if (auto d = field.find("dropout")) {
    m.dropout = number_in(*d, 0.0, 1.0);
    if (!(m.dropout < 1.0)) d->fail("must be below 1, got " + describe(d->value()));
  }
  if (auto e = field.find("estimator")) {
    const std::string name = e->string();
    try {
      m.estimator = race::parse_estimator(name, "perception.estimator");
    } catch (const InvalidInput&) {
      e->fail("must be \"latest\", \"mean\" or \"kalman\", got " + describe(e->value()));
    }
  }
}

}  // namespace

void apply_scenario(const Json& document, RaceConfig& result) {
  RaceConfig config = result;  // all or nothing
  const JsonField root(document, "");
  root.expect_object(
      {"name", "track", "vehicle", "limits", "arena", "perception", "computation", "heading"});
  parse_track(root.at("track"), config);
  if (auto n = root.find("name")) config.track->name = n->string();
  if (auto v = root.find("vehicle")) parse_vehicle(*v, config);
  if (auto l = root.find("limits")) parse_limits(*l, config);
  if (auto a = root.find("arena")) parse_arena(*a, config);
  if (auto p = root.find("perception")) parse_perception(*p, config);
  if (auto c = root.find("computation")) {
    c->expect_object({"delay", "time"});
    if (auto d = c->find("delay")) config.delay = number_in(*d, 0.0, 100.0);
    if (auto t = c->find("time")) config.nominal_computation_time = number_in(*t, 1e-6, 100.0);
  }
  if (auto h = root.find("heading")) {
    h->expect_object({"policy", "yaw"});
    if (auto p = h->find("policy")) {
      const std::string name = p->string();
      try {
        config.heading = race::parse_heading(name, "heading.policy");
      } catch (const InvalidInput&) {
        p->fail("must be \"constant\", \"velocity\" or \"next-gate\", got " + describe(p->value()));
      }
    }
    if (auto y = h->find("yaw")) config.constant_yaw = number_in(*y, -100.0, 100.0);
  }
  for (const Gate& gate : config.track->gates)
    if (!(config.body_radius < 0.5 * gate.opening))
      throw InvalidInput("vehicle.radius: " + describe(config.body_radius) +
                         " m does not fit a gate of size " + describe(gate.opening) + " m");
  race::check_config(config);
  result = std::move(config);
}

void load_scenario(std::string_view path, RaceConfig& config) {
  const Json document = read_json_input(path);
  try {
    apply_scenario(document, config);
  } catch (const InvalidInput& e) {
    throw InvalidInput("--scenario " + std::string(path) + ": " + e.what());
  }
}

}  // namespace dyntraj::cli
