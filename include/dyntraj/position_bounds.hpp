#pragma once
/// Position bounds: the exact per-axis extent of a trajectory, and how far it leaves the box of
/// DynamicLimits::position_min / position_max.

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/piecewise_polynomial.hpp"

namespace dyntraj {

/// A bound counts as met within kBoxTolerance·max(1, |bound|) [m] (1 nm on a 1 m arena).
inline constexpr double kBoxTolerance = 1e-9;

/// Per-axis extrema of the position [m] and the global times where they are reached [s].
struct PositionExtent {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  Eigen::Vector3d min_time = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_time = Eigen::Vector3d::Zero();
};

/// Exact extent over global times [t0, t1] (clipped to the trajectory): per axis and segment the
/// extrema are at piece ends or real roots of the velocity component. Ties go to the earliest
/// time; an empty trajectory gives zeros. Throws InvalidInput if t0 or t1 is NaN or t1 < t0.
[[nodiscard]] PositionExtent position_extent(const PiecewisePolynomial& trajectory, double t0,
                                             double t1);
[[nodiscard]] PositionExtent position_extent(const PiecewisePolynomial& trajectory);

/// Where a trajectory is farthest outside the box.
struct BoxViolation {
  double distance = 0.0;  ///< [m] how far outside (0: inside or on the boundary)
  double time = 0.0;      ///< [s] global time of the farthest point
  int axis = -1;          ///< 0, 1, 2 for x, y, z; −1 when inside
  bool below = false;     ///< under position_min (else over position_max)
};

/// True when limits bound the position on some axis.
[[nodiscard]] bool has_position_bounds(const DynamicLimits& limits) noexcept;

/// The farthest excursion outside the box over [t0, t1] (exact, from position_extent).
[[nodiscard]] BoxViolation box_violation(const PiecewisePolynomial& trajectory,
                                         const DynamicLimits& limits, double t0, double t1);

/// Distance [m] from `point` to the box, 0 inside it.
[[nodiscard]] double distance_outside(const Eigen::Vector3d& point, const DynamicLimits& limits);

namespace detail {

/// Throws InvalidInput naming `<prefix>position_min[k]` … unless every set bound is finite with
/// |bound| ≤ kMaxMagnitude and position_min[k] < position_max[k] where both are set.
void validate_position_bounds(const DynamicLimits& limits, std::string_view prefix);

/// "<name>: z = 0.1 m is below position_min[2] = 0.3 m" for the first axis on which `point` is
/// outside the box by more than kBoxTolerance, or "".
[[nodiscard]] std::string point_outside_box(const Eigen::Vector3d& point,
                                            const DynamicLimits& limits, const std::string& name);

/// "z = 0.013 m at t = 4.2 s is below position_min[2] = 0.3 m" (empty when v.axis < 0).
[[nodiscard]] std::string describe(const BoxViolation& v, const DynamicLimits& limits,
                                   const PiecewisePolynomial& trajectory);

}  // namespace detail

}  // namespace dyntraj
