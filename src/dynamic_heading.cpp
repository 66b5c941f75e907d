// Modifiers of the heading: a waypoint's new yaw inside the security zone.

#include <algorithm>
#include <cmath>
#include <limits>

#include "dynamic_trajectory_internal.hpp"
#include "dyntraj/yaw.hpp"

namespace dyntraj {

double DynamicTrajectory::neighbour_sigma(const Plan& plan, WaypointId id, double t_w) const {
  if (!(options_.tuning.modifier_neighbour_leak < 1.0))
    return std::numeric_limits<double>::infinity();
  // g(gap) = exp(−gap²/2σ²) ≤ leak at the nearest other waypoint.
  double gap = std::numeric_limits<double>::infinity();
  for (const WaypointTime& w : plan.times)
    if (w.id != id) gap = std::min(gap, std::abs(w.time - t_w));
  for (const WaypointTime& w : passed_) gap = std::min(gap, std::abs(w.time - t_w));
  return gap / std::sqrt(-2.0 * std::log(options_.tuning.modifier_neighbour_leak));
}

std::optional<DynamicTrajectory::HeadingModifier> DynamicTrajectory::heading_modifier(
    const Plan& plan, WaypointId id, double t_w, double yaw, double now) const {
  const detail::Composition& c = plan.composition;
  const double current = c.evaluate(t_w).yaw;
  const double turn = shortest_turn(current, yaw);
  if (!std::isfinite(turn)) throw InvalidInput("yaw - F(t_w).yaw is not finite");
  if (std::abs(turn) <= detail::kYawTolerance) return std::nullopt;
  const Eigen::Vector3d from(current, 0.0, 0.0);
  const Eigen::Vector3d to(current + turn, 0.0, 0.0);
  HeadingModifier m;
  m.kind = options_.modifier_kind;
  double window_start = 0.0, window_end = 0.0;
  if (m.kind == ModifierKind::gaussian) {
    // The paper's rule, as for the position: µ = t_w, σ = (t_w − t)/3.5.
    m.gaussian = GaussianModifier::from_modification(from, to, t_w, now);
    m.gaussian.sigma = std::min(m.gaussian.sigma, neighbour_sigma(plan, id, t_w));
    detail::check_modifier(m.gaussian, "heading modifier");
    window_start = m.gaussian.window_start();
    window_end = m.gaussian.window_end();
  } else {
    // No other waypoint inside the window, so no other heading moves: it starts at t_mod or at
    // the latest waypoint before t_w, and ends as wide after µ, or at the next waypoint.
    double start = now, next = std::numeric_limits<double>::infinity();
    for (const WaypointTime& w : plan.times) {
      if (w.id == id) continue;
      if (w.time > start && w.time < t_w) start = w.time;
      if (w.time > t_w) next = std::min(next, w.time);
    }
    const double width_after = std::min(t_w - start, next - t_w);
    m.bump = BumpModifier::from_modification(from, to, t_w, start, width_after);
    window_start = m.bump.start;
    window_end = m.bump.end;
  }
  // The heading limits, sampled over the part of the window ahead: a modifier may not raise a
  // peak beyond the limit times the kind's allowance (docs/heading.md).
  const DynamicLimits& limits = options_.limits;
  const double allowance = m.kind == ModifierKind::bump ? 1.0 + options_.tuning.limit_margin
                                                        : options_.tuning.modifier_limit_factor;
  if ((limits.yaw_rate || limits.yaw_acceleration) && std::isfinite(allowance)) {
    const double a = std::max(now, window_start), b = window_end;
    double rate_with = 0.0, rate_without = 0.0, acceleration_with = 0.0, acceleration_without = 0.0;
    constexpr int kSamples = 128;
    for (int k = 0; k <= kSamples; ++k) {
      const double t = k == kSamples ? t_w : a + (b - a) * k / (kSamples - 1);
      const State base = c.evaluate(t);
      const State added =
          m.kind == ModifierKind::bump ? m.bump.evaluate(t) : m.gaussian.evaluate(t);
      rate_without = std::max(rate_without, std::abs(base.yaw_rate));
      acceleration_without = std::max(acceleration_without, std::abs(base.yaw_acceleration));
      rate_with = std::max(rate_with, std::abs(base.yaw_rate + added.velocity.x()));
      acceleration_with =
          std::max(acceleration_with, std::abs(base.yaw_acceleration + added.acceleration.x()));
    }
    if (limits.yaw_rate && rate_with > allowance * *limits.yaw_rate && rate_with > rate_without)
      throw InvalidInput("heading modifier would raise the peak yaw rate to " +
                         detail::format_number(rate_with) + " rad/s (limit " +
                         detail::format_number(*limits.yaw_rate) + " rad/s x " +
                         detail::format_number(allowance) + ")");
    if (limits.yaw_acceleration && acceleration_with > allowance * *limits.yaw_acceleration &&
        acceleration_with > acceleration_without)
      throw InvalidInput("heading modifier would raise the peak yaw acceleration to " +
                         detail::format_number(acceleration_with) + " rad/s^2 (limit " +
                         detail::format_number(*limits.yaw_acceleration) + " rad/s^2 x " +
                         detail::format_number(allowance) + ")");
  }
  return m;
}

void DynamicTrajectory::install_heading_modifier(Plan& plan, const HeadingModifier& m, double now) {
  detail::Composition& c = plan.composition;
  if (m.kind == ModifierKind::bump) {
    BumpModifierSet set = c.yaw_bumps;  // copy first: add may throw, state intact
    set.add(m.bump);
    c.yaw_bumps = std::move(set);
  } else {
    GaussianModifierSet set = c.yaw_modifiers;
    set.add(m.gaussian);
    c.yaw_modifiers = std::move(set);
  }
  c.refresh_end();
  // Later plans and the job in flight were stitched to the heading before this move.
  ++epoch_;
  discard_pending(now);
  publish();
}

}  // namespace dyntraj
