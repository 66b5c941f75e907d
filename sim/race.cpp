#include "race.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "camera.hpp"
#include "dyntraj/error.hpp"

namespace dyntraj::race {

std::string_view strategy_name(const RaceConfig& config) noexcept {
  if (config.ideal) return "ideal";
  switch (config.policy) {
    case ModificationPolicy::full:
      return "full";
    case ModificationPolicy::regenerate_only:
      return "regen-only";
    case ModificationPolicy::modifiers_only:
      return "lgm-only";
  }
  return "full";
}

void set_strategy(RaceConfig& config, std::string_view name, std::string_view field) {
  if (name == "ideal") {
    config.policy = ModificationPolicy::regenerate_only;
    config.ideal = true;
    return;
  }
  for (ModificationPolicy policy : {ModificationPolicy::full, ModificationPolicy::regenerate_only,
                                    ModificationPolicy::modifiers_only}) {
    RaceConfig candidate;
    candidate.policy = policy;
    if (name == strategy_name(candidate)) {
      config.policy = policy;
      config.ideal = false;
      return;
    }
  }
  throw InvalidInput(std::string(field) + ": unknown strategy \"" + std::string(name) +
                     "\" (expected full, regen-only, lgm-only or ideal)");
}

int strategy_rank(const RaceConfig& config) noexcept {
  return config.ideal ? 3 : static_cast<int>(config.policy);
}

ModifierKind parse_modifier(std::string_view text, std::string_view field) {
  for (ModifierKind k : {ModifierKind::gaussian, ModifierKind::bump})
    if (text == to_string(k)) return k;
  throw InvalidInput(std::string(field) + ": unknown modifier \"" + std::string(text) +
                     "\" (expected gaussian or bump)");
}

namespace {

/// An ideal planner's computation: small enough that T_security and the swap delay vanish.
constexpr double kInstantComputation = 1e-6;

}  // namespace

Arena default_arena(double body_radius) {
  Arena arena;
  arena.min[2] = body_radius + kFloorClearance;
  return arena;
}

DynamicLimits planner_limits(const RaceConfig& config) {
  const QuadrotorParams& v = config.vehicle;
  DynamicLimits limits;
  limits.gravity = v.gravity;
  limits.velocity = config.speed_limit;
  limits.thrust_max =
      config.thrust_max_limit.value_or((1.0 - kThrustHeadroom) * v.thrust_to_weight * v.gravity);
  limits.thrust_min =
      config.thrust_min_limit.value_or((v.min_thrust_to_weight + kIdleThrustHeadroom) * v.gravity);
  limits.body_rate = config.body_rate_limit.value_or(
      (1.0 - kBodyRateHeadroom) * std::min(v.max_body_rate.x(), v.max_body_rate.y()));
  limits.acceleration = std::min(config.acceleration_limit, *limits.thrust_max + v.gravity);
  const Arena arena = config.arena.value_or(default_arena(config.body_radius));
  limits.position_min = arena.min;
  limits.position_max = arena.max;
  return limits;
}

DynamicTrajectoryOptions planner_options(const RaceConfig& config) {
  DynamicTrajectoryOptions o;
  o.limits = planner_limits(config);
  o.minimize = config.minimize;
  o.aggressiveness = config.aggressiveness;
  o.mode = RegenerationMode::simulated_clock;
  o.modifier_kind = config.modifier;
  o.policy = config.ideal ? ModificationPolicy::regenerate_only : config.policy;
  o.tuning.regeneration_hold = config.hold_time;
  if (config.ideal) {
    o.added_delay = 0.0;
    o.simulated_computation_time = kInstantComputation;
    o.tuning.initial_computation_time = kInstantComputation;
    // No stitching window: swapping points 1e-6 s apart would make segments a million times
    // shorter than their neighbours (beyond the solver's accurate range, docs/accuracy.md).
    o.n_smooth = 0;
  } else {
    o.added_delay = config.delay;
    if (!config.measured_computation)
      o.simulated_computation_time = config.nominal_computation_time;
    // What the security zone assumes before the first measurement: what a regeneration is charged.
    o.tuning.initial_computation_time = config.nominal_computation_time + config.delay;
  }
  return o;
}

Track race_track(const RaceConfig& config) {
  if (!config.track) {
    Track track = make_stadium_track(config.seed, config.laps);
    for (Gate& gate : track.gates)
      if (gate.dynamic) gate.speed = config.gate_speed;
    return track;
  }
  Track track = *config.track;
  track.laps = config.laps;
  std::mt19937_64 rng(config.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (Gate& gate : track.gates) {
    const double u = unit(rng);  // drawn for every gate: one gate's motion never shifts another's
    if (!gate.dynamic || !gate.random_phase) continue;
    gate.phase = gate.profile == GateProfile::sine ? u : u * 4.0 * gate.amplitude / gate.speed;
  }
  return track;
}

void set_gate_speed(RaceConfig& config, double speed) {
  config.gate_speed = speed;
  if (config.track)
    for (Gate& gate : config.track->gates)
      if (gate.dynamic) gate.speed = speed;
}

RaceResult run_race(const RaceConfig& config) {
  check_config(config);
  RaceResult result;
  result.config = config;
  result.limits = planner_limits(config);
  result.track = race_track(config);
  const Track& track = result.track;
  const int instances = track.gate_instances();
  const WaypointId finish_id = instances;
  result.gates_total = instances;
  result.gates.resize(static_cast<std::size_t>(instances));
  for (int k = 0; k < instances; ++k) {
    GateOutcome& g = result.gates[static_cast<std::size_t>(k)];
    g.instance = k;
    g.gate = k % static_cast<int>(track.gates.size());
    g.lap = k / static_cast<int>(track.gates.size());
  }

  const Quadrotor quad(config.vehicle);
  const GeometricController controller(config.vehicle, config.gains);
  const HeadingPlan heading = plan_heading(track, config.heading, config.constant_yaw);
  State start;
  start.position = track.start;
  start.yaw = heading.start_yaw;
  DynamicTrajectory trajectory(start, planner_options(config));

  // Perception noise and state-estimate noise come from their own streams of the seed.
  std::mt19937_64 perception_rng(config.seed * 0x9E3779B97F4A7C15ULL + 1);
  std::mt19937_64 estimate_rng(config.seed * 0x9E3779B97F4A7C15ULL + 2);
  std::normal_distribution<double> normal(0.0, 1.0);
  const auto noise = [&](std::mt19937_64& rng, double sigma) {
    if (sigma <= 0.0) return Eigen::Vector3d::Zero().eval();
    return Eigen::Vector3d(sigma * normal(rng), sigma * normal(rng), sigma * normal(rng));
  };

  // Every gate instance at its map centre (the true ones at t = 0 unless the map has an error)
  // and the finish point, set at the start.
  const std::size_t gates = track.gates.size();
  GatePerception perception(track, config.perception, config.perception_noise,
                            config.perception_latency, config.seed);
  std::vector<Eigen::Vector3d> tick_noise(gates);
  std::vector<Eigen::Vector3d> last_sent(static_cast<std::size_t>(instances));
  std::vector<Waypoint> waypoints;
  for (int k = 0; k < instances; ++k) {
    last_sent[static_cast<std::size_t>(k)] = perception.map()[static_cast<std::size_t>(k) % gates];
    Waypoint w;
    w.id = k;
    w.position = last_sent[static_cast<std::size_t>(k)];
    w.yaw = heading.gates[static_cast<std::size_t>(k)];
    waypoints.push_back(w);
  }
  Waypoint finish;
  finish.id = finish_id;
  finish.position = track.finish;
  finish.yaw = heading.finish;
  waypoints.push_back(finish);
  const auto record = [&](WaypointId id, const ModificationResult& r, const Eigen::Vector3d& p) {
    result.sends.push_back(Send{r.time, id, r.outcome, r.reason, r.limit_action, r.residual_miss,
                                r.security_time, r.waypoint_time, p});
  };
  const ModificationResult first = trajectory.set_waypoints(waypoints);
  record(-1, first, track.start);
  if (!first.accepted() || !trajectory.has_trajectory())
    throw InvalidInput("race: no first trajectory (" + first.reason + ")");
  double finish_time = 0.0;
  std::vector<bool> active(static_cast<std::size_t>(instances) + 1, false);
  const auto refresh_active = [&] {
    std::fill(active.begin(), active.end(), false);
    for (const WaypointTime& w : trajectory.waypoint_times()) {
      if (w.id < 0 || w.id > finish_id) continue;
      active[static_cast<std::size_t>(w.id)] = true;
      if (w.id == finish_id) finish_time = w.time;
    }
  };
  refresh_active();
  result.initial_duration = finish_time;

  const double dt = 1.0 / config.physics_rate;
  const auto control_every =
      std::max<std::int64_t>(1, std::llround(config.physics_rate / config.control_rate));
  const auto log_every =
      config.log_rate > 0.0
          ? std::max<std::int64_t>(1, std::llround(config.physics_rate / config.log_rate))
          : std::int64_t{0};
  const double time_limit = 2.0 * result.initial_duration + 20.0;

  VehicleState state = quad.hover_state(track.start);
  result.min_altitude = result.min_reference_altitude = track.start.z();
  state.attitude = Eigen::AngleAxisd(heading.start_yaw, Eigen::Vector3d::UnitZ());
  CameraMetric camera;
  VehicleCommand command{config.vehicle.mass * config.vehicle.gravity, Eigen::Vector3d::Zero()};
  std::int64_t perception_tick = -1;
  int next_gate = 0;  // first unresolved instance
  double speed_sum = 0.0, reference_speed_sum = 0.0;
  std::int64_t speed_samples = 0;
  State reference;
  std::vector<Eigen::Vector3d> target = last_sent;  // the planner's targets (accepted moves)
  // Reference positions at every control tick, for the miss at a waypoint's passing time.
  std::vector<std::pair<double, Eigen::Vector3d>> history;
  std::size_t passed_seen = 0;
  double miss_sum = 0.0;
  const auto reference_at = [&](double tp) {
    const auto after = std::lower_bound(history.begin(), history.end(), tp,
                                        [](const auto& h, double x) { return h.first < x; });
    if (after == history.end()) return history.back().second;
    if (after == history.begin() || after->first == tp) return after->second;
    const auto before = after - 1;
    const double f = (tp - before->first) / (after->first - before->first);
    return Eigen::Vector3d(before->second + f * (after->second - before->second));
  };

  // What perception knew of instance k's gate at time t.
  const auto note_estimate = [&](int k, double t) {
    GateOutcome& g = result.gates[static_cast<std::size_t>(k)];
    const auto gate = static_cast<std::size_t>(g.gate);
    g.observations = perception.estimate(gate).observations();
    g.estimate_error = (perception.estimate(gate).at(t) - track.gates[gate].centre(t)).norm();
    g.map_error = (perception.map()[gate] - track.gates[gate].centre(0.0)).norm();
  };
  const auto resolve = [&](int k, Crossing crossing, double t, const CrossingResult& c) {
    GateOutcome& g = result.gates[static_cast<std::size_t>(k)];
    note_estimate(k, t);
    g.result = crossing;
    g.time = t;
    g.lateral = c.lateral;
    g.vertical = c.vertical;
    g.speed = state.velocity.norm();
    if (crossing == Crossing::pass) ++result.gates_passed;
    if (crossing != Crossing::none)
      result.worst_gate_offset =
          std::max(result.worst_gate_offset, std::hypot(c.lateral, c.vertical));
    if ((k + 1) % static_cast<int>(track.gates.size()) == 0) {
      double lap_start = 0.0;
      for (double lap : result.lap_times) lap_start += lap;
      result.lap_times.push_back(t - lap_start);
    }
  };

  PiecewisePolynomial::SegmentHint hint;  // the control loop's own
  for (std::int64_t i = 0;; ++i) {
    const double t = static_cast<double>(i) * dt;
    if (i % control_every == 0) {
      trajectory.set_time(t);
      // Perception at its own rate: the gates the camera sees are observed (noise drawn for every
      // gate), and each gate's estimate is re-sent for each not yet passed instance (this lap and
      // later ones) it moved more than the threshold away from.
      const auto tick = static_cast<std::int64_t>(std::floor(t * config.perception_rate));
      if (tick != perception_tick) {
        perception_tick = tick;
        refresh_active();
        for (Eigen::Vector3d& n : tick_noise) n = noise(perception_rng, config.perception_noise);
        perception.tick(t, state.position, state.attitude, tick_noise);
        for (std::size_t g = 0; g < gates; ++g) {
          const Eigen::Vector3d estimated = perception.estimate(g).at(t);
          for (int k = static_cast<int>(g); k < instances; k += static_cast<int>(gates)) {
            if (!active[static_cast<std::size_t>(k)]) continue;
            Eigen::Vector3d& sent = last_sent[static_cast<std::size_t>(k)];
            if ((estimated - sent).norm() <= config.perception_threshold) continue;
            const State before = trajectory.preview(t);
            const ModificationResult r = trajectory.modify_waypoint(k, estimated);
            if (r.outcome == ModificationOutcome::modifier) {
              const State after = trajectory.preview(t);
              result.switch_on_jump_position = std::max(result.switch_on_jump_position,
                                                        (after.position - before.position).norm());
              result.switch_on_jump_velocity = std::max(result.switch_on_jump_velocity,
                                                        (after.velocity - before.velocity).norm());
            }
            record(k, r, estimated);
            if (r.accepted()) {
              target[static_cast<std::size_t>(k)] = estimated;
              sent = estimated;
            }
          }
        }
      }
      for (DynamicEvent& e : trajectory.drain_events()) result.events.push_back(std::move(e));
      reference = trajectory.evaluate(t, hint);
      history.emplace_back(t, reference.position);
      result.max_reference_acceleration =
          std::max(result.max_reference_acceleration, reference.acceleration.norm());
      const std::vector<WaypointTime> passed = trajectory.passed_waypoints();
      for (; passed_seen < passed.size(); ++passed_seen) {
        const WaypointTime& w = passed[passed_seen];
        if (w.id < 0 || w.id >= finish_id) continue;
        const double miss = (reference_at(w.time) - target[static_cast<std::size_t>(w.id)]).norm();
        result.max_waypoint_miss = std::max(result.max_waypoint_miss, miss);
        miss_sum += miss;
        ++result.waypoints_passed;
      }
      VehicleState estimate = state;
      estimate.position += noise(estimate_rng, config.state_noise_position);
      estimate.velocity += noise(estimate_rng, config.state_noise_velocity);
      command = controller.compute(estimate, reference).command;
      if (next_gate < instances) {
        const Gate& gate = track.gate_of(next_gate);
        camera.add(t, state.attitude, state.position, gate, gate.centre(t),
                   config.camera_min_distance);
      }
      if (config.observer) config.observer(t, trajectory);

      const double speed = state.velocity.norm(), reference_speed = reference.velocity.norm();
      result.max_speed = std::max(result.max_speed, speed);
      result.max_reference_speed = std::max(result.max_reference_speed, reference_speed);
      speed_sum += speed;
      reference_speed_sum += reference_speed;
      ++speed_samples;
      result.min_altitude = std::min(result.min_altitude, state.position.z());
      result.min_reference_altitude =
          std::min(result.min_reference_altitude, reference.position.z());
      const double error = (state.position - reference.position).norm();
      result.max_tracking_error = std::max(result.max_tracking_error, error);
      if (error > config.crash_distance || state.position.z() < 0.0) {
        result.crashed = true;
        result.end_reason = error > config.crash_distance ? "lost the reference" : "hit the ground";
        result.time_elapsed = t;
        break;
      }
    }
    if (log_every > 0 && i % log_every == 0)
      result.log.push_back(LogSample{t, state.position, state.velocity, reference.position,
                                     reference.velocity, reference.acceleration, state.thrust});

    const VehicleState next = quad.step(state, command, dt);
    const double t_next = t + dt;
    // The next gate, and the one after it (crossing that one first means this one was missed).
    for (int k = next_gate; k < std::min(next_gate + 2, instances); ++k) {
      const Gate& gate = track.gate_of(k);
      const CrossingResult c = check_crossing(gate, gate.centre(t), gate.centre(t_next),
                                              state.position, next.position, config.body_radius);
      if (c.crossing == Crossing::none) continue;
      if (k > next_gate) resolve(next_gate, Crossing::miss, t_next, CrossingResult{});
      resolve(k, c.crossing, t_next, c);
      next_gate = k + 1;
      break;
    }
    state = next;
    if (next_gate >= instances) {
      result.end_reason = "all gates resolved";
      result.time_elapsed = t_next;
      break;
    }
    if (t_next > finish_time + 3.0 || t_next > time_limit) {
      result.end_reason = t_next > time_limit ? "time limit" : "reference finished";
      result.time_elapsed = t_next;
      break;
    }
  }
  // Gates never reached count as missed (result stays `none` to tell them apart in the logs).
  for (int k = next_gate; k < instances; ++k) note_estimate(k, result.time_elapsed);
  result.observations = perception.observations();
  result.observations_dropped = perception.dropped();
  for (std::size_t g = 0; g < gates; ++g)
    result.gate_observations.push_back(perception.estimate(g).observations());
  if (speed_samples > 0) {
    result.mean_speed = speed_sum / static_cast<double>(speed_samples);
    result.mean_reference_speed = reference_speed_sum / static_cast<double>(speed_samples);
  }
  result.worst_camera_angle = camera.worst;
  result.worst_camera_angle_time = camera.worst_time;
  result.mean_camera_angle = camera.mean();
  result.camera_samples = camera.samples;
  if (result.waypoints_passed > 0) result.mean_waypoint_miss = miss_sum / result.waypoints_passed;
  result.speed_overshoot = std::max(0.0, result.max_reference_speed / config.speed_limit - 1.0);
  result.acceleration_overshoot =
      std::max(0.0, result.max_reference_acceleration / result.limits.acceleration - 1.0);
  result.success =
      static_cast<double>(result.gates_passed) / static_cast<double>(result.gates_total);
  for (DynamicEvent& e : trajectory.drain_events()) result.events.push_back(std::move(e));
  result.modify_calls = result.sends.size() - 1;
  result.swap_times = trajectory.swap_times();
  result.stats = trajectory.stats();
  return result;
}

}  // namespace dyntraj::race
