// Time allocation: the input checks and allocate_times, which runs the optimiser
// (time_allocator.hpp) and then the aggressiveness, heading and vehicle-limit stages (see
// time_allocation.hpp for the method).

#include "dyntraj/time_allocation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "aggressive_allocation.hpp"
#include "dyntraj/detail/minimum_derivative_system.hpp"
#include "dyntraj/input_domain.hpp"
#include "dyntraj/position_bounds.hpp"
#include "dyntraj/vehicle_limits.hpp"
#include "time_allocation_box.hpp"
#include "time_allocation_vehicle.hpp"
#include "time_allocation_yaw.hpp"
#include "time_allocator.hpp"

namespace dyntraj {

std::string_view to_string(AllocationStatus status) noexcept {
  switch (status) {
    case AllocationStatus::converged:
      return "converged";
    case AllocationStatus::evaluation_limit:
      return "evaluation_limit";
    case AllocationStatus::time_limit:
      return "time_limit";
    case AllocationStatus::optimizer_failed:
      return "optimizer_failed";
    case AllocationStatus::infeasible:
      return "infeasible";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;
using detail::Allocator;
using detail::free_limit_ratio;
using detail::report_maxima;

void validate(std::span<const Waypoint> waypoints, const TimeAllocationOptions& options) {
  const auto positive = [](double value, const char* name) {
    detail::expect_within(value, kMinLimit, kMaxMagnitude, std::string("limits.") + name);
  };
  positive(options.limits.velocity, "velocity");
  positive(options.limits.acceleration, "acceleration");
  if (options.limits.jerk) positive(*options.limits.jerk, "jerk");
  if (!std::isfinite(options.time_weight) || options.time_weight <= 0.0)
    throw InvalidInput("time_weight must be finite and > 0");
  if (options.max_wall_time < 0.0 || !std::isfinite(options.max_wall_time))
    throw InvalidInput("max_wall_time must be finite and >= 0");
  if (!(options.aggressiveness >= 0.0 && options.aggressiveness <= 1.0))
    throw InvalidInput("aggressiveness must be in [0, 1], got " +
                       std::to_string(options.aggressiveness));
  const std::size_t segments = waypoints.size() > 0 ? waypoints.size() - 1 : 0;
  if (!options.fixed_segment_times.empty()) {
    if (options.fixed_segment_times.size() != segments)
      throw InvalidInput("fixed_segment_times: need " + std::to_string(segments) + " values, got " +
                         std::to_string(options.fixed_segment_times.size()));
    for (std::size_t i = 0; i < segments; ++i)
      if (!std::isfinite(options.fixed_segment_times[i]) || options.fixed_segment_times[i] < 0.0)
        throw InvalidInput("fixed_segment_times[" + std::to_string(i) +
                           "] must be finite and >= 0");
  }
  if (!options.initial_segment_times.empty()) {
    if (options.initial_segment_times.size() != segments)
      throw InvalidInput("initial_segment_times: need " + std::to_string(segments) +
                         " values, got " + std::to_string(options.initial_segment_times.size()));
    for (std::size_t i = 0; i < segments; ++i)
      if (!std::isfinite(options.initial_segment_times[i]) ||
          options.initial_segment_times[i] < 0.0)
        throw InvalidInput("initial_segment_times[" + std::to_string(i) +
                           "] must be finite and >= 0");
  }
  validate_minimum_derivative_input(waypoints, std::vector<double>(segments, 1.0),
                                    options.minimize);
  // A free segment between two waypoints at one place, neither of which fixes a nonzero
  // derivative, is a hover the optimiser shrinks to nothing (a segment time of 1e-16 s).
  for (std::size_t i = 0; i < segments; ++i) {
    if (!options.fixed_segment_times.empty() && options.fixed_segment_times[i] > 0.0) continue;
    const Waypoint& a = waypoints[i];
    const Waypoint& b = waypoints[i + 1];
    const double scale =
        std::max({1.0, a.position.cwiseAbs().maxCoeff(), b.position.cwiseAbs().maxCoeff()});
    if ((b.position - a.position).norm() > 1e-12 * scale) continue;
    bool moving = false;
    for (int k = 1; k <= 3; ++k)
      for (const Waypoint* w : {&a, &b})
        if (const Eigen::Vector3d* d = w->fixed_derivative(k); d != nullptr && !d->isZero(0.0))
          moving = true;
    if (!moving)
      throw InvalidInput("waypoints[" + std::to_string(i) + "] (id " + std::to_string(a.id) +
                         ") and waypoints[" + std::to_string(i + 1) + "] (id " +
                         std::to_string(b.id) +
                         ") are at the same position: a segment between them has no length to "
                         "allocate time to (remove one, or fix its segment time)");
  }
}

/// A fixed derivative above its limit on a free segment can never be met: say so before optimising.
/// Waypoints between fixed segments only are the caller's (limits apply to free segments).
bool fixed_values_within_limits(std::span<const Waypoint> waypoints,
                                const TimeAllocationOptions& options, std::string& message) {
  const DynamicLimits& limits = options.limits;
  const auto free = [&](std::size_t segment) {
    return options.fixed_segment_times.empty() || !(options.fixed_segment_times[segment] > 0.0);
  };
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    if (!(i > 0 && free(i - 1)) && !(i + 1 < waypoints.size() && free(i))) continue;
    const double bound[] = {0.0, limits.velocity, limits.acceleration, limits.jerk.value_or(0.0)};
    static constexpr const char* kNames[] = {"", "velocity", "acceleration", "jerk"};
    for (int k = 1; k <= 3; ++k) {
      const Eigen::Vector3d* d = waypoints[i].fixed_derivative(k);
      if (d != nullptr && bound[k] > 0.0 && d->norm() > bound[k] * (1.0 + 1e-12)) {
        message = "waypoints[" + std::to_string(i) + "]." + kNames[k] + " exceeds its limit";
        return false;
      }
    }
  }
  return true;
}

template <int S>
TimeAllocationResult allocate(std::span<const Waypoint> waypoints,
                              const TimeAllocationOptions& options) {
  // Few conditions (c < s) leave a zero-cost family that the banded system cannot factor;
  // rest-to-rest ends always give enough, and without them the low-degree solution only needs its
  // times stretched. With c = s on one segment the optimum is the degree s − 1 polynomial, of zero
  // cost at every T, so the shortest T within the limits is the answer: the same stretch finds it
  // exactly (the optimiser would only see its time term and the penalty).
  const int conditions = detail::condition_count<S>(waypoints);
  if (conditions > S || (conditions == S && waypoints.size() > 2))
    return Allocator<S>(waypoints, options).run();
  const auto start = Clock::now();
  TimeAllocationResult result;
  const int segments = static_cast<int>(waypoints.size()) - 1;
  const double path = (waypoints.back().position - waypoints.front().position).norm();
  std::vector<double> T(segments, std::max(path / options.limits.velocity, 1e-3) / segments);
  std::vector<int> free;
  std::vector<char> is_free(segments, 1);
  for (int i = 0; i < segments; ++i) {
    const double fixed = options.fixed_segment_times.empty() ? 0.0 : options.fixed_segment_times[i];
    if (fixed > 0.0) {
      T[i] = fixed;
      is_free[i] = 0;
    } else {
      free.push_back(i);
    }
  }
  // A fixed derivative makes the maxima non-homogeneous in T (one stretch by limit_time_scale is
  // not exact), and fixed segments do not stretch: iterate. The limits apply to free segments only.
  MinimumDerivativeResult solved;
  double total_scale = 1.0;
  for (int iteration = 0;; ++iteration) {
    solved = solve_minimum_derivative(waypoints, T, options.minimize);
    const double needed = free_limit_ratio(solved.trajectory, options.limits, is_free, nullptr);
    if (needed <= 1.0 + 1e-12) break;
    if (!std::isfinite(needed) || total_scale > 1e6 || iteration >= 60) {
      result.status = AllocationStatus::infeasible;
      result.message =
          "no stretch of the segment times meets the limits (a fixed derivative "
          "exceeds them)";
      result.wall_time = std::chrono::duration<double>(Clock::now() - start).count();
      return result;
    }
    const double step = iteration < 20 ? needed * (1.0 + 1e-12) : std::max(needed, 1.5);
    for (int i : free) T[i] *= step;
    total_scale *= step;
  }
  result.status = AllocationStatus::converged;
  result.message =
      "no more conditions than s: the lowest-degree interpolant (zero cost at every time), "
      "stretched to the limits";
  result.trajectory = solved.trajectory;
  result.segment_times = T;
  result.duration = solved.trajectory.duration();
  result.cost = solved.cost;
  report_maxima(result, is_free);
  result.time_scale = total_scale;
  // One free segment whose cost is zero at every T: the cost cannot choose a shape, and fixing the
  // free end derivatives to zero can be shorter (from rest, the cubic peaks at 3d/T, the
  // rest-to-rest septic at 2.19d/T). The shorter of the two is returned.
  if (segments == 1 && is_free[0]) {
    std::vector<Waypoint> pinned(waypoints.begin(), waypoints.end());
    for (Waypoint& w : pinned)
      for (int k = 1; k < S; ++k)
        if (w.fixed_derivative(k) == nullptr)
          *(k == 1 ? &w.velocity : k == 2 ? &w.acceleration : &w.jerk) = Eigen::Vector3d::Zero();
    TimeAllocationResult alternative = Allocator<S>(pinned, options).run();
    if (alternative.ok() && alternative.duration < result.duration) {
      alternative.message =
          "zero cost at every time: the free end derivatives fixed to zero gave the shorter "
          "trajectory (" +
          alternative.message + ")";
      alternative.evaluations += result.evaluations;
      result = std::move(alternative);
    }
  }
  result.wall_time = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace

TimeAllocationResult allocate_times(std::span<const Waypoint> waypoints,
                                    const TimeAllocationOptions& options) {
  validate(waypoints, options);
  detail::validate_yaw_limits(options.limits);
  detail::validate_vehicle_limits(options.limits, "limits.");
  detail::validate_position_bounds(options.limits, "limits.");
  std::vector<Waypoint> prepared(waypoints.begin(), waypoints.end());
  if (options.rest_to_rest) {
    for (Waypoint* end : {&prepared.front(), &prepared.back()}) {
      if (!end->velocity && order_of(options.minimize) > 1) end->velocity = Eigen::Vector3d::Zero();
      if (!end->acceleration && order_of(options.minimize) > 2)
        end->acceleration = Eigen::Vector3d::Zero();
      if (!end->jerk && order_of(options.minimize) > 3) end->jerk = Eigen::Vector3d::Zero();
    }
  }
  TimeAllocationResult result;
  if (!fixed_values_within_limits(prepared, options, result.message)) return result;
  if (result.message = detail::waypoint_outside_box(prepared, options); !result.message.empty())
    return result;
  switch (options.minimize) {
    case Minimize::acceleration:
      result = allocate<2>(prepared, options);
      break;
    case Minimize::jerk:
      result = allocate<3>(prepared, options);
      break;
    case Minimize::snap:
      result = allocate<4>(prepared, options);
      break;
  }
  detail::make_aggressive(result, prepared, options);
  detail::attach_yaw(result, prepared, options);
  detail::attach_vehicle_limits(result, prepared, options);
  detail::keep_inside_box(result, prepared, options);
  return result;
}

}  // namespace dyntraj
