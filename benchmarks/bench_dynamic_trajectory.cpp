// DynamicTrajectory on the control loop's side: evaluate(t) latency while another thread keeps the
// worker regenerating (the target: p99.9 ≤ 2 µs), and the cost of the two kinds of
// modification a flight stack makes (a modifier inside the security zone, a regeneration request
// outside it).
//
// Latency: each evaluate is timed on its own with steady_clock (the clock read, ~20 ns, is part of
// every figure); the per-call times go to a preallocated buffer and the counters report
// p50 / p99 / p99.9 / max in ns over every call of the run. The writer thread moves a far waypoint
// every 200 µs, so a regeneration is always running and a new snapshot is published every
// ~1 ms: the reader keeps crossing publications.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include "dyntraj/dynamic_trajectory.hpp"
#include "support/random_circuit.hpp"

namespace {

using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using Clock = std::chrono::steady_clock;

DynamicTrajectoryOptions options(dyntraj::RegenerationMode mode) {
  DynamicTrajectoryOptions o;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 5.0;
  o.mode = mode;
  o.simulated_computation_time = 0.002;
  return o;
}

/// with_heading: a yaw on every waypoint, along the circuit (a 4-D reference).
std::vector<dyntraj::Waypoint> course(bool with_heading = false) {
  auto waypoints = dyntraj::bench::random_circuit(27);
  waypoints.erase(waypoints.begin());  // the start state is the vehicle's
  if (with_heading)
    for (std::size_t i = 0; i + 1 < waypoints.size(); ++i) {
      const Eigen::Vector3d d = waypoints[i + 1].position - waypoints[i].position;
      waypoints[i].yaw = std::atan2(d.y(), d.x());
    }
  return waypoints;
}

void report_percentiles(benchmark::State& state, std::vector<double>& ns) {
  if (ns.empty()) return;
  std::sort(ns.begin(), ns.end());
  const auto at = [&](double q) {
    return ns[std::min(ns.size() - 1, static_cast<std::size_t>(q * ns.size()))];
  };
  state.counters["p50_ns"] = at(0.50);
  state.counters["p99_ns"] = at(0.99);
  state.counters["p99.9_ns"] = at(0.999);
  state.counters["max_ns"] = ns.back();
}

void evaluate_latency(benchmark::State& state, bool writer_running, bool with_heading = false) {
  dyntraj::State start;
  start.position = course().back().position;
  DynamicTrajectory traj(start, options(dyntraj::RegenerationMode::worker_thread));
  traj.set_waypoints(course(with_heading));
  std::atomic<bool> stop{false};
  std::thread writer;
  if (writer_running) {
    writer = std::thread([&] {
      int k = 0;
      while (!stop.load(std::memory_order_relaxed)) {
        const auto ahead = traj.waypoints();
        if (ahead.size() > 2) {
          const dyntraj::Waypoint& far = ahead.back();
          (void)traj.modify_waypoint(
              far.id, far.position + Eigen::Vector3d(0.0, (++k % 2 ? 0.05 : -0.05), 0.0));
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    });
  }
  std::vector<double> ns;
  ns.reserve(1 << 24);
  double t = 0.0;
  for (auto _ : state) {
    const auto before = Clock::now();
    const dyntraj::State s = traj.evaluate(t);
    const auto after = Clock::now();
    benchmark::DoNotOptimize(s);
    if (ns.size() < ns.capacity())
      ns.push_back(std::chrono::duration<double, std::nano>(after - before).count());
    t += 1e-6;  // the reference advances (slowly: the course lasts well beyond the run)
  }
  stop = true;
  if (writer.joinable()) writer.join();
  report_percentiles(state, ns);
  const auto stats = traj.stats();
  state.counters["regenerations"] = static_cast<double>(stats.regenerations);
  state.counters["swaps"] = static_cast<double>(stats.swaps);
}

void BM_EvaluateWhileRegenerating(benchmark::State& state) { evaluate_latency(state, true); }
BENCHMARK(BM_EvaluateWhileRegenerating)->MinTime(1.0)->UseRealTime();

void BM_EvaluateIdle(benchmark::State& state) { evaluate_latency(state, false); }
BENCHMARK(BM_EvaluateIdle)->MinTime(0.5);

/// BM_EvaluateIdle with a heading planned (ψ … ψ⃛ in every State).
void BM_EvaluateIdleWithHeading(benchmark::State& state) { evaluate_latency(state, false, true); }
BENCHMARK(BM_EvaluateIdleWithHeading)->MinTime(0.5);

// A modification inside the security zone: validation, F(t_w), the modifier, its sampled limit
// check (65 evaluations of F), copy-and-publish of the snapshot. The vehicle is 0.5 s before the
// waypoint it moves; every 8 modifications the trajectory is rebuilt (untimed), so at most 8
// modifiers overlap, as on one gate of the race.
/// In-zone moves with the given modifier kind: a bump (the default) checks its limits exactly on
/// the composed reference, a Gaussian does not.
void modify_inside_security_zone(benchmark::State& state, dyntraj::ModifierKind kind) {
  dyntraj::State start;
  start.position = course().back().position;
  DynamicTrajectoryOptions o = options(dyntraj::RegenerationMode::simulated_clock);
  o.modifier_kind = kind;
  o.policy =
      dyntraj::ModificationPolicy::modifiers_only;  // the zone of a 2 ms computation is 10 ms
  std::unique_ptr<DynamicTrajectory> traj;
  dyntraj::WaypointTime target;
  Eigen::Vector3d position;
  int k = 0;
  for (auto _ : state) {
    if (k % 8 == 0) {
      state.PauseTiming();
      traj = std::make_unique<DynamicTrajectory>(start, o);
      traj->set_waypoints(course());
      target = traj->waypoint_times()[5];
      position = traj->waypoints()[5].position;
      traj->set_time(target.time - 0.5);
      state.ResumeTiming();
    }
    const auto r = traj->modify_waypoint(
        target.id, position + Eigen::Vector3d(0.0, (++k % 2 ? 0.05 : -0.05), 0.0));
    benchmark::DoNotOptimize(r);
    if (r.outcome != dyntraj::ModificationOutcome::modifier) {
      state.SkipWithError("the modification did not become a modifier");
      break;
    }
  }
}
void BM_ModifyInsideSecurityZone(benchmark::State& state) {
  modify_inside_security_zone(state, dyntraj::ModifierKind::bump);
}
void BM_ModifyInsideSecurityZoneGaussian(benchmark::State& state) {
  modify_inside_security_zone(state, dyntraj::ModifierKind::gaussian);
}
BENCHMARK(BM_ModifyInsideSecurityZone)->Iterations(4000);
BENCHMARK(BM_ModifyInsideSecurityZoneGaussian)->Iterations(4000);

// A modification outside the security zone: the request, plus (simulated clock) the regeneration
// itself, computed inline: what a regeneration costs the writer thread.
void BM_RegenerationRequest(benchmark::State& state) {
  dyntraj::State start;
  start.position = course().back().position;
  DynamicTrajectory traj(start, options(dyntraj::RegenerationMode::simulated_clock));
  traj.set_waypoints(course());
  const Eigen::Vector3d far = traj.waypoints().back().position;
  const dyntraj::WaypointId id = traj.waypoints().back().id;
  double t = 0.0;
  int k = 0;
  for (auto _ : state) {
    t += 0.01;  // past the previous job's ready time (2 ms): every request starts a regeneration
    traj.set_time(t);
    const auto r =
        traj.modify_waypoint(id, far + Eigen::Vector3d(0.0, (++k % 2 ? 0.05 : -0.05), 0.0));
    benchmark::DoNotOptimize(r);
  }
  state.counters["regenerations"] = static_cast<double>(traj.stats().regenerations);
}
BENCHMARK(BM_RegenerationRequest)->Iterations(300)->Unit(benchmark::kMicrosecond);

}  // namespace
