// Vehicle limits in time allocation: the free segments stretched until the collective thrust
// range and the body-rate bound (vehicle_limits.hpp) meet the limits, then bisected back to the
// shortest stretch found within them.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/time_allocation.hpp"
#include "dyntraj/vehicle_limits.hpp"
#include "dyntraj/yaw.hpp"
#include "time_allocation_vehicle.hpp"
#include "time_allocator.hpp"

namespace dyntraj::detail {

namespace {

struct Candidate {
  PiecewisePolynomial trajectory;
  std::vector<double> times;
  double cost = 0.0;
};

/// Worst ratio measured / limit over the free segments, every limit (thrust_min inverted); the
/// vehicle limits count as met at ≤ 1 + 1e-12, the others (met before the stretch) at 1 + 1e-9.
bool within(const PiecewisePolynomial& p, const std::vector<char>& is_free,
            const DynamicLimits& limits, double& vehicle_ratio) {
  constexpr double kAbove = 1.0 + 1e-9;
  vehicle_ratio = 0.0;
  bool others = true;
  for (int i = 0; i < p.segment_count(); ++i) {
    if (!is_free[i]) continue;
    const double from = p.segment_start(i), to = from + p.segment_duration(i);
    vehicle_ratio = std::max(vehicle_ratio, vehicle_limit_ratio(p, limits, from, to));
    const YawMaxima y = yaw_maxima(p, from, to);
    others = others && max_norm(p, 1, from, to).value <= limits.velocity * kAbove &&
             max_norm(p, 2, from, to).value <= limits.acceleration * kAbove &&
             (!limits.jerk || max_norm(p, 3, from, to).value <= *limits.jerk * kAbove) &&
             (!limits.yaw_rate || y.rate <= *limits.yaw_rate * kAbove) &&
             (!limits.yaw_acceleration || y.acceleration <= *limits.yaw_acceleration * kAbove);
  }
  return others && vehicle_ratio <= 1.0 + 1e-12;
}

}  // namespace

void attach_vehicle_limits(TimeAllocationResult& result, std::span<const Waypoint> waypoints,
                           const TimeAllocationOptions& options) {
  if (!result.ok()) return;
  const DynamicLimits& limits = options.limits;
  const bool limited = limits.thrust_min || limits.thrust_max || limits.body_rate;
  const std::size_t n = result.segment_times.size();
  std::vector<char> is_free(n, 1);
  for (std::size_t i = 0; i < options.fixed_segment_times.size() && i < n; ++i)
    is_free[i] = !(options.fixed_segment_times[i] > 0.0);
  const bool with_yaw = gives_yaw(waypoints);
  const YawPlanningOptions yaw{options.yaw_minimize, options.rest_to_rest};
  const std::vector<double> base = result.segment_times;
  const auto stretched = [&](double k) {  // the free segments times k, re-solved
    Candidate c;
    c.times = base;
    for (std::size_t i = 0; i < n; ++i)
      if (is_free[i]) c.times[i] *= k;
    const MinimumDerivativeResult solved =
        solve_minimum_derivative(waypoints, c.times, options.minimize);
    c.cost = solved.cost;
    c.trajectory = with_yaw ? plan_yaw(solved.trajectory, waypoints, yaw) : solved.trajectory;
    return c;
  };

  double ratio = 0.0;
  double feasible_k = 1.0, infeasible_k = 1.0;
  Candidate best;
  if (limited && !within(result.trajectory, is_free, limits, ratio)) {
    // Grow until within every limit (c → g, Ω → 0 as k → ∞ when f_min < g < f_max) ...
    for (int iteration = 0;; ++iteration) {
      if (iteration >= 40 || !(feasible_k < 1e6)) {
        result = {.status = AllocationStatus::infeasible,
                  .message =
                      "no stretch of the segment times keeps the thrust and body rate "
                      "within the limits together with the other limits (a fixed "
                      "derivative leaves no room)"};
        return;
      }
      infeasible_k = feasible_k;
      feasible_k *= std::isfinite(ratio) ? std::clamp(ratio, 1.1, 4.0) : 4.0;
      best = stretched(feasible_k);
      if (within(best.trajectory, is_free, limits, ratio)) break;
    }
    // ... then bisect back to the shortest stretch found within them.
    while (feasible_k - infeasible_k > 1e-4 * feasible_k) {
      const double k = 0.5 * (feasible_k + infeasible_k);
      Candidate c = stretched(k);
      if (within(c.trajectory, is_free, limits, ratio)) {
        feasible_k = k;
        best = std::move(c);
      } else {
        infeasible_k = k;
      }
    }
    result.trajectory = std::move(best.trajectory);
    result.segment_times = best.times;
    result.duration = result.trajectory.duration();
    result.cost = best.cost;
    result.time_scale *= feasible_k;
    result.message += "; free segments stretched " + std::to_string(feasible_k) +
                      "x for the thrust and body-rate limits";
    const PiecewisePolynomial& p = result.trajectory;
    result.max_speed = max_norm(p, 1).value;
    result.max_acceleration = max_norm(p, 2).value;
    result.max_jerk = max_norm(p, 3).value;
    result.free_max_speed = result.free_max_acceleration = result.free_max_jerk = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!is_free[i]) continue;
      const double from = p.segment_start(static_cast<int>(i));
      const double to = from + p.segment_duration(static_cast<int>(i));
      result.free_max_speed = std::max(result.free_max_speed, max_norm(p, 1, from, to).value);
      result.free_max_acceleration =
          std::max(result.free_max_acceleration, max_norm(p, 2, from, to).value);
      result.free_max_jerk = std::max(result.free_max_jerk, max_norm(p, 3, from, to).value);
    }
    const YawMaxima y = yaw_maxima(p);
    result.max_yaw_rate = y.rate;
    result.max_yaw_acceleration = y.acceleration;
  }
  report_vehicle_maxima(result, limits);
}

}  // namespace dyntraj::detail
