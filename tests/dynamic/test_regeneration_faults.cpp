// Faults injected into regeneration through a plugged-in base generator: it throws (NLopt-style
// failure, std::bad_alloc), reports no trajectory, or returns one that misses its waypoints or
// its start state. Each time the control path is unaffected: the old reference stays live, bit for
// bit, evaluate stays finite, and the failure is counted with its reason. (Overruns of 10× are in
// test_dynamic_trajectory: OverrunIsDiscardedLearnedAndRetried.)

#include <gtest/gtest.h>

#include <algorithm>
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

/// Simulated clock, 0.1 s per regeneration; the first generation is healthy, every later one runs
/// `fault` while `armed`.
DynamicTrajectoryOptions faulty_options(const Fault& fault, const bool& armed,
                                        dyntraj::ModificationPolicy policy) {
  DynamicTrajectoryOptions o;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 5.0;
  o.mode = dyntraj::RegenerationMode::simulated_clock;
  o.policy = policy;
  o.simulated_computation_time = 0.1;
  o.generator = [&fault, &armed](std::span<const Waypoint> w, const TimeAllocationOptions& a) {
    return armed ? fault.generate(w, a) : dyntraj::allocate_times(w, a);
  };
  return o;
}

/// The terminal event of `request` among `events` (nullptr if none), and how many it has.
const dyntraj::DynamicEvent* terminal_of(const std::vector<dyntraj::DynamicEvent>& events,
                                         std::uint64_t request, int& count) {
  const dyntraj::DynamicEvent* found = nullptr;
  count = 0;
  for (const auto& e : events)
    if (dyntraj::is_terminal(e.kind) && e.request == request) {
      found = &e;
      ++count;
    }
  return found;
}

int count_kind(const std::vector<dyntraj::DynamicEvent>& events, dyntraj::EventKind kind) {
  return static_cast<int>(
      std::count_if(events.begin(), events.end(), [&](const auto& e) { return e.kind == kind; }));
}

// A regenerate-only planner has no fallback: the old reference stays live through every attempt,
// and the change ends as dropped, naming the fault.
TEST_P(FaultInjection, RetriedThenDroppedWithTheReasonAndTheOldReferenceStaysLive) {
  bool armed = false;
  const DynamicTrajectoryOptions o =
      faulty_options(GetParam(), armed, dyntraj::ModificationPolicy::regenerate_only);
  DynamicTrajectory traj(State{}, o);
  traj.set_waypoints(course());
  armed = true;
  traj.set_time(0.5);
  (void)traj.drain_events();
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
  const int attempts = o.tuning.max_regeneration_attempts;
  EXPECT_EQ(stats.failed, static_cast<std::uint64_t>(attempts));
  EXPECT_EQ(stats.retries, static_cast<std::uint64_t>(attempts - 1));
  EXPECT_EQ(stats.swaps, 0u);
  EXPECT_FALSE(traj.swap_time(r.regeneration).has_value());
  EXPECT_NE(stats.last_failure.find(GetParam().reason), std::string::npos) << stats.last_failure;
  const auto events = traj.drain_events();
  EXPECT_EQ(count_kind(events, dyntraj::EventKind::regeneration_failed), attempts);
  EXPECT_EQ(count_kind(events, dyntraj::EventKind::regeneration_retried), attempts - 1);
  int terminals = 0;
  const auto* end = terminal_of(events, r.request_id, terminals);
  ASSERT_NE(end, nullptr);
  EXPECT_EQ(terminals, 1);
  EXPECT_EQ(end->kind, dyntraj::EventKind::change_dropped);
  EXPECT_NE(end->reason.find(GetParam().reason), std::string::npos) << end->reason;
  // Once the generator heals, the next regeneration honours a new change.
  armed = false;
  const auto again = traj.modify_waypoint(6, Vector3d(30, 3, 1));
  ASSERT_EQ(again.outcome, ModificationOutcome::regenerate);
  for (double t = 3.0; t < 4.0; t += 0.01) traj.set_time(t);
  ASSERT_TRUE(traj.swap_time(again.regeneration).has_value());
  for (const auto& w : traj.waypoint_times())
    if (w.id == 6) EXPECT_LE((traj.preview(w.time).position - Vector3d(30, 3, 1)).norm(), 1e-9);
  const auto healed = traj.drain_events();
  EXPECT_EQ(terminal_of(healed, again.request_id, terminals)->kind,
            dyntraj::EventKind::request_flown);
}

// Under the paper's policy a change the regenerations cannot deliver falls back to a modifier:
// flown after all, the waypoint hit.
TEST_P(FaultInjection, ExhaustedRetriesFallBackToAModifierThatHitsTheTarget) {
  bool armed = false;
  DynamicTrajectoryOptions o = faulty_options(GetParam(), armed, dyntraj::ModificationPolicy::full);
  o.modifier_kind = dyntraj::ModifierKind::gaussian;  // hits any target: the fallback flies it
  DynamicTrajectory traj(State{}, o);
  traj.set_waypoints(course());
  armed = true;
  traj.set_time(0.5);
  const Vector3d target(30, 4, 1);
  const auto r = traj.modify_waypoint(6, target);
  ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  for (double t = 0.5; t < 3.0; t += 0.01) traj.set_time(t);
  const auto events = traj.drain_events();
  int terminals = 0;
  const auto* end = terminal_of(events, r.request_id, terminals);
  ASSERT_NE(end, nullptr);
  EXPECT_EQ(terminals, 1);
  EXPECT_EQ(end->kind, dyntraj::EventKind::request_flown);
  EXPECT_EQ(traj.stats().fallbacks, 1u);
  EXPECT_EQ(count_kind(events, dyntraj::EventKind::modifier_added), 1);
  for (const auto& w : traj.waypoint_times())
    if (w.id == 6) EXPECT_LE((traj.preview(w.time).position - target).norm(), 1e-9);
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
