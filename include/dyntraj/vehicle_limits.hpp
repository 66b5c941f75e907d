#pragma once
/// Vehicle limits of a trajectory without rotor drag: the exact range of the mass-normalised
/// collective thrust c = ‖a + g e3‖, and a proven upper bound on the body-rate norm ‖Ω‖ of the
/// flat map (derivation and proof: docs/vehicle-limits.md).

#include <string_view>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/piecewise_polynomial.hpp"

namespace dyntraj {

/// Where c = ‖a + g e3‖ is lowest and highest [m/s²], with the global times [s].
struct ThrustRange {
  double min = 0.0;
  double min_time = 0.0;
  double max = 0.0;
  double max_time = 0.0;
};

/// Exact extrema of c over global times [t0, t1] (clipped to the trajectory): c² is a polynomial
/// per segment, so its extrema are at piece ends or real roots of (c²)'. Both one-sided limits
/// count at breakpoints. An empty trajectory gives {g, 0, g, 0}. Throws InvalidInput unless
/// gravity is finite and > 0 and t0 ≤ t1 are not NaN.
[[nodiscard]] ThrustRange thrust_range(const PiecewisePolynomial& trajectory, double gravity,
                                       double t0, double t1);
[[nodiscard]] ThrustRange thrust_range(const PiecewisePolynomial& trajectory, double gravity);

/// An upper bound U ≥ max ‖Ω(t)‖ [rad/s] over [t0, t1] of flat_outputs without drag (heading ψ
/// from the trajectory, 0 without one), and the largest value L ≤ U of the pointwise bound seen:
/// U − L ≤ tolerance·U unless the piece budget ran out. U is +∞ where a_z + g ≤ 0 (thrust not
/// upward: the bound does not hold there).
struct BodyRateBound {
  double upper = 0.0;  ///< proven: ‖Ω(t)‖ ≤ upper on the interval [rad/s]
  double lower = 0.0;  ///< max of the pointwise bound at the points evaluated [rad/s]
  double time = 0.0;   ///< global time of `lower` [s]
};

/// Branch and bound of the pointwise inequality of docs/vehicle-limits.md over sub-intervals
/// (exact polynomial extrema on each). `tolerance` in (0, 1). Throws InvalidInput unless gravity
/// is finite and > 0, t0 ≤ t1 are not NaN and tolerance is in (0, 1).
[[nodiscard]] BodyRateBound body_rate_bound(const PiecewisePolynomial& trajectory, double gravity,
                                            double t0, double t1, double tolerance = 1e-3);
[[nodiscard]] BodyRateBound body_rate_bound(const PiecewisePolynomial& trajectory, double gravity);

namespace detail {

/// Throws InvalidInput naming `<prefix>thrust_min` … unless: gravity finite and > 0; thrust_min
/// finite, ≥ 0 and < gravity; thrust_max finite and > gravity; body_rate finite and > 0.
void validate_vehicle_limits(const DynamicLimits& limits, std::string_view prefix);

/// max over the set vehicle limits of measured / limit (thrust_min: limit / measured), ≤ 1 when
/// all hold; 0 when none is set. Body rate by body_rate_bound's upper bound.
[[nodiscard]] double vehicle_limit_ratio(const PiecewisePolynomial& trajectory,
                                         const DynamicLimits& limits, double t0, double t1);

}  // namespace detail

}  // namespace dyntraj
