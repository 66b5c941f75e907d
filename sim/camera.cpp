#include "camera.hpp"

#include <algorithm>
#include <cmath>

namespace dyntraj::race {

double camera_angle(const Eigen::Quaterniond& attitude, const Eigen::Vector3d& position,
                    const Eigen::Vector3d& target) {
  const Eigen::Vector3d axis = attitude.normalized() * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d to = target - position;
  // atan2 of |a × b| and a · b: accurate near 0 and π, where acos is not.
  return std::atan2(axis.cross(to).norm(), axis.dot(to));
}

bool camera_counts(const Gate& gate, const Eigen::Vector3d& centre, const Eigen::Vector3d& position,
                   double min_distance) {
  const Eigen::Vector3d to = centre - position;
  return gate.normal.dot(to) > 0.0 && to.norm() > min_distance;
}

bool CameraMetric::add(double t, const Eigen::Quaterniond& attitude,
                       const Eigen::Vector3d& position, const Gate& gate,
                       const Eigen::Vector3d& centre, double min_distance) {
  if (!camera_counts(gate, centre, position, min_distance)) return false;
  const double angle = camera_angle(attitude, position, centre);
  if (samples == 0 || angle > worst) {
    worst = angle;
    worst_time = t;
  }
  sum += angle;
  ++samples;
  return true;
}

}  // namespace dyntraj::race
