// Every accepted change is flown or reported: a property over seeded random event sequences on the
// simulated clock (set, append, modify, remove; near and far; bursts inside one computation time;
// both modifier kinds), the regression cases found on the way, and worker-mode sequences where only
// the bookkeeping is deterministic. Also built and run under ThreadSanitizer (label "ledger").

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "dyntraj/dyntraj.hpp"

namespace {

using dyntraj::DynamicEvent;
using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using dyntraj::EventKind;
using dyntraj::ModificationResult;
using dyntraj::State;
using dyntraj::Waypoint;
using dyntraj::WaypointId;
using Eigen::Vector3d;

constexpr double kMissTolerance = 0.01;  // [m] a waypoint counts as hit within this

/// What one sequence produced, for the checks.
struct Flight {
  std::vector<DynamicEvent> events;
  std::map<WaypointId, Vector3d> targets;  ///< last accepted target of every waypoint
  std::set<WaypointId> removed;            ///< removed by an accepted remove (not to be passed)
  std::vector<std::pair<double, Vector3d>> history;  ///< sampled reference positions
  std::set<std::uint64_t> accepted;                  ///< request ids of accepted calls
  double max_speed = 0.0, max_acceleration = 0.0;
  double max_acceleration_time = 0.0;  ///< [s] where max_acceleration was sampled
  std::string failure;                 ///< a check made while flying that failed (empty: none)
};

Vector3d history_at(const Flight& f, double t) {
  const auto after = std::lower_bound(f.history.begin(), f.history.end(), t,
                                      [](const auto& h, double x) { return h.first < x; });
  if (after == f.history.end()) return f.history.back().second;
  if (after == f.history.begin()) return after->second;
  const auto before = after - 1;
  const double u = (t - before->first) / (after->first - before->first);
  return before->second + u * (after->second - before->second);
}

struct SequenceSetup {
  DynamicTrajectoryOptions options;
  std::vector<Waypoint> course;
};

SequenceSetup setup_for(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  SequenceSetup s;
  DynamicTrajectoryOptions& o = s.options;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 5.0;
  o.mode = dyntraj::RegenerationMode::simulated_clock;
  o.simulated_computation_time = 0.02 + 0.28 * unit(rng);
  o.modifier_kind = seed % 2 == 0 ? dyntraj::ModifierKind::bump : dyntraj::ModifierKind::gaussian;
  o.minimize = seed % 3 == 0 ? dyntraj::Minimize::jerk : dyntraj::Minimize::snap;
  const int n = 5 + static_cast<int>(seed % 4);
  Vector3d p(0, 0, 1);
  for (int i = 0; i < n; ++i) {
    const double heading = 1.2 * (unit(rng) - 0.5) + 0.3 * i;
    const double step = 3.0 + 3.0 * unit(rng);
    p += Vector3d(step * std::cos(heading), step * std::sin(heading), unit(rng) - 0.5);
    p.z() = std::clamp(p.z(), 0.5, 3.0);
    s.course.push_back({i, p});
  }
  return s;
}

/// Flies one seeded sequence to its end (every waypoint passed) on the simulated clock.
Flight fly_sequence(std::uint64_t seed) {
  SequenceSetup setup = setup_for(seed);
  std::mt19937_64 rng(seed * 7919 + 1);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  Flight f;
  State start;
  start.position = Vector3d(0, 0, 1);
  DynamicTrajectory traj(start, setup.options);
  const auto note = [&](const ModificationResult& r) {
    if (r.accepted()) f.accepted.insert(r.request_id);
  };
  note(traj.set_waypoints(setup.course));
  for (const Waypoint& w : setup.course) f.targets[w.id] = w.position;
  WaypointId next_id = static_cast<WaypointId>(setup.course.size());
  const double computation = *setup.options.simulated_computation_time;
  const auto jitter = [&](double sigma) {
    // One draw per statement: the same sequences on every compiler.
    const double x = normal(rng), y = normal(rng), z = normal(rng);
    return Vector3d(sigma * x, sigma * y, 0.3 * sigma * z);
  };
  const auto one_change = [&] {
    const std::vector<Waypoint> active = traj.waypoints();
    if (active.empty()) return;
    const double u = unit(rng);
    if (u < 0.65) {  // move: the next waypoint (near) or any (far)
      const auto next = traj.next_waypoint();
      const Waypoint& w = unit(rng) < 0.5 && next
                              ? *std::find_if(active.begin(), active.end(),
                                              [&](const Waypoint& a) { return a.id == next->id; })
                              : active[static_cast<std::size_t>(unit(rng) * active.size())];
      const Vector3d target = w.position + jitter(0.3);
      const ModificationResult r = traj.modify_waypoint(w.id, target);
      note(r);
      if (r.accepted()) f.targets[w.id] = target;
    } else if (u < 0.8) {  // append after the last
      const Vector3d target = active.back().position + Vector3d(3, 0, 0) + jitter(1.0);
      const Waypoint w{next_id++, target};
      const ModificationResult r = traj.append_waypoint(w);
      note(r);
      if (r.accepted()) f.targets[w.id] = target;
    } else if (u < 0.93) {  // remove one that is not the last
      if (active.size() < 2) return;
      const WaypointId id = active[static_cast<std::size_t>(unit(rng) * (active.size() - 1))].id;
      const ModificationResult r = traj.remove_waypoint(id);
      note(r);
      if (r.accepted()) f.removed.insert(id);
    } else {  // a new list: the active ones, each moved a little
      std::vector<Waypoint> list = active;
      for (Waypoint& w : list) w.position += jitter(0.1);
      const ModificationResult r = traj.set_waypoints(list);
      note(r);
      if (r.accepted())
        for (const Waypoint& w : list) f.targets[w.id] = w.position;
    }
  };
  constexpr double dt = 0.01;
  const double changes_until = 2.0 + 4.0 * unit(rng);
  State previous = traj.evaluate(0.0);
  f.history.emplace_back(0.0, previous.position);
  // Samples the reference at the current time: finite, continuous, within what limits it keeps.
  const auto sample = [&] {
    const State s = traj.evaluate(traj.now());
    if (!(s.position.allFinite() && s.velocity.allFinite() && s.acceleration.allFinite()) &&
        f.failure.empty())
      f.failure = "non-finite reference at t = " + std::to_string(traj.now());
    // Continuity to acceleration: over one step the change is bounded by the next derivative.
    const double h = traj.now() - f.history.back().first;
    if (!(h > 0.0)) return;
    if (f.failure.empty()) {
      const double dv = (s.velocity - previous.velocity).norm();
      const double dp = (s.position - previous.position).norm();
      if (dp > 2.0 * 5.0 * h + 1e-3 || dv > 2.0 * 5.0 * h + 0.05)
        f.failure = "jump at t = " + std::to_string(traj.now()) + ": " + std::to_string(dp) +
                    " m, " + std::to_string(dv) + " m/s in " + std::to_string(h) + " s";
    }
    previous = s;
    f.history.emplace_back(traj.now(), s.position);
    f.max_speed = std::max(f.max_speed, s.velocity.norm());
    if (s.acceleration.norm() > f.max_acceleration) {
      f.max_acceleration = s.acceleration.norm();
      f.max_acceleration_time = traj.now();
    }
  };
  for (int k = 1; k < 8000; ++k) {
    const double t = k * dt;
    traj.set_time(t);
    if (t < changes_until && unit(rng) < 0.04) {
      const int burst = unit(rng) < 0.25 ? 3 : 1;  // a burst: 3 changes inside one computation
      for (int b = 0; b < burst; ++b) {
        // Sampled densely through the burst too, so that passing times fall between close samples.
        for (double u = traj.now() + dt; u < t + b * computation / 4; u += dt) {
          traj.set_time(u);
          sample();
        }
        traj.set_time(t + b * computation / 4);
        one_change();
      }
    }
    sample();
    for (DynamicEvent& e : traj.drain_events()) f.events.push_back(std::move(e));
    if (t > changes_until + 1.0 && traj.waypoints().empty()) break;
    if (t > 75.0 && f.failure.empty()) f.failure = "still flying at 75 s";
  }
  for (DynamicEvent& e : traj.drain_events()) f.events.push_back(std::move(e));
  if (f.failure.empty() && !traj.waypoints().empty())
    f.failure = std::to_string(traj.waypoints().size()) + " waypoints never passed";
  return f;
}

/// The property: every request ends exactly once; every accepted waypoint is passed within
/// kMissTolerance of its last target or its change was reported dropped.
void check_flight(const Flight& f, bool within_limits, std::uint64_t seed) {
  SCOPED_TRACE("seed " + std::to_string(seed));
  if (const char* trace = std::getenv("DYNTRAJ_TRACE_SEED");
      trace != nullptr && std::to_string(seed) == trace)
    for (const DynamicEvent& e : f.events)
      std::printf("%.4f %s req %llu regen %llu wp %lld at %.4f miss %.4f att %d by %llu %s\n",
                  e.time, std::string(dyntraj::to_string(e.kind)).c_str(),
                  static_cast<unsigned long long>(e.request),
                  static_cast<unsigned long long>(e.regeneration),
                  static_cast<long long>(e.waypoint), e.at, e.miss, e.attempt,
                  static_cast<unsigned long long>(e.by), e.reason.c_str());
  EXPECT_TRUE(f.failure.empty()) << f.failure;
  std::map<std::uint64_t, int> terminals;
  std::set<std::uint64_t> accepted_events;
  std::map<std::uint64_t, WaypointId> request_waypoint;
  std::set<WaypointId> dropped_waypoints;
  bool list_dropped = false;
  for (const DynamicEvent& e : f.events) {
    if (e.kind == EventKind::request_accepted) {
      accepted_events.insert(e.request);
      request_waypoint[e.request] = e.waypoint;
    }
    if (dyntraj::is_terminal(e.kind)) ++terminals[e.request];
    if (e.kind == EventKind::change_dropped) {
      EXPECT_FALSE(e.reason.empty()) << "request " << e.request << " dropped without a reason";
      if (e.waypoint >= 0)
        dropped_waypoints.insert(e.waypoint);
      else
        list_dropped = true;
    }
  }
  EXPECT_EQ(accepted_events, f.accepted);
  for (std::uint64_t id : f.accepted)
    EXPECT_EQ(terminals[id], 1) << "request " << id << " ("
                                << (request_waypoint.count(id) ? request_waypoint[id] : -2) << ")";
  std::set<WaypointId> passed;
  for (const DynamicEvent& e : f.events) {
    if (e.kind != EventKind::waypoint_passed) continue;
    passed.insert(e.waypoint);
    const auto target = f.targets.find(e.waypoint);
    ASSERT_NE(target, f.targets.end()) << "passed unknown waypoint " << e.waypoint;
    const double miss = (history_at(f, e.at) - target->second).norm();
    if (miss > kMissTolerance)
      EXPECT_TRUE(dropped_waypoints.count(e.waypoint) > 0 || list_dropped)
          << "waypoint " << e.waypoint << " passed at " << e.at << " s, " << miss
          << " m from its last target, and no drop was reported";
  }
  for (const auto& [id, target] : f.targets)
    if (!f.removed.count(id) && !passed.count(id))
      EXPECT_TRUE(dropped_waypoints.count(id) > 0 || list_dropped)
          << "waypoint " << id << " was never passed and no drop was reported";
  if (within_limits) {
    const double margin = 1.0 + DynamicTrajectoryOptions{}.tuning.limit_margin;
    EXPECT_LE(f.max_speed, 5.0 * margin * (1.0 + 1e-6));
    EXPECT_LE(f.max_acceleration, 5.0 * margin * (1.0 + 1e-6)) << "at " << f.max_acceleration_time;
  }
}

// 500 sequences in 10 shards (ctest runs them in parallel).
class RandomSequences : public testing::TestWithParam<int> {};

TEST_P(RandomSequences, EveryAcceptedChangeIsFlownOrReported) {
  for (int i = 0; i < 50; ++i) {
    const auto seed = static_cast<std::uint64_t>(GetParam() * 50 + i);
    const Flight f = fly_sequence(seed);
    check_flight(f, setup_for(seed).options.modifier_kind == dyntraj::ModifierKind::bump, seed);
    if (testing::Test::HasFailure()) return;  // one seed's report is enough to debug
  }
}

INSTANTIATE_TEST_SUITE_P(Shards, RandomSequences, testing::Range(0, 10));

DynamicTrajectoryOptions simulated(dyntraj::ModifierKind kind, double computation) {
  DynamicTrajectoryOptions o;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 5.0;
  o.mode = dyntraj::RegenerationMode::simulated_clock;
  o.simulated_computation_time = computation;
  o.modifier_kind = kind;
  return o;
}

double passing_time(DynamicTrajectory& traj, WaypointId id) {
  for (const auto& w : traj.waypoint_times())
    if (w.id == id) return w.time;
  return std::nan("");
}

// Regression: an accepted append followed a moment later by a move that became a modifier left the
// appended waypoint unflown (replay reported its time as null; the reference parked at the
// previous waypoint), with nothing telling the caller.
TEST(RequestLedger, AnAppendFollowedByAModifierIsStillFlown) {
  for (const auto kind : {dyntraj::ModifierKind::gaussian, dyntraj::ModifierKind::bump}) {
    for (const double lead : {0.45, 0.6}) {
      SCOPED_TRACE(std::string(dyntraj::to_string(kind)) + ", lead " + std::to_string(lead));
      DynamicTrajectory traj(State{}, simulated(kind, 0.15));
      const std::vector<Waypoint> course{
          {1, Vector3d(4, 0, 1)}, {2, Vector3d(8, 2, 1)}, {3, Vector3d(12, 0, 1)}};
      traj.set_waypoints(course);
      const double t2 = passing_time(traj, 2);
      for (double t = 0.0; t < t2 - lead; t += 0.01) traj.set_time(t);
      const Waypoint appended{4, Vector3d(16, 2, 1)};
      const ModificationResult append = traj.append_waypoint(appended);
      ASSERT_EQ(append.outcome, dyntraj::ModificationOutcome::regenerate);
      traj.set_time(traj.now() + 0.01);
      const ModificationResult move = traj.modify_waypoint(2, Vector3d(8, 2.05, 1));
      ASSERT_EQ(move.outcome, dyntraj::ModificationOutcome::modifier) << move.reason;
      std::vector<DynamicEvent> events;
      for (double t = traj.now(); t < 30.0; t += 0.01) {
        traj.set_time(t);
        for (DynamicEvent& e : traj.drain_events()) events.push_back(std::move(e));
      }
      const auto passed = std::find_if(events.begin(), events.end(), [](const DynamicEvent& e) {
        return e.kind == EventKind::waypoint_passed && e.waypoint == 4;
      });
      ASSERT_NE(passed, events.end()) << "the appended waypoint was never flown";
      EXPECT_LE(passed->miss, 1e-6);
      const auto flown = std::find_if(events.begin(), events.end(), [&](const DynamicEvent& e) {
        return e.kind == EventKind::request_flown && e.request == append.request_id;
      });
      EXPECT_NE(flown, events.end());
    }
  }
}

// A later move of the same waypoint supersedes a pending one, explicitly.
TEST(RequestLedger, ALaterMoveSupersedesAPendingOne) {
  DynamicTrajectory traj(State{}, simulated(dyntraj::ModifierKind::bump, 0.3));
  traj.set_waypoints(std::vector<Waypoint>{{1, Vector3d(4, 0, 1)},
                                           {2, Vector3d(8, 2, 1)},
                                           {3, Vector3d(12, 0, 1)},
                                           {4, Vector3d(16, 2, 1)}});
  traj.set_time(0.2);
  const auto first = traj.modify_waypoint(4, Vector3d(16, 3, 1));
  const auto second = traj.modify_waypoint(4, Vector3d(16, 1, 1));
  ASSERT_EQ(first.outcome, dyntraj::ModificationOutcome::regenerate);
  ASSERT_EQ(second.outcome, dyntraj::ModificationOutcome::regenerate);
  for (double t = 0.2; t < 2.0; t += 0.01) traj.set_time(t);
  const auto events = traj.drain_events();
  const auto superseded = std::find_if(events.begin(), events.end(), [&](const DynamicEvent& e) {
    return e.kind == EventKind::request_superseded && e.request == first.request_id;
  });
  ASSERT_NE(superseded, events.end());
  EXPECT_EQ(superseded->by, second.request_id);
  EXPECT_EQ(std::count_if(events.begin(), events.end(),
                          [&](const DynamicEvent& e) {
                            return dyntraj::is_terminal(e.kind) && e.request == second.request_id;
                          }),
            1);
  EXPECT_LE((traj.preview(passing_time(traj, 4)).position - Vector3d(16, 1, 1)).norm(), 1e-9);
}

// A rejected call is not a request: no event, no request id.
TEST(RequestLedger, RejectedCallsAreNotRequests) {
  DynamicTrajectory traj(State{}, simulated(dyntraj::ModifierKind::bump, 0.1));
  traj.set_waypoints(std::vector<Waypoint>{{1, Vector3d(4, 0, 1)}, {2, Vector3d(8, 2, 1)}});
  (void)traj.drain_events();
  const auto r = traj.modify_waypoint(9, Vector3d(1, 1, 1));
  EXPECT_EQ(r.outcome, dyntraj::ModificationOutcome::rejected);
  EXPECT_EQ(r.request_id, 0u);
  EXPECT_TRUE(traj.drain_events().empty());
}

// Worker mode: timing is not deterministic, the bookkeeping is. Changes arrive from this thread
// while the worker regenerates and the clock runs; every request still ends exactly once.
TEST(RequestLedger, WorkerModeEndsEveryRequestExactlyOnce) {
  for (std::uint64_t seed = 0; seed < 3; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    SequenceSetup setup = setup_for(seed);
    setup.options.mode = dyntraj::RegenerationMode::worker_thread;
    setup.options.simulated_computation_time.reset();
    DynamicTrajectory traj(State{}, setup.options);
    traj.set_waypoints(setup.course);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::set<std::uint64_t> accepted{1};
    std::vector<DynamicEvent> events;
    const auto t0 = std::chrono::steady_clock::now();
    const auto clock = [&] {
      return 4.0 * std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    };
    while (!traj.waypoints().empty() && clock() < 60.0) {
      (void)traj.evaluate(clock());
      const std::vector<Waypoint> active = traj.waypoints();
      if (clock() < 3.0 && !active.empty() && unit(rng) < 0.2) {
        const Waypoint& w = active[static_cast<std::size_t>(unit(rng) * active.size())];
        const auto r = traj.modify_waypoint(w.id, w.position + Vector3d(0, 0.3 * unit(rng), 0));
        if (r.accepted()) accepted.insert(r.request_id);
      }
      for (DynamicEvent& e : traj.drain_events()) events.push_back(std::move(e));
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    traj.wait_idle();
    for (DynamicEvent& e : traj.drain_events()) events.push_back(std::move(e));
    std::map<std::uint64_t, int> terminals;
    for (const DynamicEvent& e : events)
      if (dyntraj::is_terminal(e.kind)) ++terminals[e.request];
    for (std::uint64_t id : accepted) EXPECT_EQ(terminals[id], 1) << "request " << id;
  }
}

}  // namespace
