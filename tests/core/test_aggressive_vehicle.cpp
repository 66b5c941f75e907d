// TimeAllocationOptions::aggressiveness under thrust and body-rate limits: above 0 the result is
// shorter and still exactly within every limit on the free segments (the exact thrust range, the
// proven body-rate bound, speed and acceleration), and the duration does not grow with
// aggressiveness, with or without vehicle limits.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/time_allocation.hpp"
#include "dyntraj/vehicle_limits.hpp"

namespace dyntraj {
namespace {

constexpr double kG = 9.81;
constexpr std::array<double, 5> kAggressiveness = {0.0, 0.25, 0.5, 0.75, 1.0};

/// Rest-to-rest points in a 30 × 30 × 8 m box, 8–21 of them, consecutive ones at least 1 m apart.
std::vector<Waypoint> random_course(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = std::uniform_int_distribution<int>(8, 21)(rng);
  std::vector<Waypoint> course;
  while (static_cast<int>(course.size()) < n) {
    Waypoint w;
    w.id = static_cast<int>(course.size());
    w.position = {30.0 * unit(rng), 30.0 * unit(rng), 8.0 * unit(rng)};
    if (course.empty() || (w.position - course.back().position).norm() >= 1.0) course.push_back(w);
  }
  return course;
}

/// Racing limits: speed and acceleration, and with `vehicle` a thrust_max of 3.3 g (with `body`
/// also thrust_min 0.05 g and a body rate of 12 rad/s).
TimeAllocationOptions racing(Minimize minimize, bool vehicle, bool body) {
  TimeAllocationOptions options;
  options.minimize = minimize;
  options.limits.velocity = 20.0;
  options.limits.acceleration = 32.36;
  if (vehicle) options.limits.thrust_max = 3.3 * kG;
  if (body) {
    options.limits.thrust_min = 0.05 * kG;
    options.limits.body_rate = 12.0;
  }
  return options;
}

/// Every limit of `options` exactly on every (free) segment of r, and every waypoint reached.
void expect_within_limits(const std::vector<Waypoint>& course, const TimeAllocationOptions& options,
                          const TimeAllocationResult& r, const std::string& label) {
  ASSERT_TRUE(r.ok()) << label << ": " << r.message;
  const PiecewisePolynomial& p = r.trajectory;
  const DynamicLimits& limits = options.limits;
  ASSERT_EQ(p.segment_count(), static_cast<int>(course.size()) - 1) << label;
  EXPECT_LE(max_norm(p, 1).value, limits.velocity * (1.0 + 1e-9)) << label;
  EXPECT_LE(max_norm(p, 2).value, limits.acceleration * (1.0 + 1e-9)) << label;
  for (int i = 0; i < p.segment_count(); ++i) {
    const double t0 = p.segment_start(i), t1 = t0 + p.segment_duration(i);
    const std::string where = label + ", segment " + std::to_string(i);
    const ThrustRange c = thrust_range(p, kG, t0, t1);
    if (limits.thrust_max) EXPECT_LE(c.max, *limits.thrust_max * (1.0 + 1e-12)) << where;
    if (limits.thrust_min) EXPECT_GE(c.min, *limits.thrust_min * (1.0 - 1e-12)) << where;
    if (limits.body_rate)
      EXPECT_LE(body_rate_bound(p, kG, t0, t1).upper, *limits.body_rate * (1.0 + 1e-12)) << where;
    EXPECT_LE((p.evaluate(t0).position - course[i].position).norm(), 1e-9) << where;
  }
  EXPECT_LE((p.evaluate(p.duration()).position - course.back().position).norm(), 1e-9) << label;
}

/// Durations at kAggressiveness; each result checked by expect_within_limits.
std::array<double, 5> durations(const std::vector<Waypoint>& course, TimeAllocationOptions options,
                                const std::string& label) {
  std::array<double, 5> d{};
  for (std::size_t k = 0; k < kAggressiveness.size(); ++k) {
    options.aggressiveness = kAggressiveness[k];
    const TimeAllocationResult r = allocate_times(course, options);
    expect_within_limits(course, options, r,
                         label + ", aggressiveness " + std::to_string(kAggressiveness[k]));
    d[k] = r.ok() ? r.duration : 0.0;
  }
  return d;
}

/// No larger aggressiveness more than 1 % slower than a smaller one.
void expect_monotone(const std::array<double, 5>& d, const std::string& label) {
  for (std::size_t b = 1; b < d.size(); ++b)
    for (std::size_t a = 0; a < b; ++a)
      EXPECT_LE(d[b], 1.01 * d[a]) << label << ": aggressiveness " << kAggressiveness[b]
                                   << " slower than " << kAggressiveness[a];
}

TEST(AggressiveVehicle, ShorterExactlyWithinTheLimitsAndMonotoneOnRandomCourses) {
  std::mt19937 rng(71);
  constexpr int kCourses = 24;
  int shorter = 0;
  for (int k = 0; k < kCourses; ++k) {
    const std::vector<Waypoint> course = random_course(rng);
    const Minimize minimize = k % 2 == 0 ? Minimize::snap : Minimize::jerk;
    const std::string label = "course " + std::to_string(k);
    const std::array<double, 5> d = durations(course, racing(minimize, true, k % 4 == 1), label);
    if (HasFatalFailure()) return;
    EXPECT_LE(d[4], d[0]) << label;
    if (d[4] < 0.97 * d[0]) ++shorter;
    expect_monotone(d, label);
  }
  // Measured: α = 1 is 13–35 % shorter than α = 0 on such courses.
  EXPECT_GE(shorter, kCourses * 3 / 4);
}

TEST(AggressiveVehicle, MonotoneWithoutVehicleLimits) {
  std::mt19937 rng(73);
  for (int k = 0; k < 24; ++k) {
    const std::vector<Waypoint> course = random_course(rng);
    const Minimize minimize = k % 2 == 0 ? Minimize::snap : Minimize::jerk;
    const std::string label = "course " + std::to_string(k);
    const std::array<double, 5> d = durations(course, racing(minimize, false, false), label);
    if (HasFatalFailure()) return;
    expect_monotone(d, label);
  }
}

/// Seven gates on a 30 × 20 m loop, two of them low (0.8–1.0 m), flown for three laps from rest
/// at the first gate to rest at the last: 21 points.
std::vector<Waypoint> gate_course() {
  const std::array<Eigen::Vector3d, 7> gates = {{{0.0, 0.0, 2.0},
                                                 {12.0, -2.0, 1.5},
                                                 {26.0, 2.0, 0.9},
                                                 {28.0, 14.0, 2.5},
                                                 {16.0, 19.0, 3.0},
                                                 {4.0, 17.0, 0.8},
                                                 {-3.0, 9.0, 2.0}}};
  std::vector<Waypoint> course;
  for (int lap = 0; lap < 3; ++lap)
    for (const Eigen::Vector3d& gate : gates) {
      Waypoint w;
      w.id = static_cast<int>(course.size());
      w.position = gate;
      course.push_back(w);
    }
  return course;
}

TEST(AggressiveVehicle, GateCourseUnderAThrustLimitIsShorter) {
  const std::vector<Waypoint> course = gate_course();
  for (const Minimize minimize : {Minimize::snap, Minimize::jerk}) {
    TimeAllocationOptions options = racing(minimize, true, false);
    options.limits.velocity = 25.0;
    const std::string label = minimize == Minimize::snap ? "snap" : "jerk";
    const TimeAllocationResult base = allocate_times(course, options);
    options.aggressiveness = 1.0;
    const TimeAllocationResult fast = allocate_times(course, options);
    expect_within_limits(course, options, fast, label);
    ASSERT_TRUE(base.ok()) << label;
    // The thrust limit binds at α = 0, so without the stage under vehicle limits α would change
    // nothing. Measured: 12 % (snap) and 9 % (jerk) shorter.
    EXPECT_GT(base.max_thrust, 0.999 * *options.limits.thrust_max) << label;
    EXPECT_LT(fast.duration, 0.95 * base.duration) << label;
    EXPECT_NEAR(fast.max_thrust, thrust_range(fast.trajectory, kG).max, 1e-12 * fast.max_thrust)
        << label;
  }
}

}  // namespace
}  // namespace dyntraj
