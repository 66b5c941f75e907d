// TimeAllocationOptions::aggressiveness: 0 is the default bit for bit, bad values are rejected,
// and above 0 the result keeps every limit exactly, interpolates every waypoint and fixed
// derivative, is C^{s−1} at the waypoints and never longer than at 0.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/polynomial.hpp"
#include "dyntraj/time_allocation.hpp"
#include "expect_invalid_input.hpp"

namespace dyntraj {
namespace {

struct Problem {
  std::vector<Waypoint> waypoints;
  TimeAllocationOptions options;
};

/// Seeded problems: random walks (steps N(0, 2 m)) or points in a random box (0.5–50 m), random
/// limits, cost, jerk limit and free ends; a fixed zero velocity at one interior waypoint in some.
Problem random_problem(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0), uniform01(0.0, 1.0);
  std::normal_distribution<double> step(0.0, 2.0);
  Problem c;
  const int n = std::uniform_int_distribution<int>(2, 30)(rng);
  const bool walk = uniform01(rng) < 0.5;
  const double extent = 0.5 * std::pow(100.0, uniform01(rng));
  for (int i = 0; i < n; ++i) {
    Waypoint w;
    w.id = i;
    if (walk && i > 0)
      w.position = c.waypoints.back().position + Eigen::Vector3d(step(rng), step(rng), step(rng));
    if (!walk) w.position = extent * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    c.waypoints.push_back(w);
  }
  c.options.minimize = static_cast<Minimize>(std::uniform_int_distribution<int>(2, 4)(rng));
  c.options.limits.velocity = 1.0 + 19.0 * uniform01(rng);
  c.options.limits.acceleration = 1.0 + 29.0 * uniform01(rng);
  if (uniform01(rng) < 0.25) c.options.limits.jerk = 2.0 + 98.0 * uniform01(rng);
  c.options.rest_to_rest = uniform01(rng) >= 0.2;
  if (n > 2 && uniform01(rng) < 0.2) c.waypoints[n / 2].velocity = Eigen::Vector3d::Zero();
  c.options.aggressiveness = 1.0;
  return c;
}

TimeAllocationResult allocate(const Problem& c, double aggressiveness) {
  TimeAllocationOptions options = c.options;
  options.aggressiveness = aggressiveness;
  return allocate_times(c.waypoints, options);
}

/// Value of p^(k) at the end of segment i (u = 1) or its start (u = 0).
Eigen::Vector3d derivative_at(const PiecewisePolynomial& p, int i, double tau, int k) {
  Eigen::Vector3d d;
  for (int axis = 0; axis < 3; ++axis)
    d[axis] = detail::horner(p.coefficients(i, axis), p.coefficient_count(), tau, k);
  return d;
}

/// max ‖v‖ (order 1) or ‖a‖ (order 2) over 401 samples per segment, both ends included.
double dense_max(const PiecewisePolynomial& p, int order) {
  double best = 0.0;
  for (int i = 0; i < p.segment_count(); ++i)
    for (int k = 0; k <= 400; ++k) {
      const State x = p.evaluate_segment(i, p.segment_duration(i) * k / 400.0);
      best = std::max(best, (order == 1 ? x.velocity : x.acceleration).norm());
    }
  return best;
}

/// Everything an aggressive result promises (see the file comment), and figures that are its own.
void expect_aggressive_valid(const Problem& c, const TimeAllocationResult& r,
                             const std::string& label) {
  ASSERT_TRUE(r.ok()) << label << ": " << r.message;
  const PiecewisePolynomial& p = r.trajectory;
  const int segments = static_cast<int>(c.waypoints.size()) - 1;
  ASSERT_EQ(p.segment_count(), segments) << label;
  const DynamicLimits& limits = c.options.limits;
  // Exact maxima within the limits, and a dense sample agrees with them.
  const double v = max_norm(p, 1).value, a = max_norm(p, 2).value, j = max_norm(p, 3).value;
  EXPECT_LE(v, limits.velocity * (1.0 + 1e-9)) << label;
  EXPECT_LE(a, limits.acceleration * (1.0 + 1e-9)) << label;
  if (limits.jerk) EXPECT_LE(j, *limits.jerk * (1.0 + 1e-9)) << label;
  const double dense_v = dense_max(p, 1), dense_a = dense_max(p, 2);
  EXPECT_LE(dense_v, v * (1.0 + 1e-12)) << label;
  EXPECT_LE(dense_a, a * (1.0 + 1e-12)) << label;
  EXPECT_GE(dense_v, v * (1.0 - 1e-3)) << label;
  EXPECT_GE(dense_a, a * (1.0 - 1e-3)) << label;
  // The stage reports the maxima before its stretch, scaled: equal up to round-off.
  EXPECT_NEAR(r.max_speed, v, 1e-12 * v) << label;
  EXPECT_NEAR(r.max_acceleration, a, 1e-12 * a) << label;
  EXPECT_NEAR(r.max_jerk, j, 1e-12 * std::max(j, 1.0)) << label;
  EXPECT_DOUBLE_EQ(r.duration, p.duration()) << label;
  for (int i = 0; i < segments; ++i)
    EXPECT_NEAR(p.segment_duration(i), r.segment_times[i], 1e-13 * p.duration()) << label;
  // Through every waypoint, with every fixed derivative (the rest-to-rest ends included).
  double scale = 1.0;
  for (const Waypoint& w : c.waypoints) scale = std::max(scale, w.position.cwiseAbs().maxCoeff());
  const int s = order_of(c.options.minimize);
  for (int w = 0; w <= segments; ++w) {
    const int i = std::min(w, segments - 1);
    const double tau = w < segments ? 0.0 : p.segment_duration(i);
    EXPECT_LE((derivative_at(p, i, tau, 0) - c.waypoints[w].position).norm(), 1e-9 * scale)
        << "waypoint " << w << " of " << label;
    for (int k = 1; k < s; ++k) {
      const double unit = limits.velocity * std::pow(limits.acceleration / limits.velocity, k - 1);
      const Eigen::Vector3d* fixed = c.waypoints[w].fixed_derivative(k);
      const bool rest = c.options.rest_to_rest && (w == 0 || w == segments);
      if (fixed != nullptr || rest) {
        const Eigen::Vector3d want = fixed != nullptr ? *fixed : Eigen::Vector3d::Zero();
        EXPECT_LE((derivative_at(p, i, tau, k) - want).norm(), 1e-9 * unit)
            << "order " << k << " at waypoint " << w << " of " << label;
      }
      // C^{s−1}: both sides of an interior waypoint agree to order s − 1.
      if (w > 0 && w < segments) {
        const Eigen::Vector3d left = derivative_at(p, w - 1, p.segment_duration(w - 1), k);
        const Eigen::Vector3d right = derivative_at(p, w, 0.0, k);
        EXPECT_LE((left - right).norm(), 1e-8 * std::max(unit, right.norm()))
            << "order " << k << " jumps at waypoint " << w << " of " << label;
      }
    }
  }
}

TEST(Aggressiveness, ZeroIsTheDefaultBitForBit) {
  std::mt19937 rng(41);
  for (int k = 0; k < 60; ++k) {
    Problem c = random_problem(rng);
    c.options.aggressiveness = TimeAllocationOptions{}.aggressiveness;
    const TimeAllocationResult base = allocate_times(c.waypoints, c.options);
    const TimeAllocationResult zero = allocate(c, 0.0);
    ASSERT_EQ(base.status, zero.status) << k;
    EXPECT_EQ(base.segment_times, zero.segment_times) << k;
    EXPECT_EQ(base.trajectory.coefficients(), zero.trajectory.coefficients()) << k;
    EXPECT_EQ(base.cost, zero.cost) << k;
    EXPECT_EQ(base.evaluations, zero.evaluations) << k;
    // Today's allocator: within its evaluation budget, and the minimum-derivative solution of its
    // own times (the stage's Hermite shapes are not).
    if (!zero.ok()) continue;
    EXPECT_LE(zero.evaluations, c.options.max_evaluations) << k;
    EXPECT_EQ(zero.message.find("aggressiveness"), std::string::npos) << k;
    std::vector<Waypoint> solved = c.waypoints;
    if (c.options.rest_to_rest)
      for (Waypoint* end : {&solved.front(), &solved.back()}) {
        if (!end->velocity) end->velocity = Eigen::Vector3d::Zero();
        if (!end->acceleration && order_of(c.options.minimize) > 2)
          end->acceleration = Eigen::Vector3d::Zero();
        if (!end->jerk && order_of(c.options.minimize) > 3) end->jerk = Eigen::Vector3d::Zero();
      }
    const PiecewisePolynomial p =
        solve_minimum_derivative(solved, zero.segment_times, c.options.minimize).trajectory;
    for (int i = 0; i < p.segment_count(); ++i) {
      const State want = p.evaluate_segment(i, 0.0), got = zero.trajectory.evaluate_segment(i, 0.0);
      EXPECT_LE((want.velocity - got.velocity).norm(), 1e-6 * c.options.limits.velocity)
          << "waypoint " << i << " of problem " << k;
      EXPECT_LE((want.acceleration - got.acceleration).norm(), 1e-6 * c.options.limits.acceleration)
          << "waypoint " << i << " of problem " << k;
    }
  }
}

TEST(Aggressiveness, OutOfRangeIsRejectedNamingTheField) {
  Problem c;
  c.waypoints.resize(3);
  c.waypoints[1].position = {1.0, 0.0, 0.0};
  c.waypoints[2].position = {1.0, 1.0, 0.0};
  c.options.limits = {2.0, 3.0, std::nullopt};
  for (double bad : {-1e-9, 1.0 + 1e-9, -1.0, 2.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()})
    test::expect_invalid_input([&] { (void)allocate(c, bad); }, "aggressiveness");
  EXPECT_TRUE(allocate(c, 0.0).ok());
  EXPECT_TRUE(allocate(c, 1.0).ok());
}

TEST(Aggressiveness, OneKeepsTheLimitsExactlyAndIsNeverLonger) {
  std::mt19937 rng(43);
  int shorter = 0;
  for (int k = 0; k < 120; ++k) {
    const Problem c = random_problem(rng);
    const std::string label = "problem " + std::to_string(k);
    const TimeAllocationResult fast = allocate(c, 1.0), base = allocate(c, 0.0);
    expect_aggressive_valid(c, fast, label);
    if (HasFatalFailure()) return;
    EXPECT_LE(fast.duration, base.duration) << label;
    if (fast.duration < 0.97 * base.duration) ++shorter;
  }
  // Measured: 5–20 % shorter on the benchmark's walks; most problems gain more than 3 %.
  EXPECT_GE(shorter, 60);
}

TEST(Aggressiveness, IntermediateValuesAreValidAndBetweenTheEnds) {
  std::mt19937 rng(47);
  for (int k = 0; k < 30; ++k) {
    const Problem c = random_problem(rng);
    const TimeAllocationResult base = allocate(c, 0.0);
    for (double aggressiveness : {0.25, 0.5, 0.75}) {
      const std::string label = std::to_string(aggressiveness) + ", problem " + std::to_string(k);
      const TimeAllocationResult r = allocate(c, aggressiveness);
      expect_aggressive_valid(c, r, label);
      if (HasFatalFailure()) return;
      EXPECT_LE(r.duration, base.duration) << label;
    }
  }
}

// As TimeAllocation.DurationShrinksAsTheLimitsGrow: twice the limits admit the old trajectory
// flown √2 (∛2 with a jerk limit) times faster.
TEST(Aggressiveness, DurationShrinksAsTheLimitsGrow) {
  std::mt19937 rng(53);
  for (int k = 0; k < 30; ++k) {
    Problem c = random_problem(rng);
    double previous = std::numeric_limits<double>::infinity();
    for (int step = 0; step < 3; ++step) {
      const TimeAllocationResult r = allocate(c, 1.0);
      ASSERT_TRUE(r.ok()) << k;
      EXPECT_LT(r.duration, previous) << "step " << step << " of problem " << k;
      const double speedup = c.options.limits.jerk ? std::cbrt(2.0) : std::sqrt(2.0);
      EXPECT_LE(r.duration, previous / speedup * 1.20) << "step " << step << " of problem " << k;
      previous = r.duration;
      c.options.limits.velocity *= 2.0;
      c.options.limits.acceleration *= 2.0;
      if (c.options.limits.jerk) *c.options.limits.jerk *= 2.0;
    }
  }
}

// Where a later stage re-solves minimum snap (yaw limits) or nothing is free the result is
// aggressiveness 0's (thrust and body-rate limits: test_aggressive_vehicle.cpp).
TEST(Aggressiveness, UnsupportedProblemsKeepTheDefault) {
  Problem c;
  for (int i = 0; i < 6; ++i) {
    Waypoint w;
    w.position = {2.0 * i, (i % 2) * 1.5, 0.3 * i};
    c.waypoints.push_back(w);
  }
  c.options.limits = {4.0, 6.0, std::nullopt};
  const auto same = [](const Problem& p, const char* label) {
    const TimeAllocationResult base = allocate(p, 0.0), fast = allocate(p, 1.0);
    ASSERT_TRUE(base.ok()) << label;
    EXPECT_EQ(base.segment_times, fast.segment_times) << label;
    EXPECT_EQ(base.trajectory.coefficients(), fast.trajectory.coefficients()) << label;
  };
  Problem fixed_times = c;
  fixed_times.options.fixed_segment_times = {1.0, 2.0, 2.0, 1.5, 3.0};
  same(fixed_times, "every segment time fixed");
  Problem yaw = c;
  yaw.waypoints.back().yaw = 1.0;
  yaw.options.limits.yaw_rate = 1.0;
  same(yaw, "yaw rate limit");
  Problem guess = c;
  guess.options.max_evaluations = 0;
  same(guess, "no evaluations");
  // And a supported problem is shorter, with a heading without limits too (planned on its times).
  EXPECT_LT(allocate(c, 1.0).duration, allocate(c, 0.0).duration);
  Problem heading = c;
  heading.waypoints[2].yaw = 1.0;
  heading.waypoints.back().yaw = -0.5;
  const TimeAllocationResult fast = allocate(heading, 1.0);
  ASSERT_TRUE(fast.ok()) << fast.message;
  EXPECT_TRUE(fast.trajectory.has_yaw());
  EXPECT_LT(fast.duration, allocate(heading, 0.0).duration);
  EXPECT_EQ(fast.segment_times, allocate(c, 1.0).segment_times);
  const std::vector<double> t = fast.trajectory.segment_durations();
  EXPECT_NEAR(fast.trajectory.evaluate(t[0] + t[1]).yaw, 1.0, 1e-9);
  EXPECT_NEAR(fast.trajectory.evaluate(fast.duration).yaw, -0.5, 1e-9);
}

/// The state of a fresh default plan of `c` at a random time as the first waypoint (its velocity,
/// acceleration and, under snap, jerk fixed), then the waypoints still ahead: a regeneration.
Problem from_moving_state(const Problem& c, std::mt19937& rng) {
  const TimeAllocationResult plan = allocate(c, 0.0);
  const double t = std::uniform_real_distribution<double>(0.05, 0.8)(rng) * plan.duration;
  const State x = plan.trajectory.evaluate(t);
  Problem m;
  m.options = c.options;
  m.options.rest_to_rest = false;
  Waypoint start;
  start.position = x.position;
  const int s = order_of(c.options.minimize);
  if (s > 1) start.velocity = x.velocity;
  if (s > 2) start.acceleration = x.acceleration;
  if (s > 3) start.jerk = x.jerk;
  m.waypoints.push_back(start);
  double arrival = 0.0;
  for (std::size_t i = 1; i < c.waypoints.size(); ++i) {
    arrival += plan.segment_times[i - 1];
    if (arrival > t + 0.05) m.waypoints.push_back(c.waypoints[i]);
  }
  Waypoint& end = m.waypoints.back();
  if (s > 1) end.velocity = Eigen::Vector3d::Zero();
  if (s > 2) end.acceleration = Eigen::Vector3d::Zero();
  if (s > 3) end.jerk = Eigen::Vector3d::Zero();
  return m;
}

// A regeneration's problem: no uniform stretch keeps a fixed nonzero start state, so the stage's
// own stretch search must still land exactly within the limits, and never be longer.
TEST(Aggressiveness, FromAMovingStateKeepsTheLimitsExactlyAndIsNeverLonger) {
  std::mt19937 rng(59);
  int tried = 0, shorter = 0;
  for (int k = 0; k < 80; ++k) {
    const Problem c = random_problem(rng);
    if (!c.options.rest_to_rest || c.options.minimize == Minimize::acceleration) continue;
    const Problem m = from_moving_state(c, rng);
    if (m.waypoints.size() < 3) continue;
    const std::string label = "problem " + std::to_string(k);
    const TimeAllocationResult fast = allocate(m, 1.0), base = allocate(m, 0.0);
    ASSERT_TRUE(base.ok()) << label << ": " << base.message;
    expect_aggressive_valid(m, fast, label);
    if (HasFatalFailure()) return;
    EXPECT_LE(fast.duration, base.duration) << label;
    ++tried;
    if (fast.duration < 0.97 * base.duration) ++shorter;
  }
  ASSERT_GE(tried, 20);
  EXPECT_GE(shorter, tried / 2) << "of " << tried;
}

// Fixed segment times (a stitching window) stay exactly as given, the limits hold exactly on the
// free segments, and the rest is shorter than at aggressiveness 0.
TEST(Aggressiveness, FixedSegmentTimesAreKeptAndTheFreeOnesMeetTheLimits) {
  std::mt19937 rng(61);
  int tried = 0, shorter = 0;
  for (int k = 0; k < 80; ++k) {
    const Problem c = random_problem(rng);
    if (!c.options.rest_to_rest || c.options.minimize == Minimize::acceleration) continue;
    Problem m = from_moving_state(c, rng);
    if (m.waypoints.size() < 4) continue;
    const TimeAllocationResult plan = allocate(m, 0.0);
    ASSERT_TRUE(plan.ok()) << plan.message;
    m.options.fixed_segment_times.assign(m.waypoints.size() - 1, 0.0);
    m.options.fixed_segment_times[0] = plan.segment_times[0];
    const std::string label = "problem " + std::to_string(k);
    const TimeAllocationResult fast = allocate(m, 1.0), base = allocate(m, 0.0);
    ASSERT_TRUE(fast.ok() && base.ok()) << label << ": " << fast.message;
    EXPECT_EQ(fast.segment_times[0], plan.segment_times[0]) << label;
    const PiecewisePolynomial& p = fast.trajectory;
    const DynamicLimits& limits = m.options.limits;
    double v = 0.0, a = 0.0, j = 0.0;
    for (int i = 1; i < p.segment_count(); ++i) {
      const double t0 = p.segment_start(i), t1 = t0 + p.segment_duration(i);
      v = std::max(v, max_norm(p, 1, t0, t1).value);
      a = std::max(a, max_norm(p, 2, t0, t1).value);
      j = std::max(j, max_norm(p, 3, t0, t1).value);
    }
    EXPECT_LE(v, limits.velocity * (1.0 + 1e-9)) << label;
    EXPECT_LE(a, limits.acceleration * (1.0 + 1e-9)) << label;
    if (limits.jerk) EXPECT_LE(j, *limits.jerk * (1.0 + 1e-9)) << label;
    EXPECT_NEAR(fast.free_max_speed, v, 1e-12 * v) << label;
    EXPECT_NEAR(fast.free_max_acceleration, a, 1e-12 * a) << label;
    for (std::size_t w = 0; w < m.waypoints.size(); ++w) {
      const double at = w == 0 ? 0.0
                               : p.segment_start(static_cast<int>(w) - 1) +
                                     p.segment_duration(static_cast<int>(w) - 1);
      EXPECT_LE((p.evaluate(at).position - m.waypoints[w].position).norm(),
                1e-9 * std::max(1.0, m.waypoints[w].position.norm()))
          << label;
    }
    EXPECT_LE((p.evaluate(0.0).velocity - *m.waypoints[0].velocity).norm(), 1e-8) << label;
    EXPECT_LE(fast.duration, base.duration) << label;
    ++tried;
    if (fast.duration < 0.97 * base.duration) ++shorter;
  }
  ASSERT_GE(tried, 15);
  EXPECT_GE(shorter, tried / 2) << "of " << tried;
}

}  // namespace
}  // namespace dyntraj
