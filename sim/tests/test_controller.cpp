// Geometric SE(3) controller on the simulated quadrotor: step response and circle tracking.
#include <gtest/gtest.h>

#include <cmath>

#include "controller.hpp"
#include "vehicle.hpp"

namespace dyntraj::race {
namespace {

constexpr double kDt = 0.001;     // vehicle integration
constexpr int kControlEvery = 4;  // controller at 250 Hz

TEST(RaceController, ConvergesOnAPositionStep) {
  const Quadrotor quad;
  const GeometricController controller(quad.params());
  VehicleState s = quad.hover_state(Eigen::Vector3d::Zero());
  ControlReference ref;
  ref.position = {1.0, -2.0, 1.5};
  VehicleCommand command;
  double max_tilt = 0.0;
  for (int i = 0; i < 5000; ++i) {  // 5 s
    if (i % kControlEvery == 0) command = controller.compute(s, ref).command;
    s = quad.step(s, command, kDt);
    max_tilt = std::max(max_tilt, std::acos((s.attitude * Eigen::Vector3d::UnitZ()).z()));
  }
  EXPECT_LT((s.position - ref.position).norm(), 1e-3);
  EXPECT_LT(s.velocity.norm(), 1e-3);
  EXPECT_LT(max_tilt, controller.gains().max_tilt + 0.05);  // desired tilt limit, small overshoot
}

TEST(RaceController, RecoversFromATiltedStart) {
  const Quadrotor quad;
  const GeometricController controller(quad.params());
  VehicleState s = quad.hover_state(Eigen::Vector3d::Zero());
  s.attitude = Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 1, 0).normalized()));
  ControlReference ref;
  VehicleCommand command;
  for (int i = 0; i < 5000; ++i) {
    if (i % kControlEvery == 0) command = controller.compute(s, ref).command;
    s = quad.step(s, command, kDt);
  }
  EXPECT_LT(s.position.norm(), 1e-3);
  EXPECT_NEAR((s.attitude * Eigen::Vector3d::UnitZ()).z(), 1.0, 1e-6);
}

TEST(RaceController, TracksACircle) {
  // Radius 4 m at 2 rad/s: 8 m/s, 16 m/s² centripetal, with acceleration and jerk feed-forward.
  const double radius = 4.0, rate = 2.0, height = 2.0;
  const auto reference = [&](double t) {
    ControlReference r;
    const double c = std::cos(rate * t), s = std::sin(rate * t);
    r.position = {radius * c, radius * s, height};
    r.velocity = {-radius * rate * s, radius * rate * c, 0.0};
    r.acceleration = {-radius * rate * rate * c, -radius * rate * rate * s, 0.0};
    r.jerk = {radius * rate * rate * rate * s, -radius * rate * rate * rate * c, 0.0};
    r.snap = {radius * std::pow(rate, 4) * c, radius * std::pow(rate, 4) * s, 0.0};
    return r;
  };
  const Quadrotor quad;
  const GeometricController controller(quad.params());
  VehicleState s = quad.hover_state(reference(0.0).position);
  s.velocity = reference(0.0).velocity;
  VehicleCommand command;
  double worst_late_error = 0.0;
  for (int i = 0; i < 10000; ++i) {  // 10 s, ~3 turns
    const double t = i * kDt;
    if (i % kControlEvery == 0) command = controller.compute(s, reference(t)).command;
    s = quad.step(s, command, kDt);
    if (t > 3.0)
      worst_late_error =
          std::max(worst_late_error, (s.position - reference(t + kDt).position).norm());
  }
  EXPECT_LT(worst_late_error, 2e-4);  // with the Ω̇_d feed-forward (without: ~1e-3)
}

TEST(RaceController, FliesTheReferenceHeading) {
  // Hover while the heading swings ψ(t) = 1.5 sin(1.5 t): ψ̇ up to 2.25 rad/s, ψ̈ up to 3.4 rad/s².
  const auto reference = [](double t) {
    ControlReference r;
    r.position = {0.0, 0.0, 1.0};
    r.yaw = 1.5 * std::sin(1.5 * t);
    r.yaw_rate = 2.25 * std::cos(1.5 * t);
    r.yaw_acceleration = -3.375 * std::sin(1.5 * t);
    return r;
  };
  const Quadrotor quad;
  const GeometricController controller(quad.params());
  VehicleState s = quad.hover_state(reference(0.0).position);
  s.body_rate.z() = reference(0.0).yaw_rate;
  VehicleCommand command;
  double worst_heading = 0.0;
  for (int i = 0; i < 4000; ++i) {
    const double t = i * kDt;
    if (i % kControlEvery == 0) command = controller.compute(s, reference(t)).command;
    s = quad.step(s, command, kDt);
    const Eigen::Vector3d body_x = s.attitude * Eigen::Vector3d::UnitX();
    const double heading = std::atan2(body_x.y(), body_x.x());
    worst_heading = std::max(worst_heading,
                             std::abs(std::remainder(heading - reference(t + kDt).yaw, 2 * M_PI)));
  }
  EXPECT_LT(worst_heading, 1e-3);  // with ψ̇, ψ̈ in Ω_d, Ω̇_d (without: 0.12 rad)
  EXPECT_LT((s.position - reference(4.0).position).norm(), 1e-3);
}

TEST(RaceController, HatAndVeeAreInverse) {
  const Eigen::Vector3d x(0.3, -1.2, 2.5), y(-0.7, 0.1, 0.4);
  EXPECT_EQ(vee(hat(x)), x);
  EXPECT_LT((hat(x) * y - x.cross(y)).norm(), 1e-15);
}

}  // namespace
}  // namespace dyntraj::race
