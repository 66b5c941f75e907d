#pragma once
/// Geometric tracking control on SE(3) (T. Lee, M. Leok, N. H. McClamroch, "Geometric tracking
/// control of a quadrotor UAV on SE(3)", CDC 2010), in a z-up world frame.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "dyntraj/flat_outputs.hpp"
#include "dyntraj/state.hpp"
#include "vehicle.hpp"

namespace dyntraj::race {

/// What the controller tracks at one instant: a sample of DynamicTrajectory::evaluate. Position,
/// velocity and acceleration feed the feedback law; jerk, snap and yaw ψ_d, ψ̇_d, ψ̈_d the flat
/// feed-forward (R_d heading, Ω_d, Ω̇_d).
using ControlReference = State;

/// Gains as natural frequencies and damping, so they scale with mass and inertia:
/// k_x = m ω_p², k_v = 2 ζ_p m ω_p, k_R = J ω_R², k_Ω = 2 ζ_R J ω_R (per axis).
struct ControllerGains {
  double position_frequency = 6.0;   ///< ω_p [rad/s]
  double position_damping = 0.8;     ///< ζ_p
  double attitude_frequency = 30.0;  ///< ω_R [rad/s]
  double attitude_damping = 0.8;     ///< ζ_R
  /// Feed-forward of the model's linear drag (m·drag·v): an addition to the paper's controller.
  bool drag_compensation = true;
  /// ‖b3d‖ tilt from vertical is limited to this [rad] (keeps f > 0 meaningful).
  double max_tilt = 1.3;
};

/// Diagnostics of one control step.
struct ControlOutput {
  VehicleCommand command;
  Eigen::Matrix3d desired_attitude = Eigen::Matrix3d::Identity();  ///< R_d
  Eigen::Vector3d attitude_error = Eigen::Vector3d::Zero();        ///< e_R
  Eigen::Vector3d position_error = Eigen::Vector3d::Zero();        ///< e_x
};

/// The paper's controller:
///   f = (−k_x e_x − k_v e_v + m g e3 + m ẍ_d) · R e3,
///   M = −k_R e_R − k_Ω e_Ω + Ω × JΩ − J (Ω̂ Rᵀ R_d Ω_d − Rᵀ R_d Ω̇_d),
/// with b3d along the desired force and R_d = heading_attitude(b3d, ψ_d) (ZYX heading),
/// e_R = ½ (R_dᵀ R − Rᵀ R_d)^∨, e_Ω = Ω − Rᵀ R_d Ω_d. Ω_d and Ω̇_d are the reference's flat
/// outputs (flat_outputs: from acceleration, jerk, snap and ψ_d, ψ̇_d, ψ̈_d; with the model's drag
/// when drag_compensation is on), taken in the desired body frame and clamped per axis to
/// max_body_rate and max_moment/J: beyond those the reference cannot be flown, and an unclamped
/// feed-forward would take the moment limits' room from the feedback. Throws InvalidInput for a
/// non-finite reference. Stateless and const: the same inputs give the same command.
class GeometricController {
 public:
  GeometricController(QuadrotorParams params, ControllerGains gains = {});
  [[nodiscard]] ControlOutput compute(const VehicleState& state,
                                      const ControlReference& reference) const;
  [[nodiscard]] const ControllerGains& gains() const noexcept { return gains_; }

 private:
  QuadrotorParams params_;
  ControllerGains gains_;
  VehicleModel model_;  ///< the flat map's view of params_ (gravity, drag when compensated)
  Eigen::Vector3d max_angular_acceleration_;  ///< max_moment/J per axis [rad/s²]
  double k_x_, k_v_;
  Eigen::Vector3d k_R_, k_Omega_;
};

/// x̂ ∈ so(3) for x ∈ R³, and its inverse.
[[nodiscard]] Eigen::Matrix3d hat(const Eigen::Vector3d& x);
[[nodiscard]] Eigen::Vector3d vee(const Eigen::Matrix3d& m);

}  // namespace dyntraj::race
