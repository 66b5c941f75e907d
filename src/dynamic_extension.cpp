// Extending the plan from its end at rest: where appended waypoints go when every regeneration
// from the moving state failed.

#include <algorithm>
#include <memory>

#include "dynamic_trajectory_internal.hpp"
#include "dyntraj/yaw.hpp"

namespace dyntraj {

using detail::fixed_state_waypoint;

bool DynamicTrajectory::extend_plan(double now, std::uint64_t covers, const std::string& why) {
  // A new list still waiting is dropped, and appends after it with it: nothing to extend.
  const bool list_waiting = std::any_of(open_.begin(), open_.end(), [](const Request& r) {
    return r.kind == RequestKind::set && r.await == Await::regeneration;
  });
  if (plans_.empty() || list_waiting) return false;
  // The waypoints after the last one a plan passes, each appended by an open request (not part of
  // a new list, which replaces the plan rather than extending it).
  const auto appended = [&](WaypointId id) {
    return std::any_of(open_.begin(), open_.end(), [&](const Request& r) {
      return r.kind == RequestKind::append && r.await == Await::regeneration &&
             std::find(r.appended.begin(), r.appended.end(), id) != r.appended.end();
    });
  };
  std::size_t first = active_.size();
  while (first > 0 && !timed(active_[first - 1].id) && appended(active_[first - 1].id)) --first;
  if (first == active_.size()) return false;
  const Plan& last = plans_.back();
  const detail::Composition& end = last.composition;

  Job job;
  job.allocation = detail::allocation_options(options_);
  const bool heading = gives_yaw(active_) || end.base->has_yaw();
  State rest;  // F holds end_position still from end_time on
  rest.position = end.end_position;
  rest.yaw = end.end_yaw;
  job.input.push_back(
      fixed_state_waypoint(-1, rest, options_.minimize, heading, job.allocation.yaw_minimize));
  job.input.insert(job.input.end(), active_.begin() + static_cast<std::ptrdiff_t>(first),
                   active_.end());
  job.swap_count = 1;
  run_job(job);
  if (!job.result || !job.result->ok()) return false;

  // From rest, the base is the same whenever it starts: it starts when it is computed, and not
  // before F holds still.
  const double start = std::max(end.end_time, now + job.charged);
  Plan plan;
  plan.composition.switch_time = start;
  plan.composition.base_start = start;
  plan.composition.base = std::make_shared<const PiecewisePolynomial>(job.result->trajectory);
  plan.composition.refresh_end();
  double t = start;
  for (std::size_t i = 0; i + 1 < job.input.size(); ++i) {
    t += job.result->segment_times[i];
    plan.times.push_back({job.input[i + 1].id, t});
  }
  plan.covers = covers;
  const auto extended = [&](WaypointId id) {
    return std::any_of(job.input.begin() + 1, job.input.end(),
                       [&](const Waypoint& w) { return w.id == id; });
  };
  // Appends of these waypoints and moves of them now wait for this plan, not for a regeneration.
  for (Request& r : open_) {
    if (r.await != Await::regeneration) continue;
    const bool covered =
        r.kind == RequestKind::append
            ? !r.appended.empty() && std::all_of(r.appended.begin(), r.appended.end(), extended)
            : r.kind == RequestKind::modify && extended(r.waypoint);
    if (!covered) continue;
    r.await = Await::extension;
    plan.flies.push_back(r.id);
  }
  plans_.push_back(std::move(plan));
  swaps_.push_back({covers, start});
  if (swaps_.size() > 4096) swaps_.erase(swaps_.begin());
  ++stats_.extensions;
  DynamicEvent e;
  e.kind = EventKind::plan_extended;
  e.time = now;
  e.regeneration = covers;
  e.at = start;
  e.reason = why;
  emit(std::move(e));
  publish();
  return true;
}

}  // namespace dyntraj
