// Modifiers: the paper's Gaussian, and carrying a move over to the plans stitched after it.

#include <algorithm>
#include <cmath>
#include <limits>

#include "dynamic_trajectory_internal.hpp"
#include "dyntraj/position_bounds.hpp"

namespace dyntraj {
namespace {

/// The farthest excursion outside the box of the position of `state_at(t)` over [from, to]: 256
/// samples, each sampled local extreme of an axis refined by Newton steps on its velocity (the
/// Gaussian is not a polynomial: no real-root test applies).
template <class StateAt>
BoxViolation sampled_box_violation(const StateAt& state_at, const DynamicLimits& limits,
                                   double from, double to) {
  constexpr int kSamples = 256;
  BoxViolation worst;
  std::vector<State> s(kSamples + 1);
  const double h = (to - from) / kSamples;
  for (int k = 0; k <= kSamples; ++k) s[k] = state_at(k == kSamples ? to : from + k * h);
  for (int axis = 0; axis < 3; ++axis)
    for (const bool below : {true, false}) {
      const auto& bound = below ? limits.position_min[axis] : limits.position_max[axis];
      if (!bound) continue;
      const double sign = below ? 1.0 : -1.0;  // minimise sign·x
      const auto excess = [&](double x) { return sign * (*bound - x); };
      for (int k = 0; k <= kSamples; ++k) {
        const double x = sign * s[k].position[axis];
        const bool extreme = (k == 0 || x <= sign * s[k - 1].position[axis]) &&
                             (k == kSamples || x <= sign * s[k + 1].position[axis]);
        if (!extreme) continue;
        double t = from + k * h, best_x = s[k].position[axis];
        const double lo = std::max(from, t - h), hi = std::min(to, t + h);
        for (int step = 0; step < 6; ++step) {
          const State q = state_at(t);
          if (excess(q.position[axis]) > excess(best_x)) best_x = q.position[axis];
          if (!(std::abs(q.acceleration[axis]) > 0.0)) break;
          t = std::clamp(t - q.velocity[axis] / q.acceleration[axis], lo, hi);
        }
        const State q = state_at(t);
        if (excess(q.position[axis]) > excess(best_x)) best_x = q.position[axis];
        if (excess(best_x) > worst.distance) worst = {excess(best_x), t, axis, below};
      }
    }
  return worst;
}

}  // namespace

ModificationResult DynamicTrajectory::add_modifier(WaypointId id, const Eigen::Vector3d& position,
                                                   const std::optional<double>& yaw, double now,
                                                   const std::function<void()>& commit_target,
                                                   bool rescuable, bool& rescue) {
  rescue = false;
  const std::optional<double> waypoint_time = time_of(id, now);
  Plan* plan = live_plan(now);
  if (!waypoint_time || plan == nullptr || !(*waypoint_time > now)) {
    ModificationResult r = make_result(ModificationOutcome::rejected, now);
    r.reason = "waypoint " + std::to_string(id) + " is not ahead on the live reference";
    return r;
  }
  // The heading first, installed only with the position: a rejection of either changes nothing.
  std::optional<HeadingModifier> heading;
  if (yaw) {
    try {
      heading = heading_modifier(*plan, id, *waypoint_time, *yaw, now);
    } catch (const std::exception& e) {
      ModificationResult r = make_result(ModificationOutcome::rejected, now);
      r.reason = e.what();
      r.waypoint_time = waypoint_time;
      return r;
    }
  }
  ModificationResult r =
      options_.modifier_kind == ModifierKind::bump
          ? add_bumps(*plan, id, *waypoint_time, position, now, commit_target, rescuable, rescue)
          : add_gaussian(*plan, id, *waypoint_time, position, now, commit_target);
  if (heading && r.accepted()) {
    install_heading_modifier(*live_plan(now), *heading, now);
    ++stats_.modifiers_added;
  }
  return r;
}

ModificationResult DynamicTrajectory::add_gaussian(Plan& plan, WaypointId id, double t_w,
                                                   const Eigen::Vector3d& position, double now,
                                                   const std::function<void()>& commit_target) {
  const auto rejected = [&](std::string reason, double at) {
    ModificationResult r = make_result(ModificationOutcome::rejected, at);
    r.reason = std::move(reason);
    r.waypoint_time = t_w;
    return r;
  };
  // Inside the security zone: the paper's modifier, A = w̃ − F(t_w), µ = t_w, σ = (t_w − t)/3.5.
  const Eigen::Vector3d current = plan.composition.evaluate(t_w).position;
  GaussianModifier m;
  try {
    m = GaussianModifier::from_modification(current, position, t_w, now);
    // Narrower than the paper's σ where another waypoint is near in time.
    const double narrowed = neighbour_sigma(plan, id, t_w);
    if (narrowed < m.sigma) {
      m.sigma = narrowed;
      detail::check_modifier(m, "modifier");
    }
  } catch (const std::exception& e) {
    return rejected(e.what(), now);
  }
  if (m.amplitude.isZero(0.0)) {  // already there: nothing to add
    commit_target();
    ModificationResult r = make_result(ModificationOutcome::modifier, now);
    r.waypoint_time = t_w;
    return r;
  }
  if (std::isfinite(options_.tuning.modifier_limit_factor)) {
    // Sampled peaks of ‖v‖, ‖a‖ over the part of the window still ahead, with and without it.
    const double from = std::max(now, m.window_start());
    const double to = m.window_end();  // F moves until its modifiers are over (refresh_end)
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
    const double f = options_.tuning.modifier_limit_factor;
    const DynamicLimits& limits = options_.limits;
    if (v_with > f * limits.velocity && v_with > v_without)
      return rejected("modifier would raise the peak speed to " + detail::format_number(v_with) +
                          " m/s (limit " + detail::format_number(limits.velocity) +
                          " m/s x factor " + detail::format_number(f) + ")",
                      now);
    if (a_with > f * limits.acceleration && a_with > a_without)
      return rejected("modifier would raise the peak acceleration to " +
                          detail::format_number(a_with) + " m/s^2 (limit " +
                          detail::format_number(limits.acceleration) + " m/s^2 x factor " +
                          detail::format_number(f) + ")",
                      now);
  }
  if (has_position_bounds(options_.limits)) {
    const double from = std::max(now, m.window_start());
    const BoxViolation v = sampled_box_violation(
        [&](double t) {
          State s = plan.composition.evaluate(t);
          const State added = m.evaluate(t);
          s.position += added.position;
          s.velocity += added.velocity;
          s.acceleration += added.acceleration;
          return s;
        },
        options_.limits, from, std::max(from, m.window_end()));
    const double bound = v.axis < 0 ? 0.0
                         : v.below  ? *options_.limits.position_min[v.axis]
                                    : *options_.limits.position_max[v.axis];
    if (v.axis >= 0 && v.distance > kBoxTolerance * std::max(1.0, std::abs(bound))) {
      static constexpr const char* kAxis[] = {"x", "y", "z"};
      return rejected("modifier would take " + std::string(kAxis[v.axis]) + " " +
                          detail::format_number(v.distance) + " m " +
                          (v.below ? "below position_min[" : "above position_max[") +
                          std::to_string(v.axis) + "] = " + detail::format_number(bound) +
                          " m at t = " + detail::format_number(v.time) + " s",
                      now);
    }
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
  plan.composition.refresh_end();
  ++stats_.modifiers_added;
  carry_over(id, added, now);
  publish();
  ModificationResult r = make_result(ModificationOutcome::modifier, now);
  r.waypoint_time = t_w;
  return r;
}

std::optional<std::vector<BumpModifier>> DynamicTrajectory::move_later_plan(
    Plan& later, WaypointId id, std::span<const BumpModifier> added) {
  const double at = later.composition.switch_time;
  detail::Composition& c = later.composition;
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
      // Scaled: the later plan would miss a target the live one hits; it is redone instead.
      if (moved.limited.outcome == LimitOutcome::rejected ||
          moved.limited.residual_miss > detail::kFlownTolerance)
        return std::nullopt;
      const std::vector<BumpModifier> installed = install_bumps(copy, moved);
      result.insert(result.end(), installed.begin(), installed.end());
    }
    // The copied bumps now act on another base: this plan must still keep the bumps' limits.
    double until = at;
    std::vector<BumpModifier> local = copy.composition.bumps.modifiers();
    for (BumpModifier& b : local) {
      until = std::max(until, b.end);
      b.mu -= c.base_start;
      b.start -= c.base_start;
      b.end -= c.base_start;
    }
    if (until > at) {
      const double to = until - c.base_start;
      const BumpPeaks peaks = peak_norms(*c.base, local, {}, at - c.base_start, to);
      const DynamicLimits limits = margin_limits();
      constexpr double kAbove = 1.0 + 1e-9;
      if (peaks.speed.value > limits.velocity * kAbove ||
          peaks.acceleration.value > limits.acceleration * kAbove)
        return std::nullopt;
    }
    c.bumps = std::move(copy.composition.bumps);
    c.refresh_end();
    return result;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

DynamicLimits DynamicTrajectory::margin_limits() const {
  DynamicLimits limits = options_.limits;
  limits.velocity *= 1.0 + options_.tuning.limit_margin;
  limits.acceleration *= 1.0 + options_.tuning.limit_margin;
  if (limits.jerk) *limits.jerk *= 1.0 + options_.tuning.limit_margin;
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

}  // namespace dyntraj
