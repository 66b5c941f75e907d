#pragma once
/// Exact maxima of ‖p^(k)(t)‖ over a piecewise polynomial, and the time scaling that makes a
/// trajectory respect velocity, acceleration and jerk limits.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "dyntraj/detail/real_roots.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/piecewise_polynomial.hpp"

namespace dyntraj {

/// Where a derivative norm peaks.
struct NormMaximum {
  double value = 0.0;  ///< max over the trajectory of ‖p^(order)(t)‖ [m/s^order]
  double time = 0.0;   ///< global time where it is reached [s]
};

/// Limits a trajectory must respect (norms of the 3-D vectors).
struct DynamicLimits {
  double velocity = 0.0;                   ///< v_max [m/s]
  double acceleration = 0.0;               ///< a_max [m/s²]
  std::optional<double> jerk;              ///< j_max [m/s³]; no jerk limit when empty
  std::optional<double> yaw_rate;          ///< |ψ̇| max [rad/s]; none when empty
  std::optional<double> yaw_acceleration;  ///< |ψ̈| max [rad/s²]; none when empty
  /// Mass-normalised collective thrust c = ‖a + g e3‖ bounds [m/s²] (no rotor drag), each none
  /// when empty: 0 ≤ thrust_min < gravity < thrust_max (hover needs c = g).
  std::optional<double> thrust_min;
  std::optional<double> thrust_max;  ///< [m/s²]
  /// ‖Ω‖ max [rad/s], checked by vehicle_limits.hpp's proven upper bound; none when empty.
  std::optional<double> body_rate;
  double gravity = 9.81;  ///< g [m/s²] of the thrust and body-rate limits, finite and > 0
  /// Axis-aligned box the position stays in [m], per axis (x, y, z); a component without a value
  /// is unbounded (a floor alone: position_min[2]). Where both are set, min < max. Checked exactly
  /// (position_bounds.hpp).
  std::array<std::optional<double>, 3> position_min;
  std::array<std::optional<double>, 3> position_max;  ///< [m]
};

namespace detail {

/// p^(k) of one segment in normalised time u = τ/T ∈ [0, 1], per axis: D(u) = d^k/du^k p(T u)
/// = T^k p^(k)(τ), so ‖p^(k)(τ)‖ = ‖D(u)‖ / T^k. In u the coefficients a_j T^j of a 0.01 s and of
/// a 100 s segment are of one size, where powers of τ would spread them over 10^(±30).
struct SegmentDerivative {
  int count = 0;               ///< coefficients per axis; 0 when p^(k) ≡ 0
  double inverse_scale = 1.0;  ///< T^(−k)
  double c[3][PiecewisePolynomial::kMaxCoefficients] = {};

  SegmentDerivative(const PiecewisePolynomial& trajectory, int segment, int order) noexcept {
    const int coefficient_count = trajectory.coefficient_count();
    const double duration = trajectory.segment_duration(segment);
    count = std::max(0, coefficient_count - order);
    double power[PiecewisePolynomial::kMaxCoefficients];  // T^j
    power[0] = 1.0;
    for (int j = 1; j < coefficient_count; ++j) power[j] = power[j - 1] * duration;
    for (int k = 0; k < order; ++k) inverse_scale /= duration;
    for (int axis = 0; axis < 3; ++axis) {
      const double* a = trajectory.coefficients(segment, axis);
      for (int j = 0; j < count; ++j)
        c[axis][j] = a[j + order] * power[j + order] * kFallingFactorial[j + order][order];
    }
  }

  /// ‖p^(k)‖ at normalised time u [m/s^k].
  [[nodiscard]] double norm(double u) const noexcept {
    double sum = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      double r = 0.0;
      for (int j = count - 1; j >= 0; --j) r = r * u + c[axis][j];
      sum += r * r;
    }
    return std::sqrt(sum) * inverse_scale;
  }

  /// Coefficients of h(u) = ‖D(u)‖² = Σ_axes D_axis(u)² (degree 2(count − 1)); returns their
  /// number.
  int squared_norm(double* h) const noexcept {
    const int size = 2 * count - 1;
    for (int m = 0; m < size; ++m) h[m] = 0.0;
    for (int axis = 0; axis < 3; ++axis)
      for (int i = 0; i < count; ++i) {
        const double ci = c[axis][i];
        h[2 * i] += ci * ci;
        for (int j = i + 1; j < count; ++j) h[i + j] += 2.0 * ci * c[axis][j];
      }
    return size;
  }
};

/// Room for the squared norm of one segment's derivative: degree 2·15 at most.
inline constexpr int kSquaredNormSize = 2 * PiecewisePolynomial::kMaxCoefficients - 1;
static_assert(kSquaredNormSize - 2 <= kMaxRootDegree, "h' must fit the root finder");

}  // namespace detail

/// Exact maximum of ‖p^(order)‖ (order 1 = speed, 2 = acceleration, 3 = jerk; 0..7 accepted) over
/// global times [t0, t1], clipped to [0, duration].
///
/// On each segment ‖p^(k)‖² is the polynomial h = Σ_axes (p_axis^(k))²; its maximum over a closed
/// interval is at an end or at a real root of h' inside, found by detail::real_roots_in (an
/// extremum of h is where h' changes sign, so even-multiplicity roots of h' do not matter).
/// Segments whose Bernstein bound max_i b_i ≥ h cannot beat the best value so far are skipped.
/// Where a derivative jumps at a breakpoint both one-sided limits count. Ties go to the earliest
/// time. An empty trajectory gives {0, 0}.
///
/// Throws InvalidInput if order is outside 0..7 or t0, t1 is NaN or t1 < t0.
[[nodiscard]] inline NormMaximum max_norm(const PiecewisePolynomial& trajectory, int order,
                                          double t0, double t1) {
  if (order < 0 || order > PiecewisePolynomial::kMaxDerivative)
    throw InvalidInput("order must be in 0..7, got " + std::to_string(order));
  if (std::isnan(t0) || std::isnan(t1))
    throw InvalidInput(std::isnan(t0) ? "t0 is NaN" : "t1 is NaN");
  if (t1 < t0)
    throw InvalidInput("t1 (" + std::to_string(t1) + ") must be >= t0 (" + std::to_string(t0) +
                       ")");
  if (trajectory.empty()) return {};
  const double duration = trajectory.duration();
  t0 = std::clamp(t0, 0.0, duration);
  t1 = std::clamp(t1, 0.0, duration);
  const int first = trajectory.segment_index(t0);
  int last = trajectory.segment_index(t1);
  if (last > first && t1 <= trajectory.segment_start(last)) --last;  // t1 on a breakpoint

  // The piece [lo, hi] of segment i inside [t0, t1], global and normalised.
  struct Piece {
    double start, end, u_lo, u_hi;
  };
  const auto piece = [&](int i) {
    const double ti = trajectory.segment_start(i), duration_i = trajectory.segment_duration(i);
    const double start = std::max(t0, ti);
    const double end =
        i + 1 < trajectory.segment_count() ? std::min(t1, trajectory.segment_start(i + 1)) : t1;
    return Piece{start, end, std::clamp((start - ti) / duration_i, 0.0, 1.0),
                 end >= ti + duration_i ? 1.0 : std::clamp((end - ti) / duration_i, 0.0, 1.0)};
  };

  // Pass 1: the ends of every piece, in time order (cheap, and a lower bound for the pruning).
  NormMaximum best{-1.0, t0};
  for (int i = first; i <= last; ++i) {
    const detail::SegmentDerivative d(trajectory, i, order);
    const Piece p = piece(i);
    const double at_start = d.norm(p.u_lo), at_end = d.norm(p.u_hi);
    if (at_start > best.value) best = {at_start, p.start};
    if (at_end > best.value) best = {at_end, p.end};
  }

  // Pass 2: interior critical points, where h' = 0, on pieces whose bound can beat the best.
  double h[detail::kSquaredNormSize], derivative[detail::kSquaredNormSize],
      roots[detail::kSquaredNormSize];
  double bernstein[detail::kSquaredNormSize], unit[detail::kSquaredNormSize];
  for (int i = first; i <= last; ++i) {
    const detail::SegmentDerivative d(trajectory, i, order);
    const Piece p = piece(i);
    if (d.count < 2 || !(p.u_hi > p.u_lo)) continue;  // constant p^(k), or a single point
    const int size = d.squared_norm(h);
    // Convex-hull property: h ≤ max_i b_i on the piece, b its Bernstein coefficients there.
    detail::to_unit_interval(h, size - 1, p.u_lo, p.u_hi - p.u_lo, unit);
    detail::bernstein_from_power(unit, size - 1, bernstein);
    const double bound = *std::max_element(bernstein, bernstein + size);
    if (std::sqrt(std::max(bound, 0.0)) * d.inverse_scale <= best.value) continue;
    for (int m = 0; m + 1 < size; ++m) derivative[m] = (m + 1) * h[m + 1];
    const int found = detail::real_roots_in(derivative, size - 1, p.u_lo, p.u_hi, roots);
    const double ti = trajectory.segment_start(i), duration_i = trajectory.segment_duration(i);
    for (int r = 0; r < found; ++r) {
      const double value = d.norm(roots[r]);
      if (value > best.value)
        best = {value, std::clamp(ti + roots[r] * duration_i, p.start, p.end)};
    }
  }
  best.value = std::max(best.value, 0.0);
  return best;
}

/// Exact maximum of ‖p^(order)‖ (order 1 = speed, 2 = acceleration, 3 = jerk) over [0, duration].
[[nodiscard]] inline NormMaximum max_norm(const PiecewisePolynomial& trajectory, int order) {
  return max_norm(trajectory, order, 0.0, trajectory.duration());
}

/// The trajectory with every segment time multiplied by factor k > 0: p_k(t) = p(t/k), so the
/// velocity is divided by k, the acceleration by k², the jerk by k³; positions, and hence the
/// waypoints, are the same at corresponding times. Coefficients c_j become c_j / k^j.
/// Throws InvalidInput unless factor is finite and > 0.
[[nodiscard]] inline PiecewisePolynomial scale_time(const PiecewisePolynomial& trajectory,
                                                    double factor) {
  if (!std::isfinite(factor) || factor <= 0.0)
    throw InvalidInput("factor must be finite and > 0, got " + std::to_string(factor));
  if (trajectory.empty()) return trajectory;
  const int count = trajectory.coefficient_count();
  std::vector<double> durations = trajectory.segment_durations();
  for (double& duration : durations) duration *= factor;
  double inverse_power[PiecewisePolynomial::kMaxCoefficients];  // k^(−j)
  inverse_power[0] = 1.0;
  for (int j = 1; j < count; ++j) inverse_power[j] = inverse_power[j - 1] / factor;
  std::vector<double> coefficients = trajectory.coefficients();
  for (std::size_t index = 0; index < coefficients.size(); ++index)
    coefficients[index] *= inverse_power[index % count];
  PiecewisePolynomial scaled(durations, count, std::move(coefficients));
  if (!trajectory.has_yaw()) return scaled;
  const int yaw_count = trajectory.yaw_coefficient_count();
  for (int j = count; j < yaw_count; ++j) inverse_power[j] = inverse_power[j - 1] / factor;
  std::vector<double> yaw = trajectory.yaw_coefficients();
  for (std::size_t index = 0; index < yaw.size(); ++index)
    yaw[index] *= inverse_power[index % yaw_count];
  return scaled.with_yaw(yaw_count, std::move(yaw));
}

namespace detail {
/// max(v/v_max, √(a/a_max), ∛(j/j_max)) for maxima v, a, j of ‖v‖, ‖a‖, ‖j‖ (j only counts when a
/// jerk limit is given): the time scale that brings those maxima onto the limits.
[[nodiscard]] inline double limit_ratio(const DynamicLimits& limits, double speed,
                                        double acceleration, double jerk) noexcept {
  double ratio = std::max(speed / limits.velocity, std::sqrt(acceleration / limits.acceleration));
  if (limits.jerk) ratio = std::max(ratio, std::cbrt(jerk / *limits.jerk));
  return ratio;
}
}  // namespace detail

/// The factor k for scale_time that makes the trajectory just respect the limits:
/// k = max(v/v_max, √(a/a_max), ∛(j/j_max)) with v, a, j the exact maxima of ‖v‖, ‖a‖, ‖j‖ (the
/// last only when a jerk limit is given). Since the maxima scale as k^(−1), k^(−2), k^(−3), the
/// scaled trajectory respects every limit and reaches at least one. k < 1 means the trajectory
/// could be flown faster; 0 means it never moves (any factor works). Throws InvalidInput naming the
/// limit unless each given limit is finite and > 0.
[[nodiscard]] inline double limit_time_scale(const PiecewisePolynomial& trajectory,
                                             const DynamicLimits& limits) {
  const auto check = [](double value, const char* name) {
    if (!std::isfinite(value) || value <= 0.0)
      throw InvalidInput(std::string("limits.") + name + " must be finite and > 0, got " +
                         std::to_string(value));
  };
  check(limits.velocity, "velocity");
  check(limits.acceleration, "acceleration");
  if (limits.jerk) check(*limits.jerk, "jerk");
  return detail::limit_ratio(limits, max_norm(trajectory, 1).value, max_norm(trajectory, 2).value,
                             limits.jerk ? max_norm(trajectory, 3).value : 0.0);
}

}  // namespace dyntraj
