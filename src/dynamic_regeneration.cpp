// Regenerations: jobs, their attempts and checks, the worker thread, retries and settling.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>

#include "dynamic_trajectory_internal.hpp"
#include "dyntraj/input_domain.hpp"
#include "dyntraj/yaw.hpp"

namespace dyntraj {

using detail::fixed_state_waypoint;
using detail::format_number;

std::uint64_t DynamicTrajectory::request_regeneration(double now) {
  regeneration_wanted_ = true;
  ++regenerations_;
  attempts_ = 0;  // a new request: the attempts start again
  if (!job_) maybe_start_job(now);
  return regenerations_;
}

double DynamicTrajectory::clear_time(double now, bool of_bumps) const {
  const double hold = options_.tuning.regeneration_hold;
  const Plan* plan = live_plan(now);
  if (!(hold > 0.0) || plan == nullptr) return now;
  // A regeneration started at t restarts from the end of its stitching window, t + window. Two
  // ends make it fail or fly badly (docs/dynamic-trajectory.md, "Deferred regenerations"): a
  // waypoint just after it leaves the allocation a short segment from a moving state, which it
  // answers with a long, overshooting one; and a bump decaying across it puts the bump's jerk
  // into the swapping state, which under minimum snap leaves no room within the limits. Each
  // pushes t past itself; repeat until neither applies (or the deferral grows too long).
  const double window = options_.alpha * estimator_.estimate(regeneration_size());
  constexpr double kAfter = 0.05;  // [s] a waypoint counts as passed this long before the end
  const double give_up = now + max_deferral();
  double t = now;
  for (bool moved = true; moved && t <= give_up;) {
    moved = false;
    const double end = t + window;
    double later = t;
    for (const WaypointTime& w : plan->times)
      if (w.time > end - kAfter && w.time < end + hold) later = std::max(later, w.time + kAfter);
    if (of_bumps)
      for (const BumpModifier& b : plan->composition.bumps.modifiers())
        if (b.mu < end && b.end > end) later = std::max(later, b.end);
    // Strictly later (a rounding step may leave t + window a hair short of a waypoint).
    if (const double next = std::nextafter(later - window, later); later > t + window && next > t) {
      t = next;
      moved = true;
    }
  }
  return t;
}

double DynamicTrajectory::max_deferral() const { return 3.0 * options_.tuning.regeneration_hold; }

double DynamicTrajectory::hold_horizon(double now) const {
  return now + options_.alpha * estimator_.estimate(regeneration_size()) +
         options_.tuning.regeneration_hold;
}

void DynamicTrajectory::maybe_start_job(double now) {
  if (job_ || !regeneration_wanted_) return;
  // Wait for a clear start only if it comes in time: waiting and then starting at a bad moment
  // anyway would be worse than starting now. Bumps can chain far; a start clear of the waypoints
  // alone is the second choice (a window ending just before a waypoint is the worse end).
  const double deadline = hold_since_.value_or(now) + max_deferral();
  double clear = clear_time(now, true);
  if (clear > deadline) clear = clear_time(now, false);
  if (clear > now && clear <= deadline) {
    if (!hold_since_) {
      hold_since_ = now;
      ++stats_.deferred;
    }
    // Meanwhile moves of the waypoints that hold it (and any inside the security zone) become
    // modifiers: waiting would leave them too late.
    fall_back(now, false, hold_horizon(now), "");
    return;
  }
  hold_since_.reset();
  start_job(now);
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
  // Moves of waypoints inside the window cannot come from this regeneration: modifiers take them
  // now, before the swapping states are sampled from F.
  fall_back(now, false, window_end, "");
  regeneration_wanted_ = false;
  if (plans_.empty()) return;
  const Minimize minimize = options_.minimize;
  job->allocation = detail::allocation_options(options_);
  // A heading once planned stays planned: the swapping states carry it on, continuous to the
  // order yaw_minimize keeps (that of the position by default).
  const Plan* live = live_plan(now);
  const bool heading = gives_yaw(active_) || (live != nullptr && live->composition.base->has_yaw());
  for (std::size_t i = 0; i < job->swap_count; ++i) {
    const double t = n_smooth == 0 ? now : job->swap_points[i];
    job->input.push_back(fixed_state_waypoint(-1 - static_cast<WaypointId>(i), effective_state(t),
                                              minimize, heading, job->allocation.yaw_minimize));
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
  if (job->input.size() <= job->swap_count) {  // nothing left ahead: nothing to regenerate
    attempts_ = 0;
    fall_back(now, true, window_end, "nothing is left to regenerate beyond the stitching window");
    return;
  }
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
  if (options_.tuning.warm_start) job->allocation.initial_segment_times = job->previous_times;
  const bool gaussians = !at_window_end->composition.modifiers.empty() ||
                         (live != nullptr && !live->composition.modifiers.empty());
  job->fallback_factor = options_.modifier_kind == ModifierKind::gaussian && gaussians
                             ? std::max(1.0, options_.tuning.modifier_limit_factor)
                             : 1.0 + options_.tuning.limit_margin;
  if (!timing_known) job->previous_times.clear();
  job->epoch = epoch_;
  job->covers = regenerations_;
  job->requests_seen = requests_;
  job->attempt = ++attempts_;
  job->start_time = now;
  DynamicEvent started;
  started.kind = EventKind::regeneration_started;
  started.time = now;
  started.regeneration = job->covers;
  started.attempt = job->attempt;
  emit(std::move(started));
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
  job_->finished = true;  // settled by process() once due
}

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
  if (options_.modifier_kind == ModifierKind::bump) {  // bumps promise (1 + margin)·limits
    const double most = 1.0 + options_.tuning.limit_margin;
    full.limits.velocity = std::min(full.limits.velocity, most * job.allocation.limits.velocity);
    full.limits.acceleration =
        std::min(full.limits.acceleration, most * job.allocation.limits.acceleration);
  }
  TimeAllocationOptions aimed = job.allocation;
  const double keep = 1.0 - options_.tuning.limit_margin;
  // Never below the input domain's smallest limit (a limit at kMinLimit keeps no margin).
  const auto inside = [&](double limit) {
    return std::max(limit * keep, std::min(limit, kMinLimit));
  };
  aimed.limits.velocity = inside(aimed.limits.velocity);
  aimed.limits.acceleration = inside(aimed.limits.acceleration);
  if (aimed.limits.jerk) *aimed.limits.jerk = inside(*aimed.limits.jerk);
  const auto attempt = [&](const TimeAllocationOptions& o) {
    try {
      job.result =
          options_.generator ? options_.generator(job.input, o) : allocate_times(job.input, o);
      if (!job.result->ok()) return false;
      if (const std::string problem =
              detail::check_generated(*job.result, job.input, job.swap_count, o);
          !problem.empty()) {
        job.error = "the generator returned an unusable trajectory: " + problem;
        job.result.reset();
        return false;
      }
      if (const std::string detour = detail::find_detour(*job.result, o); !detour.empty()) {
        job.error = detour;
        job.result.reset();
        return false;
      }
      if (options_.modifier_kind == ModifierKind::bump) {  // bumps promise (1 + margin)·limits
        const double most = (1.0 + options_.tuning.limit_margin) * (1.0 + 1e-6);
        const double v = max_norm(job.result->trajectory, 1).value;
        const double a = max_norm(job.result->trajectory, 2).value;
        if (v > most * job.allocation.limits.velocity ||
            a > most * job.allocation.limits.acceleration) {
          job.error = "the result reaches " + format_number(v) + " m/s, " + format_number(a) +
                      " m/s^2 (its fixed stitching segments)";
          job.result.reset();
          return false;
        }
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
  if (!(options_.tuning.limit_margin > 0.0 && attempt(aimed)) && !attempt(full) &&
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
  const auto discard = [&](const char* why) {
    ++stats_.discarded;
    regeneration_wanted_ = true;
    attempts_ = 0;  // newer information, not a failure of this attempt
    DynamicEvent e;
    e.kind = EventKind::regeneration_discarded;
    e.time = ready_time;
    e.regeneration = job.covers;
    e.reason = why;
    emit(std::move(e));
  };
  if (!job.result || !job.result->ok()) {
    ++stats_.failed;
    stats_.last_failure = job.result ? job.result->message : job.error;
    job.failure = stats_.last_failure;
    return;
  }
  if (job.epoch != epoch_) {  // a modifier, removal or new list arrived: its swap states are stale
    discard("stale: the reference changed while it was computed");
    return;
  }
  double switch_time = ready_time;
  if (!job.swap_points.empty()) {
    const auto swap = std::lower_bound(job.swap_points.begin(), job.swap_points.end(), ready_time);
    if (swap == job.swap_points.end()) {  // overran the stitching window: learn and try again
      ++stats_.discarded;
      job.failure = "overran its stitching window (ready at " + format_number(ready_time) +
                    " s, last swapping point " + format_number(job.swap_points.back()) + " s)";
      job.overran = true;
      return;
    }
    switch_time = *swap;
  }
  Plan plan;
  const TimeAllocationResult& r = *job.result;
  plan.composition.switch_time = switch_time;
  plan.composition.base_start = job.base_start;
  plan.composition.base = std::make_shared<const PiecewisePolynomial>(r.trajectory);
  plan.composition.refresh_end();
  double t = job.base_start;
  for (std::size_t i = 0; i + 1 < job.input.size(); ++i) {
    t += r.segment_times[i];
    if (i + 1 >= job.swap_count) plan.times.push_back({job.input[i + 1].id, t});
  }
  plan.dropped = job.dropped;
  plan.covers = job.covers;
  plan.requests_seen = job.requests_seen;
  if (!job.late_moves.empty()) {  // bump moves made while it ran (carry_over)
    bool carried = true;
    for (const auto& [id, added] : job.late_moves)
      carried = carried && move_later_plan(plan, id, added);
    if (!carried || !continues(plan)) {  // continues: the backstop against a wrong carry-over
      discard("a move made while it ran could not be carried over to it");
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
  job.switch_time = switch_time;
  attempts_ = 0;
  DynamicEvent e;
  e.kind = EventKind::regeneration_finished;
  e.time = ready_time;
  e.regeneration = job.covers;
  e.attempt = job.attempt;
  e.at = switch_time;
  emit(std::move(e));
  publish();
}

void DynamicTrajectory::first_generation(std::span<const Waypoint> waypoints, double now) {
  Job job;
  // A heading is planned when a waypoint or the start state gives one.
  const bool heading = gives_yaw(waypoints) || start_.yaw != 0.0 || start_.yaw_rate != 0.0 ||
                       start_.yaw_acceleration != 0.0 || start_.yaw_jerk != 0.0;
  job.allocation = detail::allocation_options(options_);
  job.input.push_back(
      fixed_state_waypoint(-1, start_, options_.minimize, heading, job.allocation.yaw_minimize));
  job.input.insert(job.input.end(), waypoints.begin(), waypoints.end());
  job.base_start = now;
  job.swap_count = 1;
  run_job(job);
  if (!job.result) throw InvalidInput("first generation failed: " + job.error);
  if (!job.result->ok())
    throw InvalidInput("first generation found no trajectory: " + job.result->message);
  active_.assign(waypoints.begin(), waypoints.end());
  job.covers = ++regenerations_;
  job.requests_seen = requests_ + 1;  // the set_waypoints request about to be accepted
  job.epoch = epoch_;
  finish_job(job, now);  // no swapping points: live at once
  plans_.front().live = true;
}

void DynamicTrajectory::worker_loop() {
  std::unique_lock lock(mutex_);
  for (;;) {
    const auto queued = [&] { return stopping_ || job_queued_; };
    if (!job_ && regeneration_wanted_)  // deferred: look again as the trajectory's time advances
      changed_.wait_for(lock, std::chrono::milliseconds(10), queued);
    else
      changed_.wait(lock, queued);
    if (stopping_) return;
    if (!job_queued_) {
      process(now());
      continue;
    }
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
    const std::unique_ptr<Job> done = std::move(job_);
    settle_job(*done, ready);
    if (regeneration_wanted_) maybe_start_job(ready);
    changed_.notify_all();
  }
}

void DynamicTrajectory::settle_job(const Job& job, double now) {
  DynamicEvent e;
  e.time = now;
  e.regeneration = job.covers;
  e.attempt = job.attempt;
  if (!job.failure) {
    return;  // finished or discarded as stale: finish_job reported it
  }
  e.kind = job.overran ? EventKind::regeneration_discarded : EventKind::regeneration_failed;
  e.reason = *job.failure;
  emit(e);
  if (attempts_ < options_.tuning.max_regeneration_attempts) {
    ++stats_.retries;
    e.kind = EventKind::regeneration_retried;
    e.attempt = attempts_ + 1;
    e.reason.clear();
    emit(std::move(e));
    regeneration_wanted_ = true;
    // A restart just before a waypoint is what fails: moves that close become modifiers.
    fall_back(now, false, hold_horizon(now), "");
    return;
  }
  attempts_ = 0;
  regeneration_wanted_ = false;
  const std::string why = "the regeneration failed " +
                          std::to_string(options_.tuning.max_regeneration_attempts) +
                          " times (last: " + *job.failure + ")";
  // Waypoints appended after the plan's end need no regeneration from the moving state.
  extend_plan(now, job.covers, why);
  fall_back(now, true, -std::numeric_limits<double>::infinity(), why);
}

}  // namespace dyntraj
