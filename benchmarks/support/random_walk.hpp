#pragma once
// Seeded rest-to-rest random walks and the duration bound they are measured against, shared by
// allocation_quality.cpp and aggressiveness_curve.cpp.

#include <random>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj::bench {

/// n waypoints from the origin, steps N(0, 2 m) per axis.
inline std::vector<Waypoint> random_walk(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> step(0.0, 2.0);
  std::vector<Waypoint> w(n);
  for (int i = 0; i < n; ++i) {
    w[i].id = i;
    if (i > 0) w[i].position = w[i - 1].position + Eigen::Vector3d(step(rng), step(rng), step(rng));
  }
  return w;
}

/// L/v_max + v_max/a_max [s], L the polyline length: a straight line of length L from rest to rest.
inline double duration_bound(const std::vector<Waypoint>& w, const DynamicLimits& limits) {
  double length = 0.0;
  for (std::size_t i = 1; i < w.size(); ++i) length += (w[i].position - w[i - 1].position).norm();
  return length / limits.velocity + limits.velocity / limits.acceleration;
}

}  // namespace dyntraj::bench
