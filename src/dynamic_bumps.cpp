// Bump modifiers: planning them on a plan within the limits, and installing them.

#include <algorithm>
#include <functional>
#include <limits>

#include "dynamic_trajectory_internal.hpp"

namespace dyntraj {

DynamicTrajectory::BumpPlan DynamicTrajectory::plan_bumps(
    const Plan& plan, std::span<const std::pair<WaypointId, Eigen::Vector3d>> moves, double now,
    const DynamicLimits& limits) const {
  const detail::Composition& c = plan.composition;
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
  // (∝ 1/w², docs/dynamic-trajectory.md, "Modifier kinds").
  result.from = now;
  {
    std::vector<double> earlier;
    for (const WaypointTime& w : plan.times)
      if (w.time < t_w && w.time > now) earlier.push_back(w.time);
    for (const WaypointTime& w : passed_)
      if (w.time < t_w && w.time > now) earlier.push_back(w.time);
    std::sort(earlier.begin(), earlier.end(), std::greater<>());
    earlier.erase(std::unique(earlier.begin(), earlier.end()), earlier.end());
    const auto back = static_cast<std::size_t>(options_.tuning.bump.start_back);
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
  BumpLimitOptions policy;
  policy.limits = limits;
  policy.margin = options_.tuning.bump.margin;
  policy.max_width_after = options_.tuning.bump.max_width_after;
  policy.width_tolerance = options_.tuning.bump.width_tolerance;
  policy.scale_tolerance = options_.tuning.bump.scale_tolerance;
  policy.allow_scaling = options_.tuning.bump.allow_scaling;
  result.limited = limit_aware_bumps(*c.base, existing, times, corrections,
                                     result.from - result.origin, 0.0, policy);
  return result;
}

std::vector<BumpModifier> DynamicTrajectory::install_bumps(Plan& plan,
                                                           const BumpPlan& bumps) const {
  std::vector<BumpModifier> installed;
  const double start = bumps.from - bumps.origin;
  for (BumpModifier b : bumps.limited.bumps) {
    b.start = b.start == start ? bumps.from : b.start + bumps.origin;
    b.mu += bumps.origin;
    b.end += bumps.origin;
    installed.push_back(b);
  }
  // A bump on exactly the window of one already held adds to its amplitude instead: the same
  // shape, so F is the same, and a waypoint moved again and again keeps one bump, not hundreds
  // that every later limit check composes (docs/dynamic-trajectory.md, "Modifier kinds").
  std::vector<BumpModifier> held = plan.composition.bumps.modifiers();
  bool merged = false;
  for (const BumpModifier& b : installed) {
    const auto same = std::find_if(held.begin(), held.end(), [&](const BumpModifier& h) {
      return h.start == b.start && h.mu == b.mu && h.end == b.end;
    });
    if (same != held.end()) {
      same->amplitude += b.amplitude;
      merged = true;
    } else {
      held.push_back(b);
    }
  }
  BumpModifierSet set;  // built aside: add may throw, the plan intact
  if (merged) {
    set.reserve(held.size());
    for (const BumpModifier& b : held) set.add(b);
  } else {
    set = plan.composition.bumps;
    for (const BumpModifier& b : installed) set.add(b);
  }
  plan.composition.bumps = std::move(set);
  return installed;
}

ModificationResult DynamicTrajectory::add_bumps(Plan& plan, WaypointId id, double t_w,
                                                const Eigen::Vector3d& position, double now,
                                                const std::function<void()>& commit_target,
                                                bool rescuable_move, bool& rescue_wanted) {
  const auto reject = [&](std::string reason, double at) {
    ModificationResult r = make_result(ModificationOutcome::rejected, at);
    r.reason = std::move(reason);
    r.waypoint_time = t_w;
    return r;
  };
  detail::Composition& c = plan.composition;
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
    const bool rescuable = rescuable_move && options_.tuning.bump.rescue &&
                           options_.policy == ModificationPolicy::full &&
                           t_w - now > options_.alpha * estimator_.estimate(regeneration_size());
    if (limited.outcome == LimitOutcome::scaled && rescuable) {
      // The regeneration starts from a state on this bump: scaled to the plain limits, not the
      // 1 + limit_margin the bump may use, so that it can still find segment times within the
      // limits from there (to 1.05·a_max it found none: a fixed derivative leaves no room).
      BumpPlan within = plan_bumps(plan, {&move, 1}, now, options_.limits);
      if (within.limited.outcome == LimitOutcome::scaled) planned = std::move(within);
    }
    if (limited.outcome == LimitOutcome::rejected && rescuable) {
      commit_target();
      ++stats_.bump_rescues;
      ModificationResult r = make_result(ModificationOutcome::regenerate, now);
      r.waypoint_time = t_w;
      r.limit_action = LimitOutcome::rejected;
      rescue_wanted = true;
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
  rescue_wanted = rescue;
  return r;
}

}  // namespace dyntraj
