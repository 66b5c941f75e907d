// Time allocation quality: duration against the bound L/v_max + v_max/a_max (L = polyline length)
// on seeded rest-to-rest random walks (steps N(0, 2 m) per axis), 6/14/26/100 waypoints,
// v = a = 5 and v = 10, a = 20, minimum snap and jerk, at the default and at aggressiveness 1.
// Prints a Markdown table.
//   allocation_quality [seeds = 5]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/time_allocation.hpp"
#include "support/random_walk.hpp"

namespace {

using dyntraj::Minimize;
using dyntraj::Waypoint;

using dyntraj::bench::random_walk;

/// The "final stage" lever, measured: from the default's times, each segment moves by the square
/// root of its own exact limit ratio (at most ×0.7..1.4 a step), the whole is stretched uniformly
/// onto the limits, 20 rounds, the shortest kept.
dyntraj::PiecewisePolynomial shorten(const std::vector<Waypoint>& waypoints, std::vector<double> T,
                                     Minimize m, const dyntraj::DynamicLimits& limits,
                                     int iterations) {
  std::vector<Waypoint> w = waypoints;
  for (Waypoint* e : {&w.front(), &w.back()})
    e->velocity = e->acceleration = e->jerk = Eigen::Vector3d::Zero();
  if (m == Minimize::jerk) w.front().jerk.reset(), w.back().jerk.reset();
  dyntraj::PiecewisePolynomial best;
  double best_duration = 1e300;
  for (int it = 0; it <= iterations; ++it) {
    auto p = dyntraj::solve_minimum_derivative(w, T, m).trajectory;
    const double s = dyntraj::limit_time_scale(p, limits) * (1 + 1e-12);
    std::vector<double> scaled = T;
    for (double& t : scaled) t *= s;
    auto q = dyntraj::solve_minimum_derivative(w, scaled, m).trajectory;
    if (q.duration() < best_duration) {
      best_duration = q.duration();
      best = q;
    }
    for (int i = 0; i < p.segment_count(); ++i) {
      const double t0 = p.segment_start(i), t1 = t0 + p.segment_duration(i);
      const double r =
          std::max(dyntraj::max_norm(p, 1, t0, t1).value / limits.velocity,
                   std::sqrt(dyntraj::max_norm(p, 2, t0, t1).value / limits.acceleration));
      if (std::isfinite(r) && r > 0.0) T[i] *= std::clamp(std::pow(r, 0.5), 0.7, 1.4);
    }
  }
  return best;
}

struct Column {
  double ratio = 0.0, speed = 0.0, acceleration = 0.0, seconds_per_waypoint = 0.0;
  double dense_gap = 0.0;  ///< max over runs of |dense sampled max − exact max| / limit
};

/// Exact maxima against a dense sampling (200 points per segment) of the same trajectory.
double dense_gap(const dyntraj::PiecewisePolynomial& p, double exact_speed, double exact_acc,
                 const dyntraj::DynamicLimits& limits) {
  double speed = 0.0, acc = 0.0;
  for (int i = 0; i < p.segment_count(); ++i)
    for (int k = 0; k <= 200; ++k) {
      const dyntraj::State s =
          p.evaluate_segment(i, p.segment_duration(i) * static_cast<double>(k) / 200.0);
      speed = std::max(speed, s.velocity.norm());
      acc = std::max(acc, s.acceleration.norm());
    }
  return std::max(std::abs(speed - exact_speed) / limits.velocity,
                  std::abs(acc - exact_acc) / limits.acceleration);
}

void add(Column& c, const dyntraj::PiecewisePolynomial& p, double b, double seconds, int n,
         const dyntraj::DynamicLimits& limits, int seeds) {
  const double speed = dyntraj::max_norm(p, 1).value, acc = dyntraj::max_norm(p, 2).value;
  c.ratio += p.duration() / b / seeds;
  c.speed = std::max(c.speed, speed / limits.velocity);
  c.acceleration = std::max(c.acceleration, acc / limits.acceleration);
  c.seconds_per_waypoint += seconds / n / seeds;
  c.dense_gap = std::max(c.dense_gap, dense_gap(p, speed, acc, limits));
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 5;
  std::printf(
      "Mean duration / (L/v_max + v_max/a_max) over %d seeds; max of exact max‖v‖/v_max and "
      "max‖a‖/a_max over the seeds; worst |dense − exact| max over limit; wall time per "
      "waypoint.\n\n",
      seeds);
  std::printf(
      "| objective | v, a | waypoints | default | aggressiveness 1 | converged time-only (ρ = "
      "1000, 400 evals) | default + per-segment shrink | max v, a ratio (default) | max v, a "
      "ratio (aggressiveness 1) | dense − exact | µs / waypoint (default, aggressiveness 1, "
      "converged, shrink) |\n");
  std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (Minimize m : {Minimize::snap, Minimize::jerk})
    for (auto [v, a] : {std::pair{5.0, 5.0}, std::pair{10.0, 20.0}})
      for (int n : {6, 14, 26, 100}) {
        Column fallback, converged, shrunk, aggressive;
        for (int seed = 0; seed < seeds; ++seed) {
          const auto w = random_walk(n, 1000 + seed);
          dyntraj::TimeAllocationOptions o;
          o.limits.velocity = v;
          o.limits.acceleration = a;
          o.minimize = m;
          const double b = dyntraj::bench::duration_bound(w, o.limits);
          auto start = std::chrono::steady_clock::now();
          const auto r = dyntraj::allocate_times(w, o);
          add(fallback, r.trajectory, b, seconds_since(start), n, o.limits, seeds);
          dyntraj::TimeAllocationOptions slow = o;
          slow.time_weight = 1000.0;
          slow.max_evaluations = 400;
          start = std::chrono::steady_clock::now();
          const auto c = dyntraj::allocate_times(w, slow);
          add(converged, c.trajectory, b, seconds_since(start), n, o.limits, seeds);
          dyntraj::TimeAllocationOptions fast = o;
          fast.aggressiveness = 1.0;
          start = std::chrono::steady_clock::now();
          const auto f = dyntraj::allocate_times(w, fast);
          add(aggressive, f.trajectory, b, seconds_since(start), n, o.limits, seeds);
          start = std::chrono::steady_clock::now();
          const auto s = shorten(w, r.segment_times, m, o.limits, 20);
          add(shrunk, s, b, seconds_since(start) + r.wall_time, n, o.limits, seeds);
        }
        std::printf(
            "| %s | %g, %g | %d | %.3f | %.3f | %.3f | %.3f | %.6f, %.6f | %.6f, %.6f | %.1e | "
            "%.0f, %.0f, %.0f, %.0f |\n",
            m == Minimize::snap ? "snap" : "jerk", v, a, n, fallback.ratio, aggressive.ratio,
            converged.ratio, shrunk.ratio, fallback.speed, fallback.acceleration, aggressive.speed,
            aggressive.acceleration,
            std::max(
                {fallback.dense_gap, converged.dense_gap, shrunk.dense_gap, aggressive.dense_gap}),
            1e6 * fallback.seconds_per_waypoint, 1e6 * aggressive.seconds_per_waypoint,
            1e6 * converged.seconds_per_waypoint, 1e6 * shrunk.seconds_per_waypoint);
      }
}
