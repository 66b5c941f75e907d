#include "dyntraj/dynamic_trajectory.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <sstream>
#include <unordered_set>
#include <utility>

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

namespace {

void add_to(State& sum, const State& term) noexcept {
  sum.position += term.position;
  sum.velocity += term.velocity;
  sum.acceleration += term.acceleration;
  sum.jerk += term.jerk;
  sum.snap += term.snap;
}

bool all_finite(const State& s) noexcept {
  return s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite() &&
         s.jerk.allFinite() && s.snap.allFinite();
}

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

std::string waypoint_field(std::size_t index, const char* field) {
  return "waypoints[" + std::to_string(index) + "]." + field;
}

/// The waypoint every (re)generation starts from: the state `s`, fixed in every derivative the
/// minimised order allows (velocity; acceleration from s = 3; jerk from s = 4).
Waypoint fixed_state_waypoint(WaypointId id, const State& s, Minimize minimize) {
  Waypoint w;
  w.id = id;
  w.position = s.position;
  const int order = order_of(minimize);
  if (order > 1) w.velocity = s.velocity;
  if (order > 2) w.acceleration = s.acceleration;
  if (order > 3) w.jerk = s.jerk;
  return w;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Snapshot: what evaluate reads.

State DynamicTrajectory::Composition::evaluate(double t) const noexcept {
  if (t >= end_time) {  // after the last waypoint: hold F(end) (including its modifiers), at rest
    State s;
    s.position = end_position;
    return s;
  }
  State s = base->evaluate(t - base_start);  // before base_start: the base's start state
  add_to(s, modifiers.evaluate(t));
  add_to(s, bumps.evaluate(t));
  return s;
}

void DynamicTrajectory::Composition::refresh_end_position() {
  end_position = base->evaluate(base->duration()).position + modifiers.evaluate(end_time).position +
                 bumps.evaluate(end_time).position;
}

State DynamicTrajectory::Snapshot::evaluate(double t) const noexcept {
  if (compositions.empty()) return hold;
  std::size_t live = 0;
  for (std::size_t i = compositions.size(); i-- > 1;) {
    if (compositions[i].switch_time <= t) {
      live = i;
      break;
    }
  }
  State s = compositions[live].evaluate(t);
  return all_finite(s) ? s : hold;  // backstop: a controller is never handed a NaN
}

// ---------------------------------------------------------------------------------------------
// Writer-side records.

struct DynamicTrajectory::Plan {
  Composition composition;
  std::vector<WaypointTime> times;    ///< the waypoints this base passes, absolute times
  std::vector<WaypointTime> dropped;  ///< waypoints inside its stitching window: passed on swap
  std::uint64_t covers = 0;           ///< regeneration requests it answers (up to this number)
  bool live = false;                  ///< has become the live plan
};

struct DynamicTrajectory::Job {
  // Input, fixed when the job starts.
  std::vector<Waypoint> input;  ///< swapping points, then the remaining waypoints
  TimeAllocationOptions allocation;
  std::vector<double> swap_points;  ///< [s] candidate switch times (N = 0: empty)
  double base_start = 0.0;          ///< [s] trajectory time of input[0]
  std::size_t swap_count = 0;       ///< leading entries of `input` that are swapping points
  std::vector<WaypointTime> dropped;
  /// The segment times of the reference being replaced, for the same waypoints (empty: unknown).
  /// A feasible fallback when the allocation finds nothing: the old F met the limits on them.
  std::vector<double> previous_times;
  /// How far above the limits (×) the last-resort fallback may go: as far as modifiers may have
  /// pushed the old F, i.e. modifier_limit_factor while Gaussians are live, else 1 + limit_margin
  /// (bumps never go beyond it).
  double fallback_factor = 1.0;
  std::uint64_t epoch = 0;
  std::uint64_t covers = 0;
  double start_time = 0.0;
  /// Bump moves made while it ran (DynamicTrajectory::carry_over): the waypoint and the bumps
  /// added to the plan it was stitched to. finish_job applies them to its result.
  std::vector<std::pair<WaypointId, std::vector<BumpModifier>>> late_moves;
  bool finished =
      false;  ///< finish_job ran (simulated clock: at once; the job then waits to be due)
  // Output.
  std::optional<TimeAllocationResult> result;
  std::string error;
  double charged = 0.0;     ///< [s] computation time as the security zone sees it
  double ready_time = 0.0;  ///< [s] simulated mode: when the result becomes available
};

// ---------------------------------------------------------------------------------------------

DynamicTrajectory::DynamicTrajectory(const State& start, DynamicTrajectoryOptions options)
    : options_(std::move(options)),
      start_(start),
      published_(Snapshot{}),
      estimator_(std::isfinite(options_.initial_computation_time) &&
                         options_.initial_computation_time > 0
                     ? options_.initial_computation_time
                     : 0.01) {
  const auto require = [](bool ok, const std::string& message) {
    if (!ok) throw InvalidInput(message);
  };
  const DynamicTrajectoryOptions& o = options_;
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
  require(std::isfinite(o.initial_computation_time) && o.initial_computation_time > 0.0,
          "options.initial_computation_time must be finite and > 0, got " +
              format_number(o.initial_computation_time));
  require(std::isfinite(o.limit_margin) && o.limit_margin >= 0.0 && o.limit_margin < 1.0,
          "options.limit_margin must be in [0, 1), got " + format_number(o.limit_margin));
  require(!std::isnan(o.modifier_limit_factor) && o.modifier_limit_factor > 0.0,
          "options.modifier_limit_factor must be > 0 (+inf disables the check)");
  require(o.modifier_neighbour_leak > 0.0 && o.modifier_neighbour_leak <= 1.0,
          "options.modifier_neighbour_leak must be in (0, 1], got " +
              format_number(o.modifier_neighbour_leak));
  require(o.modifier_kind == ModifierKind::gaussian || o.modifier_kind == ModifierKind::bump,
          "options.modifier_kind must be gaussian or bump");
  require(o.bump_start_back >= 1,
          "options.bump_start_back must be >= 1, got " + std::to_string(o.bump_start_back));
  require(
      o.bump_limits.margin >= 0.0 && o.bump_limits.margin < 1.0,
      "options.bump_limits.margin must be in [0, 1), got " + format_number(o.bump_limits.margin));
  require(std::isfinite(o.bump_limits.max_width_after) && o.bump_limits.max_width_after > 0.0,
          "options.bump_limits.max_width_after must be finite and > 0");
  require(o.bump_limits.width_tolerance > 0.0 && o.bump_limits.width_tolerance < 1.0,
          "options.bump_limits.width_tolerance must be in (0, 1)");
  require(o.bump_limits.scale_tolerance > 0.0 && o.bump_limits.scale_tolerance < 1.0,
          "options.bump_limits.scale_tolerance must be in (0, 1)");
  require(std::isfinite(o.allocation.limits.velocity) && o.allocation.limits.velocity > 0.0,
          "options.allocation.limits.velocity must be finite and > 0");
  require(std::isfinite(o.allocation.limits.acceleration) && o.allocation.limits.acceleration > 0.0,
          "options.allocation.limits.acceleration must be finite and > 0");
  detail::check_finite(start.position, "start.position");
  detail::check_finite(start.velocity, "start.velocity");
  detail::check_finite(start.acceleration, "start.acceleration");
  start_.jerk.setZero();
  start_.snap.setZero();
  Snapshot initial;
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
  return published_.read([t](const Snapshot& s) noexcept { return s.evaluate(t); });
}

// ---- helpers (writer lock held) --------------------------------------------------------------

const DynamicTrajectory::Plan* DynamicTrajectory::live_plan(double now) const {
  if (plans_.empty()) return nullptr;
  std::size_t live = 0;
  for (std::size_t i = 1; i < plans_.size(); ++i)
    if (plans_[i].composition.switch_time <= now) live = i;
  return &plans_[live];
}

DynamicTrajectory::Plan* DynamicTrajectory::live_plan(double now) {
  return const_cast<Plan*>(static_cast<const DynamicTrajectory*>(this)->live_plan(now));
}

std::optional<double> DynamicTrajectory::time_of(WaypointId id, double now) const {
  const Plan* plan = live_plan(now);
  if (plan == nullptr) return std::nullopt;
  for (const WaypointTime& w : plan->times)
    if (w.id == id) return w.time;
  return std::nullopt;
}

std::size_t DynamicTrajectory::regeneration_size() const {
  return active_.size() + static_cast<std::size_t>(std::max(options_.n_smooth, 1));
}

double DynamicTrajectory::security_time_locked(double /*now*/) const {
  return options_.security_factor * estimator_.estimate(regeneration_size());
}

State DynamicTrajectory::effective_state(double t) const { return published_.latest().evaluate(t); }

void DynamicTrajectory::publish() {
  Snapshot snapshot;
  snapshot.hold = start_;
  if (!plans_.empty()) {
    // The finite fallback: where the live reference is now, at rest.
    snapshot.hold = State{};
    snapshot.hold.position = published_.latest().evaluate(now()).position;
    if (!snapshot.hold.position.allFinite()) snapshot.hold.position = start_.position;
  }
  snapshot.compositions.reserve(plans_.size());
  for (const Plan& p : plans_) snapshot.compositions.push_back(p.composition);
  published_.publish(snapshot);
}

ModificationResult DynamicTrajectory::make_result(ModificationOutcome outcome, double now) const {
  ModificationResult r;
  r.outcome = outcome;
  r.time = now;
  r.security_time = security_time_locked(now);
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
  const int order = order_of(options_.allocation.minimize);
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    if (!seen.insert(w.id).second)
      throw InvalidInput(waypoint_field(i, "id") + " " + std::to_string(w.id) + " is used twice");
    detail::check_finite(w.position, waypoint_field(i, "position"));
    static constexpr const char* kNames[] = {"", "velocity", "acceleration", "jerk"};
    for (int k = 1; k <= 3; ++k) {
      const Eigen::Vector3d* d = w.fixed_derivative(k);
      if (d == nullptr) continue;
      detail::check_finite(*d, waypoint_field(i, kNames[k]));
      if (k >= order)
        throw InvalidInput(waypoint_field(i, kNames[k]) + " cannot be fixed while minimising " +
                           std::string(to_string(options_.allocation.minimize)));
    }
  }
}

// ---- time, pruning, jobs ---------------------------------------------------------------------

void DynamicTrajectory::prune(double now) {
  if (plans_.empty()) return;
  bool changed = false;
  std::size_t live = 0;
  for (std::size_t i = 1; i < plans_.size(); ++i)
    if (plans_[i].composition.switch_time <= now) live = i;
  if (live > 0) {
    plans_.erase(plans_.begin(), plans_.begin() + static_cast<std::ptrdiff_t>(live));
    changed = true;
  }
  Plan& plan = plans_.front();
  if (!plan.live) {
    plan.live = true;
    ++stats_.swaps;
    for (const WaypointTime& d : plan.dropped) {
      const auto it = std::find_if(active_.begin(), active_.end(),
                                   [&](const Waypoint& w) { return w.id == d.id; });
      if (it == active_.end()) continue;
      passed_.push_back(d);
      active_.erase(it);
    }
  }
  for (auto it = active_.begin(); it != active_.end();) {
    const auto t = time_of(it->id, now);
    if (t && *t <= now) {
      passed_.push_back({it->id, *t});
      it = active_.erase(it);
    } else {
      ++it;
    }
  }
  const std::size_t before = plan.composition.modifiers.size() + plan.composition.bumps.size();
  plan.composition.modifiers.remove_expired(now);
  plan.composition.bumps.remove_expired(now);
  if (plan.composition.modifiers.size() + plan.composition.bumps.size() != before) changed = true;
  if (changed) publish();
}

void DynamicTrajectory::process(double now) {
  prune(now);
  if (options_.mode == RegenerationMode::simulated_clock && job_ && now >= job_->ready_time) {
    job_.reset();
    changed_.notify_all();
  }
  if (!job_ && regeneration_wanted_) start_job(now);
}

void DynamicTrajectory::discard_pending(double now) {
  const auto pending = std::find_if(plans_.begin(), plans_.end(), [&](const Plan& p) {
    return p.composition.switch_time > now && !p.live;
  });
  if (pending != plans_.begin() && pending != plans_.end()) {
    for (auto it = pending; it != plans_.end(); ++it) {
      std::erase_if(swaps_, [&](const SwapRecord& r) { return r.covers == it->covers; });
      ++stats_.discarded;
    }
    plans_.erase(pending, plans_.end());
    regeneration_wanted_ = true;
    publish();
  }
  if (job_) regeneration_wanted_ = true;  // the running job is stale (epoch_) and will be discarded
}

void DynamicTrajectory::request_regeneration(double now) {
  regeneration_wanted_ = true;
  ++requests_;
  if (!job_) start_job(now);
}

void DynamicTrajectory::start_job(double now) {
  regeneration_wanted_ = false;
  if (plans_.empty()) return;
  auto job = std::make_unique<Job>();
  const int n_smooth = options_.n_smooth;
  const double computation = estimator_.estimate(regeneration_size());
  if (n_smooth == 0) {
    job->base_start = now;
    job->swap_count = 1;
  } else {
    const double offset = options_.alpha * computation / n_smooth;
    for (int i = 1; i <= n_smooth; ++i) job->swap_points.push_back(now + i * offset);
    job->base_start = job->swap_points.front();
    job->swap_count = job->swap_points.size();
  }
  const double window_end = n_smooth == 0 ? now : job->swap_points.back();
  const Minimize minimize = options_.allocation.minimize;
  for (std::size_t i = 0; i < job->swap_count; ++i) {
    const double t = n_smooth == 0 ? now : job->swap_points[i];
    job->input.push_back(
        fixed_state_waypoint(-1 - static_cast<WaypointId>(i), effective_state(t), minimize));
  }
  // The waypoints still ahead after the stitching window, timed on the plan flown at its end.
  const Plan* at_window_end = live_plan(window_end);
  std::vector<double> previous_arrivals;  // old arrival times of input[swap_count..], NaN unknown
  for (const Waypoint& w : active_) {
    std::optional<double> t;
    for (const WaypointTime& wt : at_window_end->times)
      if (wt.id == w.id) t = wt.time;
    // A plan not yet live may have dropped it inside its own stitching window: it is behind the
    // reference from there on, and aiming at it again would fly a loop back to it.
    for (const WaypointTime& wt : at_window_end->dropped)
      if (!t && wt.id == w.id) t = wt.time;
    if (t && *t <= window_end) {
      job->dropped.push_back({w.id, *t});
      continue;
    }
    job->input.push_back(w);
    previous_arrivals.push_back(t.value_or(std::numeric_limits<double>::quiet_NaN()));
  }
  if (job->input.size() <= job->swap_count) return;  // nothing left ahead: nothing to regenerate
  job->allocation = options_.allocation;
  job->allocation.rest_to_rest = true;
  job->allocation.initial_segment_times.clear();
  job->allocation.fixed_segment_times.assign(job->input.size() - 1, 0.0);
  for (std::size_t i = 0; i + 1 < job->swap_count; ++i)
    job->allocation.fixed_segment_times[i] = job->swap_points[i + 1] - job->swap_points[i];
  // The old reference's timing of the remaining waypoints: the optimiser's warm start (0 where
  // unknown), and, when known for every segment, the last-resort timing of run_job.
  job->previous_times = job->allocation.fixed_segment_times;
  bool timing_known = true;
  double previous = window_end;
  for (std::size_t k = 0; k < previous_arrivals.size(); ++k) {
    const double T = previous_arrivals[k] - previous;
    if (T > 0.0) {
      job->previous_times[job->swap_count - 1 + k] = T;
      previous = previous_arrivals[k];
    } else {  // NaN (appended) or not increasing: no old timing for this segment
      timing_known = false;
      if (std::isfinite(previous_arrivals[k])) previous = std::max(previous, previous_arrivals[k]);
    }
  }
  if (options_.warm_start) job->allocation.initial_segment_times = job->previous_times;
  const Plan* live = live_plan(now);
  const bool gaussians = !at_window_end->composition.modifiers.empty() ||
                         (live != nullptr && !live->composition.modifiers.empty());
  job->fallback_factor = options_.modifier_kind == ModifierKind::gaussian && gaussians
                             ? std::max(1.0, options_.modifier_limit_factor)
                             : 1.0 + options_.limit_margin;
  if (!timing_known) job->previous_times.clear();
  job->epoch = epoch_;
  job->covers = requests_;
  job->start_time = now;
  job_ = std::move(job);
  if (options_.mode == RegenerationMode::worker_thread) {
    job_queued_ = true;
    changed_.notify_all();
    return;
  }
  // Simulated clock: compute now, make the result due `charged` seconds later. Its swap is known
  // already, so it is published at once and readers switch exactly at the swapping point.
  run_job(*job_);
  job_->ready_time = now + job_->charged;
  finish_job(*job_, job_->ready_time);
  job_->finished = true;
}

namespace {

/// Why a generated result cannot be flown, or "" if it can: the checks that keep a faulty (or
/// plugged-in) planner from handing the controller a jump or a NaN.
std::string check_generated(const TimeAllocationResult& r, std::span<const Waypoint> input,
                            std::size_t fixed_states, const TimeAllocationOptions& options) {
  const PiecewisePolynomial& p = r.trajectory;
  if (p.empty() || p.segment_count() + 1 != static_cast<int>(input.size()) ||
      r.segment_times.size() + 1 != input.size())
    return "wrong number of segments";
  for (int i = 0; i < p.segment_count(); ++i)
    if (!(std::abs(r.segment_times[i] - p.segment_duration(i)) <=
          1e-9 * (1.0 + p.segment_duration(i))))
      return "segment_times disagree with the trajectory";
  for (std::size_t i = 0; i < input.size(); ++i) {
    const double t = i + 1 < input.size() ? p.segment_start(static_cast<int>(i)) : p.duration();
    const State s = p.evaluate(t);
    if (!s.position.allFinite() ||
        (s.position - input[i].position).norm() > 1e-6 * (1.0 + input[i].position.norm()))
      return "misses waypoint " + std::to_string(i);
  }
  // The leading waypoints are states of the old reference (start, swapping points): the new one
  // must pass them with every fixed derivative, or the swap would jump.
  const int order = order_of(options.minimize);
  for (std::size_t i = 0; i < fixed_states && i < input.size(); ++i) {
    const State s = p.evaluate(
        p.segment_start(static_cast<int>(std::min<std::size_t>(i, p.segment_count() - 1))));
    for (int k = 1; k < std::min(order, 4); ++k)
      if (const Eigen::Vector3d* d = input[i].fixed_derivative(k);
          d != nullptr && (s.derivative(k) - *d).norm() > 1e-6 * (1.0 + d->norm()))
        return "does not pass swapping state " + std::to_string(i) + " (derivative " +
               std::to_string(k) + ")";
  }
  return "";
}

/// A free segment the generator made far longer than the reference it replaces took for it
/// (TimeAllocationOptions::initial_segment_times, 0 = unknown): from a moving state a waypoint a
/// fraction of a second ahead can leave the allocation no room within the limits, and its optimiser
/// then answers with a loop of many seconds (docs/race.md). Such a result is not flown;
/// the next attempt (old timing, modifier-level maxima) is. "" if there is none.
std::string find_detour(const TimeAllocationResult& r, const TimeAllocationOptions& o) {
  constexpr double kFactor = 3.0, kSlack = 0.5;  // [-], [s]
  const auto& warm = o.initial_segment_times;
  for (std::size_t i = 0; i < warm.size() && i < r.segment_times.size(); ++i) {
    const bool fixed = i < o.fixed_segment_times.size() && o.fixed_segment_times[i] > 0.0;
    if (!fixed && warm[i] > 0.0 && r.segment_times[i] > kFactor * warm[i] + kSlack)
      return "detour: segment " + std::to_string(i) + " took " + format_number(r.segment_times[i]) +
             " s where the current reference takes " + format_number(warm[i]) + " s";
  }
  return "";
}

}  // namespace

void DynamicTrajectory::run_job(Job& job) const {
  const auto started = std::chrono::steady_clock::now();
  // Attempts, first success wins:
  // 1. the limits less the margin (room for later regenerations and modifiers);
  // 2. the full limits, raised to a swapping state's own level if modifiers pushed it above them
  //    (a state cannot be undone at once; the regeneration never goes beyond it);
  // 3. the old reference's timing, each segment stretched just enough to meet those limits (exact
  //    maxima; no optimiser): from a moving state the optimiser trades time for smoothness and may
  //    answer with a detour of seconds, while a waypoint moved a second ahead usually needs only
  //    its own segment a little longer;
  // 4. the old timing as it is, kept if its exact maxima stay within what modifiers may have put
  //    on the old F (Job::fallback_factor: Gaussians modifier_limit_factor·limits, bumps or no
  //    modifiers (1 + limit_margin)·limits): inside a modifier's window the old F was no better;
  //    for bumps, failing that, the old timing repaired to that bound.
  TimeAllocationOptions full = job.allocation;
  constexpr double kAbove = 1.0 + 1e-6;
  for (std::size_t i = 0; i < job.swap_count; ++i) {
    const Waypoint& w = job.input[i];
    if (w.velocity)
      full.limits.velocity = std::max(full.limits.velocity, w.velocity->norm() * kAbove);
    if (w.acceleration)
      full.limits.acceleration =
          std::max(full.limits.acceleration, w.acceleration->norm() * kAbove);
    if (w.jerk && full.limits.jerk)
      full.limits.jerk = std::max(*full.limits.jerk, w.jerk->norm() * kAbove);
  }
  TimeAllocationOptions aimed = job.allocation;
  const double keep = 1.0 - options_.limit_margin;
  aimed.limits.velocity *= keep;
  aimed.limits.acceleration *= keep;
  if (aimed.limits.jerk) *aimed.limits.jerk *= keep;
  const auto attempt = [&](const TimeAllocationOptions& o) {
    try {
      job.result =
          options_.generator ? options_.generator(job.input, o) : allocate_times(job.input, o);
      if (!job.result->ok()) return false;
      if (const std::string problem = check_generated(*job.result, job.input, job.swap_count, o);
          !problem.empty()) {
        job.error = "the generator returned an unusable trajectory: " + problem;
        job.result.reset();
        return false;
      }
      if (const std::string detour = find_detour(*job.result, o); !detour.empty()) {
        job.error = detour;
        job.result.reset();
        return false;
      }
      return true;
    } catch (const std::exception& e) {  // e.g. a swapping state above these limits
      job.error = e.what();
    } catch (...) {
      job.error = "unknown exception";
    }
    job.result.reset();
    return false;
  };
  TimeAllocationOptions repaired = full;
  repaired.max_evaluations = 0;
  repaired.initial_segment_times =
      job.previous_times.empty() ? job.allocation.initial_segment_times : job.previous_times;
  const bool have_warm_start =
      std::any_of(repaired.initial_segment_times.begin(), repaired.initial_segment_times.end(),
                  [](double T) { return T > 0.0; });
  // Attempt 4's bound, never below a swapping state's own level (`full`).
  const bool bumps = options_.modifier_kind == ModifierKind::bump;
  const double factor = job.fallback_factor;
  const double v_bound = std::max(full.limits.velocity, factor * job.allocation.limits.velocity);
  const double a_bound =
      std::max(full.limits.acceleration, factor * job.allocation.limits.acceleration);
  const auto bounded_attempt = [&] {
    if (!job.previous_times.empty()) {  // 4a. the old timing as it is, if within the bound
      TimeAllocationOptions previous = full;
      previous.fixed_segment_times = job.previous_times;
      if (attempt(previous)) {
        const double v = max_norm(job.result->trajectory, 1).value,
                     a = max_norm(job.result->trajectory, 2).value;
        if (v <= v_bound * kAbove && a <= a_bound * kAbove)
          return true;  // an infinite factor: any finite
        job.error =
            "the old timing reaches " + format_number(v) + " m/s, " + format_number(a) + " m/s^2";
        job.result.reset();
      }
    }
    // 4b. bumps only: the old timing (or the guess) repaired to the bound. The repair may speed
    // segments up to the bound, so it is only used where the bound is the limits plus the margin;
    // for Gaussians (2× the limits) that would be a reference no vehicle built for the limits
    // flies.
    if (!bumps || !have_warm_start) return false;
    TimeAllocationOptions bounded = repaired;
    bounded.limits.velocity = v_bound;
    bounded.limits.acceleration = a_bound;
    if (bounded.limits.jerk)
      *bounded.limits.jerk = std::max(*full.limits.jerk, factor * *job.allocation.limits.jerk);
    return attempt(bounded);
  };
  if (!(options_.limit_margin > 0.0 && attempt(aimed)) && !attempt(full) &&
      !(have_warm_start && attempt(repaired)) && !bounded_attempt()) {
    std::string& why = job.result ? job.result->message : job.error;
    why = "no segment times within the limits from this state, nor the old timing within " +
          format_number(factor) + "× them (last attempt: " + why + ")";
  }
  const double measured =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  const bool simulated = options_.mode == RegenerationMode::simulated_clock;
  const double base = simulated ? options_.simulated_computation_time.value_or(measured) : measured;
  job.charged = std::max(base, 1e-9) + options_.added_delay;
}

void DynamicTrajectory::finish_job(Job& job, double ready_time) {
  ++stats_.regenerations;
  estimator_.record(job.input.size(), job.charged);
  if (!job.result || !job.result->ok()) {
    ++stats_.failed;
    stats_.last_failure = job.result ? job.result->message : job.error;
    return;
  }
  if (job.epoch != epoch_) {  // a modifier, removal or new list arrived: its swap states are stale
    ++stats_.discarded;
    regeneration_wanted_ = true;
    return;
  }
  double switch_time = ready_time;
  if (!job.swap_points.empty()) {
    const auto swap = std::lower_bound(job.swap_points.begin(), job.swap_points.end(), ready_time);
    if (swap == job.swap_points.end()) {  // overran the stitching window: learn and try again
      ++stats_.discarded;
      regeneration_wanted_ = true;
      return;
    }
    switch_time = *swap;
  }
  Plan plan;
  const TimeAllocationResult& r = *job.result;
  plan.composition.switch_time = switch_time;
  plan.composition.base_start = job.base_start;
  plan.composition.base = std::make_shared<const PiecewisePolynomial>(r.trajectory);
  plan.composition.end_time = job.base_start + r.trajectory.duration();
  plan.composition.end_position = r.trajectory.evaluate(r.trajectory.duration()).position;
  double t = job.base_start;
  for (std::size_t i = 0; i + 1 < job.input.size(); ++i) {
    t += r.segment_times[i];
    if (i + 1 >= job.swap_count) plan.times.push_back({job.input[i + 1].id, t});
  }
  plan.dropped = job.dropped;
  plan.covers = job.covers;
  if (!job.late_moves.empty()) {  // bump moves made while it ran (carry_over)
    bool carried = true;
    for (const auto& [id, added] : job.late_moves)
      carried = carried && move_later_plan(plan, id, added);
    if (!carried ||
        !continues(plan)) {  // continues: the backstop against a move carried to the wrong plan
      ++stats_.discarded;
      regeneration_wanted_ = true;
      return;
    }
    stats_.carried_over += job.late_moves.size();
  }
  // A plan switching earlier carries newer information than any pending one switching later.
  std::erase_if(plans_, [&](const Plan& p) {
    const bool superseded = !p.live && p.composition.switch_time >= switch_time;
    if (superseded)
      std::erase_if(swaps_, [&](const SwapRecord& s) { return s.covers == p.covers; });
    return superseded;
  });
  plans_.push_back(std::move(plan));
  swaps_.push_back({job.covers, switch_time});
  if (swaps_.size() > 4096) swaps_.erase(swaps_.begin());
  publish();
}

void DynamicTrajectory::worker_loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return stopping_ || job_queued_; });
    if (stopping_) return;
    job_queued_ = false;
    Job& job = *job_;
    lock.unlock();
    run_job(job);  // writers may run meanwhile; none touches *job_ while it is queued or running
    lock.lock();
    if (options_.added_delay > 0.0) {
      changed_.wait_for(lock, std::chrono::duration<double>(options_.added_delay),
                        [&] { return stopping_; });
      if (stopping_) return;
    }
    const double ready = now();
    prune(ready);
    finish_job(job, ready);
    job_.reset();
    if (regeneration_wanted_) start_job(ready);
    changed_.notify_all();
  }
}

// ---- writers ---------------------------------------------------------------------------------

ModificationResult DynamicTrajectory::set_waypoints(std::span<const Waypoint> waypoints) {
  std::lock_guard lock(mutex_);
  const double now = this->now();
  check_new_waypoints(waypoints, false);
  process(now);
  if (!plans_
           .empty()) {  // mid-flight: a new list replaces the old, through a stitched regeneration
    // Old plans time only waypoints that stay active in the same order; the others wait for the
    // regeneration (a reordered or passed id timed by the old reference ran times backwards).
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
    active_.assign(waypoints.begin(), waypoints.end());
    ++epoch_;
    discard_pending(now);
    ModificationResult r = make_result(ModificationOutcome::regenerate, now);
    request_regeneration(now);
    r.request = requests_;
    return r;
  }
  // The first trajectory, from the start state, synchronously (a setup call: failures throw).
  Job job;
  job.input.push_back(fixed_state_waypoint(-1, start_, options_.allocation.minimize));
  job.input.insert(job.input.end(), waypoints.begin(), waypoints.end());
  job.allocation = options_.allocation;
  job.allocation.rest_to_rest = true;
  job.allocation.fixed_segment_times.clear();
  job.allocation.initial_segment_times.clear();
  job.base_start = now;
  job.swap_count = 1;
  run_job(job);
  if (!job.result) throw InvalidInput("first generation failed: " + job.error);
  if (!job.result->ok())
    throw InvalidInput("first generation found no trajectory: " + job.result->message);
  active_.assign(waypoints.begin(), waypoints.end());
  ++requests_;
  job.covers = requests_;
  job.epoch = epoch_;
  finish_job(job, now);  // no swapping points: live at once
  plans_.front().live = true;
  ModificationResult r = make_result(ModificationOutcome::regenerate, now);
  r.request = requests_;
  return r;
}

ModificationResult DynamicTrajectory::append_waypoints(std::span<const Waypoint> waypoints) {
  {
    std::lock_guard lock(mutex_);
    if (!plans_.empty()) {
      const double now = this->now();
      process(now);
      check_new_waypoints(waypoints, true);
      // A passed id appended again is a new waypoint: the old plans' time for it is stale.
      for (Plan& plan : plans_)
        std::erase_if(plan.times, [&](const WaypointTime& wt) {
          return std::any_of(waypoints.begin(), waypoints.end(),
                             [&](const Waypoint& w) { return w.id == wt.id; });
        });
      active_.insert(active_.end(), waypoints.begin(), waypoints.end());
      ModificationResult r = make_result(ModificationOutcome::regenerate, now);
      request_regeneration(now);
      r.request = requests_;
      return r;
    }
  }
  return set_waypoints(waypoints);  // nothing flown yet: appending is setting
}

ModificationResult DynamicTrajectory::modify_waypoint(
    WaypointId id, const Eigen::Vector3d& position, const std::optional<Eigen::Vector3d>& velocity,
    const std::optional<Eigen::Vector3d>& acceleration) {
  std::lock_guard lock(mutex_);
  const double now = this->now();
  process(now);
  if (!position.allFinite()) return reject("position is not finite", now);
  if (velocity && !velocity->allFinite()) return reject("velocity is not finite", now);
  if (acceleration && !acceleration->allFinite()) return reject("acceleration is not finite", now);
  const int order = order_of(options_.allocation.minimize);
  if (velocity && order <= 1)
    return reject("velocity cannot be fixed while minimising acceleration", now);
  if (acceleration && order <= 2)
    return reject("acceleration cannot be fixed while minimising " +
                      std::string(to_string(options_.allocation.minimize)),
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
  };
  const std::optional<double> waypoint_time = time_of(id, now);
  const double security = security_time_locked(now);
  const bool inside = waypoint_time && *waypoint_time - now < security;
  const bool modifier = waypoint_time && (options_.policy == ModificationPolicy::modifiers_only ||
                                          (options_.policy == ModificationPolicy::full && inside));
  if (!modifier) {
    commit_target();
    ModificationResult r = make_result(ModificationOutcome::regenerate, now);
    r.waypoint_time = waypoint_time;
    request_regeneration(now);
    r.request = requests_;
    return r;
  }
  Plan& plan = *live_plan(now);
  const double t_w = *waypoint_time;
  if (options_.modifier_kind == ModifierKind::bump)
    return add_bumps(plan, id, t_w, position, now, commit_target);
  // Inside the security zone: the paper's modifier, A = w̃ − F(t_w), µ = t_w, σ = (t_w − t)/3.5.
  const Eigen::Vector3d current = plan.composition.evaluate(t_w).position;
  GaussianModifier m;
  try {
    m = GaussianModifier::from_modification(current, position, t_w, now);
    if (options_.modifier_neighbour_leak < 1.0) {
      // Narrower than the paper's σ where another waypoint is near in time, so that the Gaussian
      // puts at most `leak`·A on it: g(gap) = exp(−gap²/2σ²) ≤ leak.
      double gap = std::numeric_limits<double>::infinity();
      for (const WaypointTime& w : plan.times)
        if (w.id != id) gap = std::min(gap, std::abs(w.time - t_w));
      for (const WaypointTime& w : passed_) gap = std::min(gap, std::abs(w.time - t_w));
      const double sigmas = std::sqrt(-2.0 * std::log(options_.modifier_neighbour_leak));
      if (gap / sigmas < m.sigma) {
        m.sigma = gap / sigmas;
        detail::check_modifier(m, "modifier");
      }
    }
  } catch (const std::exception& e) {
    return reject(e.what(), now);
  }
  if (m.amplitude.isZero(0.0)) {  // already there: nothing to add
    commit_target();
    ModificationResult r = make_result(ModificationOutcome::modifier, now);
    r.waypoint_time = t_w;
    return r;
  }
  if (std::isfinite(options_.modifier_limit_factor)) {
    // Sampled peaks of ‖v‖, ‖a‖ over the part of the window still ahead, with and without it.
    const double from = std::max(now, m.window_start());
    const double to = std::min(m.window_end(), plan.composition.end_time);
    double v_with = 0.0, v_without = 0.0, a_with = 0.0, a_without = 0.0;
    constexpr int kSamples = 64;
    for (int k = 0; k <= kSamples; ++k) {
      const double t = k == kSamples ? t_w : from + (to - from) * k / (kSamples - 1);
      const State base = plan.composition.evaluate(t);
      const State added = m.evaluate(t);
      v_without = std::max(v_without, base.velocity.norm());
      a_without = std::max(a_without, base.acceleration.norm());
      v_with = std::max(v_with, (base.velocity + added.velocity).norm());
      a_with = std::max(a_with, (base.acceleration + added.acceleration).norm());
    }
    const double f = options_.modifier_limit_factor;
    const DynamicLimits& limits = options_.allocation.limits;
    if (v_with > f * limits.velocity && v_with > v_without)
      return reject("modifier would raise the peak speed to " + format_number(v_with) +
                        " m/s (limit " + format_number(limits.velocity) + " m/s x factor " +
                        format_number(f) + ")",
                    now);
    if (a_with > f * limits.acceleration && a_with > a_without)
      return reject("modifier would raise the peak acceleration to " + format_number(a_with) +
                        " m/s^2 (limit " + format_number(limits.acceleration) + " m/s^2 x factor " +
                        format_number(f) + ")",
                    now);
  }
  GaussianModifierSet modifiers =
      plan.composition.modifiers;  // copy first: add may throw, state intact
  modifiers.add(m);
  plan.composition.modifiers = std::move(modifiers);
  commit_target();
  // A Gaussian is not exactly zero anywhere in its window, which starts before now: no bumps to
  // carry over, every later plan is stale.
  return modifier_added(plan, id, t_w, {}, now);
}

ModificationResult DynamicTrajectory::modifier_added(Plan& plan, WaypointId id, double t_w,
                                                     std::span<const BumpModifier> added,
                                                     double now) {
  plan.composition.refresh_end_position();
  ++stats_.modifiers_added;
  carry_over(id, added, now);
  publish();
  ModificationResult r = make_result(ModificationOutcome::modifier, now);
  r.waypoint_time = t_w;
  if (regeneration_wanted_ && !job_) start_job(now);
  return r;
}

std::optional<std::vector<BumpModifier>> DynamicTrajectory::move_later_plan(
    Plan& later, WaypointId id, std::span<const BumpModifier> added) {
  const double at = later.composition.switch_time;
  Composition& c = later.composition;
  const auto target =
      std::find_if(active_.begin(), active_.end(), [&](const Waypoint& w) { return w.id == id; });
  const auto wt = std::find_if(later.times.begin(), later.times.end(),
                               [&](const WaypointTime& w) { return w.id == id; });
  if (target == active_.end() || wt == later.times.end() || !(wt->time > at)) return std::nullopt;
  try {
    // Bumps already acting at `at` are copied as they are: F at the switch then matches the
    // earlier plan's again, in every derivative. They were solved on the earlier plan's waypoint
    // times, so the moves below re-aim this plan's waypoints from `at` on (bumps zero there).
    Plan copy = later;  // changed first: add may throw, `later` intact
    std::vector<BumpModifier> result;
    for (const BumpModifier& b : added)
      if (b.start < at && b.end > at) {
        copy.composition.bumps.add(b);
        result.push_back(b);
      }
    // Corrections: the moved waypoint to its target; others inside a copied window back to where
    // this plan put them.
    std::vector<std::pair<WaypointId, Eigen::Vector3d>> moves;
    for (const WaypointTime& w : later.times) {
      if (!(w.time > at)) continue;
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      if (w.id == id) {
        d = target->position - copy.composition.evaluate(w.time).position;
      } else {
        for (const BumpModifier& b : result)
          if (w.time > b.start && w.time < b.end) d -= b.evaluate(w.time).position;
      }
      if (!d.isZero(0.0)) moves.emplace_back(w.id, d);
    }
    if (!moves.empty()) {
      const BumpPlan moved = plan_bumps(copy, moves, at, margin_limits());
      if (moved.limited.outcome == LimitOutcome::rejected) return std::nullopt;
      const std::vector<BumpModifier> installed = install_bumps(copy, moved);
      result.insert(result.end(), installed.begin(), installed.end());
    }
    c.bumps = std::move(copy.composition.bumps);
    c.refresh_end_position();
    return result;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

bool DynamicTrajectory::continues(const Plan& later) const {
  // The plan flown just before `later` switches in: the last one switching earlier.
  const double at = later.composition.switch_time;
  const Plan* before = nullptr;
  for (const Plan& p : plans_)
    if (&p != &later && p.composition.switch_time < at) before = &p;
  if (before == nullptr) return false;
  const State a = before->composition.evaluate(at);
  const State b = later.composition.evaluate(at);
  // Position and every derivative a swapping state fixes, to check_generated's tolerance.
  const int fixed = std::min(order_of(options_.allocation.minimize), 4);
  for (int k = 0; k < fixed; ++k)
    if (!((a.derivative(k) - b.derivative(k)).norm() <= 1e-6 * (1.0 + a.derivative(k).norm())))
      return false;
  return true;
}

DynamicLimits DynamicTrajectory::margin_limits() const {
  DynamicLimits limits = options_.allocation.limits;
  limits.velocity *= 1.0 + options_.limit_margin;
  limits.acceleration *= 1.0 + options_.limit_margin;
  if (limits.jerk) *limits.jerk *= 1.0 + options_.limit_margin;
  return limits;
}

void DynamicTrajectory::carry_over(WaypointId id, std::span<const BumpModifier> added, double now) {
  // Later plans, and the job in flight, were stitched to F as it was before this move. Each gets
  // the same move (move_later_plan: the bumps acting at its switch copied, its waypoints re-aimed
  // from there), so it still switches in without a jump. One that cannot take it (the waypoint
  // is not ahead of its switch, or its limits reject the move) is discarded and redone, as every
  // one was before: that starved regenerations while a gate kept sending moves (race 20 m/s,
  // 1 s computation: 0 swaps in 22 regenerations). Gaussians (added empty) are never zero, so
  // they always discard.
  auto pending = std::find_if(plans_.begin(), plans_.end(), [&](const Plan& p) {
    return p.composition.switch_time > now && !p.live;
  });
  if (pending == plans_.begin()) pending = plans_.end();  // plans_[0] is (or was) live
  bool stale = added.empty();
  std::vector<BumpModifier> acting(added.begin(), added.end());
  std::uint64_t moved_plans = 0;
  for (; !stale && pending != plans_.end(); ++pending, ++moved_plans) {
    std::optional<std::vector<BumpModifier>> moved = move_later_plan(*pending, id, acting);
    if (!moved || !continues(*pending))
      stale = true;
    else
      acting = std::move(*moved);  // what the next plan, stitched to this one, must follow
  }
  if (stale) {
    ++epoch_;  // the job in flight was stitched to the discarded plans, or to F before the move
    discard_pending(now);
    return;
  }
  stats_.carried_over += moved_plans;
  if (job_ && !job_->finished)
    job_->late_moves.push_back({id, std::move(acting)});  // applied in finish_job
}

DynamicTrajectory::BumpPlan DynamicTrajectory::plan_bumps(
    const Plan& plan, std::span<const std::pair<WaypointId, Eigen::Vector3d>> moves, double now,
    const DynamicLimits& limits) const {
  const Composition& c = plan.composition;
  BumpPlan result;
  // The limit policy composes the base with the bumps, so it works in the base's local time;
  // the bumps found are shifted back (the moved one's start to exactly `from`: no jump there).
  result.origin = c.base_start;
  const auto correction_of = [&](WaypointId id) -> const Eigen::Vector3d* {
    for (const auto& [moved, d] : moves)
      if (moved == id) return &d;
    return nullptr;
  };
  double t_w = std::numeric_limits<double>::infinity();  // the earliest moved waypoint
  for (const WaypointTime& w : plan.times)
    if (w.time > now && correction_of(w.id) != nullptr) t_w = std::min(t_w, w.time);
  // The bump starts at t_mod or at the `bump_start_back`-th waypoint before this one, whichever
  // is later: it is zero at its start either way (no jump at t_mod). Waypoints before its start
  // lie outside its window and need no compensating bumps, so the limit check composes a few
  // pieces, not the whole remaining flight (lgm-only race at 5 m/s: ~9 s per run otherwise); the
  // ones between its start and µ get compensating bumps (bump_amplitudes.hpp). Starting one
  // waypoint further back widens the window before µ, where a late move's acceleration is
  // (∝ 1/w², README: Modifier kinds).
  result.from = now;
  {
    std::vector<double> earlier;
    for (const WaypointTime& w : plan.times)
      if (w.time < t_w && w.time > now) earlier.push_back(w.time);
    for (const WaypointTime& w : passed_)
      if (w.time < t_w && w.time > now) earlier.push_back(w.time);
    std::sort(earlier.begin(), earlier.end(), std::greater<>());
    earlier.erase(std::unique(earlier.begin(), earlier.end()), earlier.end());
    const auto back = static_cast<std::size_t>(options_.bump_start_back);
    if (earlier.size() >= back) result.from = earlier[back - 1];
  }
  std::vector<double> times;  // every waypoint this plan still has ahead: the moved ones and the
  std::vector<Eigen::Vector3d> corrections;  // others, which must stay where F puts them
  for (const WaypointTime& w : plan.times) {
    if (!(w.time > now)) continue;
    times.push_back(w.time - result.origin);
    const Eigen::Vector3d* d = correction_of(w.id);
    corrections.push_back(d != nullptr ? *d : Eigen::Vector3d::Zero());
  }
  std::vector<BumpModifier> existing = c.bumps.modifiers();
  for (BumpModifier& b : existing) {
    b.mu -= result.origin;
    b.start -= result.origin;
    b.end -= result.origin;
  }
  BumpLimitOptions policy = options_.bump_limits;
  policy.limits = limits;
  result.limited = limit_aware_bumps(*c.base, existing, times, corrections,
                                     result.from - result.origin, 0.0, policy);
  return result;
}

std::vector<BumpModifier> DynamicTrajectory::install_bumps(Plan& plan,
                                                           const BumpPlan& bumps) const {
  BumpModifierSet set = plan.composition.bumps;  // copy first: add may throw, state intact
  std::vector<BumpModifier> installed;
  const double start = bumps.from - bumps.origin;
  for (BumpModifier b : bumps.limited.bumps) {
    b.start = b.start == start ? bumps.from : b.start + bumps.origin;
    b.mu += bumps.origin;
    b.end += bumps.origin;
    set.add(b);
    installed.push_back(b);
  }
  plan.composition.bumps = std::move(set);
  return installed;
}

ModificationResult DynamicTrajectory::add_bumps(Plan& plan, WaypointId id, double t_w,
                                                const Eigen::Vector3d& position, double now,
                                                const std::function<void()>& commit_target) {
  Composition& c = plan.composition;
  const Eigen::Vector3d correction = position - c.evaluate(t_w).position;
  if (!correction.allFinite()) return reject("position - F(t_w) is not finite (overflow)", now);
  BumpPlan planned;
  std::vector<BumpModifier> added;  // as installed, trajectory time
  bool rescue = false;              // a scaled move the regeneration completes
  try {
    if (correction.isZero(0.0)) {  // already there: nothing to add
      commit_target();
      ModificationResult r = make_result(ModificationOutcome::modifier, now);
      r.waypoint_time = t_w;
      r.limit_action = LimitOutcome::within_limits;
      return r;
    }
    const std::pair<WaypointId, Eigen::Vector3d> move{id, correction};
    planned = plan_bumps(plan, {&move, 1}, now, margin_limits());
    LimitedBumps& limited = planned.limited;
    // The waypoint beyond the stitching window: a regeneration (within the limits by construction)
    // can still deliver what the bump may not.
    const bool rescuable = options_.bump_rescue && options_.policy == ModificationPolicy::full &&
                           t_w - now > options_.alpha * estimator_.estimate(regeneration_size());
    if (limited.outcome == LimitOutcome::scaled && rescuable) {
      // The regeneration starts from a state on this bump: scaled to the plain limits, not the
      // 1 + limit_margin the bump may use, so that it can still find segment times within the
      // limits from there (to 1.05·a_max it found none: a fixed derivative leaves no room).
      BumpPlan within = plan_bumps(plan, {&move, 1}, now, options_.allocation.limits);
      if (within.limited.outcome == LimitOutcome::scaled) planned = std::move(within);
    }
    if (limited.outcome == LimitOutcome::rejected && rescuable) {
      commit_target();
      ++stats_.bump_rescues;
      ModificationResult r = make_result(ModificationOutcome::regenerate, now);
      r.waypoint_time = t_w;
      r.limit_action = LimitOutcome::rejected;
      request_regeneration(now);
      r.request = requests_;
      return r;
    }
    if (limited.outcome == LimitOutcome::scaled && rescuable) {
      ++stats_.bump_rescues;
      rescue = true;
    }
    if (limited.outcome == LimitOutcome::rejected) {
      ModificationResult r = reject(limited.reason, now);
      r.waypoint_time = t_w;
      r.limit_action = LimitOutcome::rejected;
      return r;
    }
    added = install_bumps(plan, planned);
  } catch (const std::exception& e) {
    return reject(e.what(), now);
  }
  commit_target();
  const LimitedBumps& limited = planned.limited;
  if (limited.outcome == LimitOutcome::widened) ++stats_.modifiers_widened;
  if (limited.outcome == LimitOutcome::reshaped) ++stats_.modifiers_reshaped;
  if (limited.outcome == LimitOutcome::scaled) ++stats_.modifiers_scaled;
  ModificationResult r = modifier_added(plan, id, t_w, added, now);
  r.limit_action = limited.outcome;
  r.residual_miss = limited.residual_miss;
  if (rescue) {
    request_regeneration(now);
    r.request = requests_;
  }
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
  request_regeneration(now);
  r.request = requests_;
  return r;
}

void DynamicTrajectory::set_time(double t) {
  if (std::isfinite(t)) advance_time(t);
  std::lock_guard lock(mutex_);
  process(now());
}

void DynamicTrajectory::wait_idle() {
  std::unique_lock lock(mutex_);
  if (options_.mode == RegenerationMode::simulated_clock) return;
  changed_.wait(lock, [&] { return stopping_ || (!job_ && !regeneration_wanted_); });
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
  return next && next->time - now() < security_time_locked(now());
}

double DynamicTrajectory::security_time() {
  std::lock_guard lock(mutex_);
  return security_time_locked(now());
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
