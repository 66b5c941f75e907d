// One reader at full speed against two writers (modify and append) on the worker-thread
// DynamicTrajectory for about two seconds, once per modifier kind (bump moves are also carried
// over to the regeneration in flight, on the writer's side of the worker). Labelled "concurrency":
// CI runs it under ThreadSanitizer, which turns any data race between evaluate, the writers and the
// worker into a failure.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <random>
#include <thread>
#include <vector>

#include "dyntraj/dyntraj.hpp"

namespace {

using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using dyntraj::State;
using dyntraj::Waypoint;
using Eigen::Vector3d;
using Clock = std::chrono::steady_clock;

void reader_against_writers(dyntraj::ModifierKind kind, dyntraj::ModificationPolicy policy) {
  DynamicTrajectoryOptions o;
  o.modifier_kind = kind;
  o.policy = policy;
  o.limits.velocity = 4.0;
  o.limits.acceleration = 4.0;
  o.security_factor = 2.0;
  State start;
  DynamicTrajectory traj(start, o);
  std::vector<Waypoint> course;
  for (int i = 0; i < 8; ++i)
    course.push_back({i, Vector3d(4.0 * (i + 1), (i % 2 ? 2.0 : -2.0), 1.0)});
  traj.set_waypoints(course);

  const auto begin = Clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - begin).count(); };
  constexpr double kRun = 2.0;
  std::atomic<bool> stop{false};
  std::atomic<long> evaluations{0}, bad{0};

  std::thread reader([&] {
    while (!stop.load(std::memory_order_relaxed)) {
      const State s = traj.evaluate(seconds());  // the vehicle's time is the time it samples
      const bool finite = s.position.allFinite() && s.velocity.allFinite() &&
                          s.acceleration.allFinite() && s.jerk.allFinite() && s.snap.allFinite();
      // Every reference stays near the course: a torn read would mix two trajectories'
      // coefficients.
      if (!finite || s.position.norm() > 1e3) bad.fetch_add(1, std::memory_order_relaxed);
      evaluations.fetch_add(1, std::memory_order_relaxed);
    }
  });
  std::thread modifier([&] {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> move(-0.3, 0.3);
    while (seconds() < kRun) {
      const auto ahead = traj.waypoints();
      if (!ahead.empty()) {
        const Waypoint& w = ahead[rng() % ahead.size()];
        (void)traj.modify_waypoint(w.id, w.position + Vector3d(move(rng), move(rng), 0.0));
      }
      (void)traj.preview(seconds() + 0.5);
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  });
  std::thread appender([&] {
    dyntraj::WaypointId id = 100;
    while (seconds() < kRun) {
      const auto ahead = traj.waypoints();
      const Vector3d last =
          ahead.empty() ? traj.evaluate(seconds()).position : ahead.back().position;
      (void)traj.append_waypoint({id++, last + Vector3d(3.0, id % 2 ? 1.0 : -1.0, 0.0)});
      (void)traj.stats();
      (void)traj.waypoint_times();
      std::this_thread::sleep_for(std::chrono::milliseconds(40));
    }
  });
  // A monitoring thread drains the events while the others write: each request ends once.
  std::map<std::uint64_t, int> accepted, ended;
  const auto drain = [&] {
    for (const dyntraj::DynamicEvent& e : traj.drain_events()) {
      if (e.kind == dyntraj::EventKind::request_accepted) ++accepted[e.request];
      if (dyntraj::is_terminal(e.kind)) ++ended[e.request];
    }
  };
  std::thread monitor([&] {
    while (seconds() < kRun) {
      drain();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  modifier.join();
  appender.join();
  monitor.join();
  stop = true;
  reader.join();
  traj.wait_idle();
  drain();
  for (const auto& [request, count] : ended) {
    EXPECT_EQ(count, 1) << "request " << request << " ended " << count << " times";
    EXPECT_EQ(accepted[request], 1) << "request " << request << " ended but was not accepted";
  }
  EXPECT_GT(ended.size(), 10u);

  EXPECT_EQ(bad.load(), 0);
  EXPECT_GT(evaluations.load(), 1000);
  const auto stats = traj.stats();
  EXPECT_GT(stats.regenerations, 5u);
  EXPECT_GT(stats.swaps + stats.discarded, 0u);
  EXPECT_GT(stats.modifiers_added + stats.regenerations, 10u);
  if (kind == dyntraj::ModifierKind::bump)
    EXPECT_GT(stats.carried_over, 0u);  // the path under test ran
  testing::Test::RecordProperty("carried_over", static_cast<int>(stats.carried_over));
  testing::Test::RecordProperty("discarded", static_cast<int>(stats.discarded));
}

TEST(Concurrency, ReaderNeverSeesATornOrNonFiniteStateWhileWritersWork) {
  reader_against_writers(dyntraj::ModifierKind::gaussian, dyntraj::ModificationPolicy::full);
}

TEST(Concurrency, ReaderNeverSeesATornOrNonFiniteStateWhileWritersMoveBumps) {
  // Every move a bump, so that moves land while the appends' regenerations run.
  reader_against_writers(dyntraj::ModifierKind::bump, dyntraj::ModificationPolicy::modifiers_only);
}

}  // namespace
