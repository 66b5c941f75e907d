// Replanning from a moving state: allocate_times from a state sampled on a fresh plan (velocity,
// acceleration and, under minimum snap, jerk fixed at the first waypoint) against a converged
// optimisation of the same problem. Seeded rest-to-rest random walks (steps N(0, 2 m) per axis),
// 6/14/26 waypoints, v = a = 5, minimum snap and jerk; the default budget cold (built-in guess),
// cold from two starts (an experiment, see two_starts), warm (the fresh plan's remaining timing,
// as a regeneration passes it) and warm at aggressiveness 1 (checked within the limits). Prints a
// Markdown table.
//   replan_quality [seeds = 10] [samples per plan = 3]

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/time_allocation.hpp"
#include "support/random_walk.hpp"

namespace {

using dyntraj::Minimize;
using dyntraj::TimeAllocationOptions;
using dyntraj::TimeAllocationResult;
using dyntraj::Waypoint;

struct Problem {
  std::vector<Waypoint> waypoints;  ///< the moving state first, then the waypoints still ahead
  std::vector<double> warm;         ///< the fresh plan's timing of those segments
};

/// The state of `plan` at `t` as the first waypoint, followed by the waypoints it reaches later
/// than 0.05 s after t; empty when fewer than one is left.
Problem moving_start(const std::vector<Waypoint>& w, const TimeAllocationResult& plan, double t,
                     Minimize m) {
  Problem problem;
  const dyntraj::State s = plan.trajectory.evaluate(t);
  Waypoint start;
  start.id = -1;
  start.position = s.position;
  start.velocity = s.velocity;
  start.acceleration = s.acceleration;
  if (m == Minimize::snap) start.jerk = s.jerk;
  problem.waypoints.push_back(start);
  double previous = t;
  for (std::size_t i = 1; i < w.size(); ++i) {
    const double arrival = plan.trajectory.segment_start(static_cast<int>(i) - 1) +
                           plan.trajectory.segment_duration(static_cast<int>(i) - 1);
    if (arrival <= t + 0.05) continue;
    problem.waypoints.push_back(w[i]);
    problem.warm.push_back(arrival - previous);
    previous = arrival;
  }
  if (problem.waypoints.size() < 2) problem.waypoints.clear();
  return problem;
}

/// The experiment "two starts": a first-segment time that flies straight on, the time of closest
/// approach to the next waypoint of the start state's Taylor extrapolation (within 3 × the
/// rest-to-rest estimate d/v + 2√(d/a)); 0 when it never comes within a tenth of the distance.
double straight_on_time(const std::vector<Waypoint>& w, const dyntraj::DynamicLimits& limits) {
  const Eigen::Vector3d gap = w[1].position - w[0].position;
  const double d = gap.norm();
  const double horizon = 3.0 * (d / limits.velocity + 2.0 * std::sqrt(d / limits.acceleration));
  double closest = 0.1 * d, closest_time = 0.0;
  for (int k = 1; k <= 64; ++k) {
    const double t = horizon * k / 64.0;
    Eigen::Vector3d moved = *w[0].velocity * t + *w[0].acceleration * (0.5 * t * t);
    if (w[0].jerk) moved += *w[0].jerk * (t * t * t / 6.0);
    if ((gap - moved).norm() < closest) {
      closest = (gap - moved).norm();
      closest_time = t;
    }
  }
  return closest_time;
}

/// allocate_times from the built-in guess and from the guess with the first segment flown
/// straight on, each with the full budget; the lower objective J/J₁ + ρ·T/T₁ is kept.
TimeAllocationResult two_starts(const std::vector<Waypoint>& w, const TimeAllocationOptions& o) {
  TimeAllocationResult first = dyntraj::allocate_times(w, o);
  const double T = straight_on_time(w, o.limits);
  if (!(T > 0.0)) return first;
  TimeAllocationOptions direct = o;
  direct.initial_segment_times.assign(w.size() - 1, 0.0);
  direct.initial_segment_times.front() = T;
  TimeAllocationResult second = dyntraj::allocate_times(w, direct);
  if (!second.ok()) return first;
  if (!first.ok()) return second;
  const double f = second.cost / first.cost + o.time_weight * second.duration / first.duration;
  return f < 1.0 + o.time_weight ? second : first;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct Column {
  int count = 0, within = 0;
  double ratio_sum = 0.0, ratio_max = 0.0, segment_max = 0.0, segment_sum = 0.0, seconds = 0.0;
  void add(const TimeAllocationResult& r, const TimeAllocationResult& converged, double s) {
    const double ratio = r.duration / converged.duration;
    double segment = 0.0;
    for (std::size_t i = 0; i < r.segment_times.size(); ++i)
      segment = std::max(segment, r.segment_times[i] / converged.segment_times[i]);
    ++count;
    within += ratio <= 1.1 ? 1 : 0;
    ratio_sum += ratio;
    ratio_max = std::max(ratio_max, ratio);
    segment_sum += segment;
    segment_max = std::max(segment_max, segment);
    seconds += s;
  }
};

}  // namespace

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 10;
  const int samples = argc > 2 ? std::atoi(argv[2]) : 3;
  std::printf(
      "Remaining duration from a sampled moving state / converged (10 000 evaluations from two "
      "starts and from the warm start, the lowest objective under one normalisation); %d seeds "
      "× %d states; v = a = 5; worst segment = max_i T_i / T_i converged; µs per call.\n\n",
      seeds, samples);
  std::printf(
      "| objective | waypoints | start | mean ratio | max ratio | within 10 %% | mean worst "
      "segment | max worst segment | µs (this, converged) |\n");
  std::printf("|---|---:|---|---:|---:|---:|---:|---:|---:|\n");
  for (Minimize m : {Minimize::snap, Minimize::jerk})
    for (int n : {6, 14, 26}) {
      Column cold, warm, both, fast;
      double converged_seconds = 0.0;
      for (int seed = 0; seed < seeds; ++seed) {
        const auto w = dyntraj::bench::random_walk(n, 2000 + seed);
        TimeAllocationOptions o;
        o.limits.velocity = o.limits.acceleration = 5.0;
        o.minimize = m;
        const TimeAllocationResult plan = dyntraj::allocate_times(w, o);
        std::mt19937 rng(seed);
        std::uniform_real_distribution<double> when(0.05, 0.85);
        for (int k = 0; k < samples; ++k) {
          const Problem p = moving_start(w, plan, when(rng) * plan.duration, m);
          if (p.waypoints.empty()) continue;
          auto start = std::chrono::steady_clock::now();
          const TimeAllocationResult c = dyntraj::allocate_times(p.waypoints, o);
          const double cold_seconds = seconds_since(start);
          TimeAllocationOptions ow = o;
          ow.initial_segment_times = p.warm;
          start = std::chrono::steady_clock::now();
          const TimeAllocationResult h = dyntraj::allocate_times(p.waypoints, ow);
          const double warm_seconds = seconds_since(start);
          ow.aggressiveness = 1.0;
          start = std::chrono::steady_clock::now();
          const TimeAllocationResult f = dyntraj::allocate_times(p.waypoints, ow);
          const double fast_seconds = seconds_since(start);
          start = std::chrono::steady_clock::now();
          const TimeAllocationResult b = two_starts(p.waypoints, o);
          const double both_seconds = seconds_since(start);
          TimeAllocationOptions oc = o;
          oc.max_evaluations = 10000;
          start = std::chrono::steady_clock::now();
          const TimeAllocationResult ref_cold = two_starts(p.waypoints, oc);
          converged_seconds += seconds_since(start);
          oc.initial_segment_times = p.warm;
          const TimeAllocationResult ref_warm = dyntraj::allocate_times(p.waypoints, oc);
          if (!c.ok() || !h.ok() || !f.ok() || f.max_speed > o.limits.velocity ||
              f.max_acceleration > o.limits.acceleration || !b.ok() || !ref_cold.ok() ||
              !ref_warm.ok()) {
            std::printf("| %s | %d | seed %d: allocation failed |\n",
                        m == Minimize::snap ? "snap" : "jerk", n, seed);
            continue;
          }
          // Both references under one normalisation: J/J_c + ρ·T/T_c at the cold one.
          const double rho = o.time_weight;
          const double f_warm =
              ref_warm.cost / ref_cold.cost + rho * ref_warm.duration / ref_cold.duration;
          const TimeAllocationResult& ref = f_warm < 1.0 + rho ? ref_warm : ref_cold;
          cold.add(c, ref, cold_seconds);
          warm.add(h, ref, warm_seconds);
          both.add(b, ref, both_seconds);
          fast.add(f, ref, fast_seconds);
        }
      }
      for (auto [column, name] :
           {std::pair{&cold, "cold"}, std::pair{&both, "cold, two starts"},
            std::pair{&warm, "warm"}, std::pair{&fast, "warm, aggressiveness 1"}}) {
        std::printf("| %s | %d | %s | %.3f | %.3f | %d / %d | %.2f | %.2f | %.0f, %.0f |\n",
                    m == Minimize::snap ? "snap" : "jerk", n, name,
                    column->ratio_sum / column->count, column->ratio_max, column->within,
                    column->count, column->segment_sum / column->count, column->segment_max,
                    1e6 * column->seconds / column->count, 1e6 * converged_seconds / column->count);
      }
    }
}
