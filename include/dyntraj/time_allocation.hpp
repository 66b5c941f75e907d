#pragma once
/// Base trajectory generation: segment times chosen under speed and acceleration limits.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj {

struct TimeAllocationOptions {
  DynamicLimits limits;                ///< v_max, a_max (required, > 0), optional j_max
  Minimize minimize = Minimize::snap;  ///< the derivative whose squared integral J is minimised
  /// The derivative of the heading ψ minimised where waypoints give a yaw (docs/heading.md).
  Minimize yaw_minimize = Minimize::jerk;
  /// ρ in  J(T)/J(T₀) + ρ·ΣT/ΣT₀ (T₀: the limit-scaled initial guess). Dimensionless: ρ above 2s −
  /// 1 pushes every segment against the limits (fast), small ρ gives slower, smoother trajectories
  /// (the default's choice: docs/time-allocation.md).
  double time_weight = 30.0;
  /// Fix zero velocity, acceleration (and jerk, below s) at the first and last waypoint wherever
  /// the waypoint does not give them. The start state of a moving vehicle goes in
  /// waypoints.front().
  bool rest_to_rest = true;
  /// Per segment: a value > 0 keeps T_i fixed (e.g. stitching segments), 0 leaves it free.
  /// Empty: every segment is free. The limits apply to the free segments only: a fixed segment's
  /// maxima are the caller's responsibility and never make the result infeasible (they are still
  /// part of max_speed … max_jerk; free_max_speed … free_max_jerk leave them out).
  std::vector<double> fixed_segment_times;
  /// Warm start. Per segment: a value > 0 replaces the built-in estimate of T_i (not scaled), 0
  /// keeps the estimate for that segment; ignored for fixed segments. Empty: the built-in guess.
  /// The optimiser starts from the warm start repaired to the limits (each segment over a limit
  /// stretched by its exact maxima) when that repair succeeds, else from the warm start as given.
  /// A regeneration passes the timing of the trajectory it replaces, so a small move of a waypoint
  /// changes the times a little instead of re-deriving them from scratch.
  std::vector<double> initial_segment_times;
  /// Objective evaluations allowed to the optimiser (each O(n); the default's cost and quality:
  /// docs/time-allocation.md). A hard cap over all passes; 0 returns the guess (with a warm start:
  /// the warm start) repaired to the limits.
  int max_evaluations = 40;
  double max_wall_time = 0.0;  ///< [s] time budget of the optimiser over the whole call, 0 = none
  /// In [0, 1]: 0 is the minimum-derivative result above; > 0 then also moves the waypoint
  /// derivatives (C^{s−1} Hermite segments) for a shorter trajectory at the same exact limits, 1 as
  /// fast as they allow (docs/time-allocation.md, "Aggressiveness").
  double aggressiveness = 0.0;
};

enum class AllocationStatus {
  converged,         ///< the optimiser met its tolerances
  evaluation_limit,  ///< stopped at max_evaluations; best trajectory returned
  time_limit,        ///< stopped at max_wall_time; best trajectory returned
  optimizer_failed,  ///< NLopt gave up (roundoff, failure); best trajectory returned
  infeasible,  ///< no trajectory meets the limits (e.g. a fixed speed above v_max): none returned
};
[[nodiscard]] std::string_view to_string(AllocationStatus status) noexcept;

struct TimeAllocationResult {
  AllocationStatus status = AllocationStatus::infeasible;
  std::string message;                ///< why it stopped, in words
  PiecewisePolynomial trajectory;     ///< respects every limit (empty when infeasible)
  std::vector<double> segment_times;  ///< [s]
  double duration = 0.0;              ///< [s]
  double cost = 0.0;                  ///< J of the returned trajectory
  double max_speed = 0.0;             ///< exact max ‖v‖ over the whole trajectory [m/s]
  double max_acceleration = 0.0;      ///< exact max ‖a‖ over the whole trajectory [m/s²]
  double max_jerk = 0.0;              ///< exact max ‖j‖ over the whole trajectory [m/s³]
  double max_yaw_rate = 0.0;          ///< exact max |ψ̇| [rad/s] (0 without a heading)
  double max_yaw_acceleration = 0.0;  ///< exact max |ψ̈| [rad/s²]
  double min_thrust = 0.0;            ///< exact min of c = ‖a + g e3‖ (limits.gravity) [m/s²]
  double max_thrust = 0.0;            ///< exact max of c [m/s²]
  /// Proven upper bound on max ‖Ω‖ (body_rate_bound) [rad/s]; 0 unless limits.body_rate is set.
  double max_body_rate = 0.0;
  Eigen::Vector3d min_position = Eigen::Vector3d::Zero();  ///< exact per-axis minimum [m]
  Eigen::Vector3d max_position = Eigen::Vector3d::Zero();  ///< exact per-axis maximum [m]
  /// Exact maxima over the free segments only, which respect the limits (equal to max_speed …
  /// when no segment time is fixed). [m/s], [m/s²], [m/s³]
  double free_max_speed = 0.0;
  double free_max_acceleration = 0.0;  ///< [m/s²]
  double free_max_jerk = 0.0;          ///< [m/s³]
  int evaluations = 0;                 ///< objective evaluations used
  /// Final stretch of the free segments that enforced the limits: the factor of a uniform stretch,
  /// or the ratio of free durations after and before a per-segment one (fixed nonzero derivatives).
  double time_scale = 1.0;
  double wall_time = 0.0;  ///< [s] whole call

  /// True when a trajectory was returned (every status but infeasible).
  [[nodiscard]] bool ok() const noexcept { return status != AllocationStatus::infeasible; }
};

/// Chooses segment times for the waypoints and solves the minimum-derivative problem:
/// 1. initial guess from distances and limits (trapezoidal speed profile over the path), stretched
///    so the limits hold;
/// 2. NLopt L-BFGS over log T of J/J₀ + ρ·ΣT/ΣT₀ + penalty on ‖v‖, ‖a‖ (‖j‖) above the limits at
///    fixed sample points, with the exact gradient (envelope theorem for J, one adjoint solve for
///    the penalty), O(n) per evaluation;
/// 3. the free segments are stretched until the exact maxima (feasibility.hpp) meet every limit:
///    one uniform stretch when the problem is scale invariant (all segments free, fixed derivatives
///    zero), else per segment, each offending segment by its own ratio (a fixed start velocity or
///    acceleration, e.g. a swap point of a moving vehicle, makes the maxima U-shaped in T_i).
/// 4. heading (yaw limits), then thrust and body-rate limits when set: the free segments stretched
///    together until the exact thrust range and the proven body-rate bound (vehicle_limits.hpp)
///    meet them, then bisected back to the shortest such stretch (to 1e-4 relative).
/// 5. position bounds when set (limits.position_min / position_max): a free segment that leaves
///    the box is bent back, the free waypoint derivatives near it moved so that the axis touches
///    the bound tangentially at the least cost J (times kept); a bent shape above another limit is
///    stretched. Exact to kBoxTolerance (1e-9·max(1, |bound|) m) by the per-axis real roots.
/// Whatever the optimiser does, the free segments of a returned trajectory respect the limits.
/// One free segment whose cost is zero at every T (no more conditions than s) is stretched to the
/// limits directly, and the same problem with its free end derivatives fixed to zero is taken
/// instead when that is shorter (docs/time-allocation.md, "Decisions").
///
/// A waypoint touching a free segment outside the box is `infeasible` at once (named).
///
/// Fixed segments (fixed_segment_times) are not limited: a regeneration's stitching segments
/// between fully fixed swap points are the caller's. A fixed derivative above a limit at a waypoint
/// that touches a free segment is `infeasible` at once; within the limits, some fixed states still
/// leave no feasible times (e.g. minimum snap from ‖v‖ = 0.9 v_max, ‖a‖ = 0.9 a_max pointing away
/// from the path): the status is then `infeasible`, never a trajectory above a limit.
///
/// Throws InvalidInput naming the field for malformed input (fewer than 2 waypoints, non-finite
/// values, limits not > 0, a fixed derivative of order ≥ s, wrong fixed_segment_times size), and
/// when the chosen times give a trajectory doubles cannot represent to docs/accuracy.md's
/// tolerances ("too disparate": never seen from the allocator, checked all the same).
[[nodiscard]] TimeAllocationResult allocate_times(std::span<const Waypoint> waypoints,
                                                  const TimeAllocationOptions& options);

}  // namespace dyntraj
