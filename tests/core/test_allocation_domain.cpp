// Time allocation at the edges of its domain: problems whose optimum costs nothing for every
// segment time (a cubic meets both ends of a minimum-snap segment), coincident waypoints, and
// magnitudes outside the input domain (input_domain.hpp).

#include <gtest/gtest.h>

#include <cmath>
#include <initializer_list>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/input_domain.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/time_allocation.hpp"
#include "expect_invalid_input.hpp"

namespace dyntraj {
namespace {

using test::expect_invalid_input;

/// The same problem with every derivative below s that `waypoints` leave free fixed to zero.
std::vector<Waypoint> with_free_derivatives_zero(std::vector<Waypoint> waypoints, Minimize m) {
  for (Waypoint& w : waypoints) {
    if (order_of(m) > 1 && !w.velocity) w.velocity = Eigen::Vector3d::Zero();
    if (order_of(m) > 2 && !w.acceleration) w.acceleration = Eigen::Vector3d::Zero();
    if (order_of(m) > 3 && !w.jerk) w.jerk = Eigen::Vector3d::Zero();
  }
  return waypoints;
}

/// Which derivatives each waypoint fixes, e.g. "[v a] [j]".
std::string fixed_pattern(const std::vector<Waypoint>& waypoints) {
  std::string text;
  for (const Waypoint& w : waypoints)
    text += std::string("[") + (w.velocity ? "v" : "") + (w.acceleration ? "a" : "") +
            (w.jerk ? "j" : "") + "] ";
  return text;
}

TimeAllocationOptions free_ends(Minimize m, double v, double a) {
  TimeAllocationOptions o;
  o.minimize = m;
  o.limits.velocity = v;
  o.limits.acceleration = a;
  o.rest_to_rest = false;  // what `dyntraj solve` does: only the given derivatives are fixed
  return o;
}

// The documented example: [0,0,1] → [5,0,1] from rest to rest (velocities only), v = 3, a = 2,
// minimum snap. Any cubic has zero snap, so the optimum for each T is the rest-to-rest cubic, whose
// peak acceleration 6d/T² meets a = 2 at T = √(6·5/2) = √15 s (peak speed 1.5d/T = 1.94 < 3).
TEST(ZeroCostAllocation, RestToRestCubicMeetsTheAccelerationLimitExactly) {
  const std::vector<Waypoint> waypoints = {
      {.id = 0, .position = {0, 0, 1}, .velocity = Eigen::Vector3d::Zero()},
      {.id = 1, .position = {5, 0, 1}, .velocity = Eigen::Vector3d::Zero()}};
  const TimeAllocationResult r = allocate_times(waypoints, free_ends(Minimize::snap, 3.0, 2.0));
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NE(r.status, AllocationStatus::optimizer_failed) << r.message;
  EXPECT_NEAR(r.duration, std::sqrt(15.0), 1e-3 * std::sqrt(15.0));
  EXPECT_LE(r.max_acceleration, 2.0 * (1.0 + 1e-9));
  EXPECT_NEAR(r.max_acceleration, 2.0, 1e-3);
  EXPECT_NEAR(r.cost, 0.0, 1e-9);
}

// Two waypoints with a random pattern of fixed zero derivatives whose conditions leave a zero-cost
// optimum for every T (positions plus fixed derivatives ≤ s: a polynomial of degree < s fits), for
// every objective. Leaving a derivative free must never cost more than 10 % over fixing it to zero:
// the polynomial at the shortest T within the limits, or, where fixing the free end derivatives to
// zero is shorter (from rest the cubic peaks at 3d/T, the rest-to-rest septic at 2.19d/T: a
// binding speed limit), that one. One limit binds, the optimiser never gives up, and
// aggressiveness 1 is never slower.
TEST(ZeroCostAllocation, FreeDerivativesNeverCostMoreThanTenPercentOverFixingThemToZero) {
  std::mt19937 rng(20261225u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), length(0.5, 30.0), limit(0.5, 12.0);
  std::bernoulli_distribution coin(0.3);
  int cases = 0;
  for (Minimize m : {Minimize::acceleration, Minimize::jerk, Minimize::snap}) {
    for (int trial = 0; trial < 60; ++trial) {
      // One draw per statement: the order of a call's arguments is the compiler's.
      const double dx = unit(rng), dy = unit(rng), dz = unit(rng);
      const Eigen::Vector3d direction = Eigen::Vector3d(dx, dy, dz).normalized();
      const double x = unit(rng), y = unit(rng), z = unit(rng);
      std::vector<Waypoint> waypoints(2);
      waypoints[0].position = Eigen::Vector3d(x, y, 1.0 + z);
      waypoints[1].position = waypoints[0].position + length(rng) * direction;
      waypoints[1].id = 1;
      int conditions = 2;
      for (Waypoint& w : waypoints)
        for (int k = 1; k < order_of(m); ++k)
          if (coin(rng)) {
            *(k == 1 ? &w.velocity : k == 2 ? &w.acceleration : &w.jerk) = Eigen::Vector3d::Zero();
            ++conditions;
          }
      const double v = limit(rng), a = limit(rng);
      TimeAllocationOptions o = free_ends(m, v, a);
      if (conditions > order_of(m)) continue;  // J > 0: not a zero-cost problem
      // Both end jerks fixed and nothing else leaves every quadratic optimal: no unique answer.
      if (m == Minimize::snap && conditions == 4 && waypoints[0].jerk && waypoints[1].jerk) {
        EXPECT_THROW((void)allocate_times(waypoints, o), InvalidInput);
        continue;
      }
      SCOPED_TRACE(std::string(to_string(m)) + " trial " + std::to_string(trial) +
                   ", fixed: " + fixed_pattern(waypoints));
      const TimeAllocationResult base = allocate_times(waypoints, o);
      ASSERT_TRUE(base.ok()) << base.message;
      EXPECT_NE(base.status, AllocationStatus::optimizer_failed) << base.message;
      EXPECT_NEAR(std::max(base.max_speed / v, base.max_acceleration / a), 1.0, 1e-3)
          << "not at the limits: " << base.message;
      EXPECT_LE(base.max_speed, v * (1.0 + 1e-9));
      EXPECT_LE(base.max_acceleration, a * (1.0 + 1e-9));
      const TimeAllocationResult fixed =
          allocate_times(with_free_derivatives_zero(waypoints, m), o);
      o.aggressiveness = 1.0;
      const TimeAllocationResult fast = allocate_times(waypoints, o);
      ASSERT_TRUE(fixed.ok() && fast.ok()) << fixed.message << " / " << fast.message;
      EXPECT_LE(base.duration, 1.1 * fixed.duration)
          << "free " << base.duration << " s, fixed " << fixed.duration << " s (" << base.message
          << ")";
      EXPECT_LE(fast.duration, base.duration * (1.0 + 1e-9));
      EXPECT_LE(fast.max_speed, v * (1.0 + 1e-9));
      EXPECT_LE(fast.max_acceleration, a * (1.0 + 1e-9));
      ++cases;
    }
  }
  EXPECT_GE(cases, 80);  // most draws are zero-cost problems
}

// 20 m from rest to rest (velocities only) at v = 3, a = 2, minimum snap: the cubic's peak speed
// 1.5d/T binds at T = 10 s (its peak acceleration 6d/T² = 1.2 is below a); fixing the end
// accelerations and jerks to zero instead gives the septic, 2.1875d/T = 3 at 14.6 s. The
// minimum-time profile is 8.17 s, a bound no smooth trajectory reaches. Aggressiveness only helps.
TEST(ZeroCostAllocation, TwentyMetresAtRestIsTheCubicAtTheSpeedLimit) {
  const std::vector<Waypoint> waypoints = {
      {.id = 0, .position = {0, 0, 1}, .velocity = Eigen::Vector3d::Zero()},
      {.id = 1, .position = {20, 0, 1}, .velocity = Eigen::Vector3d::Zero()}};
  TimeAllocationOptions o = free_ends(Minimize::snap, 3.0, 2.0);
  const TimeAllocationResult base = allocate_times(waypoints, o);
  o.aggressiveness = 1.0;
  const TimeAllocationResult aggressive = allocate_times(waypoints, o);
  ASSERT_TRUE(base.ok() && aggressive.ok());
  EXPECT_NE(base.status, AllocationStatus::optimizer_failed) << base.message;
  EXPECT_NEAR(base.duration, 10.0, 1e-2);
  EXPECT_NEAR(base.max_speed, 3.0, 1e-3);
  EXPECT_LE(aggressive.duration, base.duration * 1.01);
  EXPECT_GE(aggressive.duration, 8.16);
}

TEST(AllocationInput, CoincidentConsecutiveWaypointsAreRefusedNamingBoth) {
  std::vector<Waypoint> waypoints = {{.id = 7, .position = {0, 0, 1}},
                                     {.id = 8, .position = {4, 0, 1}},
                                     {.id = 9, .position = {4, 0, 1}},
                                     {.id = 10, .position = {8, 0, 1}}};
  TimeAllocationOptions o = free_ends(Minimize::snap, 1.0, 1.0);
  o.rest_to_rest = true;
  expect_invalid_input([&] { (void)allocate_times(waypoints, o); },
                       "waypoints[1] (id 8) and waypoints[2] (id 9) are at the same position");
  // A fixed segment time makes the hover the caller's: allowed.
  o.fixed_segment_times = {0.0, 1.0, 0.0};
  const TimeAllocationResult hover = allocate_times(waypoints, o);
  EXPECT_TRUE(hover.ok()) << hover.message;
  // So does a loop that leaves and comes back with a nonzero fixed velocity.
  o.fixed_segment_times.clear();
  waypoints[1].velocity = Eigen::Vector3d(0.5, 0, 0);
  EXPECT_TRUE(allocate_times(waypoints, o).ok());
}

TEST(AllocationInput, MagnitudesOutsideTheDomainAreRefusedNamingTheValue) {
  std::vector<Waypoint> waypoints = {{.id = 0, .position = {0, 0, 1}},
                                     {.id = 1, .position = {1e300, 0, 1}}};
  const TimeAllocationOptions o = free_ends(Minimize::snap, 1.0, 1.0);
  expect_invalid_input([&] { (void)allocate_times(waypoints, o); },
                       "waypoints[1].position[0] must be within [-1e+06, 1e+06], got 1e+300");
  expect_invalid_input([&] { (void)solve_minimum_derivative(waypoints, {1.0}); },
                       "waypoints[1].position[0] must be within [-1e+06, 1e+06], got 1e+300");
  waypoints[1].position.x() = 1e6;  // the bound itself is inside
  EXPECT_NO_THROW((void)solve_minimum_derivative(waypoints, {1.0}));
  waypoints[0].velocity = Eigen::Vector3d(0, -2e6, 0);
  expect_invalid_input([&] { (void)solve_minimum_derivative(waypoints, {1.0}); },
                       "waypoints[0].velocity[1] must be within [-1e+06, 1e+06], got -2e+06");
  waypoints[0].velocity.reset();
  expect_invalid_input([&] { (void)solve_minimum_derivative(waypoints, {2e6}); },
                       "segment_times[0] must be > 0 and <= 1e+06, got 2e+06");
  TimeAllocationOptions fast = o;
  fast.limits.velocity = 1e7;
  expect_invalid_input([&] { (void)allocate_times(waypoints, fast); },
                       "limits.velocity must be within [0.001, 1e+06], got 1e+07");
  fast.limits.velocity = 1e-4;
  expect_invalid_input([&] { (void)allocate_times(waypoints, fast); },
                       "limits.velocity must be within [0.001, 1e+06], got 0.0001");
}

// The README's call with the times as a braced list compiles and equals the span form.
TEST(AllocationInput, BracedSegmentTimesEqualTheSpanForm) {
  const std::vector<Waypoint> waypoints = {
      {.id = 0, .position = {0, 0, 1}, .velocity = Eigen::Vector3d::Zero()},
      {.id = 1, .position = {4, 2, 1}},
      {.id = 2, .position = {8, 0, 2}, .velocity = Eigen::Vector3d::Zero()}};
  const std::vector<double> times = {2.0, 1.5};
  const MinimumDerivativeResult braced =
      solve_minimum_derivative(waypoints, {2.0, 1.5}, Minimize::snap);
  const MinimumDerivativeResult spanned = solve_minimum_derivative(waypoints, times);
  EXPECT_EQ(braced.cost, spanned.cost);
  EXPECT_EQ(braced.trajectory.evaluate(1.7).position, spanned.trajectory.evaluate(1.7).position);
}

}  // namespace
}  // namespace dyntraj
