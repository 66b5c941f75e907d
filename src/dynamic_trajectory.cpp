#include "dyntraj/dynamic_trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_set>
#include <utility>

#include "dynamic_trajectory_internal.hpp"
#include "dyntraj/input_domain.hpp"
#include "dyntraj/position_bounds.hpp"
#include "dyntraj/yaw.hpp"

namespace dyntraj {

using detail::format_number;

namespace {

std::string waypoint_field(std::size_t index, const char* field) {
  return "waypoints[" + std::to_string(index) + "]." + field;
}

}  // namespace

DynamicTrajectory::DynamicTrajectory(const State& start, DynamicTrajectoryOptions options)
    : options_((detail::validate(options), std::move(options))),
      start_(start),
      published_(detail::Snapshot{}),
      estimator_(options_.tuning.initial_computation_time) {
  detail::expect_coordinates(start.position, "start.position");
  detail::expect_coordinates(start.velocity, "start.velocity");
  detail::expect_coordinates(start.acceleration, "start.acceleration");
  if (const std::string outside =
          detail::point_outside_box(start.position, options_.limits, "start.position");
      !outside.empty())
    throw InvalidInput(outside);
  start_.jerk.setZero();
  start_.snap.setZero();
  detail::Snapshot initial;
  initial.hold = start_;
  published_.publish(initial);
  if (options_.mode == RegenerationMode::worker_thread)
    worker_ = std::thread([this] { worker_loop(); });
}

DynamicTrajectory::~DynamicTrajectory() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  if (worker_.joinable()) worker_.join();
}

// ---- the control loop ------------------------------------------------------------------------

void DynamicTrajectory::advance_time(double t) noexcept {
  double current = now_.load(std::memory_order_relaxed);
  while (t > current && !now_.compare_exchange_weak(current, t, std::memory_order_relaxed)) {
  }
}

State DynamicTrajectory::evaluate(double t) noexcept {
  if (std::isfinite(t)) advance_time(t);
  return preview(t);
}

State DynamicTrajectory::preview(double t) const noexcept {
  if (std::isnan(t)) t = now();
  return published_.read([t](const detail::Snapshot& s) noexcept { return s.evaluate(t); });
}

State DynamicTrajectory::evaluate(double t, PiecewisePolynomial::SegmentHint& hint) noexcept {
  if (std::isfinite(t)) advance_time(t);
  return preview(t, hint);
}

State DynamicTrajectory::preview(double t, PiecewisePolynomial::SegmentHint& hint) const noexcept {
  if (std::isnan(t)) t = now();
  return published_.read(
      [t, &hint](const detail::Snapshot& s) noexcept { return s.evaluate(t, &hint); });
}

// ---- helpers (writer lock held) --------------------------------------------------------------

ModificationResult DynamicTrajectory::make_result(ModificationOutcome outcome,
                                                  double /*now*/) const {
  ModificationResult r;
  r.outcome = outcome;
  r.time = now();
  r.security_time = security_time_locked();
  return r;
}

ModificationResult DynamicTrajectory::reject(std::string reason, double now) {
  ModificationResult r = make_result(ModificationOutcome::rejected, now);
  r.reason = std::move(reason);
  ++stats_.rejected;
  return r;
}

void DynamicTrajectory::check_new_waypoints(std::span<const Waypoint> waypoints,
                                            bool against_active) const {
  if (waypoints.empty()) throw InvalidInput("waypoints is empty");
  std::unordered_set<WaypointId> seen;
  if (against_active)
    for (const Waypoint& w : active_) seen.insert(w.id);
  const int order = order_of(options_.minimize);
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    if (!seen.insert(w.id).second)
      throw InvalidInput(waypoint_field(i, "id") + " " + std::to_string(w.id) + " is used twice");
    detail::expect_coordinates(w.position, waypoint_field(i, "position"));
    if (const std::string outside =
            detail::point_outside_box(w.position, options_.limits, waypoint_field(i, "position"));
        !outside.empty())
      throw InvalidInput(outside);
    static constexpr const char* kNames[] = {"", "velocity", "acceleration", "jerk"};
    for (int k = 1; k <= 3; ++k) {
      const Eigen::Vector3d* d = w.fixed_derivative(k);
      if (d == nullptr) continue;
      detail::expect_coordinates(*d, waypoint_field(i, kNames[k]));
      if (k >= order)
        throw InvalidInput(waypoint_field(i, kNames[k]) + " cannot be fixed while minimising " +
                           std::string(to_string(options_.minimize)));
    }
    const Minimize yaw_minimize = options_.yaw_minimize.value_or(options_.minimize);
    const std::pair<const std::optional<double>*, const char*> heading[] = {
        {&w.yaw, "yaw"},
        {&w.yaw_rate, "yaw_rate"},
        {&w.yaw_acceleration, "yaw_acceleration"},
        {&w.yaw_jerk, "yaw_jerk"}};
    for (int k = 0; k < 4; ++k) {
      const auto& [value, name] = heading[k];
      if (!value->has_value()) continue;
      if (!std::isfinite(**value)) throw InvalidInput(waypoint_field(i, name) + " is not finite");
      if (k == 0 && !(std::abs(**value) <= kMaxYawMagnitude))
        throw InvalidInput(waypoint_field(i, name) + " is beyond ±1e6 rad");
      if (k > 0 && !w.yaw) throw InvalidInput(waypoint_field(i, name) + " is given without a yaw");
      if (k > 0 && k >= order_of(yaw_minimize))
        throw InvalidInput(waypoint_field(i, name) +
                           " cannot be fixed while minimising the yaw's " +
                           std::string(to_string(yaw_minimize)));
    }
  }
}

// ---- writers ---------------------------------------------------------------------------------

ModificationResult DynamicTrajectory::set_waypoints(std::span<const Waypoint> waypoints) {
  std::lock_guard lock(mutex_);
  const double now = this->now();
  check_new_waypoints(waypoints, false);
  process(now);
  if (plans_.empty()) {  // the first trajectory, from the start state, synchronously (throws)
    // The start is the trajectory's first point: a first waypoint there leaves a segment of no
    // length, which time allocation refuses; say so in the caller's terms.
    const Eigen::Vector3d& first = waypoints.front().position;
    if ((first - start_.position).norm() <=
        1e-12 * std::max({1.0, first.cwiseAbs().maxCoeff(), start_.position.cwiseAbs().maxCoeff()}))
      throw InvalidInput("waypoints[0] (id " + std::to_string(waypoints.front().id) +
                         ") is at the start position: the trajectory starts there, so leave it "
                         "out and give the waypoints after it");
    first_generation(waypoints, now);
    ModificationResult r = make_result(ModificationOutcome::regenerate, now);
    r.request_id = open_request(RequestKind::set, -1, now, "set_waypoints", Await::nothing);
    fly_now(r.request_id, now);
    r.regeneration = regenerations_;
    return r;
  }
  // Mid-flight: a new list replaces the old, through a stitched regeneration. Old plans time only
  // waypoints that stay active in the same order; the others wait for the regeneration (a
  // reordered or passed id timed by the old reference ran times backwards).
  for (Plan& plan : plans_) {
    std::ptrdiff_t reached = 0;  // index in the new list the kept times have reached
    std::erase_if(plan.times, [&](const WaypointTime& wt) {
      const auto has_id = [&](const Waypoint& w) { return w.id == wt.id; };
      const auto it = std::find_if(waypoints.begin(), waypoints.end(), has_id);
      if (std::none_of(active_.begin(), active_.end(), has_id) || it == waypoints.end() ||
          it - waypoints.begin() < reached)
        return true;
      reached = it - waypoints.begin() + 1;
      return false;
    });
  }
  // A stitching window's dropped waypoints were passed on its swap: an id no longer active that
  // comes back is a new waypoint (else the next regeneration would drop it again).
  for (Plan& plan : plans_)
    std::erase_if(plan.dropped, [&](const WaypointTime& wt) {
      return std::none_of(active_.begin(), active_.end(),
                          [&](const Waypoint& w) { return w.id == wt.id; });
    });
  active_.assign(waypoints.begin(), waypoints.end());
  ++epoch_;
  discard_pending(now);
  ModificationResult r = make_result(ModificationOutcome::regenerate, now);
  r.request_id = open_request(RequestKind::set, -1, now, "set_waypoints", Await::regeneration);
  r.regeneration = request_regeneration(now);
  return r;
}

ModificationResult DynamicTrajectory::append_waypoints(std::span<const Waypoint> waypoints) {
  {
    std::lock_guard lock(mutex_);
    if (!plans_.empty()) {
      const double now = this->now();
      process(now);
      check_new_waypoints(waypoints, true);
      // A passed id appended again is a new waypoint: the old plans' time for it is stale, also
      // where a stitching window dropped it (else the next regeneration drops the new one too).
      const auto appended = [&](const WaypointTime& wt) {
        return std::any_of(waypoints.begin(), waypoints.end(),
                           [&](const Waypoint& w) { return w.id == wt.id; });
      };
      for (Plan& plan : plans_) {
        std::erase_if(plan.times, appended);
        std::erase_if(plan.dropped, appended);
      }
      if (job_) std::erase_if(job_->dropped, appended);  // read only under the lock
      active_.insert(active_.end(), waypoints.begin(), waypoints.end());
      ModificationResult r = make_result(ModificationOutcome::regenerate, now);
      r.request_id = open_request(RequestKind::append, waypoints.size() == 1 ? waypoints[0].id : -1,
                                  now, "append_waypoints", Await::regeneration, waypoints);
      r.regeneration = request_regeneration(now);
      return r;
    }
  }
  return set_waypoints(waypoints);  // nothing flown yet: appending is setting
}

ModificationResult DynamicTrajectory::modify_waypoint(
    WaypointId id, const Eigen::Vector3d& position, const std::optional<Eigen::Vector3d>& velocity,
    const std::optional<Eigen::Vector3d>& acceleration, const std::optional<double>& yaw) {
  std::lock_guard lock(mutex_);
  const double now = this->now();
  process(now);
  if (!position.allFinite()) return reject("position is not finite", now);
  if (velocity && !velocity->allFinite()) return reject("velocity is not finite", now);
  if (acceleration && !acceleration->allFinite()) return reject("acceleration is not finite", now);
  for (const auto& [value, name] :
       {std::pair{&position, "position"}, std::pair{velocity ? &*velocity : nullptr, "velocity"},
        std::pair{acceleration ? &*acceleration : nullptr, "acceleration"}})
    if (value != nullptr)
      if (std::string problem = detail::coordinates_problem(*value, name); !problem.empty())
        return reject(problem, now);
  if (const std::string outside = detail::point_outside_box(position, options_.limits, "position");
      !outside.empty())
    return reject(outside, now);
  if (yaw && !std::isfinite(*yaw)) return reject("yaw is not finite", now);
  if (yaw && !(std::abs(*yaw) <= kMaxYawMagnitude)) return reject("yaw is beyond ±1e6 rad", now);
  const int order = order_of(options_.minimize);
  if (velocity && order <= 1)
    return reject("velocity cannot be fixed while minimising acceleration", now);
  if (acceleration && order <= 2)
    return reject("acceleration cannot be fixed while minimising " +
                      std::string(to_string(options_.minimize)),
                  now);
  const auto target =
      std::find_if(active_.begin(), active_.end(), [&](const Waypoint& w) { return w.id == id; });
  if (target == active_.end()) {
    const auto passed = std::find_if(passed_.begin(), passed_.end(),
                                     [&](const WaypointTime& w) { return w.id == id; });
    if (passed != passed_.end())
      return reject("waypoint " + std::to_string(id) +
                        " was passed at t = " + format_number(passed->time) + " s",
                    now);
    return reject("unknown waypoint id " + std::to_string(id), now);
  }
  const auto commit_target = [&] {
    target->position = position;
    if (velocity) target->velocity = velocity;
    if (acceleration) target->acceleration = acceleration;
    if (yaw) target->yaw = yaw;
  };
  const std::optional<double> waypoint_time = time_of(id, now);
  const bool inside = waypoint_time && *waypoint_time - now < security_time_locked();
  const bool modifier = waypoint_time && (options_.policy == ModificationPolicy::modifiers_only ||
                                          (options_.policy == ModificationPolicy::full && inside));
  const auto regenerate = [&](ModificationResult r) {
    r.request_id =
        open_request(RequestKind::modify, id, now, "modify_waypoint", Await::regeneration);
    r.regeneration = request_regeneration(now);
    return r;
  };
  if (!modifier) {
    commit_target();
    ModificationResult r = make_result(ModificationOutcome::regenerate, now);
    r.waypoint_time = waypoint_time;
    return regenerate(std::move(r));
  }
  bool rescue = false;
  ModificationResult r = add_modifier(id, position, yaw, now, commit_target, true, rescue);
  if (!r.accepted()) {
    ++stats_.rejected;
    return r;
  }
  if (r.outcome == ModificationOutcome::regenerate) return regenerate(std::move(r));  // rescue
  const Await await = rescue                                      ? Await::regeneration
                      : r.residual_miss > detail::kFlownTolerance ? Await::remainder
                                                                  : Await::nothing;
  r.request_id = open_request(RequestKind::modify, id, now, "modify_waypoint", await);
  if (rescue) open_.back().has_modifier = true;
  emit_modifier(r.request_id, id, r, now);
  if (await == Await::nothing) fly_now(r.request_id, now);
  if (rescue) r.regeneration = request_regeneration(now);
  if (regeneration_wanted_ && !job_) maybe_start_job(now);
  return r;
}

ModificationResult DynamicTrajectory::remove_waypoint(WaypointId id) {
  std::lock_guard lock(mutex_);
  const double now = this->now();
  process(now);
  const auto it =
      std::find_if(active_.begin(), active_.end(), [&](const Waypoint& w) { return w.id == id; });
  if (it == active_.end()) {
    const bool passed = std::any_of(passed_.begin(), passed_.end(),
                                    [&](const WaypointTime& w) { return w.id == id; });
    return reject(passed ? "waypoint " + std::to_string(id) + " was already passed"
                         : "unknown waypoint id " + std::to_string(id),
                  now);
  }
  if (active_.size() == 1) return reject("cannot remove the last waypoint", now);
  active_.erase(it);
  ++epoch_;
  discard_pending(now);
  ModificationResult r = make_result(ModificationOutcome::regenerate, now);
  r.request_id = open_request(RequestKind::remove, id, now, "remove_waypoint", Await::regeneration);
  r.regeneration = request_regeneration(now);
  return r;
}

void DynamicTrajectory::set_time(double t) {
  if (!std::isfinite(t))
    throw InvalidInput("set_time: t must be finite, got " + detail::describe_number(t));
  advance_time(t);
  std::lock_guard lock(mutex_);
  process(now());
}

void DynamicTrajectory::wait_idle() {
  std::unique_lock lock(mutex_);
  if (options_.mode == RegenerationMode::simulated_clock) return;
  changed_.wait(lock, [&] {
    if (!stopping_ && !job_ && regeneration_wanted_) {  // deferred: nobody may advance the time
      hold_since_.reset();
      start_job(now());
    }
    return stopping_ || (!job_ && !regeneration_wanted_);
  });
}

std::vector<DynamicEvent> DynamicTrajectory::drain_events() {
  std::lock_guard lock(mutex_);
  process(now());
  std::vector<DynamicEvent> out(std::make_move_iterator(events_.begin()),
                                std::make_move_iterator(events_.end()));
  events_.clear();
  return out;
}

// ---- queries ---------------------------------------------------------------------------------

std::vector<WaypointTime> DynamicTrajectory::waypoint_times() {
  std::lock_guard lock(mutex_);
  const double now = this->now();
  process(now);
  std::vector<WaypointTime> out;
  for (const Waypoint& w : active_)
    if (const auto t = time_of(w.id, now)) out.push_back({w.id, *t});
  return out;
}

std::vector<WaypointTime> DynamicTrajectory::passed_waypoints() {
  std::lock_guard lock(mutex_);
  process(now());
  return passed_;
}

std::vector<Waypoint> DynamicTrajectory::waypoints() {
  std::lock_guard lock(mutex_);
  process(now());
  return active_;
}

std::optional<WaypointTime> DynamicTrajectory::next_waypoint() {
  std::lock_guard lock(mutex_);
  const double now = this->now();
  process(now);
  for (const Waypoint& w : active_)
    if (const auto t = time_of(w.id, now); t && *t > now) return WaypointTime{w.id, *t};
  return std::nullopt;
}

bool DynamicTrajectory::in_security_zone() {
  const auto next = next_waypoint();
  std::lock_guard lock(mutex_);
  return next && next->time - now() < security_time_locked();
}

double DynamicTrajectory::security_time() {
  std::lock_guard lock(mutex_);
  return security_time_locked();
}

std::optional<double> DynamicTrajectory::swap_time(std::uint64_t request) {
  std::lock_guard lock(mutex_);
  process(now());
  for (const SwapRecord& s : swaps_)
    if (s.covers >= request) return s.time;
  return std::nullopt;
}

DynamicTrajectoryStats DynamicTrajectory::stats() {
  std::lock_guard lock(mutex_);
  process(now());
  return stats_;
}

bool DynamicTrajectory::has_trajectory() {
  std::lock_guard lock(mutex_);
  return !plans_.empty();
}

double DynamicTrajectory::computation_time(std::size_t waypoint_count) {
  std::lock_guard lock(mutex_);
  return estimator_.estimate(waypoint_count);
}

void DynamicTrajectory::set_computation_time(std::size_t waypoint_count, double seconds) {
  std::lock_guard lock(mutex_);
  estimator_.set(waypoint_count, seconds);
}

std::vector<double> DynamicTrajectory::swap_times() {
  std::lock_guard lock(mutex_);
  process(now());
  std::vector<double> out;
  for (const SwapRecord& s : swaps_) out.push_back(s.time);
  return out;
}

std::vector<BumpModifier> DynamicTrajectory::live_bumps() {
  std::lock_guard lock(mutex_);
  const double now = this->now();
  process(now);
  const Plan* plan = live_plan(now);
  if (plan == nullptr) return {};
  return plan->composition.bumps.modifiers();
}

std::vector<GaussianModifier> DynamicTrajectory::live_modifiers() {
  std::lock_guard lock(mutex_);
  const double now = this->now();
  process(now);
  const Plan* plan = live_plan(now);
  if (plan == nullptr) return {};
  return plan->composition.modifiers.modifiers();
}

}  // namespace dyntraj
