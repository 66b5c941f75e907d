// Time allocation: limits respected on seeded random problems (exact maxima and dense sampling),
// monotone in the limits and in ρ, start states, fixed segment times, bad input, degenerate
// waypoints and the optimiser's stop conditions.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/time_allocation.hpp"
#include "expect_invalid_input.hpp"

namespace dyntraj {
namespace {

// ---------------------------------------------------------------------------------------------
// Helpers

/// One allocation problem, printable as a reproducer (17 significant digits, JSON-like).
struct Case {
  std::vector<Waypoint> waypoints;
  TimeAllocationOptions options;
};

std::ostream& operator<<(std::ostream& os, const Case& c) {
  const auto old_precision = os.precision(17);
  const auto vec = [&](const Eigen::Vector3d& v) {
    os << "[" << v[0] << ", " << v[1] << ", " << v[2] << "]";
  };
  const TimeAllocationOptions& o = c.options;
  os << "{\"minimize\": \"" << to_string(o.minimize) << "\", \"velocity\": " << o.limits.velocity
     << ", \"acceleration\": " << o.limits.acceleration;
  if (o.limits.jerk) os << ", \"jerk\": " << *o.limits.jerk;
  os << ", \"time_weight\": " << o.time_weight
     << ", \"rest_to_rest\": " << (o.rest_to_rest ? "true" : "false")
     << ", \"max_evaluations\": " << o.max_evaluations
     << ", \"max_wall_time\": " << o.max_wall_time;
  if (!o.fixed_segment_times.empty()) {
    os << ", \"fixed_segment_times\": [";
    for (std::size_t i = 0; i < o.fixed_segment_times.size(); ++i)
      os << (i ? ", " : "") << o.fixed_segment_times[i];
    os << "]";
  }
  os << ", \"waypoints\": [";
  static constexpr const char* kNames[] = {"position", "velocity", "acceleration", "jerk"};
  for (std::size_t i = 0; i < c.waypoints.size(); ++i) {
    os << (i ? ", " : "") << "{\"position\": ";
    vec(c.waypoints[i].position);
    for (int k = 1; k <= 3; ++k)
      if (const Eigen::Vector3d* d = c.waypoints[i].fixed_derivative(k)) {
        os << ", \"" << kNames[k] << "\": ";
        vec(*d);
      }
    os << "}";
  }
  os << "]}";
  os.precision(old_precision);
  return os;
}

TimeAllocationResult allocate(const Case& c) { return allocate_times(c.waypoints, c.options); }

/// Shape of the random problems.
struct RandomShape {
  int min_waypoints = 2, max_waypoints = 40;
  bool jerk_limit = false;  ///< also draw j_max
  bool free_ends = false;   ///< draw rest_to_rest = false for a quarter of the problems
  int max_evaluations = 60;
};

/// Random 3-D positions in a box of random size (0.5–50 m), v_max ∈ [1, 20] m/s, a_max ∈ [1, 30]
/// m/s², optional j_max ∈ [2, 100] m/s³, and one of the three costs.
Case random_case(std::mt19937& rng, const RandomShape& shape) {
  std::uniform_int_distribution<int> count(shape.min_waypoints, shape.max_waypoints);
  std::uniform_int_distribution<int> order(2, 4);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), uniform01(0.0, 1.0);
  Case c;
  const int n = count(rng);
  const double extent = 0.5 * std::pow(100.0, uniform01(rng));
  for (int i = 0; i < n; ++i) {
    Waypoint w;
    w.id = i;
    w.position = extent * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    c.waypoints.push_back(w);
  }
  c.options.minimize = static_cast<Minimize>(order(rng));
  c.options.limits.velocity = 1.0 + 19.0 * uniform01(rng);
  c.options.limits.acceleration = 1.0 + 29.0 * uniform01(rng);
  if (shape.jerk_limit) c.options.limits.jerk = 2.0 + 98.0 * uniform01(rng);
  if (shape.free_ends) c.options.rest_to_rest = uniform01(rng) >= 0.25;
  c.options.max_evaluations = shape.max_evaluations;
  return c;
}

/// True for the segments whose time the allocator chooses (the limits apply to those only).
std::vector<char> free_segments(const Case& c) {
  std::vector<char> free(c.waypoints.size() - 1, 1);
  for (std::size_t i = 0; i < c.options.fixed_segment_times.size(); ++i)
    free[i] = !(c.options.fixed_segment_times[i] > 0.0);
  return free;
}

/// max of ‖p^(order)‖ over `per_segment` evenly spaced samples per segment, both ends included,
/// over the segments marked in `only` (all when empty).
double sampled_max(const PiecewisePolynomial& p, int order, const std::vector<char>& only = {},
                   int per_segment = 65) {
  double best = 0.0;
  for (int i = 0; i < p.segment_count(); ++i) {
    if (!only.empty() && !only[i]) continue;
    const double start = p.segment_start(i), duration = p.segment_duration(i);
    for (int k = 0; k < per_segment; ++k)
      best = std::max(best, p.evaluate(start + duration * k / (per_segment - 1), order).norm());
  }
  return best;
}

/// Exact max of ‖p^(order)‖ over the segments marked in `only`.
double exact_max(const PiecewisePolynomial& p, int order, const std::vector<char>& only) {
  double best = 0.0;
  for (int i = 0; i < p.segment_count(); ++i)
    if (only[i])
      best = std::max(
          best,
          max_norm(p, order, p.segment_start(i), p.segment_start(i) + p.segment_duration(i)).value);
  return best;
}

bool all_finite(const PiecewisePolynomial& p) {
  return std::all_of(p.coefficients().begin(), p.coefficients().end(),
                     [](double c) { return std::isfinite(c); }) &&
         std::isfinite(p.duration());
}

double position_scale(const Case& c) {
  double scale = 1.0;
  for (const Waypoint& w : c.waypoints) scale = std::max(scale, w.position.cwiseAbs().maxCoeff());
  return scale;
}

/// Everything a returned trajectory promises: finite, one segment per pair of waypoints, through
/// every waypoint, every limit respected by the exact maxima and by dense sampling, the reported
/// figures equal to the trajectory's, and rest at the ends where asked for.
void expect_valid(const Case& c, const TimeAllocationResult& r) {
  ASSERT_TRUE(r.ok()) << to_string(r.status) << ": " << r.message << "\n" << c;
  const PiecewisePolynomial& p = r.trajectory;
  ASSERT_TRUE(all_finite(p)) << c;
  const int segments = static_cast<int>(c.waypoints.size()) - 1;
  ASSERT_EQ(p.segment_count(), segments) << c;
  ASSERT_EQ(r.segment_times.size(), static_cast<std::size_t>(segments)) << c;
  for (int i = 0; i < segments; ++i) {
    EXPECT_GT(r.segment_times[i], 0.0) << c;
    EXPECT_NEAR(p.segment_duration(i), r.segment_times[i], 1e-13 * p.duration()) << c;
  }
  EXPECT_DOUBLE_EQ(r.duration, p.duration()) << c;
  EXPECT_GE(r.cost, 0.0) << c;
  EXPECT_TRUE(std::isfinite(r.cost)) << c;

  const double tolerance = 1e-9 * position_scale(c);
  for (int i = 0; i < segments; ++i)
    EXPECT_LE((p.evaluate(p.segment_start(i), 0) - c.waypoints[i].position).norm(), tolerance)
        << "waypoint " << i << " of " << c;
  EXPECT_LE((p.evaluate(p.duration(), 0) - c.waypoints.back().position).norm(), tolerance) << c;

  // The limits hold on the free segments (fixed ones are the caller's), by the exact maxima and by
  // dense sampling; the reported figures are the trajectory's, whole and free.
  const DynamicLimits& limits = c.options.limits;
  const std::vector<char> free = free_segments(c);
  const double v = exact_max(p, 1, free), a = exact_max(p, 2, free), j = exact_max(p, 3, free);
  EXPECT_LE(v, limits.velocity * (1.0 + 1e-9)) << c;
  EXPECT_LE(a, limits.acceleration * (1.0 + 1e-9)) << c;
  EXPECT_LE(sampled_max(p, 1, free), limits.velocity * (1.0 + 1e-9)) << c;
  EXPECT_LE(sampled_max(p, 2, free), limits.acceleration * (1.0 + 1e-9)) << c;
  if (limits.jerk) {
    EXPECT_LE(j, *limits.jerk * (1.0 + 1e-9)) << c;
    EXPECT_LE(sampled_max(p, 3, free), *limits.jerk * (1.0 + 1e-9)) << c;
  }
  EXPECT_DOUBLE_EQ(r.max_speed, max_norm(p, 1).value) << c;
  EXPECT_DOUBLE_EQ(r.max_acceleration, max_norm(p, 2).value) << c;
  EXPECT_DOUBLE_EQ(r.max_jerk, max_norm(p, 3).value) << c;
  EXPECT_NEAR(r.free_max_speed, v, 1e-12 * std::max(v, 1.0)) << c;
  EXPECT_NEAR(r.free_max_acceleration, a, 1e-12 * std::max(a, 1.0)) << c;
  EXPECT_NEAR(r.free_max_jerk, j, 1e-12 * std::max(j, 1.0)) << c;

  if (c.options.rest_to_rest) {
    // t = duration evaluates the last segment at its end (only later times report zero).
    const int s = order_of(c.options.minimize);
    for (const auto& [w, t] :
         {std::pair{&c.waypoints.front(), 0.0}, std::pair{&c.waypoints.back(), p.duration()}}) {
      if (!w->velocity)
        EXPECT_LE(p.evaluate(t, 1).norm(), 1e-9 * limits.velocity) << "t=" << t << " of " << c;
      if (s > 2 && !w->acceleration)
        EXPECT_LE(p.evaluate(t, 2).norm(), 1e-9 * limits.acceleration) << "t=" << t << " of " << c;
    }
  }
}

using test::expect_invalid_input;

/// A closed circuit of n waypoints around a 10 m × 6 m ellipse with random height and jitter.
Case circuit(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  Case c;
  for (int i = 0; i < n; ++i) {
    const double angle = 2.0 * 3.141592653589793 * i / (n - 1);
    Waypoint w;
    w.id = i;
    w.position = {10.0 * std::cos(angle) + jitter(rng), 6.0 * std::sin(angle) + jitter(rng),
                  2.0 + jitter(rng)};
    c.waypoints.push_back(w);
  }
  c.options.limits = {5.0, 5.0, std::nullopt};
  return c;
}

// ---------------------------------------------------------------------------------------------
// Seeded random problems: the limits hold whatever the optimiser does.

struct RandomCase {
  unsigned seed;
  int problems;
  RandomShape shape;
};
void PrintTo(const RandomCase& c, std::ostream* os) {
  *os << "{seed=" << c.seed << ", problems=" << c.problems
      << ", waypoints=" << c.shape.min_waypoints << ".." << c.shape.max_waypoints
      << ", jerk_limit=" << c.shape.jerk_limit << ", free_ends=" << c.shape.free_ends
      << ", max_evaluations=" << c.shape.max_evaluations << "}";
}

class RandomAllocation : public ::testing::TestWithParam<RandomCase> {};

TEST_P(RandomAllocation, RespectsTheLimitsAndInterpolates) {
  std::mt19937 rng(GetParam().seed);
  for (int k = 0; k < GetParam().problems; ++k) {
    const Case c = random_case(rng, GetParam().shape);
    expect_valid(c, allocate(c));
    if (HasFatalFailure()) return;
  }
}

// 800 problems: 400 stopped early at 20 evaluations, 400 at the default 60; 200 with a jerk limit;
// a quarter of those with free_ends = true without rest at the ends.
INSTANTIATE_TEST_SUITE_P(Seeded, RandomAllocation,
                         ::testing::Values(RandomCase{11u, 150, {2, 40, false, true, 20}},
                                           RandomCase{12u, 150, {2, 40, false, false, 20}},
                                           RandomCase{13u, 150, {2, 40, false, true, 60}},
                                           RandomCase{14u, 150, {2, 40, false, false, 60}},
                                           RandomCase{15u, 100, {2, 40, true, true, 20}},
                                           RandomCase{16u, 100, {2, 40, true, false, 60}}));

// Twice the limits admit the old trajectory flown k times faster (k = √2, or ∛2 with a jerk limit
// since ‖j‖ grows as k³), so the duration must drop, to about the old one over k. Measured worst
// over these 80 doublings: 4.8 % above at 200 evaluations (local optima; the same at 1000), 10 %
// at the default 60. The optimiser is local: making the Hermite tables exact (a change of ~1e-13 in
// the cost) sent one doubling (minimum jerk, jerk-limited, step 2) to an optimum 17 % above, so one
// miss of the 6 % is allowed, none above 20 %.
TEST(TimeAllocation, DurationShrinksAsTheLimitsGrow) {
  std::mt19937 rng(21);
  int above_six_percent = 0;
  for (int k = 0; k < 40; ++k) {
    Case c = random_case(rng, {3, 20, k % 2 == 1, false, 200});
    double previous = std::numeric_limits<double>::infinity();
    for (int step = 0; step < 3; ++step) {
      const TimeAllocationResult r = allocate(c);
      ASSERT_TRUE(r.ok()) << c;
      EXPECT_LT(r.duration, previous) << "step " << step << " of " << c;
      const double speedup = c.options.limits.jerk ? std::cbrt(2.0) : std::sqrt(2.0);
      if (r.duration > previous / speedup * 1.06) ++above_six_percent;
      EXPECT_LE(r.duration, previous / speedup * 1.20) << "step " << step << " of " << c;
      previous = r.duration;
      c.options.limits.velocity *= 2.0;
      c.options.limits.acceleration *= 2.0;
      if (c.options.limits.jerk) *c.options.limits.jerk *= 2.0;
    }
  }
  EXPECT_LE(above_six_percent, 1);
}

// ρ trades time for smoothness: a larger ρ never gives a longer duration or a smoother (cheaper)
// trajectory, up to the optimiser's accuracy (1 %). The cost is compared up to ρ = 100 only: above
// 2s − 1 the limits bind, the duration is pinned within ~1 % and J is a small part of
// J/J₀ + ρ·ΣT/ΣT₀ that NLopt's ftol_rel = 1e−4 on the whole resolves to only ~1e−4·ρ·J₀. On the
// 6-waypoint circuit (case 0) ρ = 100 stops at 15.78 s with J = 39.7 where ρ = 1000 reaches
// 15.71 s with J = 31.9: a local optimum, not a trade.
TEST(TimeAllocation, TimeWeightTradesDurationForCost) {
  std::mt19937 rng(31);
  const double rhos[] = {1.0, 3.0, 10.0, 100.0, 1000.0};
  for (int k = 0; k < 12; ++k) {
    Case c = k < 3 ? circuit(6 + 4 * k, 100u + k) : random_case(rng, {3, 20, false, false, 200});
    c.options.max_evaluations = 200;
    std::vector<TimeAllocationResult> results;
    std::ostringstream table;
    table.precision(6);
    for (double rho : rhos) {
      c.options.time_weight = rho;
      results.push_back(allocate(c));
      const TimeAllocationResult& r = results.back();
      ASSERT_TRUE(r.ok()) << c;
      table << "\n  rho " << rho << ": duration " << r.duration << ", cost " << r.cost
            << ", v/v_max " << r.max_speed / c.options.limits.velocity << ", a/a_max "
            << r.max_acceleration / c.options.limits.acceleration << ", " << to_string(r.status)
            << " after " << r.evaluations;
    }
    for (std::size_t j = 1; j < results.size(); ++j) {
      EXPECT_LE(results[j].duration, results[j - 1].duration * 1.01)
          << "rho " << rhos[j] << ", case " << k << table.str() << "\n"
          << c;
      if (rhos[j] <= 100.0)
        EXPECT_GE(results[j].cost, results[j - 1].cost * 0.99)
            << "rho " << rhos[j] << ", case " << k << table.str() << "\n"
            << c;
    }
    // Both ends of the range: far slower and far smoother at ρ = 1 than at ρ = 1000.
    EXPECT_GT(results.front().duration, 1.05 * results.back().duration)
        << "case " << k << table.str();
    EXPECT_LT(results.front().cost, 0.8 * results.back().cost) << "case " << k << table.str();
  }
}

// ---------------------------------------------------------------------------------------------
// The gradient the allocator relies on (its objective is internal; its J-part is the solver's
// cost_gradient, moved to log T by the chain rule), in the allocator's own setting: rest-to-rest
// ends plus a fixed nonzero start velocity and acceleration, segment times spread log-uniformly
// over 0.05–20 s (the thousandfold range the optimiser may visit), checked as
// ∂J/∂log T_i = T_i ∂J/∂T_i against a 5-point central difference in log T (step 1e−3).
// Tolerance as in test_minimum_derivative.cpp: 1e−5 of max(|T_i ∂J/∂T_i|, 1e−2 J).

TEST(TimeAllocationGradient, LogTimeCostGradientMatchesFiniteDifferencesWithAFixedStartState) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), uniform01(0.0, 1.0);
  for (int k = 0; k < 45; ++k) {
    const Minimize minimize = static_cast<Minimize>(2 + k % 3);
    const int s = order_of(minimize);
    const int n = 2 + static_cast<int>(uniform01(rng) * 14);
    std::vector<Waypoint> w(n);
    std::vector<double> times(n - 1);
    for (Waypoint& p : w) p.position = 10.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    for (double& t : times) t = 0.1 * std::pow(50.0, uniform01(rng));
    w.front().velocity = 3.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    if (s > 2) w.front().acceleration = 4.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    for (Waypoint* end : {&w.front(), &w.back()}) {  // what rest_to_rest adds
      if (!end->velocity) end->velocity = Eigen::Vector3d::Zero();
      if (s > 2 && !end->acceleration) end->acceleration = Eigen::Vector3d::Zero();
      if (s > 3 && !end->jerk) end->jerk = Eigen::Vector3d::Zero();
    }
    const MinimumDerivativeResult r = solve_minimum_derivative(w, times, minimize);
    ASSERT_EQ(r.cost_gradient.size(), times.size());
    ASSERT_GT(r.cost, 0.0);
    for (std::size_t i = 0; i < times.size(); ++i) {
      const double h = 1e-3;
      const auto cost_at = [&](double offset) {
        std::vector<double> t = times;
        t[i] *= std::exp(offset);
        return solve_minimum_derivative(w, t, minimize).cost;
      };
      const double difference =
          (8.0 * (cost_at(h) - cost_at(-h)) - (cost_at(2.0 * h) - cost_at(-2.0 * h))) / (12.0 * h);
      const double analytic = times[i] * r.cost_gradient[i];
      const double scale = std::max(std::abs(analytic), 1e-2 * r.cost);
      EXPECT_NEAR(analytic, difference, 1e-5 * scale)
          << "segment " << i << ", " << to_string(minimize) << ", n=" << n << ", case " << k;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Start states

TEST(TimeAllocation, StartVelocityIsKeptAndTheEndIsAtRest) {
  std::mt19937 rng(51);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int k = 0; k < 30; ++k) {
    Case c = random_case(rng, {2, 20, k % 3 == 0, false, 60});
    const int s = order_of(c.options.minimize);
    // Within the limit, towards the next waypoint or in a random direction.
    const Eigen::Vector3d direction =
        k % 2 == 0 ? Eigen::Vector3d(c.waypoints[1].position - c.waypoints[0].position)
                   : Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    const Eigen::Vector3d v0 = 0.5 * c.options.limits.velocity * direction.normalized();
    c.waypoints.front().velocity = v0;
    const TimeAllocationResult r = allocate(c);
    expect_valid(c, r);
    if (HasFatalFailure()) return;
    EXPECT_LE((r.trajectory.evaluate(0.0, 1) - v0).norm(), 1e-9 * v0.norm()) << c;
    if (s > 2)
      EXPECT_LE(r.trajectory.evaluate(0.0, 2).norm(), 1e-9 * c.options.limits.acceleration) << c;
  }
}

TEST(TimeAllocation, StartVelocityAboveTheLimitIsInfeasible) {
  Case c = circuit(8, 5u);
  c.waypoints.front().velocity = Eigen::Vector3d(4.0, 3.0, 0.1);  // ‖v‖ > 5 m/s
  const TimeAllocationResult r = allocate(c);
  EXPECT_EQ(r.status, AllocationStatus::infeasible);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.message.find("waypoints[0]"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("velocity"), std::string::npos) << r.message;
  EXPECT_TRUE(r.trajectory.empty());
  EXPECT_TRUE(r.segment_times.empty());

  // The same at an interior waypoint and for the acceleration.
  c.waypoints.front().velocity.reset();
  c.waypoints[3].acceleration = Eigen::Vector3d(0.0, 0.0, 5.5);
  const TimeAllocationResult interior = allocate(c);
  EXPECT_EQ(interior.status, AllocationStatus::infeasible);
  EXPECT_NE(interior.message.find("waypoints[3]"), std::string::npos) << interior.message;
  EXPECT_NE(interior.message.find("acceleration"), std::string::npos) << interior.message;
  EXPECT_TRUE(interior.trajectory.empty());
}

// Fewer conditions than s (minimum snap through two or three free waypoints, no rest at the ends)
// take the lowest-degree interpolant. With a start velocity its maxima are not homogeneous in T,
// so one stretch is not exact (was: ‖v‖ up to 7.6 m/s against 5 m/s), and fixed segment times
// must be kept (were ignored).
TEST(TimeAllocation, LowDegreeCaseRespectsLimitsAndFixedTimes) {
  for (double vx : {-4.0, -2.0, 0.0, 2.0, 4.0}) {
    Case c;
    c.waypoints.resize(2);
    c.waypoints[1].position = {10.0, 0.0, 0.0};
    c.waypoints[0].velocity = Eigen::Vector3d(vx, 1.0, 0.0);
    c.options.limits = {5.0, 5.0, std::nullopt};
    c.options.rest_to_rest = false;
    const TimeAllocationResult r = allocate(c);
    expect_valid(c, r);
    EXPECT_LE((r.trajectory.evaluate(0.0, 1) - *c.waypoints[0].velocity).norm(), 1e-9) << c;

    // The straight pass at vx = −4 needs T ≥ 22.25 s (|20/T + 4| ≤ √24): 7 s exceeds the limits,
    // but a fixed segment is the caller's: returned with its maxima (was: infeasible).
    c.options.fixed_segment_times = {7.0};
    const TimeAllocationResult fixed = allocate(c);
    expect_valid(c, fixed);
    if (vx == -4.0) EXPECT_GT(fixed.max_speed, c.options.limits.velocity) << c;
    ASSERT_EQ(fixed.segment_times.size(), 1u);
    EXPECT_EQ(fixed.segment_times[0], 7.0) << c;
  }
  // Three free waypoints, the middle segment fixed.
  Case c;
  c.waypoints.resize(3);
  c.waypoints[1].position = {4.0, 1.0, 0.0};
  c.waypoints[2].position = {8.0, -2.0, 1.0};
  c.options.limits = {2.0, 1.0, 1.0};
  c.options.rest_to_rest = false;
  c.options.fixed_segment_times = {0.0, 6.0};
  const TimeAllocationResult r = allocate(c);
  expect_valid(c, r);
  EXPECT_EQ(r.segment_times[1], 6.0) << c;
}

// ---------------------------------------------------------------------------------------------
// Regeneration from a moving vehicle: swap points with every derivative below s fixed, the
// segments between them fixed in time, then free waypoints, rest at the end.

Eigen::Vector3d random_direction(std::mt19937& rng) {
  std::normal_distribution<double> normal;
  Eigen::Vector3d d;
  do d = Eigen::Vector3d(normal(rng), normal(rng), normal(rng));
  while (d.norm() < 1e-3);
  return d.normalized();
}

/// A start state at 90 % of v_max and a_max in independent random directions (the jerk, not given,
/// is filled with zero by rest_to_rest), 100 problems per cost. Minimum acceleration always finds
/// times; minimum jerk and snap sometimes cannot, because a fixed acceleration pointing away from
/// the path keeps ‖v‖ or ‖a‖ above the limit for every choice of times (a derivative-free search
/// over all segment times found none either for 18 of 20 jerk and 89 of 93 snap failures on similar
/// circuits). Those must be reported as infeasible, never returned above a limit. Measured here:
/// 100 / 83 / 39 of 100 succeed; with the previous uniform-only repair 100 / 58 / 19.
TEST(TimeAllocationRegeneration, StartStateAtNinetyPercentOfTheLimits) {
  std::mt19937 rng(81);
  int ok[5] = {}, total[5] = {};
  for (int k = 0; k < 300; ++k) {
    Case c = circuit(4 + k % 13, 300u + k);
    c.options.minimize = static_cast<Minimize>(2 + k % 3);
    const int s = order_of(c.options.minimize);
    const Eigen::Vector3d v0 = 0.9 * c.options.limits.velocity * random_direction(rng);
    const Eigen::Vector3d a0 = 0.9 * c.options.limits.acceleration * random_direction(rng);
    c.waypoints.front().velocity = v0;
    if (s > 2) c.waypoints.front().acceleration = a0;
    const TimeAllocationResult r = allocate(c);
    ++total[s];
    if (!r.ok()) {
      EXPECT_GT(s, 2) << "minimum acceleration always has feasible times\n" << c;
      EXPECT_TRUE(r.trajectory.empty()) << c;
      EXPECT_FALSE(r.message.empty()) << c;
      continue;
    }
    ++ok[s];
    expect_valid(c, r);
    if (HasFatalFailure()) return;
    EXPECT_LE((r.trajectory.evaluate(0.0, 1) - v0).norm(), 1e-9 * c.options.limits.velocity) << c;
    if (s > 2)
      EXPECT_LE((r.trajectory.evaluate(0.0, 2) - a0).norm(), 1e-9 * c.options.limits.acceleration)
          << c;
  }
  EXPECT_EQ(ok[2], total[2]);
  // Measured: 83 and 39 of 100. Regression guards, not a promise.
  EXPECT_GE(ok[3], 0.80 * total[3]) << ok[3] << " of " << total[3];
  EXPECT_GE(ok[4], 0.35 * total[4]) << ok[4] << " of " << total[4];
}

// The known bug: a fixed start acceleration (0.9 a_max, away from the path) made the allocation
// report infeasible, because only a uniform stretch of every free segment was tried; stretching the
// first segments alone meets the limits. Reproducer of the failure (minimum jerk).
TEST(TimeAllocationRegeneration, FixedStartAccelerationNeedsNonUniformStretch) {
  Case c = circuit(6, 701u);
  c.options.minimize = Minimize::jerk;
  c.waypoints.front().velocity =
      4.5 * (c.waypoints[1].position - c.waypoints[0].position).normalized();
  c.waypoints.front().acceleration = Eigen::Vector3d(-4.1897852853861526, -1.6418584781769945, 0.0);
  expect_valid(c, allocate(c));
}

/// What DynamicTrajectory hands over: a trajectory is being flown; at t₀ and t₀ + Δ its full states
/// become swap points, the segment between them fixed to Δ, and the allocation continues to the
/// remaining waypoints, one of which has moved.
/// A regeneration from the flown trajectory p of `flown`: two swap points at t0 and t0 + delta with
/// their full state (jerk too under minimum snap), then the waypoints from index `next` on.
Case regeneration_case(const Case& flown, const PiecewisePolynomial& p, double t0, double delta,
                       int next) {
  Case c;
  c.options = flown.options;
  for (double t : {t0, t0 + delta}) {
    Waypoint w;
    w.position = p.evaluate(t, 0);
    w.velocity = p.evaluate(t, 1);
    w.acceleration = p.evaluate(t, 2);
    if (order_of(flown.options.minimize) > 3) w.jerk = p.evaluate(t, 3);
    c.waypoints.push_back(w);
  }
  for (std::size_t i = next; i < flown.waypoints.size(); ++i)
    c.waypoints.push_back(flown.waypoints[i]);
  return c;
}

TEST(TimeAllocationRegeneration, SwapPointsFromAFlownTrajectory) {
  std::mt19937 rng(91);
  std::uniform_real_distribution<double> uniform01(0.0, 1.0);
  int ok = 0, total = 0;
  for (int k = 0; k < 120; ++k) {
    Case flown = circuit(6 + k % 10, 400u + k);
    flown.options.minimize = static_cast<Minimize>(3 + k % 2);
    const int s = order_of(flown.options.minimize);
    const TimeAllocationResult base = allocate(flown);
    ASSERT_TRUE(base.ok()) << flown;
    const PiecewisePolynomial& p = base.trajectory;
    const double delta = 0.1 + 0.3 * uniform01(rng);
    const double t0 = (0.05 + 0.6 * uniform01(rng)) * p.duration();
    const int next = p.segment_index(t0 + delta) + 1;  // first waypoint after the swap points
    if (next + 1 >= static_cast<int>(flown.waypoints.size())) continue;
    Case c = regeneration_case(flown, p, t0, delta, next);
    c.waypoints[2 + (k % (c.waypoints.size() - 2))].position +=
        random_direction(rng);  // the change
    c.options.fixed_segment_times.assign(c.waypoints.size() - 1, 0.0);
    c.options.fixed_segment_times[0] = delta;
    const TimeAllocationResult r = allocate(c);
    ++total;
    if (!r.ok()) {
      EXPECT_TRUE(r.trajectory.empty()) << c;
      continue;
    }
    ++ok;
    expect_valid(c, r);
    if (HasFatalFailure()) return;
    EXPECT_EQ(r.segment_times[0], delta) << c;
    for (int order = 0; order < s; ++order)
      EXPECT_LE((r.trajectory.evaluate(delta, order) - p.evaluate(t0 + delta, order)).norm(),
                1e-8 * (1.0 + p.evaluate(t0 + delta, order).norm()))
          << "order " << order << " at the last swap point of " << c;
  }
  ASSERT_GT(total, 60);
  EXPECT_GE(ok, 0.95 * total) << ok << " of " << total;  // measured: 119 of 120
}

// The regeneration case with the flown trajectory's own remaining times as warm start: the result
// is never worse, by the allocator's objective, than that warm start repaired to the limits
// (max_evaluations = 0), so its duration is at most (1 + 1/ρ) times the repaired one; and without
// the warm start the same problems come back clearly slower on average (the reason it exists).
TEST(TimeAllocationRegeneration, WarmStartIsNeverLostFromAMovingState) {
  std::mt19937 rng(92);
  std::uniform_real_distribution<double> uniform01(0.0, 1.0);
  int compared = 0;
  double warm_sum = 0.0, cold_sum = 0.0;
  for (int k = 0; k < 60; ++k) {
    Case flown = circuit(12 + k % 10, 700u + k);
    flown.options.minimize = static_cast<Minimize>(3 + k % 2);
    const int s = order_of(flown.options.minimize);
    const TimeAllocationResult base = allocate(flown);
    ASSERT_TRUE(base.ok()) << flown;
    const PiecewisePolynomial& p = base.trajectory;
    const double delta = 0.3;
    const double t0 = (0.05 + 0.6 * uniform01(rng)) * p.duration();
    const int next = p.segment_index(t0 + delta) + 1;
    if (next + 2 >= static_cast<int>(flown.waypoints.size())) continue;
    Case c = regeneration_case(flown, p, t0, delta, next);
    c.waypoints[3 + (k % (c.waypoints.size() - 3))].position += 0.2 * random_direction(rng);
    c.options.fixed_segment_times.assign(c.waypoints.size() - 1, 0.0);
    c.options.fixed_segment_times[0] = delta;
    std::vector<double> warm(c.waypoints.size() - 1, 0.0);
    warm[1] = p.segment_start(next) - (t0 + delta);
    for (std::size_t i = next; i + 1 < flown.waypoints.size(); ++i)
      warm[2 + i - next] = base.segment_times[i];
    const TimeAllocationResult cold = allocate(c);
    c.options.initial_segment_times = warm;
    const TimeAllocationResult r = allocate(c);
    Case repaired_case = c;
    repaired_case.options.max_evaluations = 0;
    const TimeAllocationResult repaired = allocate(repaired_case);
    if (!r.ok() || !repaired.ok() || !cold.ok()) continue;
    expect_valid(c, r);
    if (HasFatalFailure()) return;
    const double rho = c.options.time_weight;
    EXPECT_LE(r.duration - delta, (1.0 + 1.0 / rho) * (repaired.duration - delta) * (1.0 + 1e-9))
        << c;
    ++compared;
    warm_sum += r.duration;
    cold_sum += cold.duration;
  }
  ASSERT_GT(compared, 30);
  EXPECT_LT(warm_sum, 0.97 * cold_sum)
      << "warm " << warm_sum << " s, cold " << cold_sum << " s in all";
}

TEST(TimeAllocationInput, InitialSegmentTimesNeedOnePerSegmentAndNonNegative) {
  Case c = circuit(5, 3);
  c.options.initial_segment_times = {1.0, 1.0};
  expect_invalid_input([&] { (void)allocate(c); }, "initial_segment_times: need 4 values, got 2");
  c.options.initial_segment_times = {1.0, -1.0, 1.0, 1.0};
  expect_invalid_input([&] { (void)allocate(c); }, "initial_segment_times[1]");
  c.options.initial_segment_times = {1.0, std::numeric_limits<double>::quiet_NaN(), 1.0, 1.0};
  expect_invalid_input([&] { (void)allocate(c); }, "initial_segment_times[1]");
}

// A fixed segment faster than the limits between two fully fixed swap points (its polynomial is
// then determined by them): the caller's, so the result is ok, its maxima are reported in max_speed
// and only the free segments are held to the limits.
TEST(TimeAllocationRegeneration, FixedSegmentsDoNotMakeTheResultInfeasible) {
  Case c = circuit(8, 17u);
  c.options.minimize = Minimize::jerk;
  c.waypoints[0].velocity = Eigen::Vector3d(4.0, 0.0, 0.0);
  c.waypoints[0].acceleration = Eigen::Vector3d::Zero();
  c.waypoints[1].position = c.waypoints[0].position + Eigen::Vector3d(0.3, 0.0, 0.0);
  c.waypoints[1].velocity = Eigen::Vector3d(4.5, 0.5, 0.0);
  c.waypoints[1].acceleration = Eigen::Vector3d(0.0, 4.0, 0.0);
  c.options.fixed_segment_times.assign(c.waypoints.size() - 1, 0.0);
  c.options.fixed_segment_times[0] = 0.02;  // 0.3 m in 0.02 s: 15 m/s on average
  const TimeAllocationResult r = allocate(c);
  expect_valid(c, r);
  EXPECT_GT(r.max_speed, 2.0 * c.options.limits.velocity);
  EXPECT_LE(r.free_max_speed, c.options.limits.velocity * (1.0 + 1e-9));
  EXPECT_LT(r.free_max_speed, r.max_speed);
}

// ---------------------------------------------------------------------------------------------
// Fixed segment times

TEST(TimeAllocation, FixedSegmentTimesAreHonouredExactly) {
  std::mt19937 rng(61);
  std::uniform_real_distribution<double> uniform01(0.0, 1.0);
  for (int k = 0; k < 30; ++k) {
    Case c = random_case(rng, {3, 20, k % 3 == 0, false, 60});
    const TimeAllocationResult free = allocate(c);
    ASSERT_TRUE(free.ok()) << c;
    // Fix about a third of the segments, at 1–2 times what the free allocation chose (room for the
    // limits) — and at least one.
    const std::size_t segments = free.segment_times.size();
    c.options.fixed_segment_times.assign(segments, 0.0);
    for (std::size_t i = 0; i < segments; ++i)
      if (uniform01(rng) < 1.0 / 3.0 || i == static_cast<std::size_t>(k) % segments)
        c.options.fixed_segment_times[i] = free.segment_times[i] * 1.5;
    const TimeAllocationResult r = allocate(c);
    expect_valid(c, r);
    if (HasFatalFailure()) return;
    for (std::size_t i = 0; i < segments; ++i) {
      const double fixed = c.options.fixed_segment_times[i];
      if (fixed <= 0.0) continue;
      EXPECT_NEAR(r.segment_times[i], fixed, 1e-12 * fixed) << "segment " << i << " of " << c;
      EXPECT_NEAR(r.trajectory.segment_duration(i), fixed, 1e-12 * r.duration)
          << "segment " << i << " of " << c;
    }
  }
}

TEST(TimeAllocation, AllSegmentsFixed) {
  Case c = circuit(6, 7u);
  c.options.fixed_segment_times = {4.0, 4.0, 4.0, 4.0, 4.0};  // slow enough for 5 m/s, 5 m/s²
  const TimeAllocationResult r = allocate(c);
  expect_valid(c, r);
  EXPECT_EQ(r.status, AllocationStatus::converged);
  EXPECT_EQ(r.evaluations, 0);
  for (double t : r.segment_times) EXPECT_EQ(t, 4.0);

  // Far too fast, and nothing to stretch: fixed segments are the caller's responsibility, so the
  // trajectory comes back with its maxima reported (was: infeasible), and no free segment to limit.
  c.options.fixed_segment_times = {0.1, 0.1, 0.1, 0.1, 0.1};
  const TimeAllocationResult fast = allocate(c);
  expect_valid(c, fast);
  EXPECT_EQ(fast.status, AllocationStatus::converged);
  EXPECT_GT(fast.max_speed, 10.0 * c.options.limits.velocity);
  EXPECT_EQ(fast.free_max_speed, 0.0);
  for (double t : fast.segment_times) EXPECT_EQ(t, 0.1);
}

// ---------------------------------------------------------------------------------------------
// Bad input

TEST(TimeAllocationInput, LimitsMustBeFiniteAndPositive) {
  const Case base = circuit(5, 1u);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (double bad : {0.0, -1.0, nan, std::numeric_limits<double>::infinity()}) {
    Case c = base;
    c.options.limits.velocity = bad;
    expect_invalid_input([&] { (void)allocate(c); }, "limits.velocity");
    c = base;
    c.options.limits.acceleration = bad;
    expect_invalid_input([&] { (void)allocate(c); }, "limits.acceleration");
    c = base;
    c.options.limits.jerk = bad;
    expect_invalid_input([&] { (void)allocate(c); }, "limits.jerk");
  }
  Case c = base;
  c.options.time_weight = 0.0;
  expect_invalid_input([&] { (void)allocate(c); }, "time_weight");
  c.options.time_weight = nan;
  expect_invalid_input([&] { (void)allocate(c); }, "time_weight");
  c = base;
  c.options.max_wall_time = -1.0;
  expect_invalid_input([&] { (void)allocate(c); }, "max_wall_time");
}

TEST(TimeAllocationInput, WaypointsMustBeValid) {
  const Case base = circuit(5, 2u);
  Case c = base;
  c.waypoints[2].position.y() = std::numeric_limits<double>::quiet_NaN();
  expect_invalid_input([&] { (void)allocate(c); }, "waypoints[2].position");
  c = base;
  c.waypoints[1].velocity = Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0);
  expect_invalid_input([&] { (void)allocate(c); }, "waypoints[1].velocity");
  c = base;
  c.options.minimize = Minimize::jerk;
  c.waypoints[1].jerk = Eigen::Vector3d::Zero();  // order ≥ s
  expect_invalid_input([&] { (void)allocate(c); }, "waypoints[1].jerk");
  for (int n : {0, 1}) {
    c = base;
    c.waypoints.resize(n);
    expect_invalid_input([&] { (void)allocate(c); }, "waypoints");
  }
}

TEST(TimeAllocationInput, FixedSegmentTimesNeedOnePerSegment) {
  Case c = circuit(5, 3u);  // 4 segments
  c.options.fixed_segment_times = {1.0, 0.0, 2.0};
  expect_invalid_input([&] { (void)allocate(c); }, "fixed_segment_times");
  c.options.fixed_segment_times = {1.0, 0.0, 2.0, 0.0, 1.0};
  expect_invalid_input([&] { (void)allocate(c); }, "fixed_segment_times");
  c.options.fixed_segment_times = {1.0, -1.0, 2.0, 0.0};
  expect_invalid_input([&] { (void)allocate(c); }, "fixed_segment_times[1]");
  c.options.fixed_segment_times = {1.0, 0.0, std::numeric_limits<double>::quiet_NaN(), 0.0};
  expect_invalid_input([&] { (void)allocate(c); }, "fixed_segment_times[2]");
}

// ---------------------------------------------------------------------------------------------
// Degenerate waypoints: coincident neighbours get a floor of time (1 % of the mean segment), all
// identical waypoints give a trajectory that stands still. Neither hangs nor produces NaN.

// Consecutive waypoints at one place leave a free segment no length to allocate time to (the
// optimiser would shrink it to 1e-16 s): refused, naming both.
TEST(TimeAllocationDegenerate, CoincidentConsecutiveWaypointsAreRefused) {
  for (Minimize minimize : {Minimize::acceleration, Minimize::jerk, Minimize::snap})
    for (bool rest : {true, false}) {
      Case c = circuit(8, 9u);
      c.waypoints[3].position = c.waypoints[2].position;
      c.waypoints[4].position = c.waypoints[2].position;  // three in a row
      c.options.minimize = minimize;
      c.options.rest_to_rest = rest;
      expect_invalid_input([&] { (void)allocate(c); },
                           "waypoints[2] (id 2) and waypoints[3] (id 3) are at the same position");
      c.waypoints[3].position.x() += 1e-3;  // a millimetre apart: a problem like any other
      c.waypoints[4].position.x() += 2e-3;
      expect_valid(c, allocate(c));
    }
}

TEST(TimeAllocationDegenerate, AllWaypointsIdenticalAreRefused) {
  for (Minimize minimize : {Minimize::acceleration, Minimize::jerk, Minimize::snap})
    for (int n : {2, 3, 7}) {
      Case c;
      for (int i = 0; i < n; ++i) {
        Waypoint w;
        w.id = 10 + i;
        w.position = {1.0, -2.0, 3.0};
        c.waypoints.push_back(w);
      }
      c.options.limits = {3.0, 4.0, 10.0};
      c.options.minimize = minimize;
      expect_invalid_input([&] { (void)allocate(c); },
                           "waypoints[0] (id 10) and waypoints[1] (id 11)");
    }
}

// ---------------------------------------------------------------------------------------------
// The optimiser's stop conditions: a returned trajectory respects the limits whatever stopped it.

TEST(TimeAllocationStop, OneEvaluationStillGivesAFeasibleTrajectory) {
  for (int n : {3, 14, 40}) {
    Case c = circuit(n, 11u);
    c.options.max_evaluations = 1;
    const TimeAllocationResult r = allocate(c);
    expect_valid(c, r);
    EXPECT_EQ(r.status, AllocationStatus::evaluation_limit) << r.message;
    EXPECT_EQ(r.evaluations, 1);
  }
}

TEST(TimeAllocationStop, ATinyWallTimeStillGivesAFeasibleTrajectory) {
  for (int n : {3, 14, 40}) {
    Case c = circuit(n, 12u);
    c.options.max_wall_time = 1e-9;
    const TimeAllocationResult r = allocate(c);
    expect_valid(c, r);
    EXPECT_TRUE(r.status == AllocationStatus::time_limit ||
                r.status == AllocationStatus::evaluation_limit)
        << to_string(r.status) << ": " << r.message;
    // The budget covers the whole call: 1 ns is gone once the initial guess has been solved, so the
    // optimiser may not evaluate at all (NLopt alone checks it only after an iteration).
    EXPECT_EQ(r.evaluations, 0);
  }
}

TEST(TimeAllocationStop, EvaluationsStayWithinTheBudget) {
  std::mt19937 rng(71);
  for (int k = 0; k < 40; ++k) {
    Case c = random_case(rng, {2, 30, false, true, 1 + k % 25});
    const TimeAllocationResult r = allocate(c);
    expect_valid(c, r);
    if (HasFatalFailure()) return;
    EXPECT_LE(r.evaluations, c.options.max_evaluations) << c;
    EXPECT_GE(r.time_scale, 1.0) << c;
  }
}

// Without evaluations the limit-scaled initial guess comes back (was: status infeasible, no
// trajectory, empty message).
TEST(TimeAllocationStop, ZeroEvaluationsReturnTheScaledInitialGuess) {
  Case c = circuit(10, 13u);
  c.options.max_evaluations = 0;
  const TimeAllocationResult r = allocate(c);
  expect_valid(c, r);
  EXPECT_EQ(r.status, AllocationStatus::evaluation_limit) << r.message;
  EXPECT_EQ(r.evaluations, 0);
  // The guess is scaled so that a limit binds.
  const DynamicLimits& l = c.options.limits;
  EXPECT_GE(std::max(r.max_speed / l.velocity, std::sqrt(r.max_acceleration / l.acceleration)),
            1.0 - 2e-3);
}

TEST(TimeAllocationStop, StatusNamesRoundTrip) {
  EXPECT_EQ(to_string(AllocationStatus::converged), "converged");
  EXPECT_EQ(to_string(AllocationStatus::evaluation_limit), "evaluation_limit");
  EXPECT_EQ(to_string(AllocationStatus::time_limit), "time_limit");
  EXPECT_EQ(to_string(AllocationStatus::optimizer_failed), "optimizer_failed");
  EXPECT_EQ(to_string(AllocationStatus::infeasible), "infeasible");
}

}  // namespace
}  // namespace dyntraj
