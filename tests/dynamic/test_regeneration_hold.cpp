// Deferred regenerations (tuning.regeneration_hold): a regeneration starts only where its stitching
// window ends clear of a waypoint just ahead and of a bump decaying across it; if that lies beyond
// the longest deferral, clear of the waypoint alone; if that does too, at once.

#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <vector>

#include "dynamic_fixtures.hpp"
#include "dyntraj/dyntraj.hpp"

namespace {

using dyntraj::DynamicEvent;
using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using dyntraj::EventKind;
using dyntraj::ModificationOutcome;
using dyntraj::Waypoint;
using dyntraj::test::course;
using dyntraj::test::fly_to;
using dyntraj::test::start_state;
using dyntraj::test::target_of;
using dyntraj::test::time_of;
using Eigen::Vector3d;

constexpr double kStep = 0.01;  // [s] the control loop of fly_to

DynamicTrajectoryOptions simulated(double hold) {
  DynamicTrajectoryOptions o;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 5.0;
  o.mode = dyntraj::RegenerationMode::simulated_clock;
  o.simulated_computation_time = 0.1;
  o.tuning.regeneration_hold = hold;
  return o;
}

/// The course, with T_computation = 0.1 s whatever the waypoint count: every stitching window is
/// α·0.1 s long.
DynamicTrajectory& fly_course(DynamicTrajectory& traj) {
  for (std::size_t n = 1; n <= 40; ++n) traj.set_computation_time(n, 0.1);
  traj.set_waypoints(course());
  return traj;
}

/// The stitching window of every regeneration [s].
double window_of(const DynamicTrajectory& traj) { return traj.options().alpha * 0.1; }

/// When the first regeneration covering request `id` started (nullopt: none started).
std::optional<double> start_of(const std::vector<DynamicEvent>& events, std::uint64_t id) {
  for (const DynamicEvent& e : events)
    if (e.kind == EventKind::regeneration_started && e.regeneration >= id) return e.time;
  return std::nullopt;
}

/// Flies to `until` and returns the events; `bump_end` gets the latest end of a live bump seen.
std::vector<DynamicEvent> fly_and_drain(DynamicTrajectory& traj, double until,
                                        double* bump_end = nullptr) {
  std::vector<DynamicEvent> events;
  for (double t = traj.now(); t < until; t += kStep) {
    fly_to(traj, std::min(until, t + kStep), kStep);
    for (DynamicEvent& e : traj.drain_events()) events.push_back(std::move(e));
    if (bump_end != nullptr)
      for (const dyntraj::BumpModifier& b : traj.live_bumps())
        *bump_end = std::max(*bump_end, b.end);
  }
  return events;
}

TEST(RegenerationHold, WindowEndingJustBeforeAWaypointWaitsUntilItIsPassed) {
  for (const double hold : {0.0, 0.6}) {
    SCOPED_TRACE(hold);
    DynamicTrajectory traj(start_state(), simulated(hold));
    fly_course(traj);
    const double t2 = time_of(traj, 2);
    fly_to(traj, t2 - 0.55);  // outside the security zone (0.5 s), inside the hold (0.6 s)
    const double requested = traj.now();
    const double window = window_of(traj);
    const auto r = traj.modify_waypoint(6, target_of(traj, 6) + Vector3d(0, 0.5, 0));
    ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
    const auto events = fly_and_drain(traj, t2 + 2.5);
    const auto started = start_of(events, r.regeneration);
    ASSERT_TRUE(started.has_value());
    if (hold == 0.0) {
      EXPECT_NEAR(*started, requested, 1e-12);
      EXPECT_EQ(traj.stats().deferred, 0u);
    } else {
      // Its window ends 0.05 s past waypoint 2 at the earliest, and it waited no more than needed.
      EXPECT_GE(*started + window, t2 + 0.05 - 1e-9);
      EXPECT_LE(*started + window, t2 + 0.05 + kStep + 1e-9);
      EXPECT_EQ(traj.stats().deferred, 1u);
    }
    ASSERT_TRUE(traj.swap_time(r.regeneration).has_value());
  }
}

// A regeneration held by the next waypoint, whose move then becomes a bump: once the waypoint is
// passed it still waits until the bump has decayed (its jerk would be in the swapping state), even
// past the hold itself.
TEST(RegenerationHold, WaitsForABumpDecayingAcrossTheWindowEnd) {
  DynamicTrajectory traj(start_state(), simulated(0.6));
  fly_course(traj);
  const double t2 = time_of(traj, 2);
  fly_to(traj, t2 - 0.55);
  const double requested = traj.now();
  const double window = window_of(traj);
  const auto r = traj.modify_waypoint(6, target_of(traj, 6) + Vector3d(0, 0.5, 0));
  ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  fly_to(traj, t2 - 0.3);
  ASSERT_EQ(traj.modify_waypoint(2, target_of(traj, 2) + Vector3d(0, 0.15, 0)).outcome,
            ModificationOutcome::modifier);
  double decayed = -1.0;  // the latest end of a bump of this move (remainders included)
  for (const dyntraj::BumpModifier& b : traj.live_bumps()) decayed = std::max(decayed, b.end);
  // The test needs a bump that outlasts the hold counted from the request.
  ASSERT_GT(decayed - window, requested + traj.options().tuning.regeneration_hold);
  const auto events = fly_and_drain(traj, t2 + 3.0, &decayed);
  const auto started = start_of(events, r.regeneration);
  ASSERT_TRUE(started.has_value());
  EXPECT_GE(*started + window, decayed - 1e-9);
  EXPECT_LE(*started + window, decayed + kStep + 1e-9);
  EXPECT_EQ(traj.stats().deferred, 1u);
  EXPECT_EQ(traj.stats().failed, 0u) << traj.stats().last_failure;
}

// A bump whose decay comes too late for the longest deferral does not make the regeneration start
// at once: it still waits until its window ends past the waypoint just ahead.
TEST(RegenerationHold, PastALateBumpStillWaitsForTheWaypointAhead) {
  const double hold = 0.1;  // the longest deferral: 3 × 0.1 s
  DynamicTrajectory traj(start_state(), simulated(hold));
  fly_course(traj);
  const double t2 = time_of(traj, 2);
  const double window = window_of(traj);
  fly_to(traj, t2 - window - 0.02);  // a start now ends its window 0.02 s before waypoint 2
  const double requested = traj.now();
  const auto r = traj.modify_waypoint(6, target_of(traj, 6) + Vector3d(0, 0.5, 0));
  ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  ASSERT_EQ(traj.modify_waypoint(2, target_of(traj, 2) + Vector3d(0, 0.05, 0)).outcome,
            ModificationOutcome::modifier);
  double decayed = -1.0;
  for (const dyntraj::BumpModifier& b : traj.live_bumps()) decayed = std::max(decayed, b.end);
  // The test needs a bump whose decay lies beyond the longest deferral.
  ASSERT_GT(decayed - window, requested + 3.0 * hold + kStep);
  const auto events = fly_and_drain(traj, t2 + 3.0);
  const auto started = start_of(events, r.regeneration);
  ASSERT_TRUE(started.has_value());
  EXPECT_GE(*started + window, t2 + 0.05 - 1e-9);
  EXPECT_LE(*started + window, t2 + 0.05 + kStep + 1e-9);
  EXPECT_GE(traj.stats().deferred, 1u);
  ASSERT_TRUE(traj.swap_time(r.regeneration).has_value());
}

// Waypoints closer in time than the hold leave no clear start: waiting would only move the start
// to another bad moment, so the regeneration starts at once.
TEST(RegenerationHold, StartsAtOnceWhenNoClearStartComesInTime) {
  DynamicTrajectoryOptions o = simulated(0.6);
  o.limits.velocity = 2.0;
  std::vector<Waypoint> line;
  for (int i = 1; i <= 30; ++i) line.push_back({i, Vector3d(0.8 * i, 0.0, 1.0)});
  DynamicTrajectory traj(start_state(), o);
  for (std::size_t n = 1; n <= 40; ++n) traj.set_computation_time(n, 0.1);
  traj.set_waypoints(line);
  // Mid-course the waypoints are 0.4 s apart (0.8 m at 2 m/s): every start is held by one.
  fly_to(traj, time_of(traj, 10) - 0.3);
  ASSERT_LT(time_of(traj, 11) - time_of(traj, 10), 0.6);
  const double requested = traj.now();
  const auto r = traj.modify_waypoint(25, target_of(traj, 25) + Vector3d(0, 0.3, 0));
  ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  const auto events = fly_and_drain(traj, requested + 1.0);
  const auto started = start_of(events, r.regeneration);
  ASSERT_TRUE(started.has_value());
  EXPECT_NEAR(*started, requested, 1e-12);
  EXPECT_EQ(traj.stats().deferred, 0u);
}

}  // namespace
