#pragma once
/// One simulated race through moving gates, flown on a DynamicTrajectory.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "controller.hpp"
#include "dyntraj/dynamic_trajectory.hpp"
#include "heading.hpp"
#include "perception.hpp"
#include "track.hpp"
#include "vehicle.hpp"

namespace dyntraj::race {

struct RaceConfig;

/// A race's strategy is its planner's ModificationPolicy, named on the command line and in every
/// output "full" | "regen-only" | "lgm-only", or "ideal" (regenerate_only with no added delay and a
/// negligible computation time: the reference a perfect planner would fly).
[[nodiscard]] std::string_view strategy_name(const RaceConfig& config) noexcept;
/// Sets `config.policy` and `config.ideal` from a strategy name; throws InvalidInput naming
/// `field` for any other text (config unchanged).
void set_strategy(RaceConfig& config, std::string_view name, std::string_view field = "--strategy");
/// The order strategies are listed in tables: full, regen-only, lgm-only, ideal.
[[nodiscard]] int strategy_rank(const RaceConfig& config) noexcept;
/// "gaussian" | "bump"; throws InvalidInput naming `field` otherwise.
[[nodiscard]] ModifierKind parse_modifier(std::string_view text,
                                          std::string_view field = "--modifier");

/// Axis-aligned box the planned reference (the vehicle's centre) stays in [m], per axis (x, y, z):
/// options.limits.position_min / position_max. A component without a value is unbounded; where
/// both are set, min < max.
struct Arena {
  std::array<std::optional<double>, 3> min;
  std::array<std::optional<double>, 3> max;
};

// Margins between what the vehicle can do and what its planner plans with (docs/race.md,
// "Vehicle-derived limits"): the controller needs the rest for drag and feedback.
/// Fraction of the vehicle's maximum thrust left out of the plan: thrust_max = (1 − this)·(T/W)·g.
inline constexpr double kThrustHeadroom = 0.2;
/// [g] added to the rotors' idle thrust: thrust_min = (min_thrust_to_weight + this)·g.
inline constexpr double kIdleThrustHeadroom = 0.1;
/// Fraction of the smaller roll/pitch rate limit left out: body_rate = (1 − this)·min(Ω_x, Ω_y).
inline constexpr double kBodyRateHeadroom = 0.25;
/// [m] between the body and the ground in the default arena: floor z = body_radius + this.
inline constexpr double kFloorClearance = 0.1;

/// The arena of a race that sets none: a floor at body_radius + kFloorClearance above the ground
/// (z = 0), every other side open.
[[nodiscard]] Arena default_arena(double body_radius);

struct RaceConfig {
  double speed_limit = 10.0;  ///< options.limits.velocity [m/s]
  /// [m/s²] options.limits.acceleration is this or thrust_max + g, the smaller (planner_limits).
  double acceleration_limit = 20.0;
  /// options.limits.thrust_min / thrust_max (mass-normalised collective thrust [m/s²]) and
  /// body_rate [rad/s] when a scenario sets them; each empty: derived from `vehicle`
  /// (planner_limits).
  std::optional<double> thrust_min_limit;
  std::optional<double> thrust_max_limit;
  std::optional<double> body_rate_limit;
  /// The box the reference stays in; empty: default_arena(body_radius).
  std::optional<Arena> arena;
  /// options.minimize. Jerk, not snap: regenerations restart from a moving state, and
  /// under minimum snap (jerk fixed there too) the allocation often gives the first free segment
  /// several times the natural duration, so the reference overshoots the next gate and comes back
  /// (docs/race.md).
  Minimize minimize = Minimize::jerk;
  double aggressiveness = 0.0;  ///< options.aggressiveness, in [0, 1]
  double delay = 0.5;           ///< options.added_delay [s] (ideal: forced to 0)
  ModificationPolicy policy = ModificationPolicy::full;  ///< options.policy (see strategy_name)
  bool ideal = false;  ///< the `ideal` strategy: policy regenerate_only, no delay, instant planning
  /// options.modifier_kind: the paper's Gaussian or the compact, limit-aware bump.
  ModifierKind modifier = ModifierKind::bump;
  std::uint64_t seed = 1;  ///< gate phases, noise, the map and dropout
  /// The track; empty = the built-in stadium (make_stadium_track), whose moving gates slide at
  /// `gate_speed`. A given track keeps its gates' own speeds (set_gate_speed changes them).
  std::optional<Track> track;
  int laps = 3;
  /// [s] What each regeneration is charged on the simulated clock (deterministic). The default is
  /// the measured cost of allocate_times on the race's 25 waypoints (docs/race.md).
  double nominal_computation_time = 0.002;
  /// Charge the measured wall time of each regeneration instead (not deterministic).
  bool measured_computation = false;
  /// [m/s] Sliding speed of the dynamic gates (the paper's 0.1). Faster gates make the moves that
  /// arrive inside the security zone matter: what LGMs are for (docs/race.md).
  double gate_speed = 0.1;
  double perception_rate = 30.0;       ///< [Hz]
  double perception_threshold = 0.15;  ///< a gate's estimate is re-sent when it moved this far [m]
  double perception_noise = 0.0;       ///< σ of the Gaussian noise on observed centres [m]
  double perception_latency = 0.0;  ///< observations show the gates as they were this long ago [s]
  /// The map, the camera's range and field of view, dropout and the gate estimator.
  PerceptionModel perception;
  /// [s] The planner's DynamicTrajectoryTuning::regeneration_hold (the library defers a
  /// regeneration that would restart just before a waypoint).
  double hold_time = 0.6;
  double state_noise_position = 0.0;  ///< σ of the controller's position estimate noise [m]
  double state_noise_velocity = 0.0;  ///< σ of the velocity estimate noise [m/s]
  double control_rate = 250.0;        ///< [Hz] controller and reference sampling
  double physics_rate = 1000.0;       ///< [Hz] RK4 steps
  double body_radius = 0.2;           ///< [m]
  double log_rate = 50.0;             ///< [Hz] rows of the trajectory log (0: no log)
  double crash_distance = 5.0;        ///< vehicle this far from the reference: crashed [m]
  /// Which yaw the gate waypoints ask for (plan_heading on the track at t = 0).
  HeadingPolicy heading = HeadingPolicy::constant;
  double constant_yaw = 0.0;  ///< [rad] the `constant` policy's heading (0: none planned)
  /// [m] The camera angle counts while the next gate is ahead and farther than this (docs/race.md).
  double camera_min_distance = 2.0;
  QuadrotorParams vehicle;
  ControllerGains gains;
  /// Called after every control tick with the time and the planner (diagnostics; may be empty).
  std::function<void(double, DynamicTrajectory&)> observer;
};

/// The limits a race plans with (DynamicTrajectoryOptions::limits): velocity = speed_limit;
/// thrust_min, thrust_max, body_rate = the config's where set, else the vehicle's less the margins
/// above (k*Headroom); acceleration = min(acceleration_limit, thrust_max + g); gravity = the
/// vehicle's; the position box = the arena (default_arena when none is set).
[[nodiscard]] DynamicLimits planner_limits(const RaceConfig& config);

/// DynamicTrajectoryOptions for a race configuration (limits: planner_limits).
[[nodiscard]] DynamicTrajectoryOptions planner_options(const RaceConfig& config);

struct GateOutcome {
  int instance = 0;  ///< waypoint id: lap · gates + gate
  int gate = 0;
  int lap = 0;
  Crossing result = Crossing::none;  ///< none: never reached
  double time = 0.0;                 ///< [s] when it was resolved
  double lateral = 0.0;   ///< [m] crossing point offset from the gate's centre at that time
  double vertical = 0.0;  ///< [m]
  double speed = 0.0;     ///< [m/s] at the crossing
  /// Observations of its gate until `time` (earlier laps' included).
  std::int64_t observations = 0;
  /// [m] ‖estimate − true centre‖ of its gate at `time` (never reached: at the race's end).
  double estimate_error = 0.0;
  /// [m] ‖map − true centre at t = 0‖ of its gate.
  double map_error = 0.0;
};

/// One gate estimate perception sent to the planner (a modify_waypoint call) and its result.
struct Send {
  double time = 0.0;
  WaypointId id = 0;
  ModificationOutcome outcome = ModificationOutcome::rejected;
  std::string reason;
  std::optional<LimitOutcome> limit_action;  ///< bump modifiers: what the limit policy did
  double residual_miss = 0.0;                ///< [m] bump scaled down: F(t_w) misses by this
  double security_time = 0.0;
  std::optional<double> waypoint_time;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< the position sent
};

struct LogSample {
  double time = 0.0;
  Eigen::Vector3d position, velocity;
  Eigen::Vector3d reference_position, reference_velocity, reference_acceleration;
  double thrust = 0.0;
};

struct RaceResult {
  RaceConfig config;
  // summary.json
  double max_reference_speed = 0.0;
  double mean_reference_speed = 0.0;
  double max_speed = 0.0;
  double mean_speed = 0.0;
  double time_elapsed = 0.0;  ///< [s] start until the last gate was resolved (or the race ended)
  int gates_passed = 0;
  int gates_total = 0;
  double success = 0.0;  ///< gates_passed / gates_total
  // diagnostics
  bool crashed = false;
  std::string end_reason;
  double max_tracking_error = 0.0;  ///< [m]
  /// [m] Lowest z of the vehicle and of the reference over the control ticks flown.
  double min_altitude = 0.0;
  double min_reference_altitude = 0.0;
  DynamicLimits limits;  ///< what the planner planned with (planner_limits)
  // Reference quality, sampled at the control rate.
  double max_reference_acceleration = 0.0;  ///< [m/s²]
  /// max(0, peak/limit − 1) of the reference's speed and acceleration: the worst overshoot.
  double speed_overshoot = 0.0;
  double acceleration_overshoot = 0.0;
  /// Worst change of the reference's position [m] / velocity [m/s] at the time a modifier was
  /// added (F(t) just before the modify call against F(t) just after it, same t).
  double switch_on_jump_position = 0.0;
  double switch_on_jump_velocity = 0.0;
  /// ‖F(t_pass) − target‖ of every gate waypoint the reference passed (target: the last accepted
  /// position sent): worst and mean [m], and how many.
  double max_waypoint_miss = 0.0;
  double mean_waypoint_miss = 0.0;
  int waypoints_passed = 0;
  double initial_duration = 0.0;  ///< [s] of the first trajectory, to the finish point
  std::size_t modify_calls = 0;   ///< modify_waypoint calls made by perception
  /// Observations perception made (one gate, one tick) and those lost to dropout.
  std::int64_t observations = 0;
  std::int64_t observations_dropped = 0;
  std::vector<std::int64_t> gate_observations;  ///< per gate of the track, over the race
  /// [s] Duration of each lap the vehicle completed: from the previous lap's last gate (the start
  /// for the first) to this lap's last gate, whether its gates were passed or missed.
  std::vector<double> lap_times;
  /// [m] Largest in-plane distance of a crossing point from its gate's centre, passes and misses.
  double worst_gate_offset = 0.0;
  /// [rad] Worst and mean angle between the vehicle's body x axis (its actual attitude) and the
  /// direction to the next unresolved gate's true centre, over the control ticks where that gate is
  /// ahead and farther than camera_min_distance (camera_counts); when the worst was seen [s].
  double worst_camera_angle = 0.0;
  double mean_camera_angle = 0.0;
  double worst_camera_angle_time = 0.0;
  std::int64_t camera_samples = 0;
  std::vector<GateOutcome> gates;
  std::vector<Send> sends;           ///< every modify_waypoint call perception made
  std::vector<DynamicEvent> events;  ///< what the planner reported (drain_events), in order
  std::vector<double> swap_times;
  std::vector<LogSample> log;
  DynamicTrajectoryStats stats;
  Track track;
};

/// Runs one race. Deterministic for a given config unless measured_computation is set.
/// Throws InvalidInput for a bad configuration.
[[nodiscard]] RaceResult run_race(const RaceConfig& config);
/// Validates the configuration (InvalidInput naming the field).
void check_config(const RaceConfig& config);
/// The track a configuration flies: its own, or the stadium drawn from its seed; moving gates
/// with `random_phase` get their phase from the seed.
[[nodiscard]] Track race_track(const RaceConfig& config);
/// Sets the speed of every moving gate: `gate_speed`, and the gates of `track` if there is one.
void set_gate_speed(RaceConfig& config, double speed);

}  // namespace dyntraj::race
