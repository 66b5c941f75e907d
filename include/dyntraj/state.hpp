#pragma once

#include <Eigen/Core>

namespace dyntraj {

/// The reference a controller samples at one instant.
struct State {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      ///< [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      ///< [m/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< [m/s²]
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();          ///< [m/s³]
  Eigen::Vector3d snap = Eigen::Vector3d::Zero();          ///< [m/s⁴]
  double yaw = 0.0;       ///< heading ψ about world z [rad], unwrapped (may leave [−π, π])
  double yaw_rate = 0.0;  ///< ψ̇ [rad/s]
  double yaw_acceleration = 0.0;  ///< ψ̈ [rad/s²]
  double yaw_jerk = 0.0;          ///< ψ⃛ [rad/s³]

  /// Derivative of the given order, 0 (position) to 4 (snap).
  [[nodiscard]] const Eigen::Vector3d& derivative(int order) const noexcept {
    switch (order) {
      case 0:
        return position;
      case 1:
        return velocity;
      case 2:
        return acceleration;
      case 3:
        return jerk;
      default:
        return snap;
    }
  }
  [[nodiscard]] Eigen::Vector3d& derivative(int order) noexcept {
    return const_cast<Eigen::Vector3d&>(static_cast<const State&>(*this).derivative(order));
  }
};

}  // namespace dyntraj
