// Heading ψ as a fourth axis: the short-way rule, interpolation modulo 2π, continuity, optimality
// (a free waypoint's yaw is the optimum's own), the yaw limits in time allocation (exact maxima
// and dense sampling), scaling, evaluation and bad input.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/time_allocation.hpp"
#include "dyntraj/yaw.hpp"
#include "expect_invalid_input.hpp"

namespace dyntraj {
namespace {

constexpr double kPi = std::numbers::pi;

/// ψ reduced to (−π, π] about 0: the distance of two headings modulo 2π.
double heading_error(double a, double b) { return std::abs(shortest_turn(b, a)); }

/// A random walk of n waypoints (steps N(0, 2 m) per axis) with yaws in [−π, π] on about half
/// of them (always on the first), and its minimum-snap trajectory on segment times from distance.
struct Problem {
  std::vector<Waypoint> waypoints;
  PiecewisePolynomial position;
};

Problem random_problem(std::mt19937& rng, int n, double yaw_share = 0.5) {
  std::normal_distribution<double> step(0.0, 2.0);
  std::uniform_real_distribution<double> angle(-kPi, kPi), unit(0.0, 1.0);
  Problem p;
  Eigen::Vector3d at = Eigen::Vector3d::Zero();
  std::vector<double> T;
  for (int i = 0; i < n; ++i) {
    Waypoint w;
    w.id = i;
    w.position = at;
    if (i == 0 || unit(rng) < yaw_share) w.yaw = angle(rng);
    p.waypoints.push_back(w);
    const Eigen::Vector3d next = at + Eigen::Vector3d(step(rng), step(rng), step(rng));
    if (i + 1 < n) T.push_back(0.3 + (next - at).norm() / 2.0);
    at = next;
  }
  p.position = solve_minimum_derivative(p.waypoints, T, Minimize::snap).trajectory;
  return p;
}

double waypoint_time(const PiecewisePolynomial& p, std::size_t i) {
  return static_cast<int>(i) >= p.segment_count() ? p.duration()
                                                  : p.segment_start(static_cast<int>(i));
}

/// d^k ψ/dτ^k at local τ of one segment's yaw coefficients.
double yaw_derivative(const PiecewisePolynomial& p, int segment, double tau, int k) {
  const double* c = p.yaw_coefficients(segment);
  double value = 0.0;
  for (int j = p.yaw_coefficient_count() - 1; j >= k; --j) {
    double falling = 1.0;
    for (int m = 0; m < k; ++m) falling *= j - m;
    value = value * tau + falling * c[j];
  }
  return value;
}

TEST(Yaw, ShortestTurnTakesTheShortWayAndHalfATurnCounterClockwise) {
  const double deg = kPi / 180.0;
  EXPECT_NEAR(shortest_turn(170 * deg, -170 * deg), 20 * deg, 1e-12);
  EXPECT_NEAR(shortest_turn(-170 * deg, 170 * deg), -20 * deg, 1e-12);
  EXPECT_NEAR(shortest_turn(0.0, 3.0 * kPi + 0.1), -kPi + 0.1, 1e-12);
  EXPECT_NEAR(shortest_turn(10.0 * kPi, 10.0 * kPi + 0.3), 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(shortest_turn(0.0, kPi), kPi);
  EXPECT_DOUBLE_EQ(shortest_turn(0.0, -kPi), kPi);
  EXPECT_DOUBLE_EQ(shortest_turn(kPi, 0.0), kPi);
  EXPECT_TRUE(std::isnan(shortest_turn(0.0, std::nan(""))));
}

TEST(Yaw, ShortestTurnStaysExactForAHugeAngle) {
  // The difference of the raw angles would round 0.3 away next to 1e300; fmod is exact.
  const double huge = -1e300;
  const double reduced = std::fmod(huge, 2.0 * kPi);
  EXPECT_NEAR(shortest_turn(0.3, huge), shortest_turn(0.3, reduced), 1e-12);
  EXPECT_NEAR(shortest_turn(huge, 0.3), shortest_turn(reduced, 0.3), 1e-12);
  EXPECT_NEAR(shortest_turn(huge, huge), 0.0, 1e-12);
}

TEST(Yaw, WrapAroundTurnsTwentyDegreesNotThreeHundredForty) {
  const double deg = kPi / 180.0;
  std::vector<Waypoint> w(2);
  w[1].position = Eigen::Vector3d(4, 0, 0);
  w[0].yaw = 170 * deg;
  w[1].yaw = -170 * deg;
  const std::vector<double> T{2.0};
  const PiecewisePolynomial p =
      plan_yaw(solve_minimum_derivative(w, T, Minimize::snap).trajectory, w);
  EXPECT_NEAR(p.evaluate(2.0).yaw, 190 * deg, 1e-9);
  for (double t = 0.0; t <= 2.0; t += 0.01) {  // monotone, never the long way
    EXPECT_GE(p.evaluate(t).yaw, 170 * deg - 1e-9);
    EXPECT_LE(p.evaluate(t).yaw, 190 * deg + 1e-9);
  }
}

TEST(Yaw, MeetsEveryGivenYawModuloTwoPiAndTurnsTheShortWay) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const Problem pr = random_problem(rng, 2 + trial % 12);
    for (Minimize m : {Minimize::acceleration, Minimize::jerk, Minimize::snap}) {
      const PiecewisePolynomial p = plan_yaw(pr.position, pr.waypoints, {m, trial % 2 == 0});
      ASSERT_TRUE(p.has_yaw());
      ASSERT_EQ(p.yaw_coefficient_count(), 2 * order_of(m));
      double previous = std::nan("");
      for (std::size_t i = 0; i < pr.waypoints.size(); ++i) {
        if (!pr.waypoints[i].yaw) continue;
        const double psi = p.evaluate(waypoint_time(p, i)).yaw;
        EXPECT_LE(heading_error(psi, *pr.waypoints[i].yaw), 1e-9)
            << "trial " << trial << " i " << i;
        if (!std::isnan(previous)) EXPECT_LE(std::abs(psi - previous), kPi + 1e-9);
        previous = psi;
      }
      // The position is untouched.
      for (int i = 0; i < p.segment_count(); ++i)
        for (int axis = 0; axis < 3; ++axis)
          for (int j = 0; j < p.coefficient_count(); ++j)
            ASSERT_EQ(p.coefficients(i, axis)[j], pr.position.coefficients(i, axis)[j]);
    }
  }
}

TEST(Yaw, ContinuousToOrderTwoSMinusTwoAtEveryWaypoint) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 100; ++trial) {
    const Problem pr = random_problem(rng, 3 + trial % 10);
    for (Minimize m : {Minimize::acceleration, Minimize::jerk, Minimize::snap}) {
      const bool rest = trial % 2 == 0;
      const PiecewisePolynomial p = plan_yaw(pr.position, pr.waypoints, {m, rest});
      const int s = order_of(m);
      for (int i = 0; i + 1 < p.segment_count(); ++i) {
        // Rest-to-rest fixes ψ̇ … at the ends only; everywhere inside ψ is C^(2s−2).
        for (int k = 0; k <= 2 * s - 2; ++k) {
          const double left = yaw_derivative(p, i, p.segment_duration(i), k);
          const double right = yaw_derivative(p, i + 1, 0.0, k);
          EXPECT_NEAR(left, right, 1e-7 * (1.0 + std::abs(left)))
              << "trial " << trial << " s " << s << " waypoint " << i + 1 << " order " << k;
        }
      }
    }
  }
}

// The optimum with a waypoint left free passes some yaw there; fixing that yaw changes nothing.
// Only the optimum (free derivatives at their natural values, polynomials merged across free
// waypoints) has this property.
TEST(Yaw, FixingAFreeWaypointAtItsPlannedYawChangesNothing) {
  std::mt19937 rng(13);
  int checked = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Problem pr = random_problem(rng, 4 + trial % 8);
    for (Minimize m : {Minimize::jerk, Minimize::snap}) {
      const YawPlanningOptions o{m, false};
      const PiecewisePolynomial p = plan_yaw(pr.position, pr.waypoints, o);
      for (std::size_t i = 1; i < pr.waypoints.size(); ++i) {
        if (pr.waypoints[i].yaw) continue;
        const double planned = p.evaluate(waypoint_time(p, i)).yaw;
        // Knots are unwrapped the short way from the one before: the same problem only if the
        // turns into and out of the new knot stay below π.
        std::size_t previous = i - 1, next = i + 1;
        while (previous > 0 && !pr.waypoints[previous].yaw) --previous;
        while (next < pr.waypoints.size() && !pr.waypoints[next].yaw) ++next;
        const auto turn_to = [&](std::size_t k) {
          return std::abs(p.evaluate(waypoint_time(p, k)).yaw - planned);
        };
        if (turn_to(previous) > kPi - 1e-6 ||
            (next < pr.waypoints.size() && turn_to(next) > kPi - 1e-6))
          continue;
        std::vector<Waypoint> fixed = pr.waypoints;
        fixed[i].yaw = planned;
        const PiecewisePolynomial q = plan_yaw(pr.position, fixed, o);
        for (double t = 0.0; t <= p.duration(); t += p.duration() / 97.0) {
          const State a = p.evaluate(t), b = q.evaluate(t);
          EXPECT_NEAR(a.yaw, b.yaw, 1e-7) << "trial " << trial << " t " << t;
          EXPECT_NEAR(a.yaw_rate, b.yaw_rate, 1e-6) << "trial " << trial << " t " << t;
        }
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(Yaw, OneYawHoldsTheHeadingAndNoYawRemovesIt) {
  std::mt19937 rng(14);
  Problem pr = random_problem(rng, 6, 0.0);  // only the first gives a yaw
  const PiecewisePolynomial p = plan_yaw(pr.position, pr.waypoints);
  for (double t = -1.0; t <= p.duration() + 1.0; t += 0.1) {
    EXPECT_NEAR(p.evaluate(t).yaw, *pr.waypoints[0].yaw, 1e-12);
    EXPECT_EQ(p.evaluate(t).yaw_rate, 0.0);
  }
  pr.waypoints[0].yaw.reset();
  EXPECT_FALSE(plan_yaw(p, pr.waypoints).has_yaw());
}

TEST(Yaw, GivenYawRateIsMetAndRestToRestStopsTheTurn) {
  std::mt19937 rng(15);
  Problem pr = random_problem(rng, 5, 1.0);
  pr.waypoints[2].yaw_rate = 0.7;
  const PiecewisePolynomial p = plan_yaw(pr.position, pr.waypoints, {Minimize::jerk, true});
  EXPECT_NEAR(p.evaluate(waypoint_time(p, 2)).yaw_rate, 0.7, 1e-9);
  EXPECT_NEAR(p.evaluate(0.0).yaw_rate, 0.0, 1e-12);
  EXPECT_NEAR(p.evaluate(0.0).yaw_acceleration, 0.0, 1e-12);
  EXPECT_NEAR(p.evaluate(p.duration()).yaw_rate, 0.0, 1e-9);
  EXPECT_EQ(p.evaluate(p.duration() + 1.0).yaw_rate, 0.0);  // clamped past the end: at rest
}

TEST(Yaw, EvaluateWithHintAndOnAKnownSegmentAgree) {
  std::mt19937 rng(16);
  const Problem pr = random_problem(rng, 9);
  const PiecewisePolynomial p = plan_yaw(pr.position, pr.waypoints);
  PiecewisePolynomial::SegmentHint hint;
  for (double t = 0.0; t < p.duration(); t += 0.013) {
    const State a = p.evaluate(t), b = p.evaluate(t, hint);
    const int i = p.segment_index(t);
    const State c = p.evaluate_segment(i, t - p.segment_start(i));
    EXPECT_EQ(a.yaw, b.yaw);
    EXPECT_EQ(a.yaw_rate, b.yaw_rate);
    EXPECT_EQ(a.yaw_acceleration, c.yaw_acceleration);
    // Against finite differences of ψ itself.
    const double h = 1e-5;
    if (t > h && t + h < p.duration() && p.segment_index(t - h) == i &&
        p.segment_index(t + h) == i) {
      const double fd = (p.evaluate(t + h).yaw - p.evaluate(t - h).yaw) / (2 * h);
      EXPECT_NEAR(a.yaw_rate, fd, 1e-6 * (1 + std::abs(fd)));
      const double fd2 = (p.evaluate(t + h).yaw_rate - p.evaluate(t - h).yaw_rate) / (2 * h);
      EXPECT_NEAR(a.yaw_acceleration, fd2, 1e-5 * (1 + std::abs(fd2)));
    }
  }
}

TEST(Yaw, ScaleTimeScalesTheHeadingToo) {
  std::mt19937 rng(17);
  const Problem pr = random_problem(rng, 7);
  const PiecewisePolynomial p = plan_yaw(pr.position, pr.waypoints);
  const double k = 1.7;
  const PiecewisePolynomial q = scale_time(p, k);
  ASSERT_TRUE(q.has_yaw());
  for (double t = 0.0; t < p.duration(); t += 0.05) {
    EXPECT_NEAR(q.evaluate(k * t).yaw, p.evaluate(t).yaw, 1e-9);
    EXPECT_NEAR(q.evaluate(k * t).yaw_rate, p.evaluate(t).yaw_rate / k, 1e-9);
    EXPECT_NEAR(q.evaluate(k * t).yaw_acceleration, p.evaluate(t).yaw_acceleration / (k * k), 1e-8);
  }
}

// allocate_times with yaw limits: the exact maxima meet them (and dense sampling agrees), the
// position limits still hold, and a binding yaw limit is reached.
TEST(Yaw, AllocationRespectsYawLimitsExactly) {
  std::mt19937 rng(18);
  int binding = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Problem pr = random_problem(rng, 3 + trial % 10, 0.8);
    TimeAllocationOptions o;
    o.limits = {5.0, 5.0};
    o.limits.yaw_rate = trial % 3 == 0 ? 0.3 : 1.5;
    o.limits.yaw_acceleration = trial % 2 == 0 ? 0.5 : 4.0;
    o.minimize = trial % 2 == 0 ? Minimize::snap : Minimize::jerk;
    const TimeAllocationResult r = allocate_times(pr.waypoints, o);
    ASSERT_TRUE(r.ok()) << r.message;
    ASSERT_TRUE(r.trajectory.has_yaw());
    const YawMaxima y = yaw_maxima(r.trajectory);
    EXPECT_LE(y.rate, *o.limits.yaw_rate * (1 + 1e-9)) << "trial " << trial;
    EXPECT_LE(y.acceleration, *o.limits.yaw_acceleration * (1 + 1e-9)) << "trial " << trial;
    EXPECT_NEAR(r.max_yaw_rate, y.rate, 1e-12);
    EXPECT_LE(max_norm(r.trajectory, 1).value, o.limits.velocity * (1 + 1e-9));
    EXPECT_LE(max_norm(r.trajectory, 2).value, o.limits.acceleration * (1 + 1e-9));
    double dense_rate = 0.0, dense_acceleration = 0.0;
    for (double t = 0.0; t <= r.duration; t += r.duration / 4000.0) {
      const State s = r.trajectory.evaluate(t);
      dense_rate = std::max(dense_rate, std::abs(s.yaw_rate));
      dense_acceleration = std::max(dense_acceleration, std::abs(s.yaw_acceleration));
    }
    EXPECT_LE(dense_rate, y.rate * (1 + 1e-9));
    EXPECT_GE(dense_rate, y.rate * 0.99);
    EXPECT_LE(dense_acceleration, y.acceleration * (1 + 1e-9));
    if (y.rate > 0.999 * *o.limits.yaw_rate || y.acceleration > 0.999 * *o.limits.yaw_acceleration)
      ++binding;
    for (std::size_t i = 0; i < pr.waypoints.size(); ++i)
      if (pr.waypoints[i].yaw)
        EXPECT_LE(heading_error(r.trajectory.evaluate(waypoint_time(r.trajectory, i)).yaw,
                                *pr.waypoints[i].yaw),
                  1e-9);
  }
  EXPECT_GT(binding, 10);  // the tight limits bind
}

TEST(Yaw, BadInputNamesTheField) {
  std::mt19937 rng(19);
  Problem pr = random_problem(rng, 4, 1.0);
  Problem bad = pr;
  bad.waypoints[2].yaw.reset();
  bad.waypoints[2].yaw_rate = 0.1;
  test::expect_invalid_input([&] { (void)plan_yaw(pr.position, bad.waypoints); },
                             "waypoints[2].yaw_rate");
  bad = pr;
  bad.waypoints[1].yaw = std::nan("");
  test::expect_invalid_input([&] { (void)plan_yaw(pr.position, bad.waypoints); },
                             "waypoints[1].yaw");
  bad.waypoints[1].yaw = -1e300;  // finite, but no double there resolves 1e-9 rad
  test::expect_invalid_input([&] { (void)plan_yaw(pr.position, bad.waypoints); },
                             "waypoints[1].yaw is beyond");
  bad.waypoints[1].yaw = kMaxYawMagnitude;  // the largest accepted
  EXPECT_NO_THROW((void)plan_yaw(pr.position, bad.waypoints));
  test::expect_invalid_input([&] { (void)plan_yaw(pr.position, std::span(pr.waypoints).first(3)); },
                             "waypoints");
  TimeAllocationOptions o;
  o.limits = {5.0, 5.0};
  o.limits.yaw_rate = -1.0;
  test::expect_invalid_input([&] { (void)allocate_times(pr.waypoints, o); }, "limits.yaw_rate");
  o.limits.yaw_rate.reset();
  o.limits.yaw_acceleration = std::nan("");
  test::expect_invalid_input([&] { (void)allocate_times(pr.waypoints, o); },
                             "limits.yaw_acceleration");
}

}  // namespace
}  // namespace dyntraj
