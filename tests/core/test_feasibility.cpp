// Exact derivative-norm maxima, the real-root finder, and time scaling against limits.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <ostream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "dyntraj/detail/real_roots.hpp"
#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"

namespace dyntraj {
namespace {

// ---------------------------------------------------------------------------------------------
// Helpers

Polynomial from_roots(const std::vector<double>& roots, double leading = 1.0) {
  Polynomial p({leading});
  for (double r : roots) p = p * Polynomial({-r, 1.0});
  return p;
}

/// Every expected root has a found root within tolerance and vice versa.
void expect_roots_match(const std::vector<double>& found, const std::vector<double>& expected,
                        double tolerance) {
  EXPECT_TRUE(std::is_sorted(found.begin(), found.end()));
  for (double e : expected) {
    const bool hit = std::any_of(found.begin(), found.end(),
                                 [&](double f) { return std::abs(f - e) <= tolerance; });
    EXPECT_TRUE(hit) << "expected root " << e << " not found";
  }
  for (double f : found) {
    const bool hit = std::any_of(expected.begin(), expected.end(),
                                 [&](double e) { return std::abs(f - e) <= tolerance; });
    EXPECT_TRUE(hit) << "spurious root " << f;
  }
}

/// A random trajectory through 2..7 waypoints with log-uniform segment times in [t_lo, t_hi].
MinimumDerivativeResult random_trajectory(std::mt19937& rng, Minimize minimize, double t_lo = 0.2,
                                          double t_hi = 5.0) {
  std::uniform_int_distribution<int> count(2, 7);
  std::uniform_real_distribution<double> coordinate(-10.0, 10.0), unit(0.0, 1.0);
  const int n = count(rng);
  std::vector<Waypoint> waypoints(n);
  std::vector<double> times(n - 1);
  for (int i = 0; i < n; ++i) {
    waypoints[i].id = i;
    waypoints[i].position = {coordinate(rng), coordinate(rng), coordinate(rng)};
  }
  for (double& t : times) t = t_lo * std::pow(t_hi / t_lo, unit(rng));
  // Rest-to-rest ends half of the time, otherwise free ends (natural boundary conditions).
  if (unit(rng) < 0.5)
    for (Waypoint* w : {&waypoints.front(), &waypoints.back()}) {
      w->velocity = Eigen::Vector3d::Zero();
      if (order_of(minimize) > 2) w->acceleration = Eigen::Vector3d::Zero();
      if (order_of(minimize) > 3) w->jerk = Eigen::Vector3d::Zero();
    }
  return solve_minimum_derivative(waypoints, times, minimize);
}

/// max of ‖p^(order)‖ over `per_segment` evenly spaced samples per segment (ends included) in [t0,
/// t1].
double sampled_max(const PiecewisePolynomial& p, int order, double t0, double t1, int per_segment) {
  double best = 0.0;
  for (int i = 0; i < p.segment_count(); ++i) {
    const double start = p.segment_start(i), duration = p.segment_duration(i);
    for (int s = 0; s < per_segment; ++s) {
      const double t = start + duration * s / (per_segment - 1);
      if (t < t0 || t > t1) continue;
      best = std::max(best, p.evaluate(t, order).norm());
    }
  }
  for (double t : {t0, t1}) best = std::max(best, p.evaluate(t, order).norm());
  return best;
}

/// Golden-section maximisation of ‖p^(order)‖ on [lo, hi] (unimodal there).
double golden_max(const PiecewisePolynomial& p, int order, double lo, double hi) {
  const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
  const auto f = [&](double t) { return p.evaluate(t, order).norm(); };
  double a = lo, b = hi;
  double x1 = b - ratio * (b - a), x2 = a + ratio * (b - a), f1 = f(x1), f2 = f(x2);
  for (int i = 0; i < 200 && b - a > 1e-15 * std::max(1.0, std::abs(b)); ++i) {
    if (f1 < f2) {
      a = x1, x1 = x2, f1 = f2, x2 = a + ratio * (b - a), f2 = f(x2);
    } else {
      b = x2, x2 = x1, f2 = f1, x1 = b - ratio * (b - a), f1 = f(x1);
    }
  }
  return std::max({f1, f2, f(lo), f(hi)});
}

// ---------------------------------------------------------------------------------------------
// real_roots_in

TEST(RealRoots, SimpleKnownRoots) {
  const Polynomial p = from_roots({1.0, 2.0, 3.0});
  expect_roots_match(detail::real_roots_in(p, 0.0, 4.0), {1.0, 2.0, 3.0}, 1e-14);
  expect_roots_match(detail::real_roots_in(p, 1.5, 2.5), {2.0}, 1e-14);
  expect_roots_match(detail::real_roots_in(p, 1.0, 3.0), {1.0, 2.0, 3.0}, 1e-14);  // on the ends
  EXPECT_TRUE(detail::real_roots_in(p, 3.5, 10.0).empty());
}

TEST(RealRoots, DegreeZeroAndOne) {
  EXPECT_TRUE(detail::real_roots_in(Polynomial({5.0}), -1.0, 1.0).empty());
  EXPECT_TRUE(detail::real_roots_in(Polynomial(), -1.0, 1.0).empty());
  EXPECT_TRUE(
      detail::real_roots_in(Polynomial({0.0, 0.0, 0.0}), -1.0, 1.0).empty());  // zero polynomial
  expect_roots_match(detail::real_roots_in(Polynomial({-1.0, 2.0}), -1.0, 1.0), {0.5}, 1e-16);
  EXPECT_TRUE(detail::real_roots_in(Polynomial({-3.0, 2.0}), -1.0, 1.0).empty());
  // A degenerate interval: a root exactly there or nothing.
  expect_roots_match(detail::real_roots_in(Polynomial({-1.0, 2.0}), 0.5, 0.5), {0.5}, 0.0);
  EXPECT_TRUE(detail::real_roots_in(Polynomial({-1.0, 2.0}), 0.25, 0.25).empty());
}

TEST(RealRoots, NoRealRoots) {
  EXPECT_TRUE(detail::real_roots_in(Polynomial({1.0, 0.0, 1.0}), -10.0, 10.0).empty());
  // (x − 1)² + 10⁻⁶: close to touching but positive.
  EXPECT_TRUE(detail::real_roots_in(Polynomial({1.0 + 1e-6, -2.0, 1.0}), 0.0, 2.0).empty());
  // (x² + 1)(x² + 0.01)(x² − 4): roots ±2 only, outside [−1, 1].
  const Polynomial p =
      Polynomial({1.0, 0.0, 1.0}) * Polynomial({0.01, 0.0, 1.0}) * Polynomial({-4.0, 0.0, 1.0});
  EXPECT_TRUE(detail::real_roots_in(p, -1.0, 1.0).empty());
  expect_roots_match(detail::real_roots_in(p, -3.0, 3.0), {-2.0, 2.0}, 1e-14);
}

TEST(RealRoots, DoubleAndTripleRoots) {
  // A touching double root is found (to about √ε, its conditioning), the simple one exactly.
  expect_roots_match(detail::real_roots_in(from_roots({1.0, 1.0, 2.0}), 0.0, 3.0), {1.0, 2.0},
                     1e-7);
  // (x − 0.3)²(x − 0.7)² ≥ 0 touches zero twice and never changes sign.
  expect_roots_match(detail::real_roots_in(from_roots({0.3, 0.3, 0.7, 0.7}), 0.0, 1.0), {0.3, 0.7},
                     1e-7);
  // A triple root changes sign; determined to about ε^(1/3).
  expect_roots_match(detail::real_roots_in(from_roots({0.5, 0.5, 0.5}), 0.0, 1.0), {0.5}, 1e-4);
  // A double root next to simple ones, inside a larger polynomial.
  expect_roots_match(detail::real_roots_in(from_roots({-0.8, 0.1, 0.4, 0.4, 0.9}), -1.0, 1.0),
                     {-0.8, 0.1, 0.4, 0.9}, 1e-7);
}

TEST(RealRoots, ClusteredSimpleRoots) {
  // Three roots 10⁻⁴ apart: |p'| there is about 10⁻⁸·0.4, so coefficient rounding (ε) moves them
  // by up to ε/|p'| ≈ 3·10⁻⁸; all three must still be found, in order.
  const std::vector<double> roots{0.5, 0.5 + 1e-4, 0.5 + 2e-4, 0.9};
  const std::vector<double> found = detail::real_roots_in(from_roots(roots), 0.0, 1.0);
  ASSERT_EQ(found.size(), roots.size());
  for (std::size_t i = 0; i < roots.size(); ++i) EXPECT_NEAR(found[i], roots[i], 1e-7);
}

TEST(RealRoots, HugeAndSmallScales) {
  const std::vector<double> unit_roots{0.1, 0.35, 0.6, 0.85};
  for (double leading : {1e-200, 1e-30, 1.0, 1e30, 1e200})
    expect_roots_match(detail::real_roots_in(from_roots(unit_roots, leading), 0.0, 1.0), unit_roots,
                       1e-13);
  for (double scale : {1e-6, 1e-3, 1e3, 1e6}) {
    std::vector<double> scaled;
    for (double r : unit_roots) scaled.push_back(r * scale);
    const std::vector<double> found = detail::real_roots_in(from_roots(scaled), 0.0, scale);
    ASSERT_EQ(found.size(), scaled.size()) << "scale " << scale;
    for (std::size_t i = 0; i < scaled.size(); ++i)
      EXPECT_NEAR(found[i] / scale, unit_roots[i], 1e-12);
  }
  // A shifted interval far from 0: roots 1000 ± 0.5 in [999, 1001].
  expect_roots_match(detail::real_roots_in(from_roots({999.5, 1000.5}), 999.0, 1001.0),
                     {999.5, 1000.5}, 1e-10);
}

TEST(RealRoots, RootWithinRoundOffOfAnEndDoesNotHideAnInteriorOne) {
  // h' of a minimum-jerk segment's ‖a‖²: a simple root at 0.4233 and p(1) ≈ −7·10⁻¹¹, within
  // Horner's round-off of zero. An isolator that trusts that "zero" misses the interior root.
  const Polynomial p({1565.798877052187, 2190.4487516616286, -9197.9232091899576,
                      -13826.539883569605, -3153.4509523085212, 22421.666416354201});
  const std::vector<double> found = detail::real_roots_in(p, 0.0, 1.0);
  ASSERT_FALSE(found.empty());
  EXPECT_NEAR(found.front(), 0.42326801954227411, 1e-13);
  for (double r : found)
    EXPECT_TRUE(std::abs(r - 0.42326801954227411) < 1e-13 || r > 1.0 - 1e-6) << r;
}

TEST(RealRoots, TinyLeadingCoefficientIsHarmless) {
  Polynomial p = from_roots({0.25, 0.75});
  std::vector<double> c = p.coefficients();
  c.resize(6, 0.0);
  c[5] = 1e-30;  // a quintic term far below round-off on [0, 1]
  expect_roots_match(detail::real_roots_in(Polynomial(c), 0.0, 1.0), {0.25, 0.75}, 1e-14);
  c[5] = 1e-3;  // a real one: roots move, the quintic's far root stays outside
  const std::vector<double> found = detail::real_roots_in(Polynomial(c), 0.0, 1.0);
  ASSERT_EQ(found.size(), 2u);
  for (double r : found) EXPECT_LE(std::abs(Polynomial(c).evaluate(r)), 1e-15);
}

TEST(RealRoots, ChebyshevPolynomialsOfHighDegree) {
  // T_{n+1} = 2x T_n − T_{n−1} has integer coefficients (exact) and n roots cos((2k−1)π/(2n)).
  for (int degree : {5, 12, 20, 30}) {
    std::vector<double> previous{1.0}, current{0.0, 1.0};
    for (int m = 1; m < degree; ++m) {
      std::vector<double> next(m + 2, 0.0);
      for (int j = 0; j <= m; ++j) next[j + 1] += 2.0 * current[j];
      for (std::size_t j = 0; j < previous.size(); ++j) next[j] -= previous[j];
      previous = current;
      current = next;
    }
    std::vector<double> expected;
    for (int k = degree; k >= 1; --k)
      expected.push_back(std::cos((2 * k - 1) * std::numbers::pi / (2 * degree)));
    const Polynomial p(current);
    const std::vector<double> found = detail::real_roots_in(p, -1.0, 1.0);
    ASSERT_EQ(found.size(), expected.size()) << "degree " << degree;
    for (std::size_t i = 0; i < expected.size(); ++i) {
      // Accurate to the root's condition: rounding of p near r (2n·ε·Σ|c_j||r|^j) over |p'(r)|.
      // Near ±1 that is 10⁻⁸ for T_30, whose coefficients reach 10¹¹.
      double magnitude = 0.0;
      for (std::size_t j = 0; j < current.size(); ++j)
        magnitude += std::abs(current[j]) * std::pow(std::abs(expected[i]), j);
      const double tolerance =
          2.0 * degree * 2.2e-16 * magnitude / std::abs(p.evaluate(expected[i], 1)) + 1e-15;
      EXPECT_NEAR(found[i], expected[i], tolerance) << "degree " << degree;
      if (degree <= 12) EXPECT_NEAR(found[i], expected[i], 1e-11) << "degree " << degree;
    }
  }
}

TEST(RealRoots, RandomProductsOfLinearFactors) {
  std::mt19937 rng(20240601);
  std::uniform_real_distribution<double> root(-1.0, 1.0), leading(-3.0, 3.0);
  std::uniform_int_distribution<int> degree(1, 12);
  for (int trial = 0; trial < 500; ++trial) {
    // Roots at least 0.05 apart (well-conditioned), some outside the search interval.
    std::vector<double> roots;
    const int n = degree(rng);
    while (static_cast<int>(roots.size()) < n) {
      const double r = root(rng);
      if (std::all_of(roots.begin(), roots.end(), [&](double s) { return std::abs(s - r) > 0.05; }))
        roots.push_back(r);
    }
    double scale = leading(rng);
    if (scale == 0.0) scale = 1.0;
    const double lo = -0.7, hi = 0.8;
    std::vector<double> inside;
    for (double r : roots)
      if (r >= lo && r <= hi) inside.push_back(r);
    std::sort(inside.begin(), inside.end());
    const std::vector<double> found = detail::real_roots_in(from_roots(roots, scale), lo, hi);
    ASSERT_EQ(found.size(), inside.size()) << "trial " << trial;
    for (std::size_t i = 0; i < inside.size(); ++i)
      EXPECT_NEAR(found[i], inside[i], 1e-10) << trial;
  }
}

TEST(RealRoots, RandomPolynomialsAgainstSignChanges) {
  // Every sign change on a fine grid holds a reported root; every reported root is a zero.
  std::mt19937 rng(7);
  std::normal_distribution<double> coefficient;
  std::uniform_int_distribution<int> degree(1, 25);
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<double> c(degree(rng) + 1);
    for (double& v : c) v = coefficient(rng);
    const Polynomial p(c);
    const std::vector<double> found = detail::real_roots_in(p, -1.0, 1.0);
    EXPECT_TRUE(std::is_sorted(found.begin(), found.end()));
    for (double r : found) {
      double magnitude = 0.0;
      for (std::size_t j = 0; j < c.size(); ++j)
        magnitude += std::abs(c[j]) * std::pow(std::abs(r), j);
      EXPECT_LE(std::abs(p.evaluate(r)), 1e-13 * magnitude) << "trial " << trial << " root " << r;
    }
    constexpr int kGrid = 20000;
    double x_before = -1.0, f_before = p.evaluate(-1.0);
    for (int g = 1; g <= kGrid; ++g) {
      const double x = -1.0 + 2.0 * g / kGrid, f = p.evaluate(x);
      if ((f < 0.0) != (f_before < 0.0) && f != 0.0 && f_before != 0.0) {
        const bool hit = std::any_of(found.begin(), found.end(),
                                     [&](double r) { return r >= x_before && r <= x; });
        EXPECT_TRUE(hit) << "trial " << trial << ": sign change in [" << x_before << ", " << x
                         << "]";
      }
      x_before = x, f_before = f;
    }
  }
}

TEST(RealRoots, RejectsBadInput) {
  EXPECT_THROW((void)detail::real_roots_in(Polynomial({1.0, 1.0}), 1.0, 0.0), InvalidInput);
  EXPECT_THROW((void)detail::real_roots_in(Polynomial({1.0, 1.0}), 0.0, INFINITY), InvalidInput);
  EXPECT_THROW((void)detail::real_roots_in(Polynomial({NAN, 1.0}), 0.0, 1.0), InvalidInput);
  std::vector<double> c(detail::kMaxRootDegree + 2, 1.0);
  EXPECT_THROW((void)detail::real_roots_in(Polynomial(c), 0.0, 1.0), InvalidInput);
  c.back() = 0.0;  // trailing zeros do not count towards the degree
  EXPECT_NO_THROW((void)detail::real_roots_in(Polynomial(c), 0.0, 1.0));
}

// ---------------------------------------------------------------------------------------------
// max_norm: closed forms

/// One segment from rest to rest over distance d in time T.
PiecewisePolynomial rest_to_rest(Minimize minimize, double d, double T) {
  std::vector<Waypoint> w(2);
  const Eigen::Vector3d direction = Eigen::Vector3d(1.0, 2.0, 2.0) / 3.0;
  w[0].position = {1.0, -2.0, 0.5};
  w[1].position = w[0].position + d * direction;
  for (Waypoint& x : w) {
    x.velocity = Eigen::Vector3d::Zero();
    if (order_of(minimize) > 2) x.acceleration = Eigen::Vector3d::Zero();
    if (order_of(minimize) > 3) x.jerk = Eigen::Vector3d::Zero();
  }
  const std::vector<double> times{T};
  return solve_minimum_derivative(w, times, minimize).trajectory;
}

TEST(MaxNorm, RestToRestClosedForms) {
  for (double T : {0.01, 1.0, 3.7, 100.0}) {
    const double d = 4.2;
    // Minimum snap: p = d(35u⁴ − 84u⁵ + 70u⁶ − 20u⁷), peak speed 35/16·d/T at u = 1/2.
    const NormMaximum snap = max_norm(rest_to_rest(Minimize::snap, d, T), 1);
    EXPECT_NEAR(snap.value, 35.0 / 16.0 * d / T, 1e-12 * snap.value) << T;
    EXPECT_NEAR(snap.time, T / 2, 1e-9 * T) << T;
    // Minimum jerk: p = d(10u³ − 15u⁴ + 6u⁵), peak speed 15/8·d/T at u = 1/2, peak acceleration
    // 10/√3·d/T² at u = (3 ∓ √3)/6 (the same magnitude at both).
    const PiecewisePolynomial jerk = rest_to_rest(Minimize::jerk, d, T);
    const NormMaximum speed = max_norm(jerk, 1);
    EXPECT_NEAR(speed.value, 15.0 / 8.0 * d / T, 1e-12 * speed.value) << T;
    EXPECT_NEAR(speed.time, T / 2, 1e-9 * T) << T;
    const NormMaximum acceleration = max_norm(jerk, 2);
    EXPECT_NEAR(acceleration.value, 10.0 / std::sqrt(3.0) * d / (T * T), 1e-12 * acceleration.value)
        << T;
    const double u = acceleration.time / T;
    EXPECT_NEAR(
        std::min(std::abs(u - (3 - std::sqrt(3.0)) / 6), std::abs(u - (3 + std::sqrt(3.0)) / 6)),
        0.0, 1e-9);
    // Minimum acceleration: p = d(3u² − 2u³), peak speed 3/2·d/T at u = 1/2, acceleration 6d/T² at
    // the ends (ties go to the earliest time).
    const PiecewisePolynomial cubic = rest_to_rest(Minimize::acceleration, d, T);
    const NormMaximum cubic_speed = max_norm(cubic, 1);
    EXPECT_NEAR(cubic_speed.value, 1.5 * d / T, 1e-12 * cubic_speed.value);
    EXPECT_NEAR(cubic_speed.time, T / 2, 1e-9 * T);
    const NormMaximum cubic_acceleration = max_norm(cubic, 2);
    EXPECT_NEAR(cubic_acceleration.value, 6.0 * d / (T * T), 1e-12 * cubic_acceleration.value);
    EXPECT_TRUE(cubic_acceleration.time == 0.0 ||
                std::abs(cubic_acceleration.time - T) <= 1e-12 * T);
    // Jerk of the cubic is constant 12d/T³; snap is identically zero.
    EXPECT_NEAR(max_norm(cubic, 3).value, 12.0 * d / (T * T * T), 1e-12 * 12.0 * d / (T * T * T));
    EXPECT_EQ(max_norm(cubic, 4).value, 0.0);
  }
}

TEST(MaxNorm, ConstantSpeedStraightLine) {
  // Two free waypoints under minimum acceleration: the straight line at constant speed, where h' ≡
  // 0.
  std::vector<Waypoint> w(2);
  w[1].position = {3.0, 4.0, 0.0};
  const std::vector<double> times{2.0};
  const PiecewisePolynomial line =
      solve_minimum_derivative(w, times, Minimize::acceleration).trajectory;
  const NormMaximum speed = max_norm(line, 1);
  EXPECT_NEAR(speed.value, 2.5, 1e-14);
  EXPECT_GE(speed.time, 0.0);  // every time is a maximum (up to rounding)
  EXPECT_LE(speed.time, 2.0);
  EXPECT_NEAR(max_norm(line, 2).value, 0.0, 1e-14);
}

TEST(MaxNorm, StationaryAndEmptyTrajectories) {
  std::vector<Waypoint> w(3);
  for (Waypoint& x : w) x.position = {1.0, 2.0, 3.0};
  const std::vector<double> times{1.0, 2.0};
  const PiecewisePolynomial still = solve_minimum_derivative(w, times).trajectory;
  for (int order = 0; order <= 4; ++order) {
    const NormMaximum m = max_norm(still, order);
    EXPECT_NEAR(m.value, order == 0 ? std::sqrt(14.0) : 0.0, 1e-14);
    EXPECT_EQ(m.time, 0.0);
  }
  const NormMaximum empty = max_norm(PiecewisePolynomial(), 1);
  EXPECT_EQ(empty.value, 0.0);
  EXPECT_EQ(empty.time, 0.0);
}

TEST(MaxNorm, JumpAtBreakpointCountsBothSides) {
  // Position continuous, speed 1 on the first segment and 3 on the second.
  const std::vector<double> durations{1.0, 1.0};
  std::vector<double> c{0.0, 1.0, 0.0, 0.0, 0.0, 0.0,   // segment 0: x = τ
                        1.0, 3.0, 0.0, 0.0, 0.0, 0.0};  // segment 1: x = 1 + 3τ
  const PiecewisePolynomial p(durations, 2, c);
  const NormMaximum speed = max_norm(p, 1);
  EXPECT_DOUBLE_EQ(speed.value, 3.0);
  EXPECT_EQ(speed.time, 1.0);
  EXPECT_DOUBLE_EQ(max_norm(p, 1, 0.0, 0.9).value, 1.0);
}

TEST(MaxNorm, RejectsBadInput) {
  const PiecewisePolynomial p = rest_to_rest(Minimize::snap, 1.0, 1.0);
  EXPECT_THROW((void)max_norm(p, -1), InvalidInput);
  EXPECT_THROW((void)max_norm(p, 8), InvalidInput);
  EXPECT_THROW((void)max_norm(p, 1, 0.6, 0.4), InvalidInput);
  EXPECT_THROW((void)max_norm(p, 1, NAN, 0.4), InvalidInput);
  EXPECT_THROW((void)max_norm(p, 1, 0.0, NAN), InvalidInput);
  // Intervals beyond the trajectory are clipped to it.
  EXPECT_EQ(max_norm(p, 1, -INFINITY, INFINITY).value, max_norm(p, 1).value);
  const NormMaximum before = max_norm(p, 1, -5.0, -1.0);
  EXPECT_EQ(before.time, 0.0);
  EXPECT_NEAR(before.value, 0.0, 1e-14);
}

// ---------------------------------------------------------------------------------------------
// max_norm: properties over random minimum-derivative trajectories

struct RandomCase {
  Minimize minimize;
  unsigned seed;
  double t_lo, t_hi;  ///< segment-time range [s]
  friend std::ostream& operator<<(std::ostream& os, const RandomCase& c) {
    return os << to_string(c.minimize) << " seed " << c.seed << " T in [" << c.t_lo << ", "
              << c.t_hi << "]";
  }
};

class MaxNormRandom : public ::testing::TestWithParam<RandomCase> {};

TEST_P(MaxNormRandom, MatchesSamplingAndLocalSearch) {
  const RandomCase param = GetParam();
  std::mt19937 rng(param.seed);
  // Orders up to 2s − 2 are continuous at the waypoints (the solver's C^{2s−2}).
  const int top_order = std::min(3, 2 * order_of(param.minimize) - 2);
  for (int trial = 0; trial < 60; ++trial) {
    const PiecewisePolynomial p =
        random_trajectory(rng, param.minimize, param.t_lo, param.t_hi).trajectory;
    for (int order = 1; order <= top_order; ++order) {
      const NormMaximum m = max_norm(p, order);
      SCOPED_TRACE(testing::Message() << "trial " << trial << " order " << order);
      ASSERT_GE(m.time, 0.0);
      ASSERT_LE(m.time, p.duration());
      // A derivative that vanishes identically (a straight line's jerk) is zero only up to the
      // rounding of coefficients of size 10 m / 1 s: allow that much absolutely.
      const double floor = 1e-9;
      // Never below what dense sampling sees.
      EXPECT_GE(m.value, sampled_max(p, order, 0.0, p.duration(), 500) * (1.0 - 1e-12) - floor);
      // The value is the norm at the reported time...
      EXPECT_NEAR(m.value, p.evaluate(m.time, order).norm(), 1e-9 * m.value + floor);
      // ... and a local maximum there: golden section on a small window around it agrees.
      const double window = 1e-3 * p.segment_duration(p.segment_index(m.time));
      const double local = golden_max(p, order, std::max(0.0, m.time - window),
                                      std::min(p.duration(), m.time + window));
      EXPECT_NEAR(m.value, local, 1e-9 * m.value + floor);
      EXPECT_GE(m.value, local * (1.0 - 1e-12) - floor);
    }
  }
}

TEST_P(MaxNormRandom, RestrictedIntervalMatchesSampling) {
  const RandomCase param = GetParam();
  std::mt19937 rng(param.seed + 1000);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const PiecewisePolynomial p =
        random_trajectory(rng, param.minimize, param.t_lo, param.t_hi).trajectory;
    double t0 = unit(rng) * p.duration(), t1 = unit(rng) * p.duration();
    if (t1 < t0) std::swap(t0, t1);
    if (trial % 5 == 0) t1 = p.segment_start(p.segment_index(t1));  // end exactly on a breakpoint
    if (t1 < t0) t1 = t0;
    const NormMaximum m = max_norm(p, 1, t0, t1);
    SCOPED_TRACE(testing::Message() << "trial " << trial << " [" << t0 << ", " << t1 << "]");
    EXPECT_GE(m.time, t0);
    EXPECT_LE(m.time, t1);
    EXPECT_GE(m.value, sampled_max(p, 1, t0, t1, 2000) * (1.0 - 1e-12));
    EXPECT_NEAR(m.value, p.evaluate(m.time, 1).norm(), 1e-9 * m.value);
    // The two searches polish the same peak from different brackets: equal to a few ulps.
    EXPECT_LE(m.value, max_norm(p, 1).value * (1.0 + 1e-13));
  }
}

INSTANTIATE_TEST_SUITE_P(Trajectories, MaxNormRandom,
                         ::testing::Values(RandomCase{Minimize::snap, 11, 0.2, 5.0},
                                           RandomCase{Minimize::jerk, 12, 0.2, 5.0},
                                           RandomCase{Minimize::acceleration, 13, 0.2, 5.0},
                                           RandomCase{Minimize::snap, 14, 0.01, 0.1},
                                           RandomCase{Minimize::snap, 15, 10.0, 100.0},
                                           RandomCase{Minimize::jerk, 16, 0.01, 100.0}));

// ---------------------------------------------------------------------------------------------
// scale_time and limit_time_scale

TEST(ScaleTime, DerivativesScaleByPowersOfTheFactor) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 30; ++trial) {
    const PiecewisePolynomial p = random_trajectory(rng, Minimize::snap).trajectory;
    double peaks[5] = {};
    for (int order = 1; order <= 4; ++order) peaks[order] = max_norm(p, order).value;
    for (double k : {0.3, 1.0, 1.7, 10.0}) {
      const PiecewisePolynomial q = scale_time(p, k);
      ASSERT_EQ(q.segment_count(), p.segment_count());
      EXPECT_NEAR(q.duration(), k * p.duration(), 1e-13 * k * p.duration());
      // Corresponding times: breakpoints (the waypoints; the scaled trajectory sums its own
      // durations, so take its breakpoints rather than k·t_i) and random instants.
      std::vector<std::pair<double, double>> times;
      for (int i = 0; i < p.segment_count(); ++i)
        times.emplace_back(p.segment_start(i), q.segment_start(i));
      times.emplace_back(p.duration(), q.duration());
      for (int s = 0; s < 20; ++s) {
        const double t = unit(rng) * p.duration();
        times.emplace_back(t, k * t);
      }
      for (const auto& [t, t_scaled] : times) {
        const double scale = p.evaluate(t, 0).norm() + 10.0;
        EXPECT_NEAR((q.evaluate(t_scaled, 0) - p.evaluate(t, 0)).norm(), 0.0, 1e-11 * scale) << t;
        for (int order = 1; order <= 4; ++order) {
          // Relative to the peak: where p^(k) crosses zero its value is a cancellation of terms
          // that size (rest-to-rest ends), so only the absolute error is meaningful.
          const double peak = peaks[order] / std::pow(k, order);
          const Eigen::Vector3d expected = p.evaluate(t, order) / std::pow(k, order);
          EXPECT_NEAR((q.evaluate(t_scaled, order) - expected).norm(), 0.0, 1e-11 * peak)
              << "t " << t << " order " << order << " k " << k;
        }
      }
    }
  }
}

TEST(ScaleTime, RejectsBadFactor) {
  const PiecewisePolynomial p = rest_to_rest(Minimize::snap, 1.0, 1.0);
  for (double k : {0.0, -1.0, std::nan(""), HUGE_VAL})
    EXPECT_THROW((void)scale_time(p, k), InvalidInput) << k;
  EXPECT_TRUE(scale_time(PiecewisePolynomial(), 2.0).empty());
}

TEST(LimitTimeScale, ScaledTrajectoryRespectsAndReachesTheLimits) {
  std::mt19937 rng(4242);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 60; ++trial) {
    const Minimize minimize = trial % 3 == 0 ? Minimize::jerk : Minimize::snap;
    const PiecewisePolynomial p = random_trajectory(rng, minimize).trajectory;
    DynamicLimits limits;
    limits.velocity = 1.0 + 9.0 * unit(rng);
    limits.acceleration = 1.0 + 19.0 * unit(rng);
    if (trial % 2 == 0) limits.jerk = 5.0 + 50.0 * unit(rng);
    const double k = limit_time_scale(p, limits);
    ASSERT_GT(k, 0.0);
    const PiecewisePolynomial q = scale_time(p, k);
    const double v = max_norm(q, 1).value / limits.velocity;
    const double a = max_norm(q, 2).value / limits.acceleration;
    const double j = limits.jerk ? max_norm(q, 3).value / *limits.jerk : 0.0;
    SCOPED_TRACE(testing::Message() << "trial " << trial << " k " << k);
    EXPECT_LE(v, 1.0 + 1e-9);
    EXPECT_LE(a, 1.0 + 1e-9);
    EXPECT_LE(j, 1.0 + 1e-9);
    EXPECT_GE(std::max({v, a, j}), 1.0 - 1e-9);  // tight: one limit is reached
  }
}

TEST(LimitTimeScale, ClosedFormAndStationary) {
  // Min-snap rest to rest, d = 2, T = 1: v = 35/8, a peaks at 2·max|p''| of the unit shape.
  const PiecewisePolynomial p = rest_to_rest(Minimize::snap, 2.0, 1.0);
  DynamicLimits limits{.velocity = 1.0, .acceleration = 1000.0};
  EXPECT_NEAR(limit_time_scale(p, limits), 35.0 / 8.0, 1e-12);
  std::vector<Waypoint> w(2);
  const std::vector<double> times{1.0};
  EXPECT_EQ(limit_time_scale(solve_minimum_derivative(w, times).trajectory, limits), 0.0);
}

TEST(LimitTimeScale, RejectsBadLimits) {
  const PiecewisePolynomial p = rest_to_rest(Minimize::snap, 1.0, 1.0);
  EXPECT_THROW((void)limit_time_scale(p, DynamicLimits{}), InvalidInput);
  EXPECT_THROW((void)limit_time_scale(p, DynamicLimits{.velocity = 1.0, .acceleration = -1.0}),
               InvalidInput);
  EXPECT_THROW((void)limit_time_scale(p, DynamicLimits{.velocity = NAN, .acceleration = 1.0}),
               InvalidInput);
  EXPECT_THROW(
      (void)limit_time_scale(p, DynamicLimits{.velocity = 1.0, .acceleration = 1.0, .jerk = 0.0}),
      InvalidInput);
  try {
    (void)limit_time_scale(p, DynamicLimits{.velocity = 1.0, .acceleration = 1.0, .jerk = -2.0});
    FAIL() << "no exception";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("limits.jerk"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dyntraj
