// The bump limit policy under thrust and body-rate limits: a late move of a hovering vehicle is
// widened or scaled until the exact thrust range and the body-rate bound of F meet them, F's
// heading counts, and bad vehicle limits name the field.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dyntraj/bump_limits.hpp"
#include "dyntraj/flat_outputs.hpp"
#include "dyntraj/vehicle_limits.hpp"
#include "expect_invalid_input.hpp"

namespace dyntraj {
namespace {

using Eigen::Vector3d;
constexpr double kG = 9.81;

/// Hover at the origin for 30 s, waypoints every second, waypoint 5 moved by `d` at t_mod = 4 s.
struct Hover {
  PiecewisePolynomial base{{30.0}, 2, std::vector<double>(6, 0.0)};
  std::vector<double> times;
  std::vector<Vector3d> corrections;
  explicit Hover(const Vector3d& d) {
    for (int i = 1; i <= 9; ++i) times.push_back(i);
    corrections.assign(times.size(), Vector3d::Zero());
    corrections[4] = d;
  }
  [[nodiscard]] LimitedBumps plan(const BumpLimitOptions& o) const {
    return limit_aware_bumps(base, {}, times, corrections, 4.0, 0.0, o);
  }
};

BumpLimitOptions loose() {
  BumpLimitOptions o;
  o.limits = {.velocity = 100.0, .acceleration = 100.0};
  o.margin = 0.02;
  return o;
}

TEST(BumpVehicleLimits, ThrustLimitWidensAVerticalMoveUntilTheExactRangeMeetsIt) {
  const Hover h(Vector3d(0.0, 0.0, 0.5));
  BumpLimitOptions o = loose();
  ASSERT_EQ(h.plan(o).outcome, LimitOutcome::within_limits);  // v and a alone let it through
  o.limits.thrust_max = 1.05 * kG;
  o.limits.thrust_min = 0.95 * kG;
  const LimitedBumps r = h.plan(o);
  ASSERT_TRUE(r.outcome == LimitOutcome::widened || r.outcome == LimitOutcome::scaled) << r.reason;
  ASSERT_TRUE(r.peaks.thrust.has_value());
  const PiecewisePolynomial f = compose_with_bumps(h.base, {}, r.bumps, 4.0, r.window_end);
  const ThrustRange c = thrust_range(f, kG);
  EXPECT_EQ(c.max, r.peaks.thrust->max);
  EXPECT_LE(c.max, 0.98 * 1.05 * kG * (1 + 1e-12));
  EXPECT_GE(c.min, 0.95 * kG / 0.98 * (1 - 1e-12));
  EXPECT_GT(c.max, kG + 0.1);  // it still moves up
}

TEST(BumpVehicleLimits, BodyRateLimitHoldsOnDenseSamplingOfTheFlatMap) {
  const Hover h(Vector3d(0.5, 0.0, 0.0));
  BumpLimitOptions o = loose();
  o.limits.body_rate = 0.3;
  const LimitedBumps r = h.plan(o);
  ASSERT_NE(r.outcome, LimitOutcome::within_limits);  // unlimited it tilts faster
  ASSERT_NE(r.outcome, LimitOutcome::rejected) << r.reason;
  ASSERT_TRUE(r.peaks.body_rate.has_value());
  EXPECT_LE(*r.peaks.body_rate, 0.98 * 0.3 * (1 + 1e-12));
  const PiecewisePolynomial f = compose_with_bumps(h.base, {}, r.bumps, 4.0, r.window_end);
  double dense = 0.0;
  for (int k = 0; k <= 4000; ++k)
    dense = std::max(dense, flat_outputs(f.evaluate(f.duration() * k / 4000)).body_rate.norm());
  EXPECT_LE(dense, *r.peaks.body_rate * (1 + 1e-9));
  EXPECT_GT(dense, 0.05);
}

TEST(BumpVehicleLimits, TheBaseHeadingCountsInTheBodyRate) {
  Hover h(Vector3d(0.05, 0.0, 0.0));
  h.base = h.base.with_yaw(2, {0.0, 0.2});  // ψ̇ = 0.2 rad/s throughout
  BumpLimitOptions o = loose();
  o.limits.body_rate = 0.19;
  const LimitedBumps r = h.plan(o);
  EXPECT_EQ(r.outcome, LimitOutcome::rejected);
  EXPECT_NE(r.reason.find("already exceeded"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("body rate"), std::string::npos) << r.reason;
  o.limits.body_rate = 0.5;
  EXPECT_NE(h.plan(o).outcome, LimitOutcome::rejected);
}

TEST(BumpVehicleLimits, BadVehicleLimitsNameTheField) {
  const Hover h(Vector3d(0.5, 0.0, 0.0));
  BumpLimitOptions o = loose();
  o.limits.thrust_max = 5.0;
  test::expect_invalid_input([&] { (void)h.plan(o); }, "options.limits.thrust_max");
  o = loose();
  o.limits.body_rate = -1.0;
  test::expect_invalid_input([&] { (void)h.plan(o); }, "options.limits.body_rate");
  o = loose();
  o.limits.thrust_min = 20.0;
  test::expect_invalid_input([&] { (void)h.plan(o); }, "options.limits.thrust_min");
}

}  // namespace
}  // namespace dyntraj
