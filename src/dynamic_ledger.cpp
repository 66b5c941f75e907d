// The request ledger: every accepted change is flown, superseded or dropped, each with an event.

#include <algorithm>
#include <cmath>
#include <limits>

#include "dynamic_trajectory_internal.hpp"
#include "dyntraj/yaw.hpp"

namespace dyntraj {

void DynamicTrajectory::emit(DynamicEvent event) {
  if (events_.size() >= detail::kMaxEvents) {
    events_.pop_front();
    ++stats_.events_lost;
  }
  events_.push_back(std::move(event));
}

std::uint64_t DynamicTrajectory::open_request(RequestKind kind, WaypointId waypoint, double now,
                                              std::string_view call, Await await,
                                              std::span<const Waypoint> appended) {
  const std::uint64_t id = ++requests_;
  DynamicEvent e;
  e.kind = EventKind::request_accepted;
  e.time = now;
  e.request = id;
  e.waypoint = waypoint;
  e.reason = std::string(call);
  emit(std::move(e));
  if (kind == RequestKind::set) {  // a new list replaces every open change
    while (!open_.empty())
      close_request(0, EventKind::request_superseded, now, "replaced by a new waypoint list", 0.0,
                    id);
  } else if (kind == RequestKind::modify || kind == RequestKind::remove) {
    supersede(waypoint, id, now);
  }
  if (await != Await::nothing) {
    Request r;
    r.id = id;
    r.kind = kind;
    r.waypoint = waypoint;
    r.await = await;
    r.last_try = now;
    r.opened = now;
    for (const Waypoint& w : appended) r.appended.push_back(w.id);
    open_.push_back(std::move(r));
  }
  return id;
}

void DynamicTrajectory::fly_now(std::uint64_t request, double now) {
  DynamicEvent e;
  e.kind = EventKind::request_flown;
  e.time = now;
  e.request = request;
  emit(std::move(e));
}

void DynamicTrajectory::emit_modifier(std::uint64_t request, WaypointId waypoint,
                                      const ModificationResult& r, double now) {
  DynamicEvent e;
  e.kind = EventKind::modifier_added;
  e.time = now;
  e.request = request;
  e.waypoint = waypoint;
  e.at = r.waypoint_time.value_or(0.0);
  e.miss = r.residual_miss;
  e.modifier = options_.modifier_kind;
  e.limit_action = r.limit_action;
  emit(std::move(e));
}

void DynamicTrajectory::close_request(std::size_t index, EventKind kind, double now,
                                      std::string reason, double miss, std::uint64_t by) {
  Request r = std::move(open_[index]);
  open_.erase(open_.begin() + static_cast<std::ptrdiff_t>(index));
  DynamicEvent e;
  e.kind = kind;
  e.time = now;
  e.request = r.id;
  e.waypoint = r.waypoint;
  e.miss = miss;
  e.by = by;
  e.reason = std::move(reason);
  emit(std::move(e));
  if (kind != EventKind::change_dropped) return;
  ++stats_.changes_dropped;
  // Appended waypoints no regeneration could add leave the list again: the state is as before.
  for (WaypointId id : r.appended)
    if (!timed(id)) std::erase_if(active_, [&](const Waypoint& w) { return w.id == id; });
}

bool DynamicTrajectory::timed(WaypointId id) const {
  return std::any_of(plans_.begin(), plans_.end(), [&](const Plan& p) {
    return std::any_of(p.times.begin(), p.times.end(),
                       [&](const WaypointTime& w) { return w.id == id; });
  });
}

void DynamicTrajectory::supersede(WaypointId waypoint, std::uint64_t by, double now) {
  for (std::size_t i = 0; i < open_.size();) {
    if (open_[i].kind == RequestKind::modify && open_[i].waypoint == waypoint)
      close_request(i, EventKind::request_superseded, now, "a later change of the same waypoint",
                    0.0, by);
    else
      ++i;
  }
}

void DynamicTrajectory::requests_flown(std::uint64_t seen, double now) {
  // A regeneration started after a request was committed flies it (a remainder's full target too).
  for (std::size_t i = 0; i < open_.size();) {
    if (open_[i].id <= seen)
      close_request(i, EventKind::request_flown, now);
    else
      ++i;
  }
}

void DynamicTrajectory::requests_at_passing(WaypointId waypoint, double miss, double now) {
  bool reported = false;
  for (std::size_t i = 0; i < open_.size();) {
    if (open_[i].kind != RequestKind::modify || open_[i].waypoint != waypoint) {
      ++i;
    } else if (miss <= detail::kFlownTolerance) {
      close_request(i, EventKind::request_flown, now, {}, miss);
    } else {
      reported = true;
      close_request(i, EventKind::change_dropped, now,
                    open_[i].await == Await::remainder
                        ? "the waypoint was passed before the limits allowed the rest of the move"
                        : "the waypoint was passed before a regeneration could fly the move",
                    miss);
    }
  }
  if (reported || miss <= detail::kFlownTolerance) return;
  // Off its target with a new list still waiting: that list cannot be flown as given (later
  // regenerations still aim at its other targets).
  for (std::size_t i = 0; i < open_.size(); ++i)
    if (open_[i].kind == RequestKind::set) {
      close_request(
          i, EventKind::change_dropped, now,
          "waypoint " + std::to_string(waypoint) + " was passed before the new list could be flown",
          miss);
      return;
    }
}

/// Whether waypoint `id`, reached at t_w on the live reference, must get its target from a
/// modifier now rather than from the regeneration.
bool DynamicTrajectory::fallback_due(double t_w, double now, bool exhausted, double window_end,
                                     bool has_modifier) const {
  const bool in_window = t_w <= window_end;
  // A rescue already has its modifier: only the window or exhaustion hands its rest back.
  const bool in_zone = !has_modifier && options_.policy == ModificationPolicy::full &&
                       t_w - now < security_time_locked();
  return exhausted || in_window || in_zone;
}

void DynamicTrajectory::fall_back(double now, bool exhausted, double window_end,
                                  const std::string& why) {
  const bool modifiers_allowed = options_.policy != ModificationPolicy::regenerate_only;
  const auto target_of = [&](WaypointId id) {
    return std::find_if(active_.begin(), active_.end(),
                        [&](const Waypoint& w) { return w.id == id; });
  };
  for (std::size_t i = 0; i < open_.size();) {
    Request& r = open_[i];
    if (r.await != Await::regeneration || r.kind != RequestKind::modify) {
      ++i;
      continue;
    }
    const std::optional<double> t_w = time_of(r.waypoint, now);
    if (!t_w || !fallback_due(*t_w, now, exhausted, window_end, r.has_modifier)) {
      ++i;
      continue;
    }
    if (*t_w > now && modifiers_allowed) {
      bool rescue = false;
      const auto target = target_of(r.waypoint);
      const ModificationResult m = add_modifier(
          r.waypoint, target->position, target->yaw, now, [] {}, false, rescue);
      if (m.accepted()) {
        ++stats_.fallbacks;
        emit_modifier(r.id, r.waypoint, m, now);
        if (m.residual_miss > detail::kFlownTolerance) {
          r.await = Await::remainder;
          r.last_try = now;
          ++i;
        } else {
          close_request(i, EventKind::request_flown, now);
        }
        continue;
      }
      if (!exhausted) {  // a regeneration may still fly it, or its passing will report it
        ++i;
        continue;
      }
      close_request(i, EventKind::change_dropped, now, why + "; no modifier either: " + m.reason);
      continue;
    }
    if (exhausted)
      close_request(i, EventKind::change_dropped, now, why);
    else
      ++i;
  }
  // A new list still waiting: its waypoints that are due get their targets from modifiers too.
  const auto list = std::find_if(open_.begin(), open_.end(), [](const Request& r) {
    return r.kind == RequestKind::set && r.await == Await::regeneration;
  });
  if (list != open_.end() && modifiers_allowed &&
      (exhausted || now - list->last_try >= options_.tuning.remainder_retry_interval ||
       list->last_try == list->opened)) {
    list->last_try = now + (list->last_try == list->opened ? 1e-12 : 0.0);
    const std::uint64_t id = list->id;
    const Plan* plan = live_plan(now);
    const std::vector<WaypointTime> times =
        plan != nullptr ? plan->times : std::vector<WaypointTime>{};
    for (const WaypointTime& w : times) {
      const auto target = target_of(w.id);
      const bool moved_on_its_own = std::any_of(open_.begin(), open_.end(), [&](const Request& r) {
        return r.kind == RequestKind::modify && r.waypoint == w.id;
      });
      if (target == active_.end() || moved_on_its_own || !(w.time > now) ||
          !fallback_due(w.time, now, exhausted, window_end, false))
        continue;
      const State at = effective_state(w.time);
      if ((at.position - target->position).norm() <= detail::kFlownTolerance &&
          (!target->yaw || std::abs(shortest_turn(at.yaw, *target->yaw)) <= detail::kYawTolerance))
        continue;
      bool rescue = false;
      const ModificationResult m = add_modifier(
          w.id, target->position, target->yaw, now, [] {}, false, rescue);
      if (!m.accepted()) continue;  // its passing reports the miss
      ++stats_.fallbacks;
      emit_modifier(id, w.id, m, now);
    }
  }
  if (!exhausted) return;
  for (std::size_t i = 0; i < open_.size();) {
    if (open_[i].await == Await::regeneration)
      close_request(i, EventKind::change_dropped, now, why);
    else
      ++i;
  }
  // No regeneration is coming: waypoints of a dropped list that no plan flies leave the list.
  std::erase_if(active_, [&](const Waypoint& w) { return !timed(w.id); });
}

void DynamicTrajectory::retry_remainders(double now) {
  for (std::size_t i = 0; i < open_.size(); ++i) {
    Request& r = open_[i];
    if (r.await != Await::remainder || now - r.last_try < options_.tuning.remainder_retry_interval)
      continue;
    r.last_try = now;
    const auto target = std::find_if(active_.begin(), active_.end(),
                                     [&](const Waypoint& w) { return w.id == r.waypoint; });
    const std::optional<double> t_w = time_of(r.waypoint, now);
    if (target == active_.end() || !t_w || !(*t_w > now)) continue;  // its passing reports it
    bool rescue = false;
    const ModificationResult m = add_modifier(
        r.waypoint, target->position, target->yaw, now, [] {}, false, rescue);
    if (!m.accepted()) continue;
    emit_modifier(r.id, r.waypoint, m, now);
    if (m.residual_miss <= detail::kFlownTolerance) {
      close_request(i, EventKind::request_flown, now);
      --i;
    }
  }
}

}  // namespace dyntraj
