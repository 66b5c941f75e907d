#pragma once
/// The simulated quadrotor: a rigid body driven by a collective thrust and a body moment.

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace dyntraj::race {

/// Physical parameters (z up, gravity along −z). Defaults: a 1 kg racing quadrotor with
/// thrust-to-weight 4.
struct QuadrotorParams {
  double mass = 1.0;                                                  ///< [kg]
  Eigen::Vector3d inertia = Eigen::Vector3d(0.0045, 0.0045, 0.0080);  ///< diagonal of J [kg m²]
  double gravity = 9.81;                                              ///< [m/s²]
  double thrust_to_weight = 4.0;       ///< f_max = thrust_to_weight · m · g
  double min_thrust_to_weight = 0.05;  ///< f_min (rotors never stop) as a fraction of m·g
  double thrust_time_constant = 0.02;  ///< τ of the first-order lag f' = (f_cmd − f)/τ [s]
  double drag = 0.1;                   ///< linear drag: F = −drag · m · v [1/s]
  Eigen::Vector3d max_body_rate = Eigen::Vector3d(12.0, 12.0, 4.0);  ///< |Ω_i| ≤ this [rad/s]
  Eigen::Vector3d max_moment = Eigen::Vector3d(0.6, 0.6, 0.15);      ///< |M_i| ≤ this [N m]

  [[nodiscard]] double max_thrust() const noexcept { return thrust_to_weight * mass * gravity; }
  [[nodiscard]] double min_thrust() const noexcept { return min_thrust_to_weight * mass * gravity; }
};

/// Full state of the rigid body plus the rotors' actual collective thrust.
struct VehicleState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();            ///< [m], world
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();            ///< [m/s], world
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  ///< body → world
  Eigen::Vector3d body_rate = Eigen::Vector3d::Zero();           ///< Ω [rad/s], body
  double thrust = 0.0;                                           ///< actual collective thrust f [N]
};

/// What the controller asks for: collective thrust along the body z axis and the body moment.
struct VehicleCommand {
  double thrust = 0.0;                               ///< [N], clamped to [f_min, f_max]
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();  ///< [N m], body, clamped per axis
};

/// Quadrotor rigid body, integrated with classical RK4:
///   ṗ = v,  m v̇ = f R e3 − m g e3 − drag·m·v,  q̇ = ½ q ⊗ (0, Ω),  J Ω̇ = M − Ω × JΩ,
///   ḟ = (f_cmd − f)/τ.
/// The thrust command is clamped to [f_min, f_max] and the moment per axis; after each step the
/// quaternion is renormalised and the body rates are clamped to max_body_rate (the rate limits of
/// the vehicle's inner loop). Stateless apart from the parameters: the state is passed in.
class Quadrotor {
 public:
  explicit Quadrotor(QuadrotorParams params = {}) : params_(params) {}
  [[nodiscard]] const QuadrotorParams& params() const noexcept { return params_; }

  /// A state hovering at `position` (thrust already at m·g).
  [[nodiscard]] VehicleState hover_state(const Eigen::Vector3d& position) const;
  /// The state after `dt` seconds with the command held constant.
  [[nodiscard]] VehicleState step(const VehicleState& state, const VehicleCommand& command,
                                  double dt) const;
  /// The command as the actuators apply it (clamped).
  [[nodiscard]] VehicleCommand saturate(const VehicleCommand& command) const;
  /// Linear acceleration of `state` [m/s²] (with its current thrust).
  [[nodiscard]] Eigen::Vector3d acceleration(const VehicleState& state) const;

 private:
  QuadrotorParams params_;
};

}  // namespace dyntraj::race
