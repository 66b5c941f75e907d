// Vehicle limits: the exact thrust range and the body-rate bound against dense sampling of the
// flat map, a vertical move with known extremes, allocate_times within thrust and body-rate limits
// (monotone in them), and bad limits.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <random>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/flat_outputs.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/time_allocation.hpp"
#include "dyntraj/vehicle_limits.hpp"
#include "dyntraj/yaw.hpp"
#include "expect_invalid_input.hpp"

namespace dyntraj {
namespace {

constexpr double kG = 9.81;

/// A random walk of n waypoints (steps N(0, σ) per axis), yaws on some when `with_yaw`.
std::vector<Waypoint> random_waypoints(std::mt19937& rng, int n, double sigma, bool with_yaw) {
  std::normal_distribution<double> step(0.0, sigma);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  std::vector<Waypoint> w(n);
  Eigen::Vector3d at = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    w[i].id = i;
    w[i].position = at;
    if (with_yaw && i % 2 == 0) w[i].yaw = angle(rng);
    at += Eigen::Vector3d(step(rng), step(rng), step(rng));
  }
  return w;
}

/// A trajectory through them on segment times from distance at speed v, headed when yaws given.
PiecewisePolynomial random_trajectory(std::mt19937& rng, int n, double v, bool with_yaw) {
  const std::vector<Waypoint> w = random_waypoints(rng, n, 2.0, with_yaw);
  std::vector<double> T;
  for (int i = 0; i + 1 < n; ++i) T.push_back(0.2 + (w[i + 1].position - w[i].position).norm() / v);
  PiecewisePolynomial p = solve_minimum_derivative(w, T, Minimize::snap).trajectory;
  return with_yaw ? plan_yaw(p, w) : p;
}

struct Dense {
  double thrust_min = 1e300, thrust_max = 0.0, body_rate = 0.0;
};
Dense sample(const PiecewisePolynomial& p, int count, double gravity = kG) {
  Dense d;
  VehicleModel model;
  model.gravity = gravity;
  for (int k = 0; k <= count; ++k) {
    const FlatOutputs f = flat_outputs(p.evaluate(p.duration() * k / count), model);
    d.thrust_min = std::min(d.thrust_min, f.collective_thrust);
    d.thrust_max = std::max(d.thrust_max, f.collective_thrust);
    d.body_rate = std::max(d.body_rate, f.body_rate.norm());
  }
  return d;
}

double thrust_at(const PiecewisePolynomial& p, double t) {
  return flat_outputs(p.evaluate(t)).collective_thrust;
}

TEST(VehicleLimits, ThrustRangeIsExactAgainstDenseSamplingOfTheFlatMap) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 40; ++trial) {
    const PiecewisePolynomial p = random_trajectory(rng, 2 + trial % 6, 1.0 + trial % 5, false);
    const ThrustRange c = thrust_range(p, kG);
    const Dense d = sample(p, 4000);
    const double scale = std::max(1.0, c.max);
    EXPECT_LE(d.thrust_max, c.max + 1e-9 * scale) << "trial " << trial;
    EXPECT_GE(d.thrust_min, c.min - 1e-9 * scale) << "trial " << trial;
    // The extremes are attained where reported, to round-off.
    EXPECT_NEAR(thrust_at(p, c.max_time), c.max, 1e-9 * scale) << "trial " << trial;
    EXPECT_NEAR(thrust_at(p, c.min_time), c.min, 1e-9 * scale) << "trial " << trial;
    EXPECT_GE(d.thrust_max, c.max - 1e-3 * scale);  // dense sampling approaches them
    EXPECT_LE(d.thrust_min, c.min + 1e-3 * scale);
  }
}

TEST(VehicleLimits, BodyRateBoundIsAnUpperBoundOfDenseSampling) {
  std::mt19937 rng(32);
  for (int trial = 0; trial < 40; ++trial) {
    const bool with_yaw = trial % 2 == 0;
    const PiecewisePolynomial p = random_trajectory(rng, 2 + trial % 5, 1.0 + trial % 3, with_yaw);
    const BodyRateBound b = body_rate_bound(p, kG);
    const Dense d = sample(p, 4000);
    if (thrust_range(p, kG).min < 0.05 * kG) continue;  // near free fall: not flown here
    EXPECT_LE(d.body_rate, b.upper * (1 + 1e-9)) << "trial " << trial;
    EXPECT_LE(b.lower, b.upper);
    EXPECT_LE(b.upper, b.lower * (1 + 1e-3) + 1e-12) << "trial " << trial;
  }
}

// Minimum snap from rest at z = 0 to rest at z = h in T: no tilt, so c = g + a_z and Ω = 0; the
// 7th-degree profile has a_z = h/T² · p''(t/T) with max p'' = 7.5132… at s = 0.2231…
TEST(VehicleLimits, VerticalMoveHasKnownThrustExtremesAndZeroBodyRate) {
  std::vector<Waypoint> w(2);
  w[1].position = {0.0, 0.0, 2.0};
  for (Waypoint* e : {&w[0], &w[1]}) {
    e->velocity = Eigen::Vector3d::Zero();
    e->acceleration = Eigen::Vector3d::Zero();
    e->jerk = Eigen::Vector3d::Zero();
  }
  const double T = 2.0, h = 2.0;
  const PiecewisePolynomial p =
      solve_minimum_derivative(w, std::vector{T}, Minimize::snap).trajectory;
  // p(s) = 35s⁴ − 84s⁵ + 70s⁶ − 20s⁷; p''(s) = 420s² − 1680s³ + 2100s⁴ − 840s⁵, odd about ½.
  const auto p2 = [](double s) {
    return 420 * s * s - 1680 * s * s * s + 2100 * std::pow(s, 4) - 840 * std::pow(s, 5);
  };
  // p''' = 0 at 840s − 5040s² + 8400s³ − 4200s⁴ = 0: s = ½ ± √(1/4 − (1 − 1/√5)·… ) — found here
  // by bisection on p''' for the root in (0, ½).
  double lo = 0.05, hi = 0.45;
  const auto p3 = [](double s) {
    return 840 * s - 5040 * s * s + 8400 * s * s * s - 4200 * std::pow(s, 4);
  };
  for (int k = 0; k < 200; ++k) (p3(0.5 * (lo + hi)) > 0 ? lo : hi) = 0.5 * (lo + hi);
  const double peak = h / (T * T) * p2(lo);
  const ThrustRange c = thrust_range(p, kG);
  EXPECT_NEAR(c.max, kG + peak, 1e-12);
  EXPECT_NEAR(c.min, kG - peak, 1e-12);
  EXPECT_NEAR(c.max_time, lo * T, 1e-7);
  EXPECT_NEAR(c.min_time, (1 - lo) * T, 1e-7);
  EXPECT_LE(body_rate_bound(p, kG).upper, 1e-12);  // j ∥ z_b: no tilt rate, no heading
}

/// Allocation problems: rest to rest, loose v and a so that the vehicle limits bind.
TimeAllocationOptions vehicle_options(int trial) {
  TimeAllocationOptions o;
  o.limits = {15.0, 30.0};
  o.limits.thrust_max = trial % 3 == 0 ? 1.3 * kG : 2.0 * kG;
  o.limits.thrust_min = trial % 2 == 0 ? 0.7 * kG : 0.3 * kG;
  o.limits.body_rate = trial % 4 == 0 ? 0.5 : 2.0;
  o.minimize = trial % 2 == 0 ? Minimize::snap : Minimize::jerk;
  return o;
}

TEST(VehicleLimits, AllocationKeepsThrustExactlyAndBodyRateUnderTheBound) {
  std::mt19937 rng(33);
  int thrust_binding = 0, rate_binding = 0;
  for (int trial = 0; trial < 24; ++trial) {
    const std::vector<Waypoint> w = random_waypoints(rng, 3 + trial % 4, 3.0, trial % 3 == 1);
    const TimeAllocationOptions o = vehicle_options(trial);
    const TimeAllocationResult r = allocate_times(w, o);
    ASSERT_TRUE(r.ok()) << r.message;
    const ThrustRange c = thrust_range(r.trajectory, kG);
    EXPECT_LE(c.max, *o.limits.thrust_max * (1 + 1e-12)) << "trial " << trial;
    EXPECT_GE(c.min, *o.limits.thrust_min * (1 - 1e-12)) << "trial " << trial;
    EXPECT_EQ(r.max_thrust, c.max);
    EXPECT_EQ(r.min_thrust, c.min);
    EXPECT_LE(r.max_body_rate, *o.limits.body_rate * (1 + 1e-12)) << "trial " << trial;
    EXPECT_LE(r.max_speed, o.limits.velocity * (1 + 1e-9));
    EXPECT_LE(r.max_acceleration, o.limits.acceleration * (1 + 1e-9));
    const Dense d = sample(r.trajectory, 3000);
    EXPECT_LE(d.body_rate, r.max_body_rate * (1 + 1e-9)) << "trial " << trial;
    EXPECT_LE(d.thrust_max, c.max * (1 + 1e-9));
    EXPECT_GE(d.thrust_min, c.min * (1 - 1e-9));
    // Tight: the bisection leaves ≤ 1e-4 of stretch, so some limit is nearly reached.
    if (c.max > 0.99 * *o.limits.thrust_max || c.min < 1.01 * *o.limits.thrust_min)
      ++thrust_binding;
    if (r.max_body_rate > 0.99 * *o.limits.body_rate) ++rate_binding;
  }
  EXPECT_GT(thrust_binding, 3);
  EXPECT_GT(rate_binding, 3);
}

TEST(VehicleLimits, TighterLimitsGiveLongerDurations) {
  std::mt19937 rng(34);
  for (int trial = 0; trial < 6; ++trial) {
    const std::vector<Waypoint> w = random_waypoints(rng, 4, 3.0, trial % 2 == 1);
    TimeAllocationOptions o;
    o.limits = {15.0, 30.0};
    const double free_duration = allocate_times(w, o).duration;
    double previous = free_duration;
    for (const double f : {2.5, 2.0, 1.6, 1.3}) {
      o.limits.thrust_max = f * kG;
      const TimeAllocationResult r = allocate_times(w, o);
      ASSERT_TRUE(r.ok()) << r.message;
      EXPECT_GE(r.duration, previous * (1 - 1e-4)) << "trial " << trial << " f_max " << f;
      previous = r.duration;
    }
    EXPECT_GT(previous, free_duration * 1.01);
    o.limits.thrust_max.reset();
    previous = free_duration;
    for (const double omega : {4.0, 2.0, 1.0, 0.5}) {
      o.limits.body_rate = omega;
      const TimeAllocationResult r = allocate_times(w, o);
      ASSERT_TRUE(r.ok()) << r.message;
      EXPECT_GE(r.duration, previous * (1 - 1e-4)) << "trial " << trial << " omega " << omega;
      previous = r.duration;
    }
    EXPECT_GT(previous, free_duration * 1.01);
  }
}

TEST(VehicleLimits, BadLimitsNameTheField) {
  std::mt19937 rng(35);
  const std::vector<Waypoint> w = random_waypoints(rng, 3, 2.0, false);
  const std::vector<Waypoint> copy = w;
  const auto expect = [&](auto edit, const char* field) {
    TimeAllocationOptions o;
    o.limits = {5.0, 5.0};
    edit(o.limits);
    const TimeAllocationOptions before = o;
    test::expect_invalid_input([&] { (void)allocate_times(w, o); }, field);
    const auto same = [](const std::optional<double>& a, const std::optional<double>& b) {
      return a.has_value() == b.has_value() &&
             (!a || *a == *b || (std::isnan(*a) && std::isnan(*b)));
    };
    EXPECT_TRUE(same(o.limits.thrust_min, before.limits.thrust_min));
    EXPECT_TRUE(same(o.limits.thrust_max, before.limits.thrust_max));
    EXPECT_TRUE(same(o.limits.body_rate, before.limits.body_rate));
  };
  expect([](DynamicLimits& l) { l.thrust_min = 9.81; }, "limits.thrust_min");  // = g
  expect([](DynamicLimits& l) { l.thrust_min = -1.0; }, "limits.thrust_min");
  expect([](DynamicLimits& l) { l.thrust_min = std::nan(""); }, "limits.thrust_min");
  expect([](DynamicLimits& l) { l.thrust_max = 9.0; }, "limits.thrust_max");  // < g
  expect([](DynamicLimits& l) { l.thrust_max = INFINITY; }, "limits.thrust_max");
  expect([](DynamicLimits& l) { l.body_rate = 0.0; }, "limits.body_rate");
  expect([](DynamicLimits& l) { l.gravity = 0.0; }, "limits.gravity");
  expect(
      [](DynamicLimits& l) {
        l.gravity = 3.7;  // Mars: f_max 5 is above g there, f_min 4 is not below it
        l.thrust_max = 5.0;
        l.thrust_min = 4.0;
      },
      "limits.thrust_min");
  for (std::size_t i = 0; i < w.size(); ++i) EXPECT_EQ(w[i].position, copy[i].position);
  const PiecewisePolynomial p = random_trajectory(rng, 3, 1.0, false);
  test::expect_invalid_input([&] { (void)thrust_range(p, -1.0); }, "gravity");
  test::expect_invalid_input([&] { (void)body_rate_bound(p, kG, 0.0, 1.0, 0.0); }, "tolerance");
}

}  // namespace
}  // namespace dyntraj
