// An appended waypoint is never dropped because regenerating from the moving state failed: the
// plan can always be extended from its end, at rest, and the library falls back to that.

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <random>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "dyntraj/dyntraj.hpp"

namespace {

using dyntraj::DynamicEvent;
using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using dyntraj::EventKind;
using dyntraj::ModificationPolicy;
using dyntraj::State;
using dyntraj::Waypoint;
using dyntraj::WaypointId;
using Eigen::Vector3d;

struct SequenceOutcome {
  int appends = 0;
  int appends_dropped = 0;
  int appends_flown = 0;
  std::string first_drop;  ///< the reason of the first dropped append
  bool finite = true;
};

Vector3d random_offset(std::mt19937_64& rng, double low, double high) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0), length(low, high);
  Vector3d d(unit(rng), unit(rng), 0.3 * unit(rng));
  if (d.norm() < 1e-3) d = Vector3d::UnitX();
  return length(rng) * d.normalized();
}

/// One random sequence of moves and appends on a simulated clock, flown to its end. With
/// `failure_rate` > 0 the base generator fails that often from a moving state (as allocate_times
/// now and then does: a detour, no timing within the limits).
SequenceOutcome fly_sequence(std::uint64_t seed, double failure_rate) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  DynamicTrajectoryOptions o;
  o.limits.velocity = 3.0 + 5.0 * unit(rng);
  o.limits.acceleration = 3.0 + 7.0 * unit(rng);
  o.mode = dyntraj::RegenerationMode::simulated_clock;
  o.simulated_computation_time = std::vector<double>{0.01, 0.1, 0.3}[rng() % 3];
  o.added_delay = std::vector<double>{0.0, 0.2, 0.5}[rng() % 3];
  o.policy =
      std::vector<ModificationPolicy>{ModificationPolicy::full, ModificationPolicy::regenerate_only,
                                      ModificationPolicy::modifiers_only}[rng() % 3];
  o.minimize = rng() % 2 == 0 ? dyntraj::Minimize::jerk : dyntraj::Minimize::snap;
  if (failure_rate > 0.0) {
    auto coin = std::make_shared<std::mt19937_64>(seed + 7);
    o.generator = [coin, failure_rate](std::span<const Waypoint> input,
                                       const dyntraj::TimeAllocationOptions& options) {
      const bool moving = input.front().velocity && input.front().velocity->norm() > 1e-9;
      if (moving && std::uniform_real_distribution<double>(0.0, 1.0)(*coin) < failure_rate)
        throw std::runtime_error("no timing from this moving state");
      return dyntraj::allocate_times(input, options);
    };
  }
  DynamicTrajectory traj(State{}, o);
  std::vector<Waypoint> list;
  Vector3d last = Vector3d::Zero();
  WaypointId next_id = 0;
  for (int k = 0; k < 3; ++k) {
    last += random_offset(rng, 1.5, 5.0);
    list.push_back({next_id++, last});
  }
  traj.set_waypoints(list);

  std::map<std::uint64_t, bool> is_append;  // request id → accepted by append_waypoints
  SequenceOutcome out;
  const auto drain = [&] {
    for (const DynamicEvent& e : traj.drain_events()) {
      if (e.kind == EventKind::request_accepted)
        is_append[e.request] = e.reason == "append_waypoints";
      if (!is_append[e.request]) continue;
      if (e.kind == EventKind::change_dropped) {
        ++out.appends_dropped;
        if (out.first_drop.empty()) out.first_drop = e.reason;
      }
      if (e.kind == EventKind::request_flown) ++out.appends_flown;
    }
  };
  double t = 0.0;
  for (int step = 0; step < 40; ++step) {
    t += 0.05 + 0.3 * unit(rng);
    traj.set_time(t);
    const double u = unit(rng);
    const std::vector<Waypoint> ahead = traj.waypoints();
    if (u < 0.35 && !ahead.empty()) {
      const Waypoint& w = ahead[rng() % ahead.size()];
      traj.modify_waypoint(w.id, w.position + random_offset(rng, 0.1, 1.5));
    } else if (u < 0.55) {
      const Vector3d from = ahead.empty() ? last : ahead.back().position;
      const Waypoint appended{next_id++, from + random_offset(rng, 1.0, 6.0)};
      if (traj.append_waypoint(appended).accepted()) ++out.appends;
    }
    drain();
    out.finite = out.finite && traj.evaluate(t).position.allFinite();
  }
  // Fly until every waypoint is passed (or long after any plan could end).
  for (const double end = t + 120.0; t < end && !traj.waypoints().empty(); t += 0.05) {
    traj.set_time(t);
    drain();
  }
  drain();
  return out;
}

void expect_every_append_flown(double failure_rate, int sequences) {
  int appends = 0, flown = 0, dropped = 0;
  std::string example;
  for (std::uint64_t seed = 1; seed <= static_cast<std::uint64_t>(sequences); ++seed) {
    const SequenceOutcome s = fly_sequence(seed, failure_rate);
    appends += s.appends;
    flown += s.appends_flown;
    dropped += s.appends_dropped;
    if (s.appends_dropped > 0 && example.empty())
      example = "seed " + std::to_string(seed) + ": " + s.first_drop;
    EXPECT_TRUE(s.finite) << "seed " << seed;
  }
  EXPECT_GT(appends, sequences / 4);  // the sequences do append
  EXPECT_EQ(dropped, 0) << "of " << appends << " appends; first: " << example;
  EXPECT_EQ(flown, appends);
}

// Regenerations from the moving state that fail 90 % of the time: more than half of the requests
// see every attempt fail, and their appends are flown from the plan's end instead.
TEST(AppendFallback, AppendsSurviveRegenerationsThatKeepFailing) {
  expect_every_append_flown(0.9, 60);
}

// The allocator as it is.
TEST(AppendFallback, RandomSequencesNeverDropAnAppend) { expect_every_append_flown(0.0, 60); }

DynamicTrajectoryOptions failing_from_motion() {
  DynamicTrajectoryOptions o;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 5.0;
  o.mode = dyntraj::RegenerationMode::simulated_clock;
  o.simulated_computation_time = 0.05;
  o.generator = [](std::span<const Waypoint> input, const dyntraj::TimeAllocationOptions& options) {
    if (input.front().velocity && input.front().velocity->norm() > 1e-9)
      throw std::runtime_error("no timing from this moving state");
    return dyntraj::allocate_times(input, options);
  };
  return o;
}

// A new list replaces the plan rather than extending it: when it cannot be flown it is dropped,
// and so is an append made after it, with no extension.
TEST(AppendFallback, ANewListThatFailsIsDroppedNotExtended) {
  DynamicTrajectory traj(State{}, failing_from_motion());
  traj.set_waypoints(std::vector<Waypoint>{{1, Vector3d(4, 0, 0)}, {2, Vector3d(8, 2, 0)}});
  traj.set_time(0.5);
  const auto list =
      traj.set_waypoints(std::vector<Waypoint>{{5, Vector3d(3, 3, 0)}, {6, Vector3d(6, 5, 0)}});
  const auto append = traj.append_waypoint({7, Vector3d(9, 6, 0)});
  ASSERT_TRUE(list.accepted() && append.accepted());
  std::vector<DynamicEvent> events;
  for (double t = 0.5; t < 12.0; t += 0.01) {
    traj.set_time(t);
    for (DynamicEvent& e : traj.drain_events()) events.push_back(std::move(e));
  }
  const auto ended = [&](std::uint64_t request, EventKind kind) {
    return std::any_of(events.begin(), events.end(), [&](const DynamicEvent& e) {
      return e.request == request && e.kind == kind;
    });
  };
  EXPECT_TRUE(ended(list.request_id, EventKind::change_dropped));
  EXPECT_TRUE(ended(append.request_id, EventKind::change_dropped));
  EXPECT_EQ(traj.stats().extensions, 0u);
  for (const auto& w : traj.passed_waypoints()) EXPECT_LT(w.id, 5) << "flew a dropped waypoint";
}

// Every regeneration from a moving state fails: an append is flown after the current plan, which
// ends at rest at its last waypoint, with an event saying so.
TEST(AppendFallback, AppendAfterFailedRegenerationsExtendsThePlan) {
  const DynamicTrajectoryOptions o = failing_from_motion();
  DynamicTrajectory traj(State{}, o);
  traj.set_waypoints(std::vector<Waypoint>{{1, Vector3d(4, 0, 0)}, {2, Vector3d(8, 2, 0)}});
  traj.set_time(0.5);
  const double end_before = traj.waypoint_times().back().time;
  const Vector3d end_position = traj.preview(end_before).position;
  const auto r = traj.append_waypoint({3, Vector3d(10, 6, 1)});
  ASSERT_TRUE(r.accepted());
  std::vector<DynamicEvent> events;
  double t = 0.5;
  for (; t < end_before + 10.0; t += 0.01) {
    traj.set_time(t);
    for (DynamicEvent& e : traj.drain_events()) events.push_back(std::move(e));
  }
  const auto of = [&](EventKind kind) {
    return std::count_if(events.begin(), events.end(),
                         [&](const DynamicEvent& e) { return e.kind == kind; });
  };
  EXPECT_EQ(of(EventKind::regeneration_failed), o.tuning.max_regeneration_attempts);
  ASSERT_EQ(of(EventKind::plan_extended), 1);
  EXPECT_EQ(of(EventKind::change_dropped), 0);
  const auto extended = std::find_if(events.begin(), events.end(), [](const DynamicEvent& e) {
    return e.kind == EventKind::plan_extended;
  });
  EXPECT_GE(extended->at, end_before);  // after F came to rest at the old end
  EXPECT_NE(extended->reason.find("no timing from this moving state"), std::string::npos);
  const auto flown = std::find_if(events.begin(), events.end(), [&](const DynamicEvent& e) {
    return e.kind == EventKind::request_flown && e.request == r.request_id;
  });
  ASSERT_NE(flown, events.end());
  EXPECT_GE(flown->time, extended->at);
  EXPECT_EQ(traj.stats().extensions, 1u);
  // Continuous across the join, and waypoint 3 passed at its target.
  const State before = traj.preview(extended->at - 1e-6), after = traj.preview(extended->at + 1e-6);
  EXPECT_LE((before.position - end_position).norm(), 1e-6);
  EXPECT_LE((after.position - before.position).norm(), 1e-6);
  EXPECT_LE((after.velocity - before.velocity).norm(), 1e-4);
  const auto passed = traj.passed_waypoints();
  const auto three =
      std::find_if(passed.begin(), passed.end(), [](const auto& w) { return w.id == 3; });
  ASSERT_NE(three, passed.end());
  EXPECT_LE((traj.preview(three->time).position - Vector3d(10, 6, 1)).norm(), 1e-6);
}

}  // namespace
