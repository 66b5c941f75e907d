// Quadrotor rigid-body model: equilibrium, free fall, actuator limits.
#include <gtest/gtest.h>

#include <cmath>

#include "vehicle.hpp"

namespace dyntraj::race {
namespace {

constexpr double kDt = 0.002;

TEST(RaceVehicle, HoverIsAnEquilibrium) {
  const Quadrotor quad;
  VehicleState s = quad.hover_state({1.0, 2.0, 3.0});
  const VehicleCommand hover{quad.params().mass * quad.params().gravity, Eigen::Vector3d::Zero()};
  for (int i = 0; i < 5000; ++i) s = quad.step(s, hover, kDt);  // 10 s
  EXPECT_LT((s.position - Eigen::Vector3d(1.0, 2.0, 3.0)).norm(), 1e-9);
  EXPECT_LT(s.velocity.norm(), 1e-9);
  EXPECT_LT(s.body_rate.norm(), 1e-12);
  EXPECT_NEAR(s.attitude.w(), 1.0, 1e-12);
}

TEST(RaceVehicle, FreeFallMatchesTheClosedForm) {
  QuadrotorParams p;
  p.min_thrust_to_weight = 0.0;
  p.drag = 0.0;
  const Quadrotor quad(p);
  VehicleState s;
  s.position = {0.0, 0.0, 100.0};
  s.velocity = {2.0, 0.0, 0.0};
  s.thrust = 0.0;
  const int steps = 1000;  // 2 s
  for (int i = 0; i < steps; ++i) s = quad.step(s, VehicleCommand{}, kDt);
  const double t = steps * kDt;
  EXPECT_NEAR(s.position.z(), 100.0 - 0.5 * p.gravity * t * t, 1e-9);
  EXPECT_NEAR(s.position.x(), 2.0 * t, 1e-9);
  EXPECT_NEAR(s.velocity.z(), -p.gravity * t, 1e-9);
}

TEST(RaceVehicle, DragGivesTheTerminalVelocity) {
  QuadrotorParams p;
  p.min_thrust_to_weight = 0.0;
  const Quadrotor quad(p);
  VehicleState s;
  s.thrust = 0.0;
  const int steps = 20000;  // 40 s = 4 drag time constants
  for (int i = 0; i < steps; ++i) s = quad.step(s, VehicleCommand{}, kDt);
  // v(t) = −(g/d)(1 − e^(−d t)) towards the terminal velocity −g/d.
  const double t = steps * kDt;
  EXPECT_NEAR(s.velocity.z(), -p.gravity / p.drag * (1.0 - std::exp(-p.drag * t)), 1e-9);
}

TEST(RaceVehicle, ThrustIsLimitedAndLagged) {
  const Quadrotor quad;
  const QuadrotorParams& p = quad.params();
  VehicleState s = quad.hover_state(Eigen::Vector3d::Zero());
  const VehicleCommand full{100.0 * p.max_thrust(), Eigen::Vector3d::Zero()};
  // After one time constant the lag has covered 1 − 1/e of the step.
  const int tau_steps = static_cast<int>(std::lround(p.thrust_time_constant / kDt));
  for (int i = 0; i < tau_steps; ++i) s = quad.step(s, full, kDt);
  const double hover = p.mass * p.gravity;
  EXPECT_NEAR(s.thrust, hover + (p.max_thrust() - hover) * (1.0 - std::exp(-1.0)), 1e-3);
  for (int i = 0; i < 200; ++i) s = quad.step(s, full, kDt);
  EXPECT_LE(s.thrust, p.max_thrust() + 1e-9);
  const double expected = (p.thrust_to_weight - 1.0) * p.gravity - p.drag * s.velocity.z();
  EXPECT_NEAR(quad.acceleration(s).z(), expected, 1e-3);
  EXPECT_LE(quad.acceleration(s).z(), (p.thrust_to_weight - 1.0) * p.gravity);
  // And never below the minimum.
  EXPECT_DOUBLE_EQ(quad.saturate({-5.0, Eigen::Vector3d::Zero()}).thrust, p.min_thrust());
}

TEST(RaceVehicle, BodyRatesAndMomentsAreLimited) {
  const Quadrotor quad;
  const QuadrotorParams& p = quad.params();
  VehicleState s = quad.hover_state(Eigen::Vector3d::Zero());
  const VehicleCommand spin{p.mass * p.gravity, Eigen::Vector3d(10.0, -10.0, 10.0)};
  EXPECT_EQ(quad.saturate(spin).moment,
            Eigen::Vector3d(p.max_moment.x(), -p.max_moment.y(), p.max_moment.z()));
  for (int i = 0; i < 500; ++i) {
    s = quad.step(s, spin, kDt);
    EXPECT_LE(s.body_rate.cwiseAbs().x(), p.max_body_rate.x() + 1e-12);
    EXPECT_LE(s.body_rate.cwiseAbs().z(), p.max_body_rate.z() + 1e-12);
  }
  EXPECT_NEAR(s.attitude.norm(), 1.0, 1e-12);
}

TEST(RaceVehicle, RotationTurnsTheThrust) {
  // A constant roll rate for a known time rolls the body by rate · time.
  QuadrotorParams p;
  p.drag = 0.0;
  const Quadrotor quad(p);
  VehicleState s = quad.hover_state(Eigen::Vector3d::Zero());
  s.body_rate = {0.5, 0.0, 0.0};
  const VehicleCommand coast{p.mass * p.gravity, Eigen::Vector3d::Zero()};
  for (int i = 0; i < 500; ++i) s = quad.step(s, coast, kDt);  // 1 s
  const Eigen::Vector3d body_z = s.attitude * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(std::atan2(-body_z.y(), body_z.z()), 0.5, 1e-9);
}

}  // namespace
}  // namespace dyntraj::race
