#pragma once
/// One Local Gaussian Modifier (LGM): LGM(t) = A·exp(−(t−µ)²/(2σ²)), the paper's correction that
/// moves a trajectory onto a waypoint that moved too late to regenerate the base trajectory.

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "dyntraj/detail/exp_nonpositive.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/state.hpp"

namespace dyntraj {

namespace detail {

/// d^k/dt^k exp(−x²/2) for k = 0..4 given x = (t − µ)/σ, g = exp(−x²/2) and 1/σ, in the Hermite
/// form (−1)^k He_k(x)·g/σ^k: the modifier's k-th derivative is A·weights[k]. GaussianModifierSet
/// computes x and g for a batch of modifiers at once and then calls this, GaussianModifier via
/// gaussian_weights: one place for the math, so both give the same bits.
[[nodiscard]] inline std::array<double, 5> gaussian_weights_from(double x, double g,
                                                                 double inverse_sigma) noexcept {
  const double x2 = x * x;
  const double s1 = inverse_sigma;
  const double s2 = s1 * inverse_sigma;
  const double s3 = s2 * inverse_sigma;
  const double s4 = s3 * inverse_sigma;
  return {g, -x * g * s1, (x2 - 1.0) * g * s2, -(x2 - 3.0) * x * g * s3,
          ((x2 - 6.0) * x2 + 3.0) * g * s4};
}

/// gaussian_weights_from at x = (t − µ)/σ (scalars first, so A is touched once per derivative).
[[nodiscard]] inline std::array<double, 5> gaussian_weights(double mu, double inverse_sigma,
                                                            double t) noexcept {
  const double x = (t - mu) * inverse_sigma;
  return gaussian_weights_from(x, exp_nonpositive(-0.5 * (x * x)), inverse_sigma);
}

/// Adds A·d^k/dt^k exp(−x²/2), x = (t − µ)/σ, for k = 0..4 to `out`.
inline void add_gaussian(const Eigen::Vector3d& amplitude, double mu, double inverse_sigma,
                         double t, State& out) noexcept {
  const std::array<double, 5> w = gaussian_weights(mu, inverse_sigma, t);
  for (int k = 0; k < 5; ++k) out.derivative(k) += amplitude * w[k];
}

}  // namespace detail

/// Plain data: A, µ, σ of one modifier. `evaluate` is the full (untruncated) Gaussian;
/// GaussianModifierSet sums modifiers only inside their window [µ − kWindowSigmas·σ, µ +
/// kWindowSigmas·σ]. A valid modifier has finite A and µ and finite σ > 0 (GaussianModifierSet::add
/// checks this).
struct GaussianModifier {
  Eigen::Vector3d amplitude = Eigen::Vector3d::Zero();  ///< A [m]
  double mu = 0.0;                                      ///< µ [s]
  double sigma = 1.0;                                   ///< σ [s]

  /// Half-width of the window in σ. With x = (t−µ)/σ the k-th derivative is
  /// A·(−1)^k He_k(x)·exp(−x²/2)/σ^k, so outside |x| ≥ W every derivative up to snap is below
  /// 1e-12·|A|/σ^k iff |He_k(x)|·exp(−x²/2) < 1e-12 for k = 0..4 and all |x| ≥ W. These
  /// functions decrease monotonically for |x| > 3; the largest crossing of 1e-12 is snap's
  /// (k = 4) at |x| ≈ 8.4975 (k = 0..3 cross at 7.43, 7.70, 7.97, 8.24). At 8.5:
  /// He_4 = 4789.56, exp(−36.125) = 2.05e-16, product 9.8e-13 < 1e-12.
  static constexpr double kWindowSigmas = 8.5;
  /// The paper's factor: σ = |t_mod − µ|/3.5, so LGM(t_mod) = A·exp(−3.5²/2) ≈ 0.22 %·A.
  static constexpr double kModificationSigmas = 3.5;

  /// The contribution A·g(t) and its derivatives up to snap, g = exp(−x²/2), x = (t−µ)/σ:
  /// d^k g/dt^k = (−1)^k He_k(x)·g/σ^k with the probabilists' Hermite polynomials
  /// He_0..He_4 = 1, x, x²−1, x³−3x, x⁴−6x²+3. The acceleration keeps the −1/σ² term
  /// (He_2 = x²−1) that the paper's code dropped: at t = µ it is −A/σ², not 0.
  [[nodiscard]] State evaluate(double t) const noexcept {
    State s;
    detail::add_gaussian(amplitude, mu, 1.0 / sigma, t, s);
    return s;
  }

  /// µ − kWindowSigmas·σ [s]: before it every derivative up to snap is below 1e-12·|A|/σ^k.
  [[nodiscard]] double window_start() const noexcept { return mu - kWindowSigmas * sigma; }
  /// µ + kWindowSigmas·σ [s].
  [[nodiscard]] double window_end() const noexcept { return mu + kWindowSigmas * sigma; }
  /// µ − kModificationSigmas·σ [s]: the modification time t_mod from which the paper's rule built
  /// this modifier (σ = (µ − t_mod)/3.5). GaussianModifierSet sorts by it: in flight, adds come in
  /// this order.
  [[nodiscard]] double switch_on_time() const noexcept { return mu - kModificationSigmas * sigma; }

  /// The paper's rule for waypoint w (trajectory time t_w) moved to w̃ at time t_mod:
  /// A = w̃ − F(t_w), µ = t_w, σ = |t_mod − µ|/3.5. `current_position_at_waypoint` is F(t_w)
  /// *including* the modifiers already applied, so base + existing + new passes w̃ exactly at t_w
  /// (g(µ) = 1) and several modifiers stack on one waypoint. Throws InvalidInput naming the field
  /// if an input is not finite, if t_mod == t_w (σ would be 0), or if t_mod is so close to t_w
  /// that |A|/σ⁴ would exceed detail::kMaxModifierPeak.
  [[nodiscard]] static GaussianModifier from_modification(
      const Eigen::Vector3d& current_position_at_waypoint, const Eigen::Vector3d& new_position,
      double waypoint_time, double modification_time);
};

namespace detail {

/// Largest peak magnitude of any derivative up to snap a modifier may have. max|He_k·g| ≤ 3, so a
/// valid modifier's contributions stay below 3e100 and sums of any practical count stay finite.
inline constexpr double kMaxModifierPeak = 1e100;

inline void check_finite(const Eigen::Vector3d& v, const std::string& name) {
  for (int axis = 0; axis < 3; ++axis)
    if (!std::isfinite(v[axis]))
      throw InvalidInput(name + "[" + std::to_string(axis) + "] is not finite");
}

inline void check_finite(double v, const std::string& name) {
  if (!std::isfinite(v)) throw InvalidInput(name + " is not finite");
}

/// check_modifier's full test, kept out of line: returns if the modifier is valid, otherwise
/// throws InvalidInput naming the field.
[[gnu::cold, gnu::noinline]] inline void check_modifier_fields(const GaussianModifier& m,
                                                               const char* name) {
  const bool amplitude_ok = m.amplitude.allFinite();
  const bool sigma_ok = std::isfinite(m.sigma) && m.sigma > 0.0;
  if (amplitude_ok && std::isfinite(m.mu) && sigma_ok && std::isfinite(m.window_start()) &&
      std::isfinite(m.window_end())) {
    const double inverse_sigma = 1.0 / m.sigma;
    const double scale =
        std::max(1.0, inverse_sigma * inverse_sigma * inverse_sigma * inverse_sigma);
    if (m.amplitude.cwiseAbs().maxCoeff() * scale <= kMaxModifierPeak) return;
    throw InvalidInput(std::string(name) +
                       ".sigma is too small for the amplitude (|A|/sigma^4 > 1e100)");
  }
  const std::string prefix(name);
  check_finite(m.amplitude, prefix + ".amplitude");
  check_finite(m.mu, prefix + ".mu");
  if (!sigma_ok)
    throw InvalidInput(prefix + ".sigma must be finite and > 0, got " + std::to_string(m.sigma));
  throw InvalidInput(prefix + ".mu ± window is not finite");
}

/// A sufficient condition for check_modifier_fields to accept, without a division: every field
/// and both window ends finite, σ ≥ 1e-20 (so σ⁴ is normal) and |A|_∞ ≤ (1 − 1e-12)·1e100·
/// min(1, σ⁴) (the factor covers the roundings of both forms).
[[nodiscard]] inline bool modifier_plainly_valid(const GaussianModifier& m) noexcept {
  constexpr double kPeak = kMaxModifierPeak * (1.0 - 1e-12);
  const Eigen::Vector3d& a = m.amplitude;
  // A sum is finite only if every term is (an infinity or NaN propagates; +inf − inf is NaN), and
  // s − s == 0 iff s is finite; so past that test the maximum below sees no NaN.
  const double sum = a.x() + a.y() + a.z() + m.mu + m.sigma + m.window_start() + m.window_end();
  const double sigma2 = m.sigma * m.sigma;
  const double sigma4 = sigma2 * sigma2;
  const double peak = kPeak * (sigma4 < 1.0 ? sigma4 : 1.0);  // ≤ 1e100·min(1, σ⁴)
  const double largest = std::max(std::abs(a.x()), std::max(std::abs(a.y()), std::abs(a.z())));
  return ((sum - sum) == 0.0) & (m.sigma >= 1e-20) & (largest <= peak);
}

/// Throws InvalidInput naming `name`.field unless A and µ are finite, σ is finite and > 0, the
/// window ends are finite, and |A|_∞·max(1, σ⁻⁴) ≤ kMaxModifierPeak (so evaluation never
/// overflows). Builds no string unless it throws, so a valid add() into reserved storage does not
/// allocate.
inline void check_modifier(const GaussianModifier& m, const char* name) {
  // One predictable branch on the fast, division-free test; anything it does not accept goes to
  // the full test, which alone decides, so the accepted set and the messages are the full test's.
  if (modifier_plainly_valid(m)) [[likely]]
    return;
  check_modifier_fields(m, name);
}

}  // namespace detail

inline GaussianModifier GaussianModifier::from_modification(
    const Eigen::Vector3d& current_position_at_waypoint, const Eigen::Vector3d& new_position,
    double waypoint_time, double modification_time) {
  detail::check_finite(current_position_at_waypoint, "current_position_at_waypoint");
  detail::check_finite(new_position, "new_position");
  detail::check_finite(waypoint_time, "waypoint_time");
  detail::check_finite(modification_time, "modification_time");
  if (modification_time == waypoint_time)
    throw InvalidInput("modification_time equals waypoint_time (sigma would be 0)");
  GaussianModifier m;
  m.amplitude = new_position - current_position_at_waypoint;
  m.mu = waypoint_time;
  m.sigma = std::abs(modification_time - waypoint_time) / kModificationSigmas;
  if (!m.amplitude.allFinite())
    throw InvalidInput("new_position - current_position_at_waypoint is not finite (overflow)");
  const double inverse_sigma = 1.0 / m.sigma;
  const double scale = std::max(1.0, inverse_sigma * inverse_sigma * inverse_sigma * inverse_sigma);
  if (!(m.amplitude.cwiseAbs().maxCoeff() * scale <= detail::kMaxModifierPeak))
    throw InvalidInput(
        "modification_time is too close to waypoint_time for this amplitude (sigma = " +
        std::to_string(m.sigma) + " s gives |A|/sigma^4 > 1e100)");
  detail::check_modifier(m, "modifier");  // backstop: the window ends µ ± Wσ must be finite too
  return m;
}

}  // namespace dyntraj
