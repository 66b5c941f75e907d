// Waypoint-list updates in flight (reordering, re-appending passed ids): each case is a bug fuzzing
// once found (tests/fuzz/fuzz_dynamic.cpp), named after what went wrong; each input is also a seed
// in tests/fuzz/corpus/dynamic/.

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "dyntraj/dyntraj.hpp"

namespace {

using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using dyntraj::ModificationOutcome;
using dyntraj::State;
using dyntraj::Waypoint;
using Eigen::Vector3d;

DynamicTrajectoryOptions simulated() {
  DynamicTrajectoryOptions o;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 5.0;
  o.mode = dyntraj::RegenerationMode::simulated_clock;
  o.simulated_computation_time = 0.4;
  return o;
}

void expect_increasing_and_ahead(DynamicTrajectory& traj, const char* when) {
  double previous = traj.now();
  for (const auto& w : traj.waypoint_times()) {
    EXPECT_GT(w.time, previous) << when << ": waypoint " << w.id;
    previous = w.time;
  }
}

// fuzz_dynamic crash-9166e9f8: a mid-flight set_waypoints listing known ids in another order was
// timed by the old reference until its regeneration went live, so waypoint_times() ran backwards
// (and an old time could mark a waypoint of the new list passed that was never flown to).
TEST(WaypointListUpdates, ReorderedSetWaypointsKeepsTimesInFlightOrder) {
  DynamicTrajectory traj(State{}, simulated());
  traj.set_waypoints(std::vector<Waypoint>{{1, Vector3d(4, 0, 0)},
                                           {2, Vector3d(8, 2, 0)},
                                           {3, Vector3d(12, 0, 0)},
                                           {4, Vector3d(16, 2, 0)}});
  traj.set_time(0.5);
  const auto r = traj.set_waypoints(std::vector<Waypoint>{{1, Vector3d(4, 0, 0)},
                                                          {3, Vector3d(8, 2, 0)},
                                                          {2, Vector3d(12, 0, 0)},
                                                          {4, Vector3d(16, 2, 0)}});
  ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  expect_increasing_and_ahead(traj, "before the swap");
  for (double t = 0.5; t < 3.0; t += 0.01) traj.set_time(t);
  ASSERT_TRUE(traj.swap_time(r.regeneration).has_value());
  expect_increasing_and_ahead(traj, "after the swap");
  for (const auto& w : traj.waypoint_times())
    for (const Waypoint& target : traj.waypoints())
      if (target.id == w.id)
        EXPECT_LE((traj.preview(w.time).position - target.position).norm(), 1e-6) << w.id;
}

// The same with a passed id appended again (a circuit's next lap): the old passing time made the
// new waypoint count as passed the moment it was appended, and it was never flown to.
TEST(WaypointListUpdates, ReappendedPassedIdIsFlownTo) {
  DynamicTrajectory traj(State{}, simulated());
  traj.set_waypoints(std::vector<Waypoint>{
      {1, Vector3d(3, 0, 0)}, {2, Vector3d(6, 2, 0)}, {3, Vector3d(9, 0, 0)}});
  double t = 0.0;
  while (traj.passed_waypoints().empty()) traj.set_time(t += 0.01);
  ASSERT_EQ(traj.passed_waypoints().front().id, 1);
  const auto r = traj.append_waypoint({1, Vector3d(12, 2, 0)});
  ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  EXPECT_EQ(traj.passed_waypoints().size(), 1u) << "the appended waypoint 1 counts as passed";
  for (const double end = t + 3.0; t < end; t += 0.01) traj.set_time(t);
  ASSERT_TRUE(traj.swap_time(r.regeneration).has_value());
  const auto times = traj.waypoint_times();
  const auto it = std::find_if(times.begin(), times.end(), [](const auto& w) { return w.id == 1; });
  ASSERT_NE(it, times.end()) << "the appended waypoint 1 is not in the live plan";
  EXPECT_LE((traj.preview(it->time).position - Vector3d(12, 2, 0)).norm(), 1e-6);
  expect_increasing_and_ahead(traj, "after the swap");
}

// fuzz_dynamic: the same when the stitching window of a regeneration dropped the old waypoint
// (passed on the swap): that plan kept the old passing time among its dropped ones, so the next
// regeneration, after an append or a new list with that id, dropped the new waypoint too and
// passed it at its old time.
void fly_again_to_an_id_once_dropped_by_a_stitching_window(bool append) {
  DynamicTrajectory traj(State{}, simulated());
  traj.set_waypoints(std::vector<Waypoint>{{1, Vector3d(3, 0, 0)}, {2, Vector3d(6, 2, 0)}});
  double t = 0.0;
  const double t1 = traj.waypoint_times().front().time;
  while (t < t1 - 0.1) traj.set_time(t += 0.01);
  const auto extended = traj.append_waypoint({3, Vector3d(9, 0, 0)});  // its window covers 1
  ASSERT_EQ(extended.outcome, ModificationOutcome::regenerate);
  while (traj.passed_waypoints().size() < 3 && t < 30.0) traj.set_time(t += 0.01);
  const std::vector<Waypoint> again{{1, Vector3d(12, 2, 0)}};
  const auto r = append ? traj.append_waypoints(again) : traj.set_waypoints(again);
  ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  const auto live = [&] {
    const auto swap = traj.swap_time(r.regeneration);
    return swap && *swap <= traj.now();
  };
  for (const double end = t + 3.0; t < end && !live();) traj.set_time(t += 0.01);
  ASSERT_TRUE(live()) << "the regeneration flying the appended waypoint never went live";
  const auto times = traj.waypoint_times();
  const auto it = std::find_if(times.begin(), times.end(), [](const auto& w) { return w.id == 1; });
  ASSERT_NE(it, times.end()) << "the appended waypoint 1 is not in the live plan";
  EXPECT_LE((traj.preview(it->time).position - Vector3d(12, 2, 0)).norm(), 1e-6);
  while (traj.passed_waypoints().size() < 4 && t < 30.0) traj.set_time(t += 0.01);
  const auto passed = traj.passed_waypoints();
  for (std::size_t i = 1; i < passed.size(); ++i)
    EXPECT_GE(passed[i].time, passed[i - 1].time) << "passing times decrease at " << passed[i].id;
}

TEST(WaypointListUpdates, ReappendedIdOnceDroppedByAStitchingWindowIsFlownTo) {
  fly_again_to_an_id_once_dropped_by_a_stitching_window(true);
}

TEST(WaypointListUpdates, ResetListWithAnIdOnceDroppedByAStitchingWindowIsFlownTo) {
  fly_again_to_an_id_once_dropped_by_a_stitching_window(false);
}

}  // namespace
