#pragma once
/// Heading ψ (yaw about world z) planned as a fourth axis on a position trajectory's segments.

#include <span>

#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj {

/// Largest |yaw| [rad] a waypoint or a move may give: a double near it still resolves the 1e-9 rad
/// to which a yaw is met. A heading is an angle; wrap larger ones.
inline constexpr double kMaxYawMagnitude = 1e6;

/// The turn from heading `from` to heading `to` the short way [rad], in (−π, π]: exactly half a
/// turn is taken counter-clockwise (+π). Exact to rounding for any finite input (each angle is
/// reduced modulo 2π before the difference). Non-finite input gives NaN.
[[nodiscard]] double shortest_turn(double from, double to) noexcept;

struct YawPlanningOptions {
  Minimize minimize = Minimize::jerk;  ///< the derivative of ψ whose squared integral is minimised
  /// Fix ψ̇ = 0 and the higher derivatives below the minimised one to 0 at the first and at the
  /// last waypoint, where they give a yaw and leave those free.
  bool rest_to_rest = true;
};

/// True when some waypoint gives a yaw.
[[nodiscard]] bool gives_yaw(std::span<const Waypoint> waypoints) noexcept;

/// `trajectory` (waypoint i reached at the start of segment i, the last at the end) with a heading
/// through every waypoint that gives a yaw, each turn taken the short way (shortest_turn from the
/// previous such waypoint's unwrapped heading): between two of them the minimum-derivative
/// polynomial of degree 2s − 1 on the same segment times, free where a waypoint gives none; before
/// the first and after the last, the polynomial of degree < s its natural end conditions leave
/// (a constant when one waypoint gives a yaw and no rate). Without any yaw the heading is removed.
/// Throws InvalidInput naming the field for a waypoint count that does not match, a non-finite
/// yaw, yaw_rate, yaw_acceleration or yaw_jerk, one of those three without a yaw, or a fixed
/// derivative of ψ at or above the minimised one (yaw_acceleration under acceleration, yaw_jerk
/// under acceleration or jerk).
[[nodiscard]] PiecewisePolynomial plan_yaw(const PiecewisePolynomial& trajectory,
                                           std::span<const Waypoint> waypoints,
                                           const YawPlanningOptions& options = {});

/// Exact maxima of |ψ̇| [rad/s] and |ψ̈| [rad/s²] (0 without heading).
struct YawMaxima {
  double rate = 0.0;
  double acceleration = 0.0;
};
/// Over the global time interval [from, to] (clamped to the trajectory).
[[nodiscard]] YawMaxima yaw_maxima(const PiecewisePolynomial& trajectory, double from, double to);
[[nodiscard]] YawMaxima yaw_maxima(const PiecewisePolynomial& trajectory);

}  // namespace dyntraj
