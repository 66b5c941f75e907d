#pragma once
/// What DynamicTrajectory::evaluate reads: immutable compositions of a base and its modifiers.

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "dyntraj/modifier_set.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/state.hpp"

namespace dyntraj::detail {

/// F(t) = P(t − base_start) + Σ modifiers(t), live from `switch_time`.
struct Composition {
  double switch_time = 0.0;  ///< [s] live from here (until the next composition's switch)
  double base_start = 0.0;   ///< [s] the base's local time 0
  /// [s] The base's end or, if later, the end of the last modifier's window; after it F holds
  /// end_position at rest (before it the base, at rest past its own end, plus the modifiers).
  double end_time = 0.0;
  std::shared_ptr<const PiecewisePolynomial> base;
  /// Only the kind of options.modifier_kind is ever filled; the other costs one emptiness test.
  GaussianModifierSet modifiers;
  BumpModifierSet bumps;
  /// Modifiers of the heading ψ, same kinds: amplitude (Δψ, 0, 0) [rad]; ψ gains their x.
  GaussianModifierSet yaw_modifiers;
  BumpModifierSet yaw_bumps;
  Eigen::Vector3d end_position = Eigen::Vector3d::Zero();
  double end_yaw = 0.0;  ///< [rad] F's heading at end_time, held after it
  /// F(t); with a hint the base tries the hinted segment first (same result).
  [[nodiscard]] State evaluate(double t,
                               PiecewisePolynomial::SegmentHint* hint = nullptr) const noexcept;
  void refresh_end();  ///< after the base or its modifiers changed: end_time, end_position, end_yaw
};

/// The compositions in switch order, and a finite state to fall back on.
struct Snapshot {
  State hold;                             ///< before any trajectory, and the finite fallback
  std::vector<Composition> compositions;  ///< ascending switch_time
  [[nodiscard]] State evaluate(double t,
                               PiecewisePolynomial::SegmentHint* hint = nullptr) const noexcept;
};

}  // namespace dyntraj::detail
