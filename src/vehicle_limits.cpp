// Thrust range and body-rate bound without rotor drag (docs/vehicle-limits.md): per segment the
// polynomials c²(u), a_z(u) + g, ‖j(u)‖² and ψ̇(u) in normalised time, and their exact extrema.

#include "dyntraj/vehicle_limits.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <string>
#include <vector>

#include "dyntraj/detail/real_roots.hpp"
#include "dyntraj/error.hpp"

namespace dyntraj {
namespace {

constexpr int kSize = detail::kSquaredNormSize;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

double horner(const double* c, int count, double u) {
  double r = 0.0;
  for (int j = count - 1; j >= 0; --j) r = r * u + c[j];
  return r;
}

/// Exact min and max of Σ c_j u^j over [lo, hi], with where.
struct Range {
  double lo = 0.0, lo_u = 0.0, hi = 0.0, hi_u = 0.0;
};
Range polynomial_range(const double* c, int count, double lo, double hi) {
  Range r{horner(c, count, lo), lo, horner(c, count, lo), lo};
  const auto consider = [&](double u) {
    const double v = horner(c, count, u);
    if (v < r.lo) r = {v, u, r.hi, r.hi_u};
    if (v > r.hi) r = {r.lo, r.lo_u, v, u};
  };
  consider(hi);
  if (count < 3 || !(hi > lo)) return r;
  double derivative[kSize], roots[kSize];
  for (int m = 0; m + 1 < count; ++m) derivative[m] = (m + 1) * c[m + 1];
  const int found = detail::real_roots_in(derivative, count - 1, lo, hi, roots);
  for (int k = 0; k < found; ++k) consider(roots[k]);
  return r;
}

/// One segment's polynomials in u = τ/T, each with the factor that undoes the time scaling.
struct SegmentPolynomials {
  static constexpr int kCross = 2 * PiecewisePolynomial::kMaxCoefficients;
  double start = 0.0, duration = 1.0;
  int thrust_count = 0, lift_count = 0, cross_count = 0, yaw_count = 0;
  double thrust_squared[kSize] = {};                            ///< T⁴ c²
  double lift[PiecewisePolynomial::kMaxCoefficients] = {};      ///< T² (a_z + g)
  double cross[3][kCross] = {};                                 ///< T⁵ (j × (a + g e3))
  double yaw_rate[PiecewisePolynomial::kMaxCoefficients] = {};  ///< T ψ̇
  double inverse2 = 1.0, inverse3 = 1.0;                        ///< T^−2, T^−3

  SegmentPolynomials(const PiecewisePolynomial& p, int i, double gravity)
      : start(p.segment_start(i)), duration(p.segment_duration(i)) {
    detail::SegmentDerivative a(p, i, 2);
    inverse2 = a.inverse_scale;
    if (a.count == 0) a.count = 1;  // a ≡ 0: c ≡ g
    a.c[2][0] += gravity / inverse2;
    thrust_count = a.squared_norm(thrust_squared);
    lift_count = a.count;
    std::copy_n(a.c[2], a.count, lift);
    const detail::SegmentDerivative j(p, i, 3);
    inverse3 = j.inverse_scale;
    if (j.count > 0) {
      cross_count = j.count + a.count - 1;
      for (int k = 0; k < 3; ++k) {
        const int y = (k + 1) % 3, z = (k + 2) % 3;  // (j × α)_k = j_y α_z − j_z α_y
        for (int m = 0; m < j.count; ++m)
          for (int l = 0; l < a.count; ++l)
            cross[k][m + l] += j.c[y][m] * a.c[z][l] - j.c[z][m] * a.c[y][l];
      }
    }
    if (p.has_yaw()) {
      const double* c = p.yaw_coefficients(i);
      yaw_count = p.yaw_coefficient_count() - 1;
      double power = duration;  // T^(m+1)
      for (int m = 0; m < yaw_count; ++m, power *= duration)
        yaw_rate[m] = (m + 1) * c[m + 1] * power;
    }
  }

  [[nodiscard]] double thrust(double u) const {
    return std::sqrt(std::max(horner(thrust_squared, thrust_count, u), 0.0)) * inverse2;
  }
};

/// The pointwise bound on ‖Ω‖ from W ≥ ‖Ω_xy‖, N ≤ n_z = (a_z + g)/c and Y ≥ |ψ̇|
/// (docs/vehicle-limits.md): increasing in W and Y, decreasing in N ∈ (0, 1].
double rate_bound(double w, double n, double y) {
  if (!(n > 0.0) || !std::isfinite(w)) return kInfinity;
  n = std::min(n, 1.0);
  const double z = (y + w * std::sqrt(std::max(0.0, 1.0 - n * n))) / n;
  return std::sqrt(w * w + z * z);
}

/// The bound over u ∈ [lo, hi] from the exact extrema of each factor there:
/// W = max‖j × α‖ / min c² (‖j × α‖ ≤ √Σ_k max|(j × α)_k|²), N = min(a_z + g) / max c.
double interval_bound(const SegmentPolynomials& s, double lo, double hi) {
  const Range c2 = polynomial_range(s.thrust_squared, s.thrust_count, lo, hi);
  const double c_min = std::sqrt(std::max(c2.lo, 0.0)) * s.inverse2;
  const double c_max = std::sqrt(std::max(c2.hi, 0.0)) * s.inverse2;
  const double lift_min = polynomial_range(s.lift, s.lift_count, lo, hi).lo * s.inverse2;
  double cross = 0.0;
  for (int k = 0; k < 3 && s.cross_count > 0; ++k) {
    const Range x = polynomial_range(s.cross[k], s.cross_count, lo, hi);
    const double m = std::max(std::abs(x.lo), std::abs(x.hi));
    cross += m * m;
  }
  double yaw = 0.0;
  if (s.yaw_count > 0) {
    const Range y = polynomial_range(s.yaw_rate, s.yaw_count, lo, hi);
    yaw = std::max(std::abs(y.lo), std::abs(y.hi)) / s.duration;
  }
  if (!(c_min > 0.0) || !(lift_min > 0.0)) return kInfinity;
  const double w = std::sqrt(cross) * s.inverse2 * s.inverse3 / (c_min * c_min);
  return rate_bound(w, lift_min / c_max, yaw);
}

/// The pointwise bound at u (W = ‖Ω_xy‖ exactly).
double point_bound(const SegmentPolynomials& s, double u) {
  const double c = s.thrust(u);
  const double lift = horner(s.lift, s.lift_count, u) * s.inverse2;
  double cross = 0.0;
  for (int k = 0; k < 3 && s.cross_count > 0; ++k) {
    const double x = horner(s.cross[k], s.cross_count, u);
    cross += x * x;
  }
  const double yaw =
      s.yaw_count > 0 ? std::abs(horner(s.yaw_rate, s.yaw_count, u)) / s.duration : 0.0;
  if (!(c > 0.0)) return kInfinity;
  return rate_bound(std::sqrt(cross) * s.inverse2 * s.inverse3 / (c * c), lift / c, yaw);
}

void check_interval(double gravity, double t0, double t1) {
  if (!(std::isfinite(gravity) && gravity > 0.0))
    throw InvalidInput("gravity must be finite and > 0, got " + std::to_string(gravity));
  if (std::isnan(t0) || std::isnan(t1))
    throw InvalidInput(std::isnan(t0) ? "t0 is NaN" : "t1 is NaN");
  if (t1 < t0) throw InvalidInput("t1 must be >= t0");
}

/// Calls f(segment, u_lo, u_hi) for each segment's part of [t0, t1] (a breakpoint t1 ends the
/// earlier segment; a single point t0 = t1 is one piece).
template <class F>
void for_each_piece(const PiecewisePolynomial& p, double t0, double t1, F&& f) {
  t0 = std::clamp(t0, 0.0, p.duration());
  t1 = std::clamp(t1, 0.0, p.duration());
  for (int i = 0; i < p.segment_count(); ++i) {
    const double ti = p.segment_start(i), T = p.segment_duration(i);
    const bool last = i + 1 == p.segment_count();
    const double end_i = last ? p.duration() : p.segment_start(i + 1);
    const double from = std::max(t0, ti), to = std::min(t1, end_i);
    if (to < from || (to == from && !(t0 == t1 && (from < end_i || last)))) continue;
    f(i, std::clamp((from - ti) / T, 0.0, 1.0),
      to >= end_i ? 1.0 : std::clamp((to - ti) / T, 0.0, 1.0));
    if (t0 == t1) return;
  }
}

}  // namespace

ThrustRange thrust_range(const PiecewisePolynomial& p, double gravity, double t0, double t1) {
  check_interval(gravity, t0, t1);
  ThrustRange r{kInfinity, 0.0, -kInfinity, 0.0};
  for_each_piece(p, t0, t1, [&](int i, double lo, double hi) {
    const SegmentPolynomials s(p, i, gravity);
    const Range c2 = polynomial_range(s.thrust_squared, s.thrust_count, lo, hi);
    const double c_min = std::sqrt(std::max(c2.lo, 0.0)) * s.inverse2;
    const double c_max = std::sqrt(std::max(c2.hi, 0.0)) * s.inverse2;
    if (c_min < r.min) r.min = c_min, r.min_time = s.start + c2.lo_u * s.duration;
    if (c_max > r.max) r.max = c_max, r.max_time = s.start + c2.hi_u * s.duration;
  });
  if (r.max < 0.0) return {gravity, 0.0, gravity, 0.0};
  return r;
}

ThrustRange thrust_range(const PiecewisePolynomial& p, double gravity) {
  return thrust_range(p, gravity, 0.0, p.duration());
}

BodyRateBound body_rate_bound(const PiecewisePolynomial& p, double gravity, double t0, double t1,
                              double tolerance) {
  check_interval(gravity, t0, t1);
  if (!(tolerance > 0.0 && tolerance < 1.0)) throw InvalidInput("tolerance must be in (0, 1)");
  struct Node {
    double upper;
    int segment;
    double lo, hi;
    bool operator<(const Node& other) const { return upper < other.upper; }
  };
  std::vector<SegmentPolynomials> segments;
  std::vector<int> index(static_cast<std::size_t>(std::max(p.segment_count(), 0)), -1);
  std::priority_queue<Node> open;
  BodyRateBound result;
  const auto see = [&](int k, double u) {
    const double value = point_bound(segments[k], u);
    if (value > result.lower || result.lower == 0.0) {
      result.lower = std::max(result.lower, value);
      result.time = segments[k].start + u * segments[k].duration;
    }
  };
  const auto push = [&](int k, double lo, double hi) {
    open.push({interval_bound(segments[k], lo, hi), k, lo, hi});
    see(k, 0.5 * (lo + hi));
  };
  for_each_piece(p, t0, t1, [&](int i, double lo, double hi) {
    index[i] = static_cast<int>(segments.size());
    segments.emplace_back(p, i, gravity);
    see(index[i], lo);
    see(index[i], hi);
    push(index[i], lo, hi);
  });
  constexpr int kBudget = 4096;  // interval evaluations
  for (int evaluations = 0; !open.empty(); ++evaluations) {
    const Node top = open.top();
    if (top.upper <= result.lower * (1.0 + tolerance) || evaluations >= kBudget ||
        top.hi - top.lo < 1e-12) {
      result.upper = std::max(top.upper, result.lower);
      return result;
    }
    open.pop();
    const double mid = 0.5 * (top.lo + top.hi);
    push(top.segment, top.lo, mid);
    push(top.segment, mid, top.hi);
  }
  return result;
}

BodyRateBound body_rate_bound(const PiecewisePolynomial& p, double gravity) {
  return body_rate_bound(p, gravity, 0.0, p.duration());
}

namespace detail {

void validate_vehicle_limits(const DynamicLimits& limits, std::string_view prefix) {
  const std::string head(prefix);
  const double g = limits.gravity;
  if (!(std::isfinite(g) && g > 0.0))
    throw InvalidInput(head + "gravity must be finite and > 0, got " + std::to_string(g));
  if (limits.thrust_min &&
      !(std::isfinite(*limits.thrust_min) && *limits.thrust_min >= 0.0 && *limits.thrust_min < g))
    throw InvalidInput(head + "thrust_min must be finite, >= 0 and < gravity (" +
                       std::to_string(g) + ": hover needs c = g), got " +
                       std::to_string(*limits.thrust_min));
  if (limits.thrust_max && !(std::isfinite(*limits.thrust_max) && *limits.thrust_max > g))
    throw InvalidInput(head + "thrust_max must be finite and > gravity (" + std::to_string(g) +
                       ": hover needs c = g), got " + std::to_string(*limits.thrust_max));
  if (limits.body_rate && !(std::isfinite(*limits.body_rate) && *limits.body_rate > 0.0))
    throw InvalidInput(head + "body_rate must be finite and > 0, got " +
                       std::to_string(*limits.body_rate));
}

double vehicle_limit_ratio(const PiecewisePolynomial& trajectory, const DynamicLimits& limits,
                           double t0, double t1) {
  double ratio = 0.0;
  if (limits.thrust_min || limits.thrust_max) {
    const ThrustRange c = thrust_range(trajectory, limits.gravity, t0, t1);
    if (limits.thrust_max) ratio = std::max(ratio, c.max / *limits.thrust_max);
    if (limits.thrust_min)
      ratio = std::max(ratio, c.min > 0.0 ? *limits.thrust_min / c.min : kInfinity);
  }
  if (limits.body_rate)
    ratio = std::max(ratio,
                     body_rate_bound(trajectory, limits.gravity, t0, t1).upper / *limits.body_rate);
  return ratio;
}

}  // namespace detail

}  // namespace dyntraj
