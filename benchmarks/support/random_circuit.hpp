#pragma once
// Seeded random closed 3-D circuits, shared by bench_generation.cpp and rho_curve.cpp.

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "dyntraj/waypoint.hpp"

namespace dyntraj::bench {

/// n waypoints (n ≥ 3) around a loop back to the start: angles evenly spaced with ±30 % of a step
/// of jitter, radius max(5 m, 3 m · (n − 1)/2π) (so ~3 m between waypoints for n ≳ 12) ± 1 m,
/// heights 2 ± 1 m; the last waypoint is the first one again. The jitter is absolute, so every
/// size has turns of the same sharpness.
inline std::vector<Waypoint> random_circuit(int n, unsigned seed = 2024) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  const double radius = std::max(5.0, 3.0 * (n - 1) / (2.0 * std::numbers::pi));
  const double step = 2.0 * std::numbers::pi / (n - 1);
  std::vector<Waypoint> waypoints(n);
  for (int i = 0; i + 1 < n; ++i) {
    const double angle = step * (i + (i > 0 ? 0.3 * jitter(rng) : 0.0));
    const double r = radius + jitter(rng);
    waypoints[i].id = i;
    waypoints[i].position = {r * std::cos(angle), r * std::sin(angle), 2.0 + jitter(rng)};
  }
  waypoints.back().id = n - 1;
  waypoints.back().position = waypoints.front().position;
  return waypoints;
}

}  // namespace dyntraj::bench
