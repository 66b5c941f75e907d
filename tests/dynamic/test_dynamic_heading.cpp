// The heading through a changing trajectory: every regeneration carries ψ, ψ̇, ψ̈ on from the
// reference it replaces (C² at every swap), each waypoint's yaw is met when it is passed, and
// the heading holds after the end.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <vector>

#include "dynamic_fixtures.hpp"
#include "dyntraj/dyntraj.hpp"

namespace {

using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using dyntraj::EventKind;
using dyntraj::State;
using dyntraj::Waypoint;
using dyntraj::WaypointId;
using dyntraj::test::course;
using dyntraj::test::start_state;
using dyntraj::test::target_of;
using Eigen::Vector3d;

constexpr double kPi = std::numbers::pi;

DynamicTrajectoryOptions simulated(dyntraj::ModifierKind kind) {
  DynamicTrajectoryOptions o;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 5.0;
  o.mode = dyntraj::RegenerationMode::simulated_clock;
  o.simulated_computation_time = 0.15;
  o.modifier_kind = kind;
  return o;
}

/// The course with a yaw on every waypoint but the third, turning through ±π.
std::vector<Waypoint> course_with_heading() {
  std::vector<Waypoint> w = course();
  for (std::size_t i = 0; i < w.size(); ++i)
    if (i != 2) w[i].yaw = std::remainder(1.3 * static_cast<double>(i + 1), 2.0 * kPi);
  return w;
}

TEST(DynamicHeading, SwapsKeepTheHeadingC2AndEveryYawIsMetWhenPassed) {
  for (const auto kind : {dyntraj::ModifierKind::bump, dyntraj::ModifierKind::gaussian}) {
    SCOPED_TRACE(std::string(to_string(kind)));
    DynamicTrajectory traj(start_state(), simulated(kind));
    const std::vector<Waypoint> waypoints = course_with_heading();
    std::map<WaypointId, double> yaw_of;
    for (const Waypoint& w : waypoints)
      if (w.yaw) yaw_of[w.id] = *w.yaw;
    traj.set_waypoints(waypoints);
    std::mt19937 rng(5);
    std::normal_distribution<double> jitter(0.0, 0.3);
    constexpr double dt = 1e-3;
    State previous = traj.evaluate(0.0);
    EXPECT_NEAR(previous.yaw, 0.0, 1e-12);  // the start state's heading
    int swaps = 0, passed_with_yaw = 0;
    for (int k = 1; k * dt < 40.0 && !traj.waypoints().empty(); ++k) {
      const double t = k * dt;
      traj.set_time(t);
      if (k % 700 == 0) {  // a move near or far: modifiers and regenerations
        const auto active = traj.waypoints();
        const Waypoint& w = active[static_cast<std::size_t>(k / 700) % active.size()];
        (void)traj.modify_waypoint(w.id,
                                   target_of(traj, w.id) + Vector3d(jitter(rng), jitter(rng), 0.0));
      }
      const State s = traj.evaluate(t);
      ASSERT_TRUE(std::isfinite(s.yaw) && std::isfinite(s.yaw_rate) &&
                  std::isfinite(s.yaw_acceleration))
          << t;
      // C²: over 1 ms, ψ and ψ̇ move by at most their larger end rate (plus what the next
      // derivative adds within the step), ψ̈ by at most a bounded yaw jerk.
      const auto larger = [](double a, double b) { return std::max(std::abs(a), std::abs(b)); };
      EXPECT_LE(std::abs(s.yaw - previous.yaw),
                dt * (larger(s.yaw_rate, previous.yaw_rate) + 0.01) + 1e-12)
          << t;
      EXPECT_LE(std::abs(s.yaw_rate - previous.yaw_rate),
                dt * (larger(s.yaw_acceleration, previous.yaw_acceleration) + 0.05) + 1e-12)
          << t;
      EXPECT_LE(std::abs(s.yaw_acceleration - previous.yaw_acceleration), 0.05) << t;
      previous = s;
      for (const dyntraj::DynamicEvent& e : traj.drain_events()) {
        if (e.kind == EventKind::swap) ++swaps;
        if (e.kind != EventKind::waypoint_passed || !yaw_of.count(e.waypoint)) continue;
        ++passed_with_yaw;
        const double psi = traj.evaluate(e.at).yaw;
        EXPECT_NEAR(dyntraj::shortest_turn(yaw_of[e.waypoint], psi), 0.0, 1e-6)
            << "waypoint " << e.waypoint;
      }
    }
    EXPECT_TRUE(traj.waypoints().empty());
    EXPECT_GE(swaps, 3);
    EXPECT_EQ(passed_with_yaw, static_cast<int>(yaw_of.size()));
    // After the end the heading holds the last yaw, at rest.
    const State end = traj.evaluate(traj.now() + 100.0);
    EXPECT_NEAR(dyntraj::shortest_turn(yaw_of.rbegin()->second, end.yaw), 0.0, 1e-6);
    EXPECT_EQ(end.yaw_rate, 0.0);
  }
}

TEST(DynamicHeading, WithoutAWaypointYawTheStartHeadingHolds) {
  for (const double start_yaw : {0.0, 0.4}) {
    State start = start_state();
    start.yaw = start_yaw;
    DynamicTrajectory traj(start, simulated(dyntraj::ModifierKind::bump));
    traj.set_waypoints(course());
    int swaps = 0;
    for (int k = 0; k < 600; ++k) {
      const double t = 0.01 * k;
      traj.set_time(t);
      if (k == 100) (void)traj.modify_waypoint(5, target_of(traj, 5) + Vector3d(0, 1, 0));
      const State s = traj.evaluate(t);
      EXPECT_NEAR(s.yaw, start_yaw, 1e-12) << t;
      EXPECT_NEAR(s.yaw_rate, 0.0, 1e-12) << t;
      for (const dyntraj::DynamicEvent& e : traj.drain_events()) swaps += e.kind == EventKind::swap;
    }
    EXPECT_GE(swaps, 1);
  }
}

}  // namespace
