#pragma once
/// Shared fixtures of the DynamicTrajectory tests: a six-gate course from rest, flying the
/// simulated clock in control-loop steps, and looking up waypoints, their times and everything
/// observable about the reference.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <vector>

#include "dyntraj/dyntraj.hpp"

namespace dyntraj::test {

/// At rest at (0, 0, 1).
inline State start_state() {
  State s;
  s.position = Eigen::Vector3d(0, 0, 1);
  return s;
}

/// Six waypoints, ids 1–6, 5 m apart in x with turns in y and z.
inline std::vector<Waypoint> course() {
  const double p[][3] = {{5, 0, 1}, {10, 3, 1}, {15, 0, 2}, {20, -3, 1}, {25, 0, 1}, {30, 2, 1.5}};
  std::vector<Waypoint> w;
  for (int i = 0; i < 6; ++i) w.push_back({i + 1, Eigen::Vector3d(p[i][0], p[i][1], p[i][2])});
  return w;
}

/// Advances the simulated clock in control-loop steps, as a flight would.
inline void fly_to(DynamicTrajectory& traj, double t, double dt = 0.01) {
  for (double now = traj.now(); now < t; now = std::min(t, now + dt)) {
    traj.set_time(std::min(t, now + dt));
    (void)traj.evaluate(std::min(t, now + dt));
  }
}

/// The time at which the reference reaches waypoint `id` (a test failure and NaN if it has none).
inline double time_of(DynamicTrajectory& traj, WaypointId id) {
  for (const WaypointTime& w : traj.waypoint_times())
    if (w.id == id) return w.time;
  ADD_FAILURE() << "waypoint " << id << " has no time";
  return std::numeric_limits<double>::quiet_NaN();
}

/// The target position of active waypoint `id` (a test failure and NaN if it is not active).
inline Eigen::Vector3d target_of(DynamicTrajectory& traj, WaypointId id) {
  for (const Waypoint& w : traj.waypoints())
    if (w.id == id) return w.position;
  ADD_FAILURE() << "waypoint " << id << " is not active";
  return Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
}

/// Everything observable about the reference and its waypoints: samples of F up to snap and of
/// its heading over 0–20 s, the targets and their times.
inline std::vector<double> fingerprint(DynamicTrajectory& traj) {
  std::vector<double> f;
  for (int k = 0; k <= 400; ++k) {
    const State s = traj.preview(0.05 * k);
    for (int order = 0; order <= 4; ++order)
      for (int axis = 0; axis < 3; ++axis) f.push_back(s.derivative(order)[axis]);
    f.insert(f.end(), {s.yaw, s.yaw_rate, s.yaw_acceleration, s.yaw_jerk});
  }
  for (const Waypoint& w : traj.waypoints()) {
    f.push_back(static_cast<double>(w.id));
    for (int axis = 0; axis < 3; ++axis) f.push_back(w.position[axis]);
    f.push_back(w.yaw.value_or(-1e300));
  }
  for (const WaypointTime& w : traj.waypoint_times()) f.push_back(w.time);
  return f;
}

inline bool bitwise_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace dyntraj::test
