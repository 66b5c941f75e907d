#pragma once
/// The camera-to-gate angle: how far the forward camera (body x axis) looks away from the gate.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

#include "track.hpp"

namespace dyntraj::race {

/// [rad, 0..π] Angle between the body x axis of `attitude` (body → world) and the direction from
/// `position` to `target`; 0 when they coincide.
[[nodiscard]] double camera_angle(const Eigen::Quaterniond& attitude,
                                  const Eigen::Vector3d& position, const Eigen::Vector3d& target);

/// Whether a sample counts for the metric: the gate's centre is ahead (the vehicle is on the
/// approach side of its plane, normal·(centre − position) > 0) and farther than `min_distance` [m].
[[nodiscard]] bool camera_counts(const Gate& gate, const Eigen::Vector3d& centre,
                                 const Eigen::Vector3d& position, double min_distance);

/// Worst and mean camera angle over the samples that count.
struct CameraMetric {
  double worst = 0.0;       ///< [rad]
  double worst_time = 0.0;  ///< [s] when the worst was seen
  double sum = 0.0;         ///< [rad] of every counted angle
  std::int64_t samples = 0;

  /// Adds the angle at time `t` when the sample counts (camera_counts); returns whether it did.
  bool add(double t, const Eigen::Quaterniond& attitude, const Eigen::Vector3d& position,
           const Gate& gate, const Eigen::Vector3d& centre, double min_distance);
  [[nodiscard]] double mean() const noexcept {
    return samples > 0 ? sum / static_cast<double>(samples) : 0.0;
  }
};

}  // namespace dyntraj::race
