#pragma once
/// A compactly supported modifier: A·b(t) with b = 1 at µ and b ≡ 0 outside (start, end), every
/// derivative up to snap continuous everywhere. The smooth replacement of the paper's Gaussian.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#if (defined(__x86_64__) || defined(_M_X64)) && !defined(DYNTRAJ_NO_SSE2)
#include <emmintrin.h>
#endif

#include "dyntraj/error.hpp"
#include "dyntraj/gaussian_modifier.hpp"  // detail::check_finite, detail::kMaxModifierPeak
#include "dyntraj/state.hpp"

namespace dyntraj {

namespace detail {

/// The shape of one side, b(u) for u ∈ [0, 1] (u = 0 at µ, u = 1 at the window end):
///   b(u) = (1 − u)⁵·(1 + 5u + 15u² + 35u³ + 70u⁴ + u⁵·r(u)),  r(u) = −695 + 3503u − 6316u² +
///   4182u³,
/// i.e. the C⁴ smoothstep b₉ = 1 − (126u⁵ − 420u⁶ + 540u⁷ − 315u⁸ + 70u⁹) plus v⁵·r(u), v = u(1 −
/// u). Any r keeps b(0) = 1, b(1) = 0 and derivatives 1..4 zero at both ends (v⁵ is flat to order 4
/// there); this r (integer coefficients, degree 13 in all) minimises the peak |b''| with the
/// contact constant b(u)/(1 − u)⁵ → 800 at u → 1 (so 1e-3 of a width after the switch-on the
/// bump is 8e-13·|A|): peak |b''| 6.096 against 9.372 for b₉ (the lowest over degree-13
/// polynomials of this form with that contact constant, to ~0.1 %; bang-bang would give 4). It
/// also lowers the peak speed (2.145 against 2.461) and jerk (65.37 against 78.75); the snap
/// is higher (1174 against 622.5). b is within [−2e-11, 1] (not exactly monotone: |b'| ≤ 1.4e-10
/// where it rises). Ascending coefficients in u (for Taylor shifts), exact in double.
inline constexpr double kBumpShape[14] = {1.0,      0.0,      0.0,      0.0,     0.0,
                                          -821.0,   7398.0,   -31321.0, 78057.0, -122645.0,
                                          123190.0, -76903.0, 27226.0,  -4182.0};
inline constexpr int kBumpCoefficients = 14;

/// d^k/dt^k b(u(t)) for k = 0..4 (the bump's k-th derivative is A·weights[k]), u = (µ − t)/w_b
/// before µ and (t − µ)/w_a after, all zero unless start < t < end. With v = u(1 − u),
/// w = 1 − 2u and p(u) = −4105 + 27968u − 82745u² + 109248u³ − 54366u⁴ the derivatives in u
/// factor as
///   b' = v⁴p,  b'' = v³q₂,  b''' = v²q₃,  b'''' = v(2w·q₃ + v·q₃'),
///   q₂ = 4w·p + v·p',  q₃ = 3w·q₂ + v·q₂'
/// so b(0) = 1 and b^(k)(0) = b^(k)(1) = 0 hold exactly in floating point (v = 0 there), and the
/// chain rule multiplies b^(k) by (du/dt)^k = (∓1/w)^k.
[[nodiscard]] inline std::array<double, 5> bump_weights(double mu, double start, double end,
                                                        double inverse_width_before,
                                                        double inverse_width_after,
                                                        double t) noexcept {
  if (!(t > start && t < end)) return {};  // exactly zero at and outside the ends (NaN included)
  const bool before = t < mu;
  const double rate = before ? -inverse_width_before : inverse_width_after;  // du/dt
  const double u =
      std::min(before ? (mu - t) * inverse_width_before : (t - mu) * inverse_width_after, 1.0);
  const double one_minus = 1.0 - u;
  const double om2 = one_minus * one_minus;
  const double v = u * one_minus;
  const double w = 1.0 - 2.0 * u;
  const double v2 = v * v;
  const double u2 = u * u;
  const double b0 = om2 * om2 * one_minus *
                    (1.0 + u * (5.0 + u * (15.0 + u * (35.0 + u * 70.0))) +
                     u2 * u2 * u * (-695.0 + u * (3503.0 + u * (-6316.0 + u * 4182.0))));
  // p and its derivatives in u
  const double p = -4105.0 + u * (27968.0 + u * (-82745.0 + u * (109248.0 + u * -54366.0)));
  const double p1 = 27968.0 + u * (-165490.0 + u * (327744.0 + u * -217464.0));
  const double p2 = -165490.0 + u * (655488.0 + u * -652392.0);
  const double p3 = 655488.0 + u * -1304784.0;
  const double q2 = 4.0 * w * p + v * p1;
  const double q2d = -8.0 * p + 5.0 * w * p1 + v * p2;
  const double q2dd = -18.0 * p1 + 6.0 * w * p2 + v * p3;
  const double q3 = 3.0 * w * q2 + v * q2d;
  const double q3d = -6.0 * q2 + 4.0 * w * q2d + v * q2dd;
  const double r2 = rate * rate;
  const double b1 = v2 * v2 * p * rate;
  const double b2 = v2 * v * q2 * r2;
  const double b3 = v2 * q3 * r2 * rate;
  const double b4 = v * (2.0 * w * q3 + v * q3d) * r2 * r2;
  return {b0, b1, b2, b3, b4};
}

/// {1/a, 1/b}, the same bits as two divisions, in one two-wide division where SSE2 is baseline
/// (a division occupies the divider for several cycles; an add into a BumpModifierSet needs both).
[[nodiscard]] inline std::array<double, 2> reciprocals(double a, double b) noexcept {
#if (defined(__x86_64__) || defined(_M_X64)) && !defined(DYNTRAJ_NO_SSE2)
  std::array<double, 2> result;
  _mm_storeu_pd(result.data(), _mm_div_pd(_mm_set1_pd(1.0), _mm_set_pd(b, a)));
  return result;
#else
  return {1.0 / a, 1.0 / b};
#endif
}

/// Adds A·d^k/dt^k b(u(t)) for k = 0..4 to `out` (nothing outside the window).
inline void add_bump(const Eigen::Vector3d& amplitude, double mu, double start, double end,
                     double inverse_width_before, double inverse_width_after, double t,
                     State& out) noexcept {
  if (!(t > start && t < end)) return;
  const std::array<double, 5> b =
      bump_weights(mu, start, end, inverse_width_before, inverse_width_after, t);
  for (int k = 0; k < 5; ++k) out.derivative(k) += amplitude * b[k];
}

}  // namespace detail

/// Plain data: amplitude A, centre µ and window (start, end) of one bump modifier,
/// M(t) = A·b(t), b(µ) = 1, b(t) = 0 for t ≤ start and t ≥ end.
///
/// Why this shape: each side is the degree-13 polynomial of detail::kBumpShape from 1 at µ to 0 at
/// the window end, flat to order 4 at *both* of its ends. So (1) a modifier started at t_mod =
/// start changes nothing up to snap at t_mod (the Gaussian jumps by e^(−6.125) ≈ 0.22 % of A
/// there), (2) it is exactly zero outside its window, so it cannot disturb waypoints outside it,
/// (3) the two sides are independent: the window after µ can be widened (to respect limits)
/// without breaking continuity at µ, and (4) velocity, acceleration, jerk and snap at the waypoint
/// itself are untouched (a waypoint's fixed derivatives survive). It is a polynomial of degree 13
/// between breakpoints start, µ, end, so F = base + bumps is piecewise polynomial and
/// feasibility.hpp's exact maxima apply. Per metre of A over a side of width w the peaks are
/// 2.145/w (speed), 6.096/w² (acceleration), 65.37/w³ (jerk), 1174/w⁴ (snap); the comparison with
/// the Gaussian and the shapes it replaced is in docs/dynamic-trajectory.md.
///
/// A valid modifier has finite A, start < µ < end, all finite, and |A|_∞·max(1, w⁻⁴) ≤
/// detail::kMaxModifierPeak for the narrower side w (BumpModifier::check and BasicModifierSet::add
/// check it).
struct BumpModifier {
  Eigen::Vector3d amplitude = Eigen::Vector3d::Zero();  ///< A [m]
  double mu = 0.0;                                      ///< µ, where M = A exactly [s]
  double start = -1.0;                                  ///< M ≡ 0 for t ≤ start (t_mod) [s]
  double end = 1.0;                                     ///< M ≡ 0 for t ≥ end [s]

  [[nodiscard]] double window_start() const noexcept { return start; }
  [[nodiscard]] double window_end() const noexcept { return end; }
  /// µ − start [s].
  [[nodiscard]] double width_before() const noexcept { return mu - start; }
  /// end − µ [s].
  [[nodiscard]] double width_after() const noexcept { return end - mu; }

  /// A·b(t) and its derivatives up to snap (zero outside (start, end)).
  [[nodiscard]] State evaluate(double t) const noexcept {
    State s;
    detail::add_bump(amplitude, mu, start, end, 1.0 / width_before(), 1.0 / width_after(), t, s);
    return s;
  }

  /// The modifier that moves waypoint w (trajectory time t_w) to w̃, decided at t_mod < t_w:
  /// A = w̃ − F(t_w) (F including the modifiers already there, so the sum passes w̃ at t_w),
  /// µ = t_w, start = t_mod (it switches on at t_mod with nothing to jump), end = t_w + width_after
  /// (width_after ≤ 0 means "as wide as before µ"). This alone keeps the *other* waypoints only if
  /// none lies inside (start, end); otherwise see bump_amplitudes.hpp. Throws InvalidInput naming
  /// the field for non-finite input, t_mod ≥ t_w, or a window too narrow for the amplitude.
  [[nodiscard]] static BumpModifier from_modification(
      const Eigen::Vector3d& current_position_at_waypoint, const Eigen::Vector3d& new_position,
      double waypoint_time, double modification_time, double width_after = 0.0);

  /// Throws InvalidInput naming `name`.field unless the modifier is valid (see the class doc).
  /// Builds no string unless it throws.
  static void check(const BumpModifier& m, const char* name);

  /// A sufficient condition for check to accept, without a division: every field finite, the
  /// narrower side w ≥ 1e-20 (so w⁴ is normal) and |A|_∞ ≤ (1 − 1e-12)·1e100·min(1, w⁴) (the
  /// factor covers both forms' roundings).
  [[nodiscard]] static bool plainly_valid(const BumpModifier& m) noexcept;
};

inline bool BumpModifier::plainly_valid(const BumpModifier& m) noexcept {
  constexpr double kPeak = detail::kMaxModifierPeak * (1.0 - 1e-12);
  const Eigen::Vector3d& a = m.amplitude;
  // A sum is finite only if every term is (an infinity or NaN propagates; +inf − inf is NaN), and
  // s − s == 0 iff s is finite; so past that test the maxima below see no NaN.
  const double sum = a.x() + a.y() + a.z() + m.mu + m.start + m.end;
  const double narrow = std::min(m.width_before(), m.width_after());  // ≥ 1e-20 ⇒ start < µ < end
  const double narrow2 = narrow * narrow;
  const double narrow4 = narrow2 * narrow2;
  const double peak = kPeak * (narrow4 < 1.0 ? narrow4 : 1.0);  // ≤ 1e100·min(1, w⁴)
  const double largest = std::max(std::abs(a.x()), std::max(std::abs(a.y()), std::abs(a.z())));
  return ((sum - sum) == 0.0) & (narrow >= 1e-20) & (largest <= peak);
}

namespace detail {

/// BumpModifier::check's full test, kept out of line: returns if the modifier is valid, otherwise
/// throws InvalidInput naming the field.
[[gnu::cold, gnu::noinline]] inline void check_bump_fields(const BumpModifier& m,
                                                           const char* name) {
  const bool finite = m.amplitude.allFinite() && std::isfinite(m.mu) && std::isfinite(m.start) &&
                      std::isfinite(m.end);
  if (finite && m.start < m.mu && m.mu < m.end) {
    const double narrow = std::min(m.width_before(), m.width_after());
    const double inverse = 1.0 / narrow;
    const double scale = std::max(1.0, inverse * inverse * inverse * inverse);
    if (narrow > 0.0 && std::isfinite(inverse) &&
        m.amplitude.cwiseAbs().maxCoeff() * scale <= detail::kMaxModifierPeak)
      return;
    throw InvalidInput(std::string(name) +
                       " window is too narrow for the amplitude (|A|/w^4 > 1e100)");
  }
  const std::string prefix(name);
  detail::check_finite(m.amplitude, prefix + ".amplitude");
  detail::check_finite(m.mu, prefix + ".mu");
  detail::check_finite(m.start, prefix + ".start");
  detail::check_finite(m.end, prefix + ".end");
  if (!(m.start < m.mu))
    throw InvalidInput(prefix + ".start must be < mu, got start " + std::to_string(m.start) +
                       ", mu " + std::to_string(m.mu));
  throw InvalidInput(prefix + ".end must be > mu, got end " + std::to_string(m.end) + ", mu " +
                     std::to_string(m.mu));
}

}  // namespace detail

inline void BumpModifier::check(const BumpModifier& m, const char* name) {
  // One predictable branch on the fast, division-free test; anything it does not accept goes to
  // the full test, which alone decides, so the accepted set and the messages are the full test's.
  if (plainly_valid(m)) [[likely]]
    return;
  detail::check_bump_fields(m, name);
}

inline BumpModifier BumpModifier::from_modification(
    const Eigen::Vector3d& current_position_at_waypoint, const Eigen::Vector3d& new_position,
    double waypoint_time, double modification_time, double width_after) {
  detail::check_finite(current_position_at_waypoint, "current_position_at_waypoint");
  detail::check_finite(new_position, "new_position");
  detail::check_finite(waypoint_time, "waypoint_time");
  detail::check_finite(modification_time, "modification_time");
  detail::check_finite(width_after, "width_after");
  if (!(modification_time < waypoint_time))
    throw InvalidInput(
        "modification_time must be < waypoint_time (the bump switches on at modification_time)");
  BumpModifier m;
  m.amplitude = new_position - current_position_at_waypoint;
  if (!m.amplitude.allFinite())
    throw InvalidInput("new_position - current_position_at_waypoint is not finite (overflow)");
  m.mu = waypoint_time;
  m.start = modification_time;
  m.end = waypoint_time + (width_after > 0.0 ? width_after : waypoint_time - modification_time);
  check(m, "modifier");
  return m;
}

}  // namespace dyntraj
