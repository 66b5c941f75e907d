// Position bounds: exact per-axis extent of a piecewise polynomial and its distance to the box.

#include "dyntraj/position_bounds.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "dyntraj/detail/real_roots.hpp"
#include "dyntraj/input_domain.hpp"

namespace dyntraj {

PositionExtent position_extent(const PiecewisePolynomial& trajectory, double t0, double t1) {
  if (std::isnan(t0) || std::isnan(t1))
    throw InvalidInput(std::isnan(t0) ? "t0 is NaN" : "t1 is NaN");
  if (t1 < t0)
    throw InvalidInput("t1 (" + detail::describe_number(t1) + ") must be >= t0 (" +
                       detail::describe_number(t0) + ")");
  PositionExtent extent;
  if (trajectory.empty()) return extent;
  const double duration = trajectory.duration();
  t0 = std::clamp(t0, 0.0, duration);
  t1 = std::clamp(t1, 0.0, duration);
  int first = trajectory.segment_index(t0);
  int last = trajectory.segment_index(t1);
  if (last > first && t1 <= trajectory.segment_start(last)) --last;  // t1 on a breakpoint
  extent.min.setConstant(std::numeric_limits<double>::infinity());
  extent.max.setConstant(-std::numeric_limits<double>::infinity());
  const int count = trajectory.coefficient_count();
  double unit[PiecewisePolynomial::kMaxCoefficients];  // p in u = τ/T
  double slope[PiecewisePolynomial::kMaxCoefficients];
  double roots[PiecewisePolynomial::kMaxCoefficients + 1];
  for (int i = first; i <= last; ++i) {
    const double start = trajectory.segment_start(i), T = trajectory.segment_duration(i);
    const double from = std::max(t0, start), to = std::min(t1, start + T);
    const double u_lo = std::clamp((from - start) / T, 0.0, 1.0);
    const double u_hi = std::clamp((to - start) / T, 0.0, 1.0);
    for (int axis = 0; axis < 3; ++axis) {
      const double* c = trajectory.coefficients(i, axis);
      double power = 1.0;
      for (int j = 0; j < count; ++j, power *= T) unit[j] = c[j] * power;
      const auto value = [&](double u) {
        double r = 0.0;
        for (int j = count - 1; j >= 0; --j) r = r * u + unit[j];
        return r;
      };
      const auto consider = [&](double u) {
        const double p = value(u), t = std::clamp(start + u * T, from, to);
        if (p < extent.min[axis]) {
          extent.min[axis] = p;
          extent.min_time[axis] = t;
        }
        if (p > extent.max[axis]) {
          extent.max[axis] = p;
          extent.max_time[axis] = t;
        }
      };
      consider(u_lo);
      consider(u_hi);
      if (count < 3 || !(u_hi > u_lo)) continue;  // linear: the ends are the extrema
      for (int j = 0; j + 1 < count; ++j) slope[j] = (j + 1) * unit[j + 1];
      const int found = detail::real_roots_in(slope, count - 1, u_lo, u_hi, roots);
      for (int r = 0; r < found; ++r) consider(roots[r]);
    }
  }
  return extent;
}

PositionExtent position_extent(const PiecewisePolynomial& trajectory) {
  return position_extent(trajectory, 0.0, trajectory.duration());
}

bool has_position_bounds(const DynamicLimits& limits) noexcept {
  for (int axis = 0; axis < 3; ++axis)
    if (limits.position_min[axis] || limits.position_max[axis]) return true;
  return false;
}

BoxViolation box_violation(const PiecewisePolynomial& trajectory, const DynamicLimits& limits,
                           double t0, double t1) {
  BoxViolation worst;
  if (!has_position_bounds(limits) || trajectory.empty()) return worst;
  const PositionExtent e = position_extent(trajectory, t0, t1);
  for (int axis = 0; axis < 3; ++axis) {
    if (const auto& low = limits.position_min[axis]; low && *low - e.min[axis] > worst.distance)
      worst = {*low - e.min[axis], e.min_time[axis], axis, true};
    if (const auto& high = limits.position_max[axis]; high && e.max[axis] - *high > worst.distance)
      worst = {e.max[axis] - *high, e.max_time[axis], axis, false};
  }
  return worst;
}

double distance_outside(const Eigen::Vector3d& point, const DynamicLimits& limits) {
  double distance = 0.0;
  for (int axis = 0; axis < 3; ++axis) {
    if (const auto& low = limits.position_min[axis])
      distance = std::max(distance, *low - point[axis]);
    if (const auto& high = limits.position_max[axis])
      distance = std::max(distance, point[axis] - *high);
  }
  return distance;
}

namespace detail {

void validate_position_bounds(const DynamicLimits& limits, std::string_view prefix) {
  for (int axis = 0; axis < 3; ++axis) {
    const std::string index = "[" + std::to_string(axis) + "]";
    const auto& low = limits.position_min[axis];
    const auto& high = limits.position_max[axis];
    if (low)
      expect_within(*low, -kMaxMagnitude, kMaxMagnitude,
                    std::string(prefix) + "position_min" + index);
    if (high)
      expect_within(*high, -kMaxMagnitude, kMaxMagnitude,
                    std::string(prefix) + "position_max" + index);
    if (low && high && !(*low < *high))
      throw InvalidInput(std::string(prefix) + "position_min" + index + " (" +
                         describe_number(*low) + ") must be < " + std::string(prefix) +
                         "position_max" + index + " (" + describe_number(*high) + ")");
  }
}

namespace {
std::string short_number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g", x);
  return text;
}
}  // namespace

std::string point_outside_box(const Eigen::Vector3d& point, const DynamicLimits& limits,
                              const std::string& name) {
  static constexpr const char* kAxis[] = {"x", "y", "z"};
  for (int axis = 0; axis < 3; ++axis) {
    const auto& low = limits.position_min[axis];
    const auto& high = limits.position_max[axis];
    const bool below = low && *low - point[axis] > kBoxTolerance * std::max(1.0, std::abs(*low));
    const bool above = high && point[axis] - *high > kBoxTolerance * std::max(1.0, std::abs(*high));
    if (!below && !above) continue;
    return name + " is outside the position box: " + kAxis[axis] + " = " +
           short_number(point[axis]) + " m is " +
           (below ? "below position_min[" : "above position_max[") + std::to_string(axis) +
           "] = " + short_number(below ? *low : *high) + " m";
  }
  return {};
}

std::string describe(const BoxViolation& v, const DynamicLimits& limits,
                     const PiecewisePolynomial& trajectory) {
  if (v.axis < 0) return {};
  static constexpr const char* kAxis[] = {"x", "y", "z"};
  const double bound = v.below ? *limits.position_min[v.axis] : *limits.position_max[v.axis];
  const double at = trajectory.empty() ? 0.0 : trajectory.evaluate(v.time, 0)[v.axis];
  return std::string(kAxis[v.axis]) + " = " + short_number(at) +
         " m at t = " + short_number(v.time) + " s is " +
         (v.below ? "below position_min[" : "above position_max[") + std::to_string(v.axis) +
         "] = " + short_number(bound) + " m";
}

}  // namespace detail
}  // namespace dyntraj
