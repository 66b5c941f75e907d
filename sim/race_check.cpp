// check_config: every field of a RaceConfig, its vehicle limits and its arena.
#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <string>

#include "dyntraj/error.hpp"
#include "race.hpp"

namespace dyntraj::race {

namespace {

void require(bool ok, std::string_view field, std::string_view what) {
  if (!ok) throw InvalidInput(std::string(field) + " " + std::string(what));
}

constexpr double kMaxArenaCoordinate = 1e4;  ///< [m] the scenario files' coordinate range

std::string number_text(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", x);
  return text;
}

/// Throws InvalidInput naming arena.min[k] / arena.max[k] unless `point` (called `what`) is inside
/// the arena.
void require_inside(const Arena& arena, const Eigen::Vector3d& point, const std::string& what) {
  static constexpr const char* kAxis[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    const std::string index = "[" + std::to_string(k) + "]";
    if (arena.min[k] && point[k] < *arena.min[k])
      throw InvalidInput("arena.min" + index + ": " + what + " is at " + kAxis[k] + " = " +
                         number_text(point[k]) + " m, below the arena's " +
                         number_text(*arena.min[k]) + " m");
    if (arena.max[k] && point[k] > *arena.max[k])
      throw InvalidInput("arena.max" + index + ": " + what + " is at " + kAxis[k] + " = " +
                         number_text(point[k]) + " m, above the arena's " +
                         number_text(*arena.max[k]) + " m");
  }
}

}  // namespace

void check_config(const RaceConfig& c) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  const auto non_negative = [](double x) { return std::isfinite(x) && x >= 0.0; };
  require(positive(c.speed_limit), "speed_limit", "must be a finite number > 0");
  require(positive(c.acceleration_limit), "acceleration_limit", "must be a finite number > 0");
  require(non_negative(c.delay), "delay", "must be a finite number >= 0");
  require(c.laps >= 1 && c.laps <= 100, "laps", "must be between 1 and 100");
  require(positive(c.nominal_computation_time), "nominal_computation_time", "must be > 0");
  require(non_negative(c.gate_speed) && c.gate_speed <= 10.0, "gate_speed",
          "must be in [0, 10] m/s");
  require(positive(c.perception_rate), "perception_rate", "must be > 0");
  require(non_negative(c.perception_threshold), "perception_threshold", "must be >= 0");
  require(non_negative(c.perception_noise), "perception_noise", "must be >= 0");
  require(non_negative(c.hold_time), "hold_time", "must be >= 0");
  require(c.aggressiveness >= 0.0 && c.aggressiveness <= 1.0, "aggressiveness",
          "must be in [0, 1]");
  require(non_negative(c.state_noise_position), "state_noise_position", "must be >= 0");
  require(non_negative(c.state_noise_velocity), "state_noise_velocity", "must be >= 0");
  require(positive(c.physics_rate) && c.physics_rate >= 500.0, "physics_rate", "must be >= 500 Hz");
  require(positive(c.control_rate) && c.control_rate <= c.physics_rate, "control_rate",
          "must be > 0 and <= physics_rate");
  require(non_negative(c.log_rate), "log_rate", "must be >= 0");
  double opening = 1.5;  // the stadium's
  if (c.track) {
    require(!c.track->gates.empty(), "track.gates", "must hold at least one gate");
    opening = c.track->gates.front().opening;
    for (const Gate& g : c.track->gates) {
      require(g.nominal_centre.allFinite(), "track.gates[].position", "must be finite");
      require(std::abs(g.normal.norm() - 1.0) < 1e-9, "track.gates[].normal",
              "must be a unit vector");
      require(positive(g.opening), "track.gates[].size", "must be > 0");
      require(!g.dynamic || (positive(g.amplitude) && non_negative(g.speed) && g.speed <= 10.0 &&
                             std::isfinite(g.phase)),
              "track.gates[].motion", "needs amplitude > 0, speed in [0, 10] m/s, a finite phase");
      opening = std::min(opening, g.opening);
    }
    require(c.track->start.allFinite() && c.track->finish.allFinite(), "track.start",
            "must be finite");
  }
  require(positive(c.body_radius) && c.body_radius < 0.5 * opening, "body_radius",
          "must be > 0 and smaller than half the gate opening");
  require(non_negative(c.perception_latency), "perception_latency", "must be >= 0");
  check_perception(c.perception);
  require(positive(c.crash_distance), "crash_distance", "must be > 0");
  require(std::abs(c.constant_yaw) <= 100.0, "heading.yaw",
          "must be a finite number within [-100, 100] rad");
  require(non_negative(c.camera_min_distance), "camera_min_distance", "must be >= 0");

  // The vehicle limits: hover (thrust g) must lie strictly inside the thrust range.
  const double g = c.vehicle.gravity;
  if (c.thrust_min_limit)
    require(non_negative(*c.thrust_min_limit) && *c.thrust_min_limit < g, "limits.thrust_min",
            "must be >= 0 and below gravity (" + number_text(g) + " m/s²)");
  else
    require(c.vehicle.min_thrust_to_weight + kIdleThrustHeadroom < 1.0,
            "vehicle.min_thrust_to_weight",
            "plus the idle-thrust headroom (" + number_text(kIdleThrustHeadroom) +
                ") must stay below 1: the planner's thrust_min would not let it hover");
  if (c.thrust_max_limit)
    require(std::isfinite(*c.thrust_max_limit) && *c.thrust_max_limit > g, "limits.thrust_max",
            "must be a finite number above gravity (" + number_text(g) + " m/s²)");
  else
    require((1.0 - kThrustHeadroom) * c.vehicle.thrust_to_weight > 1.0, "vehicle.thrust_to_weight",
            "must exceed " + number_text(1.0 / (1.0 - kThrustHeadroom)) + ": the planner keeps " +
                number_text(100.0 * kThrustHeadroom) +
                " % of the thrust for the controller and needs the rest above hover");
  if (c.body_rate_limit)
    require(positive(*c.body_rate_limit), "limits.body_rate", "must be a finite number > 0");
  else
    require(positive(c.vehicle.max_body_rate.x()) && positive(c.vehicle.max_body_rate.y()),
            "vehicle.max_body_rate", "must be finite and > 0");
  const DynamicLimits limits = planner_limits(c);
  require(*limits.thrust_min < *limits.thrust_max, "limits.thrust_min",
          "must be below limits.thrust_max");

  // The arena: a valid box holding the start, the finish and every gate's whole motion.
  const Arena arena = c.arena.value_or(default_arena(c.body_radius));
  for (int k = 0; k < 3; ++k) {
    const std::string index = "[" + std::to_string(k) + "]";
    const auto& low = arena.min[k];
    const auto& high = arena.max[k];
    require(!low || (std::isfinite(*low) && std::abs(*low) <= kMaxArenaCoordinate),
            "arena.min" + index, "must be a finite number within ±1e4 m or null");
    require(!high || (std::isfinite(*high) && std::abs(*high) <= kMaxArenaCoordinate),
            "arena.max" + index, "must be a finite number within ±1e4 m or null");
    require(!low || !high || *low < *high, "arena.min" + index,
            "(" + number_text(low.value_or(0.0)) + " m) must be below arena.max" + index + " (" +
                number_text(high.value_or(0.0)) + " m)");
  }
  const Track track = race_track(c);
  require_inside(arena, track.start, "the start");
  require_inside(arena, track.finish, "the finish");
  for (std::size_t i = 0; i < track.gates.size(); ++i) {
    const Gate& gate = track.gates[i];
    const std::string name = "gate " + std::to_string(i);
    if (!gate.dynamic) {
      require_inside(arena, gate.nominal_centre, name);
      continue;
    }
    const Eigen::Vector3d axis = gate.axis.value_or(gate.lateral());
    require_inside(arena, gate.nominal_centre - gate.amplitude * axis, name + " (its motion)");
    require_inside(arena, gate.nominal_centre + gate.amplitude * axis, name + " (its motion)");
  }
}

}  // namespace dyntraj::race
