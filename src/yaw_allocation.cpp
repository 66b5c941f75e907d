// Heading in time allocation: ψ planned on the allocated segment times, and the free segments
// stretched until its rate and acceleration meet the yaw limits exactly.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/time_allocation.hpp"
#include "dyntraj/yaw.hpp"
#include "time_allocation_yaw.hpp"

namespace dyntraj::detail {

namespace {

struct FreeMaxima {
  double speed = 0.0, acceleration = 0.0, jerk = 0.0, yaw_rate = 0.0, yaw_acceleration = 0.0;
};

/// Exact maxima over the segments marked free.
FreeMaxima free_maxima(const PiecewisePolynomial& p, const std::vector<char>& is_free) {
  FreeMaxima m;
  for (int i = 0; i < p.segment_count(); ++i) {
    if (!is_free[i]) continue;
    const double from = p.segment_start(i), to = from + p.segment_duration(i);
    m.speed = std::max(m.speed, max_norm(p, 1, from, to).value);
    m.acceleration = std::max(m.acceleration, max_norm(p, 2, from, to).value);
    m.jerk = std::max(m.jerk, max_norm(p, 3, from, to).value);
    const YawMaxima y = yaw_maxima(p, from, to);
    m.yaw_rate = std::max(m.yaw_rate, y.rate);
    m.yaw_acceleration = std::max(m.yaw_acceleration, y.acceleration);
  }
  return m;
}

/// The stretch the heading needs on the free segments: ≤ 1 when within the yaw limits.
double yaw_ratio(const FreeMaxima& m, const DynamicLimits& limits) {
  double ratio = 0.0;
  if (limits.yaw_rate) ratio = std::max(ratio, m.yaw_rate / *limits.yaw_rate);
  if (limits.yaw_acceleration)
    ratio = std::max(ratio, std::sqrt(m.yaw_acceleration / *limits.yaw_acceleration));
  return ratio;
}

bool position_within(const FreeMaxima& m, const DynamicLimits& limits) {
  constexpr double kAbove = 1.0 + 1e-9;
  return m.speed <= limits.velocity * kAbove && m.acceleration <= limits.acceleration * kAbove &&
         (!limits.jerk || m.jerk <= *limits.jerk * kAbove);
}

}  // namespace

void validate_yaw_limits(const DynamicLimits& limits) {
  for (const auto& [value, name] : {std::pair{limits.yaw_rate, "yaw_rate"},
                                    std::pair{limits.yaw_acceleration, "yaw_acceleration"}})
    if (value && !(std::isfinite(*value) && *value > 0.0))
      throw InvalidInput(std::string("limits.") + name + " must be finite and > 0, got " +
                         std::to_string(*value));
}

void attach_yaw(TimeAllocationResult& result, std::span<const Waypoint> waypoints,
                const TimeAllocationOptions& options) {
  if (!result.ok() || !gives_yaw(waypoints)) return;
  const YawPlanningOptions yaw{options.yaw_minimize, options.rest_to_rest};
  PiecewisePolynomial planned = plan_yaw(result.trajectory, waypoints, yaw);
  const std::size_t n = result.segment_times.size();
  std::vector<char> is_free(n, 1);
  for (std::size_t i = 0; i < options.fixed_segment_times.size() && i < n; ++i)
    is_free[i] = !(options.fixed_segment_times[i] > 0.0);
  const bool limited = options.limits.yaw_rate || options.limits.yaw_acceleration;
  std::vector<double> T = result.segment_times;
  double stretched = 1.0;
  MinimumDerivativeResult solved;
  for (int iteration = 0; limited; ++iteration) {
    FreeMaxima m = free_maxima(planned, is_free);
    const double ratio = yaw_ratio(m, options.limits);
    if (ratio <= 1.0 + 1e-12 && position_within(m, options.limits)) break;
    if (iteration >= 60 || !std::isfinite(ratio) || stretched > 1e6) {
      result = TimeAllocationResult{};
      result.status = AllocationStatus::infeasible;
      result.message =
          "no stretch of the segment times keeps both the position and the heading within the "
          "limits (a fixed yaw rate or derivative leaves no room)";
      return;
    }
    // Uniform stretches divide ψ̇ by k and ψ̈ by k² when nothing but positions is fixed; fixed
    // rates make it inexact, hence the loop (and, late, bigger steps).
    const double step =
        iteration < 20 ? std::max(ratio, 1.0 + 1e-9) * (1.0 + 1e-12) : std::max(ratio, 1.5);
    for (std::size_t i = 0; i < n; ++i)
      if (is_free[i]) T[i] *= step;
    stretched *= step;
    solved = solve_minimum_derivative(waypoints, T, options.minimize);
    planned = plan_yaw(solved.trajectory, waypoints, yaw);
  }
  if (stretched > 1.0) {  // the position changed with the times: report it anew
    result.segment_times = T;
    result.duration = planned.duration();
    result.cost = solved.cost;
    result.time_scale *= stretched;
    result.message += "; segments stretched " + std::to_string(stretched) + "x for the yaw limits";
  }
  result.trajectory = std::move(planned);
  const FreeMaxima free = free_maxima(result.trajectory, is_free);
  result.free_max_speed = free.speed;
  result.free_max_acceleration = free.acceleration;
  result.free_max_jerk = free.jerk;
  result.max_speed = max_norm(result.trajectory, 1).value;
  result.max_acceleration = max_norm(result.trajectory, 2).value;
  result.max_jerk = max_norm(result.trajectory, 3).value;
  const YawMaxima y = yaw_maxima(result.trajectory);
  result.max_yaw_rate = y.rate;
  result.max_yaw_acceleration = y.acceleration;
}

}  // namespace dyntraj::detail
