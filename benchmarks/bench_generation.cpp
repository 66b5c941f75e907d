// Full base-trajectory generation: allocate_times = initial guess, NLopt allocation (default 60
// evaluations), minimum-snap solve and exact limit enforcement, on seeded random circuits with
// v_max = 5 m/s, a_max = 5 m/s². Inputs are built outside the timed loop. Items are waypoints, so
// bench_table.py's "per item" is the time per waypoint. Counters (from the last call; the run is
// deterministic): duration_s = flight time reached [s], evaluations = objective evaluations used,
// converged = 1 when the optimiser met its tolerances (0: stopped at max_evaluations), and
// per_waypoint = CPU time per waypoint (the same as one over items_per_second).

#include <benchmark/benchmark.h>

#include <vector>

#include "dyntraj/time_allocation.hpp"
#include "support/random_circuit.hpp"

namespace {

void BM_GenerateTrajectory(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<dyntraj::Waypoint> waypoints = dyntraj::bench::random_circuit(n);
  dyntraj::TimeAllocationOptions options;
  options.limits = {5.0, 5.0, std::nullopt};
  dyntraj::TimeAllocationResult result;
  for (auto _ : state) {
    result = dyntraj::allocate_times(waypoints, options);
    benchmark::DoNotOptimize(result);
    benchmark::ClobberMemory();
  }
  if (!result.ok()) {
    state.SkipWithError(result.message.c_str());
    return;
  }
  state.SetItemsProcessed(state.iterations() * n);
  state.SetLabel("item = waypoint");
  state.counters["duration_s"] = result.duration;
  state.counters["evaluations"] = result.evaluations;
  state.counters["converged"] = result.status == dyntraj::AllocationStatus::converged ? 1.0 : 0.0;
  state.counters["per_waypoint"] =  // [s], printed with an SI prefix
      benchmark::Counter(static_cast<double>(state.iterations()) * n,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_GenerateTrajectory)
    ->Arg(6)
    ->Arg(14)
    ->Arg(26)
    ->Arg(100)
    ->Arg(1000)
    ->Unit(benchmark::kMillisecond);

}  // namespace
