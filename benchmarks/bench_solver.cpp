// The minimum-snap solver per waypoint count, evaluation of the full State, and exact maxima.
// Inputs are built outside the timed loops; items_per_second counts waypoints (solver),
// evaluations (evaluate) or segments (max_norm), so time per item is one over it.

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/piecewise_polynomial.hpp"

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

dyntraj::PiecewisePolynomial snap_trajectory(int n) {
  const std::vector<Waypoint> waypoints = random_walk(n);
  const std::vector<double> times(n - 1, 1.0);
  return dyntraj::solve_minimum_derivative(waypoints, times, Minimize::snap).trajectory;
}

/// Fixed-time 3-D minimum snap, 1 s segments. Items: waypoints.
void BM_SolveMinimumSnap(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<Waypoint> waypoints = random_walk(n);
  const std::vector<double> times(n - 1, 1.0);
  for (auto _ : state) {
    dyntraj::MinimumDerivativeResult result =
        dyntraj::solve_minimum_derivative(waypoints, times, Minimize::snap);
    benchmark::DoNotOptimize(result);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.SetLabel("item = waypoint");
}
BENCHMARK(BM_SolveMinimumSnap)
    ->Arg(6)
    ->Arg(14)
    ->Arg(26)
    ->Arg(100)
    ->Arg(1000)
    ->Arg(10000)
    ->Unit(benchmark::kMicrosecond);

/// PiecewisePolynomial::evaluate(t) → State (p, v, a, j, s) of a 26-waypoint trajectory at
/// pseudo-random times (binary search + Horner for 5 orders × 3 axes). Items: evaluations.
void BM_EvaluateState(benchmark::State& state) {
  const dyntraj::PiecewisePolynomial trajectory = snap_trajectory(26);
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
BENCHMARK(BM_EvaluateState)->Unit(benchmark::kNanosecond);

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
