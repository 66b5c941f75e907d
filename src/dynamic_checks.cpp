// Checks on a generated trajectory before it may be flown.

#include <algorithm>
#include <cmath>

#include "dynamic_trajectory_internal.hpp"
#include "dyntraj/position_bounds.hpp"

namespace dyntraj::detail {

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
  // Free segments (not the stitching ones, which are the old reference's) inside the box.
  for (int i = 0; i < p.segment_count(); ++i) {
    if (i < static_cast<int>(options.fixed_segment_times.size()) &&
        options.fixed_segment_times[i] > 0.0)
      continue;
    const double from = p.segment_start(i);
    const BoxViolation v = box_violation(p, options.limits, from, from + p.segment_duration(i));
    const double bound = v.axis < 0 ? 0.0
                         : v.below  ? *options.limits.position_min[v.axis]
                                    : *options.limits.position_max[v.axis];
    if (v.axis >= 0 && v.distance > kBoxTolerance * std::max(1.0, std::abs(bound)))
      return "leaves the position box: " + describe(v, options.limits, p);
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

}  // namespace dyntraj::detail
