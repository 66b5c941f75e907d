// Faults injected into regeneration through a plugged-in base generator: it throws (NLopt-style
// failure, std::bad_alloc), reports no trajectory, or returns one that misses its waypoints or
// its start state. Each time the control path is unaffected: the old reference stays live, bit for
// bit, evaluate stays finite, and the failure is counted with its reason. (Overruns of 10× are in
// test_dynamic_trajectory: OverrunIsDiscardedLearnedAndRetried.)

#include <gtest/gtest.h>

#include <cstring>
#include <functional>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "dyntraj/dyntraj.hpp"

namespace {

using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using dyntraj::ModificationOutcome;
using dyntraj::State;
using dyntraj::TimeAllocationOptions;
using dyntraj::TimeAllocationResult;
using dyntraj::Waypoint;
using Eigen::Vector3d;

std::vector<Waypoint> course() {
  std::vector<Waypoint> w;
  for (int i = 0; i < 6; ++i)
    w.push_back({i + 1, Vector3d(5.0 * (i + 1), i % 2 ? 2.0 : -2.0, 1.0)});
  return w;
}

std::vector<double> samples(DynamicTrajectory& traj) {
  std::vector<double> out;
  for (int k = 0; k <= 300; ++k) {
    const State s = traj.preview(0.05 * k);
    for (int order = 0; order <= 4; ++order)
      for (int axis = 0; axis < 3; ++axis) out.push_back(s.derivative(order)[axis]);
  }
  return out;
}

struct Fault {
  const char* name;
  const char* reason;  ///< expected in stats().last_failure
  std::function<TimeAllocationResult(std::span<const Waypoint>, const TimeAllocationOptions&)>
      generate;
};

class FaultInjection : public testing::TestWithParam<Fault> {};

TEST_P(FaultInjection, OldReferenceStaysLiveAndTheFailureIsCounted) {
  bool armed = false;  // the first generation is healthy; every later one is faulty
  DynamicTrajectoryOptions o;
  o.allocation.limits.velocity = 5.0;
  o.allocation.limits.acceleration = 5.0;
  o.mode = dyntraj::RegenerationMode::simulated_clock;
  o.simulated_computation_time = 0.1;
  o.generator = [&](std::span<const Waypoint> w, const TimeAllocationOptions& a) {
    return armed ? GetParam().generate(w, a) : dyntraj::allocate_times(w, a);
  };
  DynamicTrajectory traj(State{}, o);
  traj.set_waypoints(course());
  armed = true;
  traj.set_time(0.5);
  const auto before = samples(traj);
  const auto r = traj.modify_waypoint(6, Vector3d(30, 4, 1));
  ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  for (double t = 0.5; t < 3.0; t += 0.01) {
    traj.set_time(t);
    const State s = traj.evaluate(t);
    ASSERT_TRUE(s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite());
  }
  const auto after = samples(traj);
  ASSERT_EQ(before.size(), after.size());
  EXPECT_EQ(std::memcmp(before.data(), after.data(), before.size() * sizeof(double)), 0)
      << "the live reference changed";
  const auto stats = traj.stats();
  EXPECT_GE(stats.failed, 1u);
  EXPECT_EQ(stats.swaps, 0u);
  EXPECT_FALSE(traj.swap_time(r.request).has_value());
  EXPECT_NE(stats.last_failure.find(GetParam().reason), std::string::npos) << stats.last_failure;
  // The target is kept: once the generator heals, the next regeneration honours it.
  armed = false;
  const auto again = traj.modify_waypoint(5, traj.waypoints()[4].position);
  ASSERT_EQ(again.outcome, ModificationOutcome::regenerate);
  for (double t = 3.0; t < 4.0; t += 0.01) traj.set_time(t);
  ASSERT_TRUE(traj.swap_time(again.request).has_value());
  for (const auto& w : traj.waypoint_times())
    if (w.id == 6) EXPECT_LE((traj.preview(w.time).position - Vector3d(30, 4, 1)).norm(), 1e-9);
}

TimeAllocationResult healthy(std::span<const Waypoint> w, const TimeAllocationOptions& a) {
  return dyntraj::allocate_times(w, a);
}

INSTANTIATE_TEST_SUITE_P(
    Faults, FaultInjection,
    testing::Values(Fault{"throws_runtime_error", "NLopt",
                          [](auto, const auto&) -> TimeAllocationResult {
                            throw std::runtime_error("NLopt failure (injected)");
                          }},
                    Fault{
                        "throws_bad_alloc", "bad_alloc",
                        [](auto, const auto&) -> TimeAllocationResult { throw std::bad_alloc(); }},
                    Fault{"reports_infeasible", "injected",
                          [](auto, const auto&) {
                            TimeAllocationResult r;
                            r.status = dyntraj::AllocationStatus::infeasible;
                            r.message = "infeasible (injected)";
                            return r;
                          }},
                    Fault{"ok_but_empty", "wrong number of segments",
                          [](auto, const auto&) {
                            TimeAllocationResult r;
                            r.status = dyntraj::AllocationStatus::converged;
                            return r;
                          }},
                    Fault{"misses_a_waypoint", "misses waypoint",
                          [](std::span<const Waypoint> w, const TimeAllocationOptions& a) {
                            std::vector<Waypoint> moved(w.begin(), w.end());
                            moved.back().position.x() += 3.0;
                            return healthy(moved, a);
                          }},
                    Fault{"ignores_the_start_state", "swapping state",
                          [](std::span<const Waypoint> w, const TimeAllocationOptions& a) {
                            std::vector<Waypoint> loose(w.begin(), w.end());
                            for (Waypoint& p : loose)
                              p.velocity = Vector3d::Zero(), p.acceleration.reset(), p.jerk.reset();
                            TimeAllocationOptions o = a;
                            o.fixed_segment_times.clear();
                            return healthy(loose, o);
                          }}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
