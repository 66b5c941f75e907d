// Position bounds: the exact per-axis extent, and allocate_times keeping a trajectory inside the
// box of limits.position_min / position_max.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/position_bounds.hpp"
#include "dyntraj/time_allocation.hpp"
#include "expect_invalid_input.hpp"

namespace dyntraj {
namespace {

using test::expect_invalid_input;

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

/// A racing course: `n` points inside 30 × 30 m at z ∈ [0.5, 1.5] (low gates), legs turning
/// sharply, from rest to rest.
std::vector<Waypoint> low_course(std::mt19937_64& rng, int n) {
  std::vector<Waypoint> w;
  Eigen::Vector3d p(uniform(rng, 5, 25), uniform(rng, 5, 25), uniform(rng, 0.5, 1.5));
  double heading = uniform(rng, -M_PI, M_PI);
  for (int i = 0; i < n; ++i) {
    w.push_back({.id = i, .position = p});
    heading += (rng() % 2 ? 1 : -1) * uniform(rng, 0.5 * M_PI, 0.95 * M_PI);
    const double step = uniform(rng, 3.0, 8.0);
    p.x() = std::clamp(p.x() + step * std::cos(heading), 0.0, 30.0);
    p.y() = std::clamp(p.y() + step * std::sin(heading), 0.0, 30.0);
    p.z() = uniform(rng, 0.5, 1.5);
  }
  return w;
}

TimeAllocationOptions race_options(Minimize m) {
  TimeAllocationOptions o;
  o.minimize = m;
  o.limits.velocity = 12.0;
  o.limits.acceleration = 25.0;
  return o;
}

/// Dense samples of one axis: the lowest and highest value seen.
std::pair<double, double> sampled_range(const PiecewisePolynomial& p, int axis) {
  double lo = 1e300, hi = -1e300;
  const int samples = 20000;
  for (int k = 0; k <= samples; ++k) {
    const double z = p.evaluate(p.duration() * k / samples, 0)[axis];
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  return {lo, hi};
}

TEST(PositionExtent, AnalyticParabolaAndCubic) {
  // x(t) = 1 − 4t + 4t² on [0, 1]: minimum 0 at t = 0.5, maximum 1 at both ends (earliest: 0).
  // z(t) = t³ − 3t on [0, 2]: minimum −2 at t = 1, maximum 2 at t = 2.
  std::vector<double> c(3 * 4, 0.0);
  c[0] = 1.0, c[1] = -4.0, c[2] = 4.0;  // x
  c[8 + 1] = -3.0, c[8 + 3] = 1.0;      // z
  const PiecewisePolynomial p({2.0}, 4, c);
  const PositionExtent e = position_extent(p);
  EXPECT_NEAR(e.min.x(), 0.0, 1e-14);
  EXPECT_NEAR(e.min_time.x(), 0.5, 1e-12);
  EXPECT_NEAR(e.max.x(), 9.0, 1e-12);  // x(2) = 1 − 8 + 16
  EXPECT_NEAR(e.min.z(), -2.0, 1e-12);
  EXPECT_NEAR(e.min_time.z(), 1.0, 1e-9);
  EXPECT_NEAR(e.max.z(), 2.0, 1e-12);
  EXPECT_NEAR(e.max_time.z(), 2.0, 1e-12);
  // Over [1.5, 2] only: x rises from 4 to 9, z from −1.125 to 2.
  const PositionExtent part = position_extent(p, 1.5, 2.0);
  EXPECT_NEAR(part.min.x(), 4.0, 1e-12);
  EXPECT_NEAR(part.min.z(), -1.125, 1e-12);
  expect_invalid_input([&] { (void)position_extent(p, 1.0, 0.5); }, "t1");
}

TEST(PositionExtent, NeverAboveADenseSampleAndReached) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<Waypoint> w = low_course(rng, 6);
    const TimeAllocationResult r = allocate_times(w, race_options(Minimize::snap));
    ASSERT_TRUE(r.ok());
    const PositionExtent e = position_extent(r.trajectory);
    for (int axis = 0; axis < 3; ++axis) {
      const auto [lo, hi] = sampled_range(r.trajectory, axis);
      EXPECT_LE(e.min[axis], lo + 1e-12);
      EXPECT_GE(e.max[axis], hi - 1e-12);
      EXPECT_NEAR(r.trajectory.evaluate(e.min_time[axis], 0)[axis], e.min[axis], 1e-9);
      EXPECT_NEAR(r.trajectory.evaluate(e.max_time[axis], 0)[axis], e.max[axis], 1e-9);
      EXPECT_NEAR(lo, e.min[axis], 1e-4);  // the samples come close to the exact extremum
      EXPECT_DOUBLE_EQ(r.min_position[axis], e.min[axis]);
      EXPECT_DOUBLE_EQ(r.max_position[axis], e.max[axis]);
    }
  }
}

TEST(PositionBounds, InvalidBoxesAreNamed) {
  const std::vector<Waypoint> w = {{.id = 0, .position = {0, 0, 1}},
                                   {.id = 1, .position = {5, 0, 1}}};
  TimeAllocationOptions o = race_options(Minimize::snap);
  o.limits.position_min[2] = std::nan("");
  expect_invalid_input([&] { (void)allocate_times(w, o); }, "limits.position_min[2]");
  o.limits.position_min[2] = 2.0;
  o.limits.position_max[2] = 2.0;
  expect_invalid_input([&] { (void)allocate_times(w, o); }, "limits.position_max[2]");
  o.limits.position_min[2].reset();
  o.limits.position_max[0] = 1e300;
  expect_invalid_input([&] { (void)allocate_times(w, o); }, "limits.position_max[0]");
}

TEST(PositionBounds, WaypointOutsideTheBoxIsInfeasibleAndNamed) {
  const std::vector<Waypoint> w = {{.id = 4, .position = {0, 0, 1}},
                                   {.id = 9, .position = {5, 0, 0.1}},
                                   {.id = 2, .position = {9, 0, 1}}};
  TimeAllocationOptions o = race_options(Minimize::snap);
  o.limits.position_min[2] = 0.3;
  const TimeAllocationResult r = allocate_times(w, o);
  EXPECT_EQ(r.status, AllocationStatus::infeasible);
  EXPECT_NE(r.message.find("waypoints[1] (id 9)"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("position_min[2]"), std::string::npos) << r.message;
  EXPECT_TRUE(r.trajectory.empty());
}

// A start diving at 4 m/s from 1 m towards a point 1 m up, 6 m away, with a floor at 0.5: the
// unbounded jerk-optimal path dips under 0.5; bounded, it touches the floor (tangentially, to the
// contact margin) and never goes below it.
TEST(PositionBounds, ADiveIsBentToTouchTheFloor) {
  const std::vector<Waypoint> w = {
      {.id = 0, .position = {0, 0, 1}, .velocity = Eigen::Vector3d(2, 0, -4)},
      {.id = 1, .position = {6, 0, 1}}};
  TimeAllocationOptions o = race_options(Minimize::jerk);
  o.rest_to_rest = false;
  o.limits.velocity = 6.0;
  const TimeAllocationResult free = allocate_times(w, o);
  ASSERT_TRUE(free.ok()) << free.message;
  ASSERT_LT(position_extent(free.trajectory).min.z(), 0.45);
  o.limits.position_min[2] = 0.5;
  const TimeAllocationResult r = allocate_times(w, o);
  ASSERT_TRUE(r.ok()) << r.message;
  const PositionExtent e = position_extent(r.trajectory);
  EXPECT_GE(e.min.z(), 0.5 - 1e-9);
  EXPECT_LE(e.min.z(), 0.5 + 1e-4) << "touches the floor";
  EXPECT_NEAR(r.min_position.z(), e.min.z(), 0.0);
  EXPECT_LE(r.max_speed, o.limits.velocity * (1 + 1e-9));
  EXPECT_LE(r.max_acceleration, o.limits.acceleration * (1 + 1e-9));
  EXPECT_TRUE(r.trajectory.evaluate(0.0, 1).isApprox(Eigen::Vector3d(2, 0, -4), 1e-9));
  EXPECT_TRUE(r.trajectory.evaluate(r.duration, 0).isApprox(Eigen::Vector3d(6, 0, 1), 1e-9));
}

struct Case {
  Minimize minimize;
  double aggressiveness;
  bool thrust;
};

class BoundedCourses : public ::testing::TestWithParam<Case> {};

// Seeded random low courses: without the floor some trajectories dip below it (the property can
// fail); with it every result is inside the box exactly, within every limit, through every
// waypoint, and costs little time.
TEST_P(BoundedCourses, StayInsideTheBoxExactlyWithinEveryLimit) {
  const Case c = GetParam();
  std::mt19937_64 rng(11 + static_cast<int>(c.minimize));
  int below_without = 0, count = 0;
  double worst_cost = 1.0;
  for (int trial = 0; trial < 12; ++trial) {
    const std::vector<Waypoint> w = low_course(rng, 8 + trial % 7);
    TimeAllocationOptions o = race_options(c.minimize);
    o.aggressiveness = c.aggressiveness;
    if (c.thrust) {
      o.limits.thrust_max = 3.3 * 9.81;
      o.limits.acceleration = 40.0;
    }
    const TimeAllocationResult open = allocate_times(w, o);
    ASSERT_TRUE(open.ok()) << open.message;
    // Tight: just under the lowest and over the highest point of the course.
    double floor = 1e300, ceiling = -1e300;
    for (const Waypoint& p : w) {
      floor = std::min(floor, p.position.z() - 0.05);
      ceiling = std::max(ceiling, p.position.z() + 0.05);
    }
    const PositionExtent open_extent = position_extent(open.trajectory);
    if (open_extent.min.z() < floor - 1e-6 || open_extent.max.z() > ceiling + 1e-6) ++below_without;
    o.limits.position_min[2] = floor;
    o.limits.position_max[2] = ceiling;
    o.limits.position_min[0] = -0.5;
    o.limits.position_max[0] = 30.5;
    const TimeAllocationResult r = allocate_times(w, o);
    ASSERT_TRUE(r.ok()) << "trial " << trial << ": " << r.message;
    ++count;
    const PositionExtent e = position_extent(r.trajectory);
    EXPECT_GE(e.min.z(), floor - 1e-9) << trial;
    EXPECT_LE(e.max.z(), ceiling + 1e-9) << trial;
    EXPECT_GE(e.min.x(), -0.5 - 1e-9) << trial;
    EXPECT_LE(e.max.x(), 30.5 + 1e-9) << trial;
    EXPECT_LE(max_norm(r.trajectory, 1).value, o.limits.velocity * (1 + 1e-9)) << trial;
    EXPECT_LE(max_norm(r.trajectory, 2).value, o.limits.acceleration * (1 + 1e-9)) << trial;
    if (c.thrust) EXPECT_LE(r.max_thrust, *o.limits.thrust_max * (1 + 1e-9)) << trial;
    for (int k = 0; k + 1 < static_cast<int>(w.size()); ++k)
      EXPECT_TRUE(
          r.trajectory.evaluate(r.trajectory.segment_start(k), 0).isApprox(w[k].position, 1e-9))
          << trial << " waypoint " << k;
    EXPECT_TRUE(r.trajectory.evaluate(r.duration, 0).isApprox(w.back().position, 1e-9));
    EXPECT_EQ(r.segment_times.size(), w.size() - 1);
    worst_cost = std::max(worst_cost, r.duration / open.duration);
  }
  EXPECT_GT(below_without, 0) << "no course left the box without it: the test proves nothing";
  EXPECT_EQ(count, 12);
  EXPECT_LT(worst_cost, 1.5) << "the floor should cost little time";
}

INSTANTIATE_TEST_SUITE_P(
    Objectives, BoundedCourses,
    ::testing::Values(Case{Minimize::snap, 0.0, false}, Case{Minimize::jerk, 0.0, false},
                      Case{Minimize::acceleration, 0.0, false}, Case{Minimize::snap, 1.0, false},
                      Case{Minimize::jerk, 1.0, false}, Case{Minimize::snap, 0.0, true},
                      Case{Minimize::jerk, 1.0, true}));

// A fixed segment is the caller's: the box is not applied to it and it is not bent.
TEST(PositionBounds, FixedSegmentsAreKept) {
  std::mt19937_64 rng(3);
  const std::vector<Waypoint> w = low_course(rng, 6);
  TimeAllocationOptions o = race_options(Minimize::snap);
  const TimeAllocationResult open = allocate_times(w, o);
  ASSERT_TRUE(open.ok());
  o.fixed_segment_times.assign(w.size() - 1, 0.0);
  o.fixed_segment_times[0] = open.segment_times[0];
  o.limits.position_min[2] = 0.3;
  const TimeAllocationResult r = allocate_times(w, o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_DOUBLE_EQ(r.segment_times[0], open.segment_times[0]);
  for (int i = 1; i < r.trajectory.segment_count(); ++i) {
    const double from = r.trajectory.segment_start(i);
    EXPECT_GE(position_extent(r.trajectory, from, from + r.segment_times[i]).min.z(), 0.3 - 1e-9);
  }
}

}  // namespace
}  // namespace dyntraj
