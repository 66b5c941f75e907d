#pragma once
/// A 3-D piecewise polynomial trajectory: the base trajectory every other part builds on.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "dyntraj/error.hpp"
#include "dyntraj/polynomial.hpp"
#include "dyntraj/state.hpp"

namespace dyntraj {

/// Segments i = 0..n−1 of durations T_i > 0 placed end to end from t = 0. On segment i each axis is
/// a polynomial in local time τ = t − t_i ∈ [0, T_i], coefficients in ascending powers of τ; so is
/// the heading ψ [rad] when one is attached (with_yaw; otherwise ψ ≡ 0).
///
/// Outside [0, duration] the trajectory is clamped: before 0 it returns the start state (all
/// derivatives at t = 0), after the end the final position with zero derivatives, so a controller
/// holding on past the end is told to stop. A NaN time counts as "before the start".
///
/// Invariant: breakpoints strictly increasing and finite; coefficients finite.
/// Thread-safety: an immutable value; const calls may run concurrently. `evaluate` is noexcept and
/// does not allocate.
class PiecewisePolynomial {
 public:
  /// Coefficient counts above this are refused (degree 15: far above the solver's 7).
  static constexpr int kMaxCoefficients = 16;
  /// Highest derivative order `evaluate(t, order)` supports.
  static constexpr int kMaxDerivative = 7;

  /// An empty trajectory: duration 0, evaluates to the zero state.
  PiecewisePolynomial() = default;

  /// `coefficients[(i·3 + axis)·coefficient_count + j]` is c_j of axis `axis` on segment i.
  /// Throws InvalidInput naming the bad field if a duration is not finite and positive, the
  /// coefficient count is outside 1..16, the vector has the wrong size or holds a non-finite value.
  PiecewisePolynomial(const std::vector<double>& segment_durations, int coefficient_count,
                      std::vector<double> coefficients)
      : coefficient_count_(coefficient_count), coefficients_(std::move(coefficients)) {
    if (segment_durations.empty()) throw InvalidInput("segment_durations is empty");
    if (coefficient_count < 1 || coefficient_count > kMaxCoefficients)
      throw InvalidInput("coefficient_count must be in 1..16, got " +
                         std::to_string(coefficient_count));
    const std::size_t expected = segment_durations.size() * 3 * coefficient_count;
    if (coefficients_.size() != expected)
      throw InvalidInput("coefficients has " + std::to_string(coefficients_.size()) +
                         " values, expected " + std::to_string(expected));
    breakpoints_.resize(segment_durations.size() + 1);
    breakpoints_[0] = 0.0;
    for (std::size_t i = 0; i < segment_durations.size(); ++i) {
      const double T = segment_durations[i];
      if (!std::isfinite(T) || T <= 0.0)
        throw InvalidInput("segment_durations[" + std::to_string(i) +
                           "] must be finite and > 0, got " + std::to_string(T));
      breakpoints_[i + 1] = breakpoints_[i] + T;
      if (!(breakpoints_[i + 1] > breakpoints_[i]) || !std::isfinite(breakpoints_[i + 1]))
        throw InvalidInput("segment_durations[" + std::to_string(i) +
                           "] is lost in round-off or overflows the total duration");
    }
    for (std::size_t k = 0; k < coefficients_.size(); ++k)
      if (!std::isfinite(coefficients_[k]))
        throw InvalidInput("coefficients[" + std::to_string(k) + "] is not finite");
    build_buckets();
  }

  [[nodiscard]] bool empty() const noexcept { return breakpoints_.size() < 2; }
  [[nodiscard]] int segment_count() const noexcept {
    return empty() ? 0 : static_cast<int>(breakpoints_.size()) - 1;
  }
  [[nodiscard]] int coefficient_count() const noexcept { return coefficient_count_; }
  /// Total duration Σ T_i [s].
  [[nodiscard]] double duration() const noexcept { return empty() ? 0.0 : breakpoints_.back(); }
  /// Global start time t_i of segment i [s].
  [[nodiscard]] double segment_start(int i) const noexcept { return breakpoints_[i]; }
  /// T_i [s].
  [[nodiscard]] double segment_duration(int i) const noexcept {
    return breakpoints_[i + 1] - breakpoints_[i];
  }
  [[nodiscard]] std::vector<double> segment_durations() const {
    std::vector<double> T(segment_count());
    for (int i = 0; i < segment_count(); ++i) T[i] = segment_duration(i);
    return T;
  }
  /// Pointer to the coefficient_count() ascending coefficients of one axis on one segment.
  [[nodiscard]] const double* coefficients(int segment, int axis) const noexcept {
    return coefficients_.data() + (segment * 3 + axis) * coefficient_count_;
  }
  [[nodiscard]] const std::vector<double>& coefficients() const noexcept { return coefficients_; }
  /// True when a heading ψ is attached (with_yaw).
  [[nodiscard]] bool has_yaw() const noexcept { return yaw_coefficient_count_ > 0; }
  /// Coefficients per segment of ψ (0 without heading).
  [[nodiscard]] int yaw_coefficient_count() const noexcept { return yaw_coefficient_count_; }
  /// Pointer to the yaw_coefficient_count() ascending coefficients of ψ on one segment.
  [[nodiscard]] const double* yaw_coefficients(int segment) const noexcept {
    return yaw_coefficients_.data() + segment * yaw_coefficient_count_;
  }
  [[nodiscard]] const std::vector<double>& yaw_coefficients() const noexcept {
    return yaw_coefficients_;
  }
  /// This trajectory with heading ψ: `coefficients[i·count + j]` is c_j of ψ on segment i [rad].
  /// Throws InvalidInput naming the field for a count outside 1..16, a wrong size or a non-finite
  /// value.
  [[nodiscard]] PiecewisePolynomial with_yaw(int count, std::vector<double> coefficients) const {
    if (empty()) throw InvalidInput("with_yaw: the trajectory is empty");
    if (count < 1 || count > kMaxCoefficients)
      throw InvalidInput("yaw coefficient count must be in 1..16, got " + std::to_string(count));
    if (coefficients.size() != static_cast<std::size_t>(segment_count()) * count)
      throw InvalidInput("yaw coefficients has " + std::to_string(coefficients.size()) +
                         " values, expected " + std::to_string(segment_count() * count));
    for (std::size_t k = 0; k < coefficients.size(); ++k)
      if (!std::isfinite(coefficients[k]))
        throw InvalidInput("yaw coefficients[" + std::to_string(k) + "] is not finite");
    PiecewisePolynomial out = *this;
    out.yaw_coefficient_count_ = count;
    out.yaw_coefficients_ = std::move(coefficients);
    return out;
  }
  /// This trajectory without heading.
  [[nodiscard]] PiecewisePolynomial without_yaw() const {
    PiecewisePolynomial out = *this;
    out.yaw_coefficient_count_ = 0;
    out.yaw_coefficients_.clear();
    return out;
  }

  [[nodiscard]] Polynomial polynomial(int segment, int axis) const {
    const double* c = coefficients(segment, axis);
    return Polynomial(std::vector<double>(c, c + coefficient_count_));
  }

  /// Index of the segment holding global time t (clamped to the first and last segment); a
  /// breakpoint belongs to the segment it starts. O(1) for t inside (0, duration): see locate.
  [[nodiscard]] int segment_index(double t) const noexcept {
    if (empty() || !(t > 0.0)) return 0;
    if (t >= duration()) return segment_count() - 1;
    return bucketed_index(t);
  }

  /// Derivative `order` (0..7) of the position at global time t, clamped as described above (the
  /// heading comes with evaluate(t)).
  [[nodiscard]] Eigen::Vector3d evaluate(double t, int order) const noexcept {
    Eigen::Vector3d r = Eigen::Vector3d::Zero();
    if (empty() || order < 0 || order > kMaxDerivative) return r;
    if (t > duration() && order > 0) return r;
    const auto [i, tau] = locate(t);
    for (int axis = 0; axis < 3; ++axis)
      r[axis] = detail::horner(coefficients(i, axis), coefficient_count_, tau, order);
    return r;
  }

  /// Position, velocity, acceleration, jerk, snap and ψ … ψ⃛ at global time t, clamped as
  /// described above.
  /// One Horner pass carries all five derivatives at once (r_k ← r_k·τ + r_{k−1}, then r_k·k!), the
  /// three axes side by side: no table lookups on the control loop's path.
  [[nodiscard]] State evaluate(double t) const noexcept {
    if (empty()) return State{};
    const auto [i, tau] = locate(t);
    State s = evaluate_segment(i, tau);
    if (t > duration()) {
      s.velocity = s.acceleration = s.jerk = s.snap = Eigen::Vector3d::Zero();
      s.yaw_rate = s.yaw_acceleration = s.yaw_jerk = 0.0;
    }
    return s;
  }

  /// A caller's own memory of the segment it evaluated last (one per control loop or thread; never
  /// shared between threads). Any value is safe: a hint is checked against this trajectory's own
  /// breakpoints before use, and a stale one only costs the table lookup.
  struct SegmentHint {
    int segment = 0;
    double start = 0.0;  ///< [s] that segment's start, so τ needs no breakpoint read
  };

  /// evaluate(t), same result, for a caller that samples nearby times in turn: the hinted segment
  /// is tried first and the hint updated, so monotone sampling skips the lookup.
  [[nodiscard]] State evaluate(double t, SegmentHint& hint) const noexcept {
    const int i = hint.segment;
    // τ comes from the hint; the check (predicted true in a control loop) runs beside the Horner
    // pass instead of before it.
    if (static_cast<unsigned>(i) < static_cast<unsigned>(segment_count()) &&
        breakpoints_[i] == hint.start && hint.start <= t && t < breakpoints_[i + 1]) [[likely]]
      return evaluate_segment(i, t - hint.start);
    if (!(t > 0.0) || t >= duration()) return evaluate(t);  // clamped (also NaN, empty)
    hint.segment = bucketed_index(t);
    hint.start = breakpoints_[hint.segment];
    return evaluate_segment(hint.segment, t - hint.start);
  }

  /// Position..snap and ψ … ψ⃛ on a known segment i (0 ≤ i < segment_count()) at local time τ [s],
  /// no lookup and no clamping (τ outside [0, T_i] extrapolates). The cost evaluate(t) adds is
  /// finding i.
  [[nodiscard]] State evaluate_segment(int i, double tau) const noexcept {
    double r[5][3] = {};
    const double* c = coefficients(i, 0);
    for (int j = coefficient_count_ - 1; j >= 0; --j)
      for (int axis = 0; axis < 3; ++axis) {
        for (int k = 4; k > 0; --k) r[k][axis] = r[k][axis] * tau + r[k - 1][axis];
        r[0][axis] = r[0][axis] * tau + c[axis * coefficient_count_ + j];
      }
    static constexpr double kFactorial[5] = {1.0, 1.0, 2.0, 6.0, 24.0};
    State s;
    for (int k = 0; k < 5; ++k)
      s.derivative(k) = kFactorial[k] * Eigen::Vector3d(r[k][0], r[k][1], r[k][2]);
    if (yaw_coefficient_count_ > 0) {
      const double* y = yaw_coefficients_.data() + i * yaw_coefficient_count_;
      double psi = 0.0, rate = 0.0, acceleration = 0.0, jerk = 0.0;
      for (int j = yaw_coefficient_count_ - 1; j >= 0; --j) {
        jerk = jerk * tau + acceleration;
        acceleration = acceleration * tau + rate;
        rate = rate * tau + psi;
        psi = psi * tau + y[j];
      }
      s.yaw = psi;
      s.yaw_rate = rate;
      s.yaw_acceleration = 2.0 * acceleration;
      s.yaw_jerk = 6.0 * jerk;
    }
    return s;
  }

  /// The piecewise polynomial of the derivative of the given order of the position (same segments,
  /// no heading).
  [[nodiscard]] PiecewisePolynomial derivative(int order) const {
    if (empty() || order <= 0) return without_yaw();
    const int count = std::max(1, coefficient_count_ - order);
    std::vector<double> d(segment_count() * 3 * count, 0.0);
    for (int i = 0; i < segment_count(); ++i)
      for (int axis = 0; axis < 3; ++axis)
        for (int j = order; j < coefficient_count_; ++j)
          d[(i * 3 + axis) * count + (j - order)] =
              coefficients(i, axis)[j] * detail::kFallingFactorial[j][order];
    return PiecewisePolynomial(segment_durations(), count, std::move(d));
  }

 private:
  struct Location {
    int segment;
    double tau;
  };
  /// Segment and local time for global t, clamped into [0, duration]; NaN maps to 0.
  [[nodiscard]] Location locate(double t) const noexcept {
    if (!(t > 0.0)) return {0, 0.0};
    if (t >= duration()) {
      const int last = segment_count() - 1;
      return {last, segment_duration(last)};
    }
    const int i = bucketed_index(t);
    return {i, t - breakpoints_[i]};
  }

  /// The segment holding t ∈ (0, duration). Time is cut into equal buckets, each shorter than the
  /// shortest segment when the table allows, so a bucket holds at most one breakpoint: one table
  /// read and a step past that breakpoint, then a test that is almost always true (rounding or a
  /// bucket with several breakpoints falls back to binary search). Same answer as std::upper_bound.
  [[nodiscard]] int bucketed_index(double t) const noexcept {
    const std::size_t b =
        std::min(static_cast<std::size_t>(t * bucket_rate_), bucket_first_.size() - 1);
    const double* bp = breakpoints_.data();
    int i = bucket_first_[b];
    // A branch, not a data dependency: predicted, the coefficient loads start from the table
    // entry without waiting for the breakpoint read (docs/benchmarks.md, segment lookup).
    if (bp[i + 1] <= t) [[unlikely]]
      ++i;
    if (bp[i] <= t && t < bp[i + 1]) [[likely]]  // bp[n] = duration > t: no end case
      return i;
    const auto it = std::upper_bound(breakpoints_.begin() + 1, breakpoints_.end() - 1, t);
    return static_cast<int>(it - (breakpoints_.begin() + 1));
  }

  /// Fills bucket_first_: bucket b covers [b, b + 1) / bucket_rate_ and holds the index of the
  /// segment its start falls in. Buckets: duration / shortest segment, between n and 4n.
  void build_buckets() {
    const int n = segment_count();
    double shortest = segment_duration(0);
    for (int i = 1; i < n; ++i) shortest = std::min(shortest, segment_duration(i));
    const double wanted = std::ceil(duration() / shortest);
    const std::size_t count = static_cast<std::size_t>(
        std::clamp(std::isfinite(wanted) ? wanted : 4.0 * n, 1.0 * n, 4.0 * n));
    bucket_rate_ = static_cast<double>(count) / duration();
    bucket_first_.resize(count);
    int i = 0;
    for (std::size_t b = 0; b < count; ++b) {
      const double start = static_cast<double>(b) / bucket_rate_;
      while (i + 1 < n && breakpoints_[i + 1] <= start) ++i;
      bucket_first_[b] = i;
    }
  }

  std::vector<double> breakpoints_;  ///< t_0 = 0 < t_1 < … < t_n = duration [s]
  int coefficient_count_ = 0;
  std::vector<double> coefficients_;
  int yaw_coefficient_count_ = 0;  ///< 0: no heading
  std::vector<double> yaw_coefficients_;
  std::vector<int> bucket_first_;  ///< segment holding each bucket's start (see bucketed_index)
  double bucket_rate_ = 0.0;       ///< buckets per second
};

}  // namespace dyntraj
