// 01 — Minimum snap through a few 3-D waypoints, with fixed segment times.
//
// The quadrotor starts and stops at rest; the waypoints in between fix only their positions, so
// the solver chooses their velocities, accelerations and jerks. Prints a few samples.
#include <cstdio>
#include <dyntraj/dyntraj.hpp>
#include <vector>

int main() {
  const Eigen::Vector3d rest = Eigen::Vector3d::Zero();
  const std::vector<dyntraj::Waypoint> waypoints = {
      {.id = 0, .position = {0.0, 0.0, 1.0}, .velocity = rest, .acceleration = rest, .jerk = rest},
      {.id = 1, .position = {4.0, 2.0, 1.0}},
      {.id = 2, .position = {8.0, 0.0, 2.0}},
      {.id = 3, .position = {8.0, -4.0, 1.5}, .velocity = rest, .acceleration = rest, .jerk = rest},
  };
  const std::vector<double> segment_times = {2.0, 1.5, 2.0};  // [s]

  const dyntraj::MinimumDerivativeResult result =
      dyntraj::solve_minimum_derivative(waypoints, segment_times, dyntraj::Minimize::snap);
  const dyntraj::PiecewisePolynomial& trajectory = result.trajectory;

  std::printf("duration %.2f s, snap cost %.4g\n", trajectory.duration(), result.cost);
  std::printf("%6s %8s %8s %8s %10s\n", "t [s]", "x [m]", "y [m]", "z [m]", "|v| [m/s]");
  for (double t = 0.0; t <= trajectory.duration() + 1e-9; t += 0.5) {
    const dyntraj::State s = trajectory.evaluate(t);
    std::printf("%6.2f %8.3f %8.3f %8.3f %10.3f\n", t, s.position.x(), s.position.y(),
                s.position.z(), s.velocity.norm());
  }
  return 0;
}
