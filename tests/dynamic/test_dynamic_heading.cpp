// The heading through a changing trajectory: every regeneration carries ψ and its derivatives on
// from the reference it replaces (to the order of the position: C³ under snap), each waypoint's
// yaw is met when it is passed, a moved yaw is met by a regeneration or a heading modifier, and
// the heading holds after the end.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <span>
#include <stdexcept>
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
using dyntraj::test::fingerprint;
using dyntraj::test::fly_to;
using dyntraj::test::start_state;
using dyntraj::test::target_of;
using dyntraj::test::time_of;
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

/// The yaw F has at waypoint `id` on the live reference.
double yaw_at(DynamicTrajectory& traj, WaypointId id) {
  return traj.preview(time_of(traj, id)).yaw;
}

TEST(DynamicHeading, SwapsKeepTheHeadingC3UnderSnap) {
  // Minimum snap: the position is stitched C³, and so, by default, is the heading.
  DynamicTrajectory traj(start_state(), simulated(dyntraj::ModifierKind::bump));
  traj.set_waypoints(course_with_heading());
  constexpr double dt = 1e-4;
  State previous = traj.evaluate(0.0);
  int swaps = 0;
  double worst = 0.0;
  for (int k = 1; k * dt < 12.0; ++k) {
    const double t = k * dt;
    traj.set_time(t);
    if (k % 15000 == 0) (void)traj.modify_waypoint(6, target_of(traj, 6) + Vector3d(0, 0.5, 0));
    const State s = traj.evaluate(t);
    worst = std::max(worst, std::abs(s.yaw_jerk - previous.yaw_jerk));
    previous = s;
    for (const dyntraj::DynamicEvent& e : traj.drain_events()) swaps += e.kind == EventKind::swap;
  }
  EXPECT_GE(swaps, 2);
  // ψ⃛ moves by at most (bounded yaw snap)·dt per step: a C² swap jumps by ~0.1–1 rad/s³.
  EXPECT_LE(worst, 2e-3);
}

class HeadingMoves : public ::testing::TestWithParam<dyntraj::ModifierKind> {};

TEST_P(HeadingMoves, EveryAcceptedYawIsMetWhenItsWaypointIsPassed) {
  // Random yaw moves, early (regenerations) and late (heading modifiers), with and without a
  // position move: each waypoint is passed at its latest accepted yaw, modulo 2π (also when the
  // limits let a late position move through only in part: its rest is dropped, the yaw is not).
  for (const unsigned seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    DynamicTrajectory traj(start_state(), simulated(GetParam()));
    traj.set_waypoints(course_with_heading());
    std::map<WaypointId, double> yaw_of;
    for (const Waypoint& w : course_with_heading())
      if (w.yaw) yaw_of[w.id] = *w.yaw;
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> heading(-kPi, kPi);
    std::uniform_int_distribution<int> pick(0, 1);
    std::normal_distribution<double> jitter(0.0, 0.2);
    constexpr double dt = 1e-3;
    int moves = 0, late = 0, passed = 0;
    for (int k = 1; k * dt < 40.0 && !traj.waypoints().empty(); ++k) {
      const double t = k * dt;
      traj.set_time(t);
      if (k % 450 == 0) {
        const auto active = traj.waypoints();
        const Waypoint& w = active[static_cast<std::size_t>(k / 450) % active.size()];
        const double yaw = heading(rng);
        Vector3d position = w.position;
        if (pick(rng) == 1) {
          const double dx = jitter(rng);
          const double dy = jitter(rng);
          position += Vector3d(dx, dy, 0.0);
        }
        const auto r = traj.modify_waypoint(w.id, position, std::nullopt, std::nullopt, yaw);
        if (r.accepted()) {
          yaw_of[w.id] = yaw;
          ++moves;
          late += r.outcome == dyntraj::ModificationOutcome::modifier;
        }
      }
      (void)traj.evaluate(t);
      for (const dyntraj::DynamicEvent& e : traj.drain_events()) {
        if (e.kind != EventKind::waypoint_passed || !yaw_of.count(e.waypoint)) continue;
        ++passed;
        EXPECT_NEAR(dyntraj::shortest_turn(yaw_of[e.waypoint], traj.preview(e.at).yaw), 0.0, 1e-9)
            << "waypoint " << e.waypoint << " at " << e.at;
      }
    }
    EXPECT_TRUE(traj.waypoints().empty());
    EXPECT_GE(moves, 20);
    EXPECT_GE(late, 3);
    EXPECT_EQ(passed, 6);
  }
}

TEST_P(HeadingMoves, ALateYawMoveTurnsTheShortWayAndLeavesTheOtherHeadings) {
  DynamicTrajectory traj(start_state(), simulated(GetParam()));
  traj.set_waypoints(course_with_heading());
  fly_to(traj, 1.0);
  const double t_w = time_of(traj, 2);
  fly_to(traj, t_w - 0.5 * traj.security_time());
  ASSERT_TRUE(traj.in_security_zone());
  // From F's heading there to 20° past half a turn: the short way is −160°.
  const double before = yaw_at(traj, 2);
  const double target = std::remainder(before + kPi + 20.0 * kPi / 180.0, 2.0 * kPi);
  std::map<WaypointId, double> others;
  for (const dyntraj::WaypointTime& w : traj.waypoint_times())
    if (w.id != 2) others[w.id] = traj.preview(w.time).yaw;
  const double now = traj.now();
  const State at_now = traj.preview(now);
  const auto r = traj.modify_waypoint(2, target_of(traj, 2), std::nullopt, std::nullopt, target);
  ASSERT_EQ(r.outcome, dyntraj::ModificationOutcome::modifier) << r.reason;
  EXPECT_NEAR(yaw_at(traj, 2) - before, -160.0 * kPi / 180.0, 1e-9);
  EXPECT_NEAR(dyntraj::shortest_turn(target, yaw_at(traj, 2)), 0.0, 1e-9);
  // Nothing before now moves (the Gaussian's tail at t_mod aside: the paper's jump).
  const State after_now = traj.preview(now);
  if (GetParam() == dyntraj::ModifierKind::bump) {
    EXPECT_EQ(after_now.yaw, at_now.yaw);
    EXPECT_EQ(after_now.yaw_rate, at_now.yaw_rate);
    EXPECT_EQ(after_now.yaw_acceleration, at_now.yaw_acceleration);
    for (const auto& [id, yaw] : others) EXPECT_NEAR(yaw_at(traj, id), yaw, 1e-12) << id;
  } else {
    EXPECT_NEAR(after_now.yaw, at_now.yaw, 0.01);
  }
  EXPECT_EQ(after_now.position, at_now.position);
}

TEST_P(HeadingMoves, ABadOrTooFastYawChangesNothing) {
  DynamicTrajectoryOptions o = simulated(GetParam());
  o.limits.yaw_rate = 2.0;
  DynamicTrajectory traj(start_state(), o);
  traj.set_waypoints(course_with_heading());
  fly_to(traj, 1.0);
  const double t_w = time_of(traj, 2);
  fly_to(traj, t_w - 0.3);
  ASSERT_TRUE(traj.in_security_zone());
  const std::vector<double> unchanged = fingerprint(traj);
  const auto bad = traj.modify_waypoint(2, target_of(traj, 2), std::nullopt, std::nullopt,
                                        std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(bad.accepted());
  EXPECT_NE(bad.reason.find("yaw"), std::string::npos) << bad.reason;
  EXPECT_TRUE(dyntraj::test::bitwise_equal(fingerprint(traj), unchanged));
  const auto huge = traj.modify_waypoint(2, target_of(traj, 2), std::nullopt, std::nullopt, -1e300);
  EXPECT_FALSE(huge.accepted());
  EXPECT_NE(huge.reason.find("yaw is beyond"), std::string::npos) << huge.reason;
  EXPECT_TRUE(dyntraj::test::bitwise_equal(fingerprint(traj), unchanged));
  // Half a turn in 0.3 s needs ψ̇ ≈ 2π/0.3 ≫ 2 rad/s, also with the position moved.
  const auto fast = traj.modify_waypoint(2, target_of(traj, 2) + Vector3d(0, 0.1, 0), std::nullopt,
                                         std::nullopt, yaw_at(traj, 2) + 3.0);
  EXPECT_FALSE(fast.accepted());
  EXPECT_NE(fast.reason.find("yaw rate"), std::string::npos) << fast.reason;
  EXPECT_TRUE(dyntraj::test::bitwise_equal(fingerprint(traj), unchanged));
  // A small turn fits.
  const auto small = traj.modify_waypoint(2, target_of(traj, 2), std::nullopt, std::nullopt,
                                          yaw_at(traj, 2) + 0.05);
  EXPECT_TRUE(small.accepted()) << small.reason;
}

TEST_P(HeadingMoves, AYawMoveNoRegenerationDeliversFallsBackToAHeadingModifier) {
  DynamicTrajectoryOptions o = simulated(GetParam());
  bool failing = false;
  o.generator = [&](std::span<const Waypoint> w, const dyntraj::TimeAllocationOptions& a) {
    if (failing) throw std::runtime_error("injected failure");
    return dyntraj::allocate_times(w, a);
  };
  DynamicTrajectory traj(start_state(), o);
  traj.set_waypoints(course_with_heading());
  failing = true;
  fly_to(traj, 0.5);
  const double yaw = std::remainder(yaw_at(traj, 6) + 2.0, 2.0 * kPi);
  const auto r = traj.modify_waypoint(6, target_of(traj, 6), std::nullopt, std::nullopt, yaw);
  ASSERT_EQ(r.outcome, dyntraj::ModificationOutcome::regenerate);
  bool flown = false, passed = false;
  for (double t = 0.5; t < 30.0 && !passed; t += 0.01) {
    traj.set_time(t);
    for (const dyntraj::DynamicEvent& e : traj.drain_events()) {
      if (e.request == r.request_id && e.kind == EventKind::change_dropped)
        ADD_FAILURE() << e.reason;
      flown |= e.request == r.request_id && e.kind == EventKind::request_flown;
      if (e.kind == EventKind::waypoint_passed && e.waypoint == 6) {
        passed = true;
        EXPECT_NEAR(dyntraj::shortest_turn(yaw, traj.preview(e.at).yaw), 0.0, 1e-9);
      }
    }
  }
  EXPECT_TRUE(flown);
  EXPECT_TRUE(passed);
  EXPECT_GE(traj.stats().fallbacks, 1u);
}

TEST(DynamicHeading, ABadHeadingInAListIsRejectedNamingTheField) {
  DynamicTrajectoryOptions o = simulated(dyntraj::ModifierKind::bump);
  o.yaw_minimize = dyntraj::Minimize::jerk;
  DynamicTrajectory traj(start_state(), o);
  traj.set_waypoints(course_with_heading());
  fly_to(traj, 1.0);
  const std::vector<double> unchanged = fingerprint(traj);
  const auto rejects = [&](std::vector<Waypoint> list, const std::string& field) {
    try {
      (void)traj.append_waypoints(std::span<const Waypoint>(list).subspan(0, 1));
      ADD_FAILURE() << "accepted: " << field;
    } catch (const dyntraj::InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
    EXPECT_THROW((void)traj.set_waypoints(list), dyntraj::InvalidInput) << field;
    EXPECT_TRUE(dyntraj::test::bitwise_equal(fingerprint(traj), unchanged)) << field;
  };
  std::vector<Waypoint> list = course_with_heading();
  for (Waypoint& w : list) w.id += 100;
  std::vector<Waypoint> bad = list;
  bad[0].yaw = std::numeric_limits<double>::infinity();
  rejects(bad, "waypoints[0].yaw is not finite");
  bad[0].yaw = 2e6;
  rejects(bad, "waypoints[0].yaw is beyond");
  bad = list;
  bad[0].yaw.reset();
  bad[0].yaw_rate = 0.1;
  rejects(bad, "waypoints[0].yaw_rate is given without a yaw");
  bad = list;
  bad[0].yaw_jerk = 0.1;  // minimum yaw jerk leaves ψ⃛ free
  rejects(bad, "waypoints[0].yaw_jerk cannot be fixed");
}

INSTANTIATE_TEST_SUITE_P(Kinds, HeadingMoves,
                         ::testing::Values(dyntraj::ModifierKind::bump,
                                           dyntraj::ModifierKind::gaussian),
                         [](const auto& info) { return std::string(to_string(info.param)); });

}  // namespace
