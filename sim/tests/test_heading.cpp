// Heading policies and the camera-to-gate angle: the metric against exact geometry, each policy's
// waypoint yaws against the track, bad names refused, and races where the policy decides the
// angle.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "camera.hpp"
#include "dyntraj/error.hpp"
#include "heading.hpp"
#include "race.hpp"
#include "sweep.hpp"

namespace dyntraj::race {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Quaterniond about(const Eigen::Vector3d& axis, double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

Gate gate_at(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal) {
  Gate g;
  g.nominal_centre = centre;
  g.normal = normal.normalized();
  return g;
}

/// A 20 m square lap, flown counter-clockwise, gates on the middle of each side at 2 m height.
Track square_track(int laps = 1) {
  Track t;
  t.name = "square";
  t.laps = laps;
  t.gates = {gate_at({10, 0, 2}, {1, 0, 0}), gate_at({20, 10, 2}, {0, 1, 0}),
             gate_at({10, 20, 2}, {-1, 0, 0}), gate_at({0, 10, 2}, {0, -1, 0})};
  t.start = {2, 0, 2};
  t.finish = {4, 0, 2};
  return t;
}

TEST(CameraAngle, MatchesTheGeometryOfAKnownAttitude) {
  const Eigen::Vector3d p(1, 2, 3);
  // Level, facing +x: a gate 45° to the left, one straight behind, one straight ahead.
  EXPECT_NEAR(camera_angle(Eigen::Quaterniond::Identity(), p, p + Eigen::Vector3d(4, 4, 0)),
              kPi / 4, 1e-12);
  EXPECT_NEAR(camera_angle(Eigen::Quaterniond::Identity(), p, p + Eigen::Vector3d(-3, 0, 0)), kPi,
              1e-12);
  EXPECT_NEAR(camera_angle(Eigen::Quaterniond::Identity(), p, p + Eigen::Vector3d(7, 0, 0)), 0.0,
              1e-12);
  // Yawed by 30°: a gate along that heading is dead ahead, one along +x is 30° off.
  const Eigen::Quaterniond yawed = about(Eigen::Vector3d::UnitZ(), kPi / 6);
  EXPECT_NEAR(
      camera_angle(yawed, p, p + 5.0 * Eigen::Vector3d(std::cos(kPi / 6), std::sin(kPi / 6), 0)),
      0.0, 1e-12);
  EXPECT_NEAR(camera_angle(yawed, p, p + Eigen::Vector3d(2, 0, 0)), kPi / 6, 1e-12);
  // Pitched nose-down by 20° (about +y) a level gate ahead is 20° above the camera axis; a gate
  // 20° below the horizon is on it.
  const Eigen::Quaterniond pitched = about(Eigen::Vector3d::UnitY(), 20.0 * kPi / 180.0);
  EXPECT_NEAR(camera_angle(pitched, p, p + Eigen::Vector3d(10, 0, 0)), 20.0 * kPi / 180.0, 1e-12);
  EXPECT_NEAR(
      camera_angle(pitched, p, p + Eigen::Vector3d(std::cos(kPi / 9), 0.0, -std::sin(kPi / 9))),
      0.0, 1e-12);
  // Rolling about the camera axis changes nothing.
  const Eigen::Quaterniond rolled = yawed * about(Eigen::Vector3d::UnitX(), 1.0);
  EXPECT_NEAR(camera_angle(rolled, p, p + Eigen::Vector3d(2, 0, 0)), kPi / 6, 1e-12);
}

TEST(CameraAngle, CountsOnlyGatesAheadAndFartherThanTheMinimum) {
  const Gate g = gate_at({10, 0, 2}, {1, 0, 0});
  const Eigen::Vector3d c = g.nominal_centre;
  EXPECT_TRUE(camera_counts(g, c, {5, 0, 2}, 2.0));
  EXPECT_FALSE(camera_counts(g, c, {8.5, 0, 2}, 2.0));  // 1.5 m: too close
  EXPECT_FALSE(camera_counts(g, c, {12, 0, 2}, 0.0));   // beyond the plane: behind
  EXPECT_TRUE(camera_counts(g, c, {9, -5, 2}, 2.0));    // ahead, off to the side
  CameraMetric m;
  const Eigen::Quaterniond level = Eigen::Quaterniond::Identity();
  EXPECT_TRUE(m.add(1.0, level, {0, 0, 2}, g, c, 2.0));    // 0°
  EXPECT_TRUE(m.add(2.0, level, {0, -10, 2}, g, c, 2.0));  // 45°
  EXPECT_FALSE(m.add(3.0, about(Eigen::Vector3d::UnitZ(), kPi), {11, 0, 2}, g, c, 2.0));
  EXPECT_EQ(m.samples, 2);
  EXPECT_NEAR(m.worst, kPi / 4, 1e-12);
  EXPECT_EQ(m.worst_time, 2.0);
  EXPECT_NEAR(m.mean(), kPi / 8, 1e-12);
}

TEST(HeadingPlan, EachPolicyGivesTheGeometrysYaws) {
  const Track track = square_track(2);
  const HeadingPlan none = plan_heading(track, HeadingPolicy::constant);
  ASSERT_EQ(none.gates.size(), 8u);
  EXPECT_EQ(none.start_yaw, 0.0);
  for (const auto& yaw : none.gates) EXPECT_FALSE(yaw.has_value());
  EXPECT_FALSE(none.finish.has_value());

  const HeadingPlan fixed = plan_heading(track, HeadingPolicy::constant, 0.7);
  EXPECT_EQ(fixed.start_yaw, 0.7);
  for (const auto& yaw : fixed.gates) EXPECT_EQ(yaw, 0.7);
  EXPECT_EQ(fixed.finish, 0.7);

  // Velocity: the gates' normals, every lap.
  const HeadingPlan velocity = plan_heading(track, HeadingPolicy::velocity);
  const double normals[] = {0.0, kPi / 2, kPi, -kPi / 2};
  for (int k = 0; k < 8; ++k) {
    ASSERT_TRUE(velocity.gates[k].has_value()) << k;
    EXPECT_NEAR(std::remainder(*velocity.gates[k] - normals[k % 4], 2 * kPi), 0.0, 1e-12) << k;
  }
  EXPECT_NEAR(velocity.start_yaw, 0.0, 1e-12);  // start → gate 0 along +x

  // Next gate: halfway between the normal and the direction to the following centre (45° on
  // this square: a bisector at 22.5° past the normal); the last instance faces the finish.
  const HeadingPlan next = plan_heading(track, HeadingPolicy::next_gate);
  for (int k = 0; k < 7; ++k) {
    ASSERT_TRUE(next.gates[k].has_value()) << k;
    EXPECT_NEAR(std::remainder(*next.gates[k] - (normals[k % 4] + kPi / 8), 2 * kPi), 0.0, 1e-12)
        << k;
  }
  // Gate 3 at (0, 10) faces down (−π/2); the finish (4, 0) lies at atan2(−10, 4).
  const double to_finish = std::atan2(-10.0, 4.0);
  const double bisector = std::atan2(std::sin(-kPi / 2) + std::sin(to_finish),
                                     std::cos(-kPi / 2) + std::cos(to_finish));
  EXPECT_NEAR(*next.gates[7], bisector, 1e-12);
  EXPECT_FALSE(next.finish.has_value());
}

TEST(HeadingPlan, VerticalGatesAndStackedCentresLeaveTheYawFree) {
  Track t;
  t.laps = 1;
  t.gates = {gate_at({5, 0, 2}, {0.05, 0, 1}), gate_at({5, 0.2, 6}, {1, 0, 0}),
             gate_at({10, 0, 6}, {1, 0, 0})};
  t.start = {0, 0, 2};
  t.finish = {12, 0, 6};
  const HeadingPlan velocity = plan_heading(t, HeadingPolicy::velocity);
  EXPECT_FALSE(velocity.gates[0].has_value());  // faces up, 3° from vertical
  EXPECT_TRUE(velocity.gates[1].has_value());
  const HeadingPlan next = plan_heading(t, HeadingPolicy::next_gate);
  EXPECT_FALSE(next.gates[0].has_value());  // the next centre is straight above (0.2 m aside)
  ASSERT_TRUE(next.gates[1].has_value());
  EXPECT_NEAR(*next.gates[1], 0.5 * std::atan2(-0.2, 5.0), 1e-12);  // bisector of 0 and that
}

TEST(HeadingPlan, AFollowingGateStraightBehindIsFaced) {
  Track t;
  t.laps = 1;
  t.gates = {gate_at({5, 0, 2}, {1, 0, 0}), gate_at({0, 0.01, 2}, {-1, 0, 0})};
  t.start = {0, 0, 2};
  t.finish = {-5, 0, 2};
  const HeadingPlan next = plan_heading(t, HeadingPolicy::next_gate);
  ASSERT_TRUE(next.gates[0].has_value());
  EXPECT_NEAR(std::abs(*next.gates[0]), kPi, 0.01);  // no bisector of +x and −x: face −x
}

TEST(HeadingPolicy, NamesRoundTripAndBadOnesNameTheField) {
  for (HeadingPolicy p :
       {HeadingPolicy::constant, HeadingPolicy::velocity, HeadingPolicy::next_gate})
    EXPECT_EQ(parse_heading(heading_name(p)), p);
  try {
    static_cast<void>(parse_heading("sideways", "heading.policy"));
    FAIL() << "no throw";
  } catch (const InvalidInput& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("heading.policy"), std::string::npos) << what;
    EXPECT_NE(what.find("sideways"), std::string::npos) << what;
  }
  EXPECT_THROW(static_cast<void>(parse_heading("next_gate")), InvalidInput);
  RaceConfig c;
  c.constant_yaw = std::nan("");
  EXPECT_THROW(check_config(c), InvalidInput);
}

RaceConfig square_race(HeadingPolicy heading) {
  RaceConfig c;
  c.track = square_track(1);
  c.laps = 1;
  c.speed_limit = 5.0;
  c.log_rate = 0.0;
  c.heading = heading;
  return c;
}

TEST(HeadingRace, NextGateKeepsTheCameraOnTheGatesWhereAConstantHeadingLooksAway) {
  const RaceResult constant = run_race(square_race(HeadingPolicy::constant));
  const RaceResult next = run_race(square_race(HeadingPolicy::next_gate));
  EXPECT_EQ(constant.success, 1.0);
  EXPECT_EQ(next.success, 1.0);
  EXPECT_GT(constant.camera_samples, 1000);
  EXPECT_GT(next.camera_samples, 1000);
  // Flying −x with ψ = 0 the camera looks backwards; facing the next gate it stays within 35°
  // (measured 24°, the pitch of the start's acceleration included).
  EXPECT_GT(constant.worst_camera_angle, 150.0 * kPi / 180.0);
  EXPECT_LT(next.worst_camera_angle, 35.0 * kPi / 180.0);
  EXPECT_LT(next.mean_camera_angle, 0.25 * constant.mean_camera_angle);
}

TEST(HeadingRace, TheDefaultPlansNoHeadingAndASweepRunsEveryPolicy) {
  const RaceConfig defaults;
  EXPECT_EQ(defaults.heading, HeadingPolicy::constant);
  EXPECT_EQ(defaults.constant_yaw, 0.0);
  SweepConfig sweep;
  sweep.base = square_race(HeadingPolicy::constant);
  sweep.speed_limits = {5.0};
  sweep.delays = {0.5};
  sweep.strategies = {"full"};
  sweep.seeds = 1;
  sweep.headings = {HeadingPolicy::constant, HeadingPolicy::velocity, HeadingPolicy::next_gate};
  const std::vector<RaceConfig> runs = sweep_runs(sweep);
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[2].heading, HeadingPolicy::next_gate);
  EXPECT_EQ(run_name(runs[0]), "v5_d0.5_full_s1");
  EXPECT_EQ(run_name(runs[2]), "v5_d0.5_full_s1_next-gate");
}

}  // namespace
}  // namespace dyntraj::race
