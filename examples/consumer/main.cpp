// Solves a small minimum-snap problem with an installed dyntraj. Exits nonzero if the trajectory
// misses a waypoint or the installed headers and library disagree on the version.
#include <cstdio>
#include <cstring>
#include <dyntraj/dyntraj.hpp>
#include <vector>

int main() {
  const std::vector<dyntraj::Waypoint> waypoints = {
      {.id = 0, .position = {0.0, 0.0, 1.0}, .velocity = Eigen::Vector3d::Zero()},
      {.id = 1, .position = {3.0, 1.0, 1.5}},
      {.id = 2, .position = {6.0, -1.0, 2.0}},
      {.id = 3, .position = {9.0, 0.0, 1.0}, .velocity = Eigen::Vector3d::Zero()},
  };
  const std::vector<double> segment_times = {1.5, 1.0, 1.5};
  const auto result =
      dyntraj::solve_minimum_derivative(waypoints, segment_times, dyntraj::Minimize::snap);

  std::printf("dyntraj %s (headers %s)\n", dyntraj::library_version(), dyntraj::kVersion);
  int failures = std::strcmp(dyntraj::library_version(), dyntraj::kVersion) != 0 ? 1 : 0;
  double t = 0.0;
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const double miss = (result.trajectory.evaluate(t).position - waypoints[i].position).norm();
    std::printf("waypoint %zu at t = %.2f s: missed by %.3g m\n", i, t, miss);
    if (!(miss < 1e-9)) ++failures;
    if (i < segment_times.size()) t += segment_times[i];
  }
  return failures == 0 ? 0 : 1;
}
