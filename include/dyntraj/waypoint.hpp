#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>

namespace dyntraj {

using WaypointId = std::int64_t;

/// A point the trajectory must pass. The position is always fixed; each derivative given is fixed
/// too, each one left empty is free (chosen by the optimiser, also at the two ends).
struct Waypoint {
  WaypointId id = 0;  ///< caller's name for it (unique where it matters)
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< [m]
  std::optional<Eigen::Vector3d> velocity;             ///< [m/s]
  std::optional<Eigen::Vector3d> acceleration;         ///< [m/s²]
  std::optional<Eigen::Vector3d> jerk;                 ///< [m/s³]
  std::optional<double> yaw;               ///< heading ψ [rad]; free (interpolated) when empty
  std::optional<double> yaw_rate;          ///< ψ̇ [rad/s]; only with a yaw
  std::optional<double> yaw_acceleration;  ///< ψ̈ [rad/s²]; only with a yaw
  std::optional<double> yaw_jerk;          ///< ψ⃛ [rad/s³]; only with a yaw

  /// The fixed derivative of order 1..3, or nullptr when that order is free.
  [[nodiscard]] const Eigen::Vector3d* fixed_derivative(int order) const noexcept {
    const std::optional<Eigen::Vector3d>* d = order == 1   ? &velocity
                                              : order == 2 ? &acceleration
                                              : order == 3 ? &jerk
                                                           : nullptr;
    return d != nullptr && d->has_value() ? &**d : nullptr;
  }
};

}  // namespace dyntraj
