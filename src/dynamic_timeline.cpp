// The plan timeline: what evaluate reads, publication, pruning of passed plans and waypoints.

#include <algorithm>

#include "dynamic_trajectory_internal.hpp"

namespace dyntraj {

using detail::all_finite;

State detail::Composition::evaluate(double t,
                                    PiecewisePolynomial::SegmentHint* hint) const noexcept {
  if (t >= end_time) {  // after the last waypoint and its modifiers: hold F(end), at rest
    State s;
    s.position = end_position;
    s.yaw = end_yaw;
    return s;
  }
  // Before base_start: the base's start state.
  State s = hint ? base->evaluate(t - base_start, *hint) : base->evaluate(t - base_start);
  add_to(s, modifiers.evaluate(t));
  add_to(s, bumps.evaluate(t));
  if (!yaw_modifiers.empty()) add_yaw(s, yaw_modifiers.evaluate(t));
  if (!yaw_bumps.empty()) add_yaw(s, yaw_bumps.evaluate(t));
  return s;
}

void detail::Composition::refresh_end() {
  // A modifier planned on the last waypoint may still move F after the base ends (the limit
  // policy composes it with the base at rest there): F holds only once the last one is over.
  end_time = base_start + base->duration();
  for (const BumpModifier& b : bumps.modifiers()) end_time = std::max(end_time, b.end);
  for (const GaussianModifier& m : modifiers.modifiers())
    end_time = std::max(end_time, m.window_end());
  for (const BumpModifier& b : yaw_bumps.modifiers()) end_time = std::max(end_time, b.end);
  for (const GaussianModifier& m : yaw_modifiers.modifiers())
    end_time = std::max(end_time, m.window_end());
  const State base_end = base->evaluate(base->duration());
  end_position =
      base_end.position + modifiers.evaluate(end_time).position + bumps.evaluate(end_time).position;
  end_yaw = base_end.yaw + yaw_modifiers.evaluate(end_time).position.x() +
            yaw_bumps.evaluate(end_time).position.x();
}

State detail::Snapshot::evaluate(double t, PiecewisePolynomial::SegmentHint* hint) const noexcept {
  if (compositions.empty()) return hold;
  std::size_t live = 0;
  for (std::size_t i = compositions.size(); i-- > 1;) {
    if (compositions[i].switch_time <= t) {
      live = i;
      break;
    }
  }
  State s = compositions[live].evaluate(t, hint);
  return all_finite(s) ? s : hold;  // backstop: a controller is never handed a NaN
}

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

double DynamicTrajectory::security_time_locked() const {
  return options_.security_factor * estimator_.estimate(regeneration_size());
}

State DynamicTrajectory::effective_state(double t) const { return published_.latest().evaluate(t); }

void DynamicTrajectory::publish() {
  detail::Snapshot snapshot;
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

void DynamicTrajectory::pass_waypoint(const WaypointTime& passed, const detail::Snapshot& flown,
                                      double now) {
  const auto it = std::find_if(active_.begin(), active_.end(),
                               [&](const Waypoint& w) { return w.id == passed.id; });
  if (it == active_.end()) return;
  const double miss = (flown.evaluate(passed.time).position - it->position).norm();
  passed_.push_back(passed);
  active_.erase(it);
  DynamicEvent e;
  e.kind = EventKind::waypoint_passed;
  e.time = now;
  e.waypoint = passed.id;
  e.at = passed.time;
  e.miss = miss;
  emit(std::move(e));
  requests_at_passing(passed.id, miss, now);
}

void DynamicTrajectory::prune(double now) {
  if (plans_.empty()) return;
  std::size_t live = 0;
  for (std::size_t i = 1; i < plans_.size(); ++i)
    if (plans_[i].composition.switch_time <= now) live = i;
  // Misses are measured on the published compositions, which still hold every plan; waypoints
  // a swap drops (inside its stitching window) were flown by the plan before it.
  const detail::Snapshot& flown = published_.latest();
  if (!plans_[live].live) {
    Plan& plan = plans_[live];
    plan.live = true;
    ++stats_.swaps;
    DynamicEvent e;
    e.kind = EventKind::swap;
    e.time = now;
    e.regeneration = plan.covers;
    e.at = plan.composition.switch_time;
    emit(std::move(e));
    detail::Snapshot before;
    if (live > 0) before.compositions.push_back(plans_[live - 1].composition);
    before.hold = flown.hold;
    const std::vector<WaypointTime> dropped = plan.dropped;
    for (const WaypointTime& d : dropped) pass_waypoint(d, live > 0 ? before : flown, now);
    requests_flown(plans_[live].requests_seen, now);
    for (const std::uint64_t id : plans_[live].flies)
      for (std::size_t i = 0; i < open_.size(); ++i)
        if (open_[i].id == id) {
          close_request(i, EventKind::request_flown, now);
          break;
        }
  }
  std::vector<WaypointTime> reached;
  for (const Waypoint& w : active_)
    for (const WaypointTime& t : plans_[live].times)
      if (t.id == w.id && t.time <= now) reached.push_back(t);
  for (const WaypointTime& t : reached) pass_waypoint(t, flown, now);
  bool changed = false;
  if (live > 0) {
    plans_.erase(plans_.begin(), plans_.begin() + static_cast<std::ptrdiff_t>(live));
    changed = true;
  }
  detail::Composition& c = plans_.front().composition;
  const std::size_t before = c.modifiers.size() + c.bumps.size();
  c.modifiers.remove_expired(now);
  c.bumps.remove_expired(now);
  if (c.modifiers.size() + c.bumps.size() != before) changed = true;
  if (changed) publish();
}

void DynamicTrajectory::process(double now) {
  prune(now);
  if (options_.mode == RegenerationMode::simulated_clock && job_ && now >= job_->ready_time) {
    const std::unique_ptr<Job> due = std::move(job_);
    settle_job(*due, now);
    changed_.notify_all();
  }
  retry_remainders(now);
  if (!job_ && regeneration_wanted_) maybe_start_job(now);
}

void DynamicTrajectory::discard_pending(double now) {
  const auto pending = std::find_if(plans_.begin(), plans_.end(), [&](const Plan& p) {
    return p.composition.switch_time > now && !p.live;
  });
  if (pending != plans_.begin() && pending != plans_.end()) {
    for (auto it = pending; it != plans_.end(); ++it) {
      std::erase_if(swaps_, [&](const SwapRecord& r) { return r.covers == it->covers; });
      ++stats_.discarded;
      DynamicEvent e;
      e.kind = EventKind::regeneration_discarded;
      e.time = now;
      e.regeneration = it->covers;
      e.reason = "stale: the reference it was stitched to changed before it went live";
      emit(std::move(e));
    }
    plans_.erase(pending, plans_.end());
    regeneration_wanted_ = true;
    publish();
  }
  if (job_) regeneration_wanted_ = true;  // the running job is stale (epoch_) and will be discarded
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
  const int fixed = std::min(order_of(options_.minimize), 4);
  for (int k = 0; k < fixed; ++k)
    if (!((a.derivative(k) - b.derivative(k)).norm() <= 1e-6 * (1.0 + a.derivative(k).norm())))
      return false;
  return true;
}

}  // namespace dyntraj
