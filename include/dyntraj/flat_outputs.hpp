#pragma once
/// Differential flatness of the quadrotor: the attitude, collective thrust, body rates and body
/// angular accelerations that fly a State exactly (conventions and derivation:
/// docs/flat-outputs.md).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dyntraj/state.hpp"

namespace dyntraj {

/// The vehicle constants of the translational model (world z up, R body → world):
///   a = c·R e3 − g e3 − R D Rᵀ v,  D = diag(rotor_drag).
struct VehicleModel {
  double gravity = 9.81;  ///< g [m/s²], finite and > 0, acting along −z
  /// Linear rotor drag per body axis (d_x, d_y, d_z) [1/s], each finite and ≥ 0: the drag
  /// acceleration is −R D Rᵀ v; equal entries d give the isotropic −d·v.
  Eigen::Vector3d rotor_drag = Eigen::Vector3d::Zero();
};

/// Which construction of the attitude produced a FlatOutputs (docs/flat-outputs.md).
enum class FlatRegime {
  regular,  ///< R = Rz(ψ)·Ry(θ)·Rx(φ), body x ⊥ y_c = (−sin ψ, cos ψ, 0); |φ| < π/2 if d_x = d_y
  /// Thrust axis within ~1e-3 rad of ±y_c (roll ±π/2): body y ⊥ x_c = (cos ψ, sin ψ, 0) instead.
  heading_fallback,
  /// ‖a + g e3 + d_{x,y} v‖ < 1e-6 g (free fall), or no well-conditioned construction (unequal
  /// drag only): R = Rz(ψ), Ω = (0, 0, ψ̇), Ω̇ = (0, 0, ψ̈), c and ċ still by their formulas.
  thrust_degenerate
};

/// The inputs that fly a State, every vector finite for finite input.
struct FlatOutputs {
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  ///< R, body → world, unit norm
  /// c = f/m [m/s²] along body z: c = e3ᵀRᵀ(a + g e3 + R D Rᵀ v); without drag ≥ 0, except
  /// |c| < 1e-6 g when thrust_degenerate.
  double collective_thrust = 0.0;
  double collective_thrust_rate = 0.0;                  ///< ċ [m/s³]
  Eigen::Vector3d body_rate = Eigen::Vector3d::Zero();  ///< Ω [rad/s], Ṙ = R Ω̂
  Eigen::Vector3d body_angular_acceleration = Eigen::Vector3d::Zero();  ///< Ω̇ [rad/s²], body
  FlatRegime regime = FlatRegime::regular;                              ///< how R was built
};

/// The flat map: attitude and inputs of `state` (acceleration, jerk, snap, yaw and its two
/// derivatives; velocity for the drag) under `model`. Does not allocate unless it throws
/// InvalidInput naming the field when a State field is not finite ("state.jerk[2] is not
/// finite"), gravity is not finite and > 0, or a drag coefficient is not finite and ≥ 0.
[[nodiscard]] FlatOutputs flat_outputs(const State& state, const VehicleModel& model = {});

/// The attitude flat_outputs gives without drag when a + g e3 is along `thrust_axis`: body z along
/// thrust_axis (any length), heading `yaw` [rad] by the same convention and regimes; Rz(yaw) when
/// thrust_axis is zero or not finite (a non-finite yaw counts as 0). Columns x_b, y_b, z_b.
[[nodiscard]] Eigen::Matrix3d heading_attitude(const Eigen::Vector3d& thrust_axis,
                                               double yaw) noexcept;

}  // namespace dyntraj
