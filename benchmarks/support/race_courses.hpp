#pragma once
// Seeded random race courses: low gates in a 30 × 30 m hall, with sharp turns, the same on every
// platform (no std::*_distribution: the mapping from the engine's output is written out here).

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "dyntraj/waypoint.hpp"

namespace dyntraj::bench {

/// The hall and the gates [m]: x, y in [0, 30]; every waypoint (the start and the end too) at
/// z in [0.5, 1.5], the height of a low gate above the ground z = 0, so the box's 8 m of height
/// is room the trajectories may use but no waypoint does.
inline constexpr double kCourseSide = 30.0;
inline constexpr double kCourseMargin = 1.0;  ///< waypoints keep this far from the walls [m]
inline constexpr double kGateLow = 0.5, kGateHigh = 1.5;

/// Uniform in [0, 1) from the top 53 bits of one engine output.
inline double unit_draw(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}
/// Uniform in [lo, hi).
inline double uniform_draw(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * unit_draw(rng);
}

/// One course: n ≥ 2 waypoints, ids 0 … n − 1, positions only (rest at both ends is the
/// planner's rest-to-rest condition). A heading walk: each leg 3–10 m long; at each interior
/// waypoint the horizontal heading turns by 90–170° with probability 0.6, else by 0–90°, to either
/// side; a leg that would leave the hall (less kCourseMargin) is drawn again (up to 64 times,
/// then the heading points at the hall's centre). z is drawn per waypoint in [0.5, 1.5].
inline std::vector<Waypoint> race_course(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  constexpr double pi = std::numbers::pi;
  const double lo = kCourseMargin, hi = kCourseSide - kCourseMargin;
  const auto inside = [&](double x, double y) { return x >= lo && x <= hi && y >= lo && y <= hi; };
  std::vector<Waypoint> w(static_cast<std::size_t>(n));
  double x = uniform_draw(rng, lo, hi), y = uniform_draw(rng, lo, hi);
  double heading = uniform_draw(rng, -pi, pi);
  for (int i = 0; i < n; ++i) {
    if (i > 0) {
      double nx = 0.0, ny = 0.0, next_heading = heading;
      bool placed = false;
      for (int attempt = 0; attempt < 64 && !placed; ++attempt) {
        double turn = 0.0;
        if (i > 1) {
          const bool sharp = unit_draw(rng) < 0.6;
          turn = sharp ? uniform_draw(rng, 0.5 * pi, 170.0 / 180.0 * pi)
                       : uniform_draw(rng, 0.0, 0.5 * pi);
          if (unit_draw(rng) < 0.5) turn = -turn;
        } else if (attempt > 0) {
          turn = uniform_draw(rng, -pi, pi);  // the first leg has no turn to keep
        }
        const double length = uniform_draw(rng, 3.0, 10.0);
        next_heading = heading + turn;
        nx = x + length * std::cos(next_heading);
        ny = y + length * std::sin(next_heading);
        placed = inside(nx, ny);
      }
      if (!placed) {  // towards the centre, 3 m
        next_heading = std::atan2(0.5 * kCourseSide - y, 0.5 * kCourseSide - x);
        nx = x + 3.0 * std::cos(next_heading);
        ny = y + 3.0 * std::sin(next_heading);
      }
      x = nx;
      y = ny;
      heading = next_heading;
    }
    w[static_cast<std::size_t>(i)].id = i;
    w[static_cast<std::size_t>(i)].position = {x, y, uniform_draw(rng, kGateLow, kGateHigh)};
  }
  return w;
}

/// A seeded course with its size.
struct RaceCourse {
  int index = 0;
  std::vector<Waypoint> waypoints;
};

/// The benchmark set: `per_bucket` courses in each of the size buckets 8–12, 13–20 and 21–30
/// waypoints, sizes spread evenly over each bucket from its smallest to its largest (so the
/// largest course of the set has 30 waypoints), course k seeded with seed + k.
inline std::vector<RaceCourse> race_courses(int per_bucket = 10, std::uint64_t seed = 2024) {
  constexpr int bucket_lo[3] = {8, 13, 21}, bucket_hi[3] = {12, 20, 30};
  std::vector<RaceCourse> courses;
  for (int b = 0; b < 3; ++b)
    for (int k = 0; k < per_bucket; ++k) {
      const int n =
          per_bucket > 1
              ? bucket_lo[b] +
                    (k * (bucket_hi[b] - bucket_lo[b]) + (per_bucket - 1) / 2) / (per_bucket - 1)
              : bucket_hi[b];
      const int index = static_cast<int>(courses.size());
      courses.push_back({index, race_course(n, seed + static_cast<std::uint64_t>(index))});
    }
  return courses;
}

}  // namespace dyntraj::bench
