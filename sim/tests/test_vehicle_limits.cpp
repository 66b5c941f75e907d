// The race plans with its vehicle: thrust range, body rate and acceleration derived from the
// QuadrotorParams with the documented margins, a configuration's own limits override them, and
// the arena (a floor by default) becomes the planner's position box.
#include <gtest/gtest.h>

#include <string>

#include "dyntraj/error.hpp"
#include "race.hpp"

namespace dyntraj::race {
namespace {

/// check_config(c) throws InvalidInput whose message contains `field`.
void expect_refused(const RaceConfig& c, const std::string& field) {
  try {
    check_config(c);
    ADD_FAILURE() << "accepted; expected a refusal naming " << field;
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

/// A one-gate track with the gate at height z (optionally sliding vertically by ±amplitude).
RaceConfig one_gate_at(double z, double amplitude = 0.0) {
  RaceConfig c;
  Track track;
  track.start = Eigen::Vector3d(0.0, 0.0, 2.0);
  track.finish = track.start;
  Gate gate;
  gate.nominal_centre = Eigen::Vector3d(10.0, 0.0, z);
  if (amplitude > 0.0) {
    gate.dynamic = true;
    gate.axis = Eigen::Vector3d::UnitZ();
    gate.amplitude = amplitude;
  }
  track.gates.push_back(gate);
  c.track = track;
  c.laps = 1;
  return c;
}

TEST(VehicleLimits, TheDefaultVehicleGivesItsThrustRangeAndBodyRateLessTheMargins) {
  const RaceConfig c;  // 1 kg, thrust-to-weight 4, idle 0.05, rates (12, 12, 4)
  const DynamicLimits l = planner_limits(c);
  const double g = c.vehicle.gravity;
  ASSERT_TRUE(l.thrust_min && l.thrust_max && l.body_rate);
  EXPECT_DOUBLE_EQ(*l.thrust_max, (1.0 - kThrustHeadroom) * 4.0 * g);
  EXPECT_DOUBLE_EQ(*l.thrust_min, (0.05 + kIdleThrustHeadroom) * g);
  EXPECT_DOUBLE_EQ(*l.body_rate, (1.0 - kBodyRateHeadroom) * 12.0);
  EXPECT_NEAR(*l.thrust_max, 31.392, 1e-9);  // the numbers docs/race.md gives
  EXPECT_NEAR(*l.thrust_min, 1.4715, 1e-9);
  EXPECT_NEAR(*l.body_rate, 9.0, 1e-12);
  EXPECT_EQ(l.velocity, c.speed_limit);
  EXPECT_EQ(l.acceleration, c.acceleration_limit);  // 20 < thrust_max + g
  EXPECT_EQ(l.gravity, g);
  // The limits allow hovering with room on both sides.
  EXPECT_LT(*l.thrust_min, g);
  EXPECT_GT(*l.thrust_max, g);
}

TEST(VehicleLimits, TheSmallerRollOrPitchRateAndTheThrustBindTheirLimits) {
  RaceConfig c;
  c.vehicle.max_body_rate = Eigen::Vector3d(8.0, 12.0, 4.0);
  c.vehicle.thrust_to_weight = 3.3;
  c.acceleration_limit = 50.0;  // above what the thrust allows
  const DynamicLimits l = planner_limits(c);
  EXPECT_DOUBLE_EQ(*l.body_rate, (1.0 - kBodyRateHeadroom) * 8.0);
  EXPECT_DOUBLE_EQ(*l.thrust_max, (1.0 - kThrustHeadroom) * 3.3 * 9.81);
  EXPECT_DOUBLE_EQ(l.acceleration, *l.thrust_max + 9.81);
  c.vehicle.max_body_rate = Eigen::Vector3d(12.0, 6.0, 20.0);  // yaw's limit does not count
  EXPECT_DOUBLE_EQ(*planner_limits(c).body_rate, (1.0 - kBodyRateHeadroom) * 6.0);
}

TEST(VehicleLimits, AConfigurationsOwnLimitsOverrideTheVehicles) {
  RaceConfig c;
  c.thrust_min_limit = 2.0;
  c.thrust_max_limit = 18.0;
  c.body_rate_limit = 5.0;
  c.acceleration_limit = 40.0;
  const DynamicLimits l = planner_limits(c);
  EXPECT_EQ(*l.thrust_min, 2.0);
  EXPECT_EQ(*l.thrust_max, 18.0);
  EXPECT_EQ(*l.body_rate, 5.0);
  EXPECT_DOUBLE_EQ(l.acceleration, 18.0 + 9.81);
  // Only the limit set is overridden.
  RaceConfig partial;
  partial.body_rate_limit = 3.0;
  EXPECT_EQ(*planner_limits(partial).body_rate, 3.0);
  EXPECT_EQ(*planner_limits(partial).thrust_max, *planner_limits(RaceConfig{}).thrust_max);
}

TEST(VehicleLimits, ThePlannerFliesThemAndTheRaceReportsThem) {
  RaceConfig c = one_gate_at(2.5);
  c.log_rate = 0.0;
  const DynamicTrajectoryOptions o = planner_options(c);
  const DynamicLimits l = planner_limits(c);
  EXPECT_EQ(o.limits.thrust_max, l.thrust_max);
  EXPECT_EQ(o.limits.thrust_min, l.thrust_min);
  EXPECT_EQ(o.limits.body_rate, l.body_rate);
  EXPECT_EQ(o.limits.position_min, l.position_min);
  EXPECT_EQ(o.limits.position_max, l.position_max);
  const RaceResult r = run_race(c);
  EXPECT_EQ(r.limits.thrust_max, l.thrust_max);
  EXPECT_EQ(r.limits.position_min, l.position_min);
  EXPECT_EQ(r.gates_passed, 1) << r.end_reason;
  EXPECT_GT(r.min_reference_altitude, 1.9);  // a level flight from z = 2 to 2.5 and back
  EXPECT_LE(r.min_reference_altitude, 2.0);
  EXPECT_LE(r.min_altitude, 2.0);
}

TEST(Arena, TheDefaultIsAFloorAtTheBodyRadiusPlusTheClearance) {
  RaceConfig c;
  c.body_radius = 0.25;
  const DynamicLimits l = planner_limits(c);
  ASSERT_TRUE(l.position_min[2].has_value());
  EXPECT_DOUBLE_EQ(*l.position_min[2], 0.25 + kFloorClearance);
  EXPECT_FALSE(l.position_min[0] || l.position_min[1]);
  EXPECT_FALSE(l.position_max[0] || l.position_max[1] || l.position_max[2]);
  EXPECT_DOUBLE_EQ(*default_arena(0.2).min[2], 0.2 + kFloorClearance);
}

TEST(Arena, AnExplicitArenaReplacesTheDefault) {
  RaceConfig c;
  Arena arena;
  arena.min = {-50.0, std::nullopt, std::nullopt};  // no floor
  arena.max = {60.0, 40.0, 12.0};
  c.arena = arena;
  const DynamicLimits l = planner_limits(c);
  EXPECT_EQ(l.position_min, arena.min);
  EXPECT_EQ(l.position_max, arena.max);
  EXPECT_NO_THROW(check_config(c));
}

TEST(Arena, ItMustHoldTheStartTheFinishAndEveryGatesMotion) {
  EXPECT_NO_THROW(check_config(one_gate_at(1.0)));
  expect_refused(one_gate_at(0.25), "arena.min[2]");      // below the default floor (0.3 m)
  expect_refused(one_gate_at(1.0, 0.8), "arena.min[2]");  // slides down to 0.2 m
  RaceConfig c = one_gate_at(1.0);
  Arena arena;
  arena.max[0] = 8.0;  // the gate is at x = 10
  c.arena = arena;
  expect_refused(c, "arena.max[0]");
  arena = Arena{};
  arena.max[2] = 1.5;  // the start is at z = 2
  c.arena = arena;
  expect_refused(c, "arena.max[2]");
  arena = Arena{};
  arena.min[1] = 3.0;
  arena.max[1] = 3.0;
  c.arena = arena;
  expect_refused(c, "arena.min[1]");
}

TEST(VehicleLimits, LimitsThatLeaveNoRoomAroundHoverAreRefused) {
  RaceConfig c;
  c.vehicle.thrust_to_weight = 1.2;  // (1 − 0.2)·1.2 < 1: no thrust above hover
  expect_refused(c, "vehicle.thrust_to_weight");
  c.thrust_max_limit = 12.0;  // an explicit limit replaces the derived one
  EXPECT_NO_THROW(check_config(c));
  c = RaceConfig{};
  c.vehicle.min_thrust_to_weight = 0.95;
  expect_refused(c, "vehicle.min_thrust_to_weight");
  c = RaceConfig{};
  c.thrust_max_limit = 9.0;
  expect_refused(c, "limits.thrust_max");
  c = RaceConfig{};
  c.thrust_min_limit = 10.0;
  expect_refused(c, "limits.thrust_min");
  c = RaceConfig{};
  c.body_rate_limit = 0.0;
  expect_refused(c, "limits.body_rate");
}

}  // namespace
}  // namespace dyntraj::race
