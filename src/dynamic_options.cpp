// Options validation, names of the dynamic trajectory's enums, and small shared helpers.

#include <cmath>
#include <sstream>

#include "dynamic_trajectory_internal.hpp"
#include "dyntraj/input_domain.hpp"
#include "dyntraj/position_bounds.hpp"
#include "dyntraj/vehicle_limits.hpp"

namespace dyntraj {

std::string_view to_string(RegenerationMode mode) noexcept {
  return mode == RegenerationMode::worker_thread ? "worker_thread" : "simulated_clock";
}

std::string_view to_string(ModificationPolicy policy) noexcept {
  switch (policy) {
    case ModificationPolicy::full:
      return "full";
    case ModificationPolicy::regenerate_only:
      return "regenerate_only";
    case ModificationPolicy::modifiers_only:
      return "modifiers_only";
  }
  return "unknown";
}

std::string_view to_string(ModificationOutcome outcome) noexcept {
  switch (outcome) {
    case ModificationOutcome::modifier:
      return "modifier";
    case ModificationOutcome::regenerate:
      return "regenerate";
    case ModificationOutcome::rejected:
      return "rejected";
  }
  return "unknown";
}

std::string_view to_string(EventKind kind) noexcept {
  switch (kind) {
    case EventKind::request_accepted:
      return "request_accepted";
    case EventKind::modifier_added:
      return "modifier_added";
    case EventKind::regeneration_started:
      return "regeneration_started";
    case EventKind::regeneration_finished:
      return "regeneration_finished";
    case EventKind::regeneration_failed:
      return "regeneration_failed";
    case EventKind::regeneration_discarded:
      return "regeneration_discarded";
    case EventKind::regeneration_retried:
      return "regeneration_retried";
    case EventKind::swap:
      return "swap";
    case EventKind::waypoint_passed:
      return "waypoint_passed";
    case EventKind::request_flown:
      return "request_flown";
    case EventKind::request_superseded:
      return "request_superseded";
    case EventKind::change_dropped:
      return "change_dropped";
    case EventKind::plan_extended:
      return "plan_extended";
  }
  return "unknown";
}

namespace detail {

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

void add_to(State& sum, const State& term) noexcept {
  sum.position += term.position;
  sum.velocity += term.velocity;
  sum.acceleration += term.acceleration;
  sum.jerk += term.jerk;
  sum.snap += term.snap;
}

void add_yaw(State& sum, const State& heading_term) noexcept {
  sum.yaw += heading_term.position.x();
  sum.yaw_rate += heading_term.velocity.x();
  sum.yaw_acceleration += heading_term.acceleration.x();
  sum.yaw_jerk += heading_term.jerk.x();
}

bool all_finite(const State& s) noexcept {
  return s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite() &&
         s.jerk.allFinite() && s.snap.allFinite() && std::isfinite(s.yaw) &&
         std::isfinite(s.yaw_rate) && std::isfinite(s.yaw_acceleration) &&
         std::isfinite(s.yaw_jerk);
}

Waypoint fixed_state_waypoint(WaypointId id, const State& s, Minimize minimize, bool heading,
                              Minimize yaw_minimize) {
  Waypoint w;
  w.id = id;
  w.position = s.position;
  const int order = order_of(minimize);
  if (order > 1) w.velocity = s.velocity;
  if (order > 2) w.acceleration = s.acceleration;
  if (order > 3) w.jerk = s.jerk;
  if (heading) {
    w.yaw = s.yaw;
    w.yaw_rate = s.yaw_rate;
    if (order_of(yaw_minimize) > 2) w.yaw_acceleration = s.yaw_acceleration;
    if (order_of(yaw_minimize) > 3) w.yaw_jerk = s.yaw_jerk;
  }
  return w;
}

TimeAllocationOptions allocation_options(const DynamicTrajectoryOptions& options) {
  TimeAllocationOptions a;
  a.limits = options.limits;
  a.minimize = options.minimize;
  a.aggressiveness = options.aggressiveness;
  a.yaw_minimize = options.yaw_minimize.value_or(options.minimize);
  a.time_weight = options.tuning.time_weight;
  a.max_evaluations = options.tuning.max_evaluations;
  a.max_wall_time = options.tuning.max_wall_time;
  a.rest_to_rest = true;
  return a;
}

void validate(const DynamicTrajectoryOptions& o) {
  const auto require = [](bool ok, const std::string& message) {
    if (!ok) throw InvalidInput(message);
  };
  const auto in_unit = [](double x, bool closed_top) {
    return x >= 0.0 && (closed_top ? x <= 1.0 : x < 1.0);
  };
  detail::expect_within(o.limits.velocity, kMinLimit, kMaxMagnitude, "options.limits.velocity");
  detail::expect_within(o.limits.acceleration, kMinLimit, kMaxMagnitude,
                        "options.limits.acceleration");
  if (o.limits.jerk)
    detail::expect_within(*o.limits.jerk, kMinLimit, kMaxMagnitude, "options.limits.jerk");
  require(o.aggressiveness >= 0.0 && o.aggressiveness <= 1.0,
          "options.aggressiveness must be in [0, 1], got " + format_number(o.aggressiveness));
  require(!o.limits.yaw_rate || (std::isfinite(*o.limits.yaw_rate) && *o.limits.yaw_rate > 0.0),
          "options.limits.yaw_rate must be finite and > 0 when given");
  require(!o.limits.yaw_acceleration ||
              (std::isfinite(*o.limits.yaw_acceleration) && *o.limits.yaw_acceleration > 0.0),
          "options.limits.yaw_acceleration must be finite and > 0 when given");
  detail::validate_vehicle_limits(o.limits, "options.limits.");
  detail::validate_position_bounds(o.limits, "options.limits.");
  require(
      std::isfinite(o.security_factor) && o.security_factor >= 0.0,
      "options.security_factor must be finite and >= 0, got " + format_number(o.security_factor));
  require(o.n_smooth >= 0 && o.n_smooth <= 3,
          "options.n_smooth must be in 0..3, got " + std::to_string(o.n_smooth));
  require(std::isfinite(o.alpha) && o.alpha > 0.0,
          "options.alpha must be finite and > 0, got " + format_number(o.alpha));
  require(std::isfinite(o.added_delay) && o.added_delay >= 0.0,
          "options.added_delay must be finite and >= 0, got " + format_number(o.added_delay));
  require(!o.simulated_computation_time ||
              (std::isfinite(*o.simulated_computation_time) && *o.simulated_computation_time > 0.0),
          "options.simulated_computation_time must be finite and > 0");
  require(o.modifier_kind == ModifierKind::gaussian || o.modifier_kind == ModifierKind::bump,
          "options.modifier_kind must be gaussian or bump");
  const DynamicTrajectoryTuning& t = o.tuning;
  require(std::isfinite(t.time_weight) && t.time_weight > 0.0,
          "options.tuning.time_weight must be finite and > 0, got " + format_number(t.time_weight));
  require(t.max_evaluations >= 0,
          "options.tuning.max_evaluations must be >= 0, got " + std::to_string(t.max_evaluations));
  require(std::isfinite(t.max_wall_time) && t.max_wall_time >= 0.0,
          "options.tuning.max_wall_time must be finite and >= 0");
  require(std::isfinite(t.limit_margin) && in_unit(t.limit_margin, false),
          "options.tuning.limit_margin must be in [0, 1), got " + format_number(t.limit_margin));
  require(std::isfinite(t.initial_computation_time) && t.initial_computation_time > 0.0,
          "options.tuning.initial_computation_time must be finite and > 0, got " +
              format_number(t.initial_computation_time));
  require(!std::isnan(t.modifier_limit_factor) && t.modifier_limit_factor > 0.0,
          "options.tuning.modifier_limit_factor must be > 0 (+inf disables the check)");
  require(t.modifier_neighbour_leak > 0.0 && t.modifier_neighbour_leak <= 1.0,
          "options.tuning.modifier_neighbour_leak must be in (0, 1], got " +
              format_number(t.modifier_neighbour_leak));
  require(in_unit(t.bump.margin, false),
          "options.tuning.bump.margin must be in [0, 1), got " + format_number(t.bump.margin));
  require(std::isfinite(t.bump.max_width_after) && t.bump.max_width_after > 0.0,
          "options.tuning.bump.max_width_after must be finite and > 0");
  require(t.bump.width_tolerance > 0.0 && t.bump.width_tolerance < 1.0,
          "options.tuning.bump.width_tolerance must be in (0, 1)");
  require(t.bump.scale_tolerance > 0.0 && t.bump.scale_tolerance < 1.0,
          "options.tuning.bump.scale_tolerance must be in (0, 1)");
  require(t.bump.start_back >= 1,
          "options.tuning.bump.start_back must be >= 1, got " + std::to_string(t.bump.start_back));
  require(t.max_regeneration_attempts >= 1,
          "options.tuning.max_regeneration_attempts must be >= 1, got " +
              std::to_string(t.max_regeneration_attempts));
  require(std::isfinite(t.regeneration_hold) && t.regeneration_hold >= 0.0,
          "options.tuning.regeneration_hold must be finite and >= 0, got " +
              format_number(t.regeneration_hold));
  require(std::isfinite(t.remainder_retry_interval) && t.remainder_retry_interval > 0.0,
          "options.tuning.remainder_retry_interval must be finite and > 0, got " +
              format_number(t.remainder_retry_interval));
}

}  // namespace detail
}  // namespace dyntraj
