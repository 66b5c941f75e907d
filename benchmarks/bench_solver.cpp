// The minimum-snap solver per waypoint count, evaluation of the full State, and exact maxima.
// Inputs are built outside the timed loops; items_per_second counts waypoints (solver),
// evaluations (evaluate) or segments (max_norm), so time per item is one over it.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/yaw.hpp"

namespace {

using dyntraj::Minimize;
using dyntraj::Waypoint;

/// n waypoints on a seeded random walk (steps up to 2 m per axis), at rest at both ends.
std::vector<Waypoint> random_walk(int n, unsigned seed = 2024) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> step(-2.0, 2.0);
  std::vector<Waypoint> waypoints(n);
  for (int i = 0; i < n; ++i) {
    waypoints[i].id = i;
    if (i > 0)
      waypoints[i].position =
          waypoints[i - 1].position + Eigen::Vector3d(step(rng), step(rng), step(rng));
  }
  for (Waypoint* w : {&waypoints.front(), &waypoints.back()}) {
    w->velocity = Eigen::Vector3d::Zero();
    w->acceleration = Eigen::Vector3d::Zero();
    w->jerk = Eigen::Vector3d::Zero();
  }
  return waypoints;
}

/// The random walk with a yaw on every waypoint (a heading along each step, turning up to ±π).
std::vector<Waypoint> random_walk_with_yaw(int n) {
  std::vector<Waypoint> waypoints = random_walk(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d step =
        waypoints[std::min(i + 1, n - 1)].position - waypoints[std::max(i - 1, 0)].position;
    waypoints[i].yaw = std::atan2(step.y(), step.x());
  }
  return waypoints;
}

dyntraj::PiecewisePolynomial snap_trajectory(int n) {
  const std::vector<Waypoint> waypoints = random_walk(n);
  const std::vector<double> times(n - 1, 1.0);
  return dyntraj::solve_minimum_derivative(waypoints, times, Minimize::snap).trajectory;
}

/// snap_trajectory with a minimum-jerk heading (the 4-D reference).
dyntraj::PiecewisePolynomial snap_trajectory_with_yaw(int n) {
  const std::vector<Waypoint> waypoints = random_walk_with_yaw(n);
  const std::vector<double> times(n - 1, 1.0);
  return dyntraj::plan_yaw(
      dyntraj::solve_minimum_derivative(waypoints, times, Minimize::snap).trajectory, waypoints);
}

/// Fixed-time minimum snap, 1 s segments, position alone or (with_yaw) with a yaw on every
/// waypoint planned after it (plan_yaw, minimum jerk: the 4-D solve). Items: waypoints.
void solve(benchmark::State& state, bool with_yaw) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<Waypoint> waypoints = with_yaw ? random_walk_with_yaw(n) : random_walk(n);
  const std::vector<double> times(n - 1, 1.0);
  for (auto _ : state) {
    dyntraj::MinimumDerivativeResult result =
        dyntraj::solve_minimum_derivative(waypoints, times, Minimize::snap);
    if (with_yaw) result.trajectory = dyntraj::plan_yaw(result.trajectory, waypoints);
    benchmark::DoNotOptimize(result);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.SetLabel("item = waypoint");
}
void BM_SolveMinimumSnap(benchmark::State& state) { solve(state, false); }
void BM_SolveMinimumSnapWithYaw(benchmark::State& state) { solve(state, true); }
void waypoint_counts(benchmark::internal::Benchmark* b) {
  for (const int n : {6, 14, 26, 100, 1000, 10000}) b->Arg(n);
  b->Unit(benchmark::kMicrosecond);
}
BENCHMARK(BM_SolveMinimumSnap)->Apply(waypoint_counts);
BENCHMARK(BM_SolveMinimumSnapWithYaw)->Apply(waypoint_counts);

/// PiecewisePolynomial::evaluate(t) → State (p, v, a, j, s; with_yaw: and ψ … ψ⃛) of a 26-waypoint
/// trajectory at pseudo-random times (segment lookup + Horner for 5 orders × 3 axes). Items:
/// evaluations.
void evaluate_state(benchmark::State& state, const dyntraj::PiecewisePolynomial& trajectory) {
  constexpr std::size_t kTimes = 4096;  // a power of two, so the index wraps with a mask
  std::vector<double> times(kTimes);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> when(0.0, trajectory.duration());
  for (double& t : times) t = when(rng);
  std::size_t i = 0;
  for (auto _ : state) {
    const dyntraj::State s = trajectory.evaluate(times[i]);
    benchmark::DoNotOptimize(s);
    i = (i + 1) & (kTimes - 1);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel("item = evaluation");
}
void BM_EvaluateState(benchmark::State& state) { evaluate_state(state, snap_trajectory(26)); }
BENCHMARK(BM_EvaluateState)->Unit(benchmark::kNanosecond);
void BM_EvaluateStateWithYaw(benchmark::State& state) {
  evaluate_state(state, snap_trajectory_with_yaw(26));
}
BENCHMARK(BM_EvaluateStateWithYaw)->Unit(benchmark::kNanosecond);

/// Exact max of ‖p^(k)‖ (k = 1 speed, 2 acceleration, 3 jerk) over a 26-waypoint minimum-snap
/// trajectory. Items: segments.
void BM_MaxNorm(benchmark::State& state) {
  const int order = static_cast<int>(state.range(0));
  const dyntraj::PiecewisePolynomial trajectory = snap_trajectory(26);
  for (auto _ : state) {
    const dyntraj::NormMaximum m = dyntraj::max_norm(trajectory, order);
    benchmark::DoNotOptimize(m);
  }
  state.SetItemsProcessed(state.iterations() * trajectory.segment_count());
  state.SetLabel("item = segment");
}
BENCHMARK(BM_MaxNorm)->ArgName("order")->Arg(1)->Arg(2)->Arg(3)->Unit(benchmark::kMicrosecond);

}  // namespace

namespace {

// The same solve through a MinimumDerivativeSolver kept across calls: its workspace is reused, so
// this is the arithmetic alone, without the fresh-page faults a one-shot solve pays at large n
// (glibc serves allocations above 128 KiB with mmap and returns them on free).
void BM_SolveMinimumSnapReusedSolver(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<Waypoint> waypoints = random_walk(n);
  const std::vector<double> times(n - 1, 1.0);
  dyntraj::MinimumDerivativeSolver solver(Minimize::snap);
  for (auto _ : state) {
    dyntraj::MinimumDerivativeResult result = solver.solve(waypoints, times);
    benchmark::DoNotOptimize(result);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.SetLabel("item = waypoint");
}
BENCHMARK(BM_SolveMinimumSnapReusedSolver)
    ->Arg(6)
    ->Arg(26)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMicrosecond);

}  // namespace
