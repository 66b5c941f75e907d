// DynamicTrajectory with modifier_kind = bump on the simulated clock: the bump switches on without
// a jump, is exactly zero outside its window, keeps every current waypoint hit when modifications
// overlap, stays within (1 + limit_margin)·limits or says why not, is retired when expired, and is
// deterministic.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <limits>
#include <mutex>
#include <optional>
#include <span>
#include <vector>

#include "allocation_counter.hpp"
#include "dynamic_fixtures.hpp"
#include "dyntraj/dyntraj.hpp"

namespace {

using dyntraj::BumpModifier;
using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using dyntraj::LimitOutcome;
using dyntraj::ModificationOutcome;
using dyntraj::ModificationPolicy;
using dyntraj::ModificationResult;
using dyntraj::ModifierKind;
using dyntraj::RegenerationMode;
using dyntraj::State;
using dyntraj::Waypoint;
using dyntraj::WaypointTime;
using Eigen::Vector3d;
using namespace dyntraj::test;  // course, fly_to, time_of, target_of, fingerprint
                                // (dynamic_fixtures.hpp)

DynamicTrajectoryOptions bump_options() {
  DynamicTrajectoryOptions o;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 8.0;
  o.mode = RegenerationMode::simulated_clock;
  o.simulated_computation_time = 0.2;
  o.policy = ModificationPolicy::modifiers_only;  // every move a modifier: what is tested here
  o.modifier_kind = ModifierKind::bump;
  return o;
}

bool same_bits(const State& a, const State& b) {
  for (int order = 0; order <= 4; ++order)
    if (std::memcmp(a.derivative(order).data(), b.derivative(order).data(), 3 * sizeof(double)) !=
        0)
      return false;
  return true;
}

std::pair<double, double> sampled_peaks(DynamicTrajectory& traj, double from, double to) {
  double v = 0.0, a = 0.0;
  for (double t = from; t <= to; t += 1e-3) {
    const State s = traj.preview(t);
    v = std::max(v, s.velocity.norm());
    a = std::max(a, s.acceleration.norm());
  }
  return {v, a};
}

/// Flies to `until` in steps of `step` as the controller samples it; the largest step of the
/// position and of the velocity. A jump (e.g. a stale swap state) shows as a step far beyond
/// limit × step.
std::pair<double, double> largest_steps(DynamicTrajectory& traj, double until, double step) {
  State previous = traj.evaluate(traj.now());
  double position = 0.0, velocity = 0.0;
  for (double t = traj.now() + step; t <= until; t += step) {
    traj.set_time(t);
    const State s = traj.evaluate(t);
    position = std::max(position, (s.position - previous.position).norm());
    velocity = std::max(velocity, (s.velocity - previous.velocity).norm());
    previous = s;
  }
  return {position, velocity};
}

TEST(DynamicBump, SwitchesOnWithoutAJumpUpToJerkAndLeavesThePastUntouched) {
  for (const double lead : {2.0, 1.0, 0.6}) {
    DynamicTrajectory traj(start_state(), bump_options());
    DynamicTrajectory twin(start_state(), bump_options());
    traj.set_waypoints(course());
    twin.set_waypoints(course());
    const double t_w = time_of(traj, 3);
    const double now = t_w - lead;
    fly_to(traj, now);
    fly_to(twin, now);
    const Vector3d target = target_of(traj, 3) + Vector3d(0, 0.3, -0.2);
    const ModificationResult r = traj.modify_waypoint(3, target);
    ASSERT_EQ(r.outcome, ModificationOutcome::modifier) << r.reason;
    ASSERT_TRUE(r.limit_action.has_value());
    const double amplitude = (target - twin.preview(t_w).position).norm();
    // At t_mod and before it the modified reference is the unmodified one, every derivative.
    const State at = traj.preview(now), at_twin = twin.preview(now);
    for (int order = 0; order <= 3; ++order)
      EXPECT_LE((at.derivative(order) - at_twin.derivative(order)).norm(), 1e-12 * amplitude)
          << "order " << order << " jumps at switch-on, lead " << lead;
    for (double t = 0.0; t <= now; t += 0.05)
      EXPECT_TRUE(same_bits(traj.preview(t), twin.preview(t))) << t;
    // Just after t_mod the difference grows like (t − t_mod)^5 in position, ^2 in jerk: no step
    // (jerk ≈ 800·60·ε²/w³·|A|, ε = 1e-4/w: ~6e-3·|A| for w = 0.6 s, against ~100·|A| for a step).
    const State soon = traj.preview(now + 1e-4), soon_twin = twin.preview(now + 1e-4);
    EXPECT_LE((soon.position - soon_twin.position).norm(), 1e-12 * amplitude);
    EXPECT_LE((soon.jerk - soon_twin.jerk).norm(), 1e-2 * amplitude);
    EXPECT_LE((traj.preview(t_w).position - target).norm(), 1e-9 + r.residual_miss);
  }
}

TEST(DynamicBump, IsExactlyZeroOutsideItsWindowAndOtherWaypointsAreUnchangedBitForBit) {
  DynamicTrajectory traj(start_state(), bump_options());
  DynamicTrajectory twin(start_state(), bump_options());
  traj.set_waypoints(course());
  twin.set_waypoints(course());
  const double t_w = time_of(traj, 4);
  const double now = t_w - 0.4;  // window (t_w − 0.4, t_w + 0.4) holds no other waypoint
  fly_to(traj, now);
  fly_to(twin, now);
  const ModificationResult r = traj.modify_waypoint(4, target_of(traj, 4) + Vector3d(0, 0.02, 0));
  ASSERT_EQ(r.outcome, ModificationOutcome::modifier) << r.reason;
  ASSERT_EQ(r.limit_action, LimitOutcome::within_limits);  // so the window is the symmetric one
  const std::vector<BumpModifier> bumps = traj.live_bumps();
  ASSERT_EQ(bumps.size(), 1u);  // no neighbour inside: no compensating bumps
  EXPECT_EQ(bumps[0].start, now);
  EXPECT_EQ(bumps[0].mu, t_w);
  for (const WaypointTime& w : twin.waypoint_times()) {
    if (w.id == 4) continue;
    EXPECT_TRUE(same_bits(traj.preview(w.time), twin.preview(w.time))) << "waypoint " << w.id;
  }
  int outside = 0;
  for (double t = now - 2.0; t < now + 6.0; t += 0.01) {
    if (t > bumps[0].start && t < bumps[0].end) continue;
    ++outside;
    EXPECT_TRUE(same_bits(traj.preview(t), twin.preview(t))) << "t = " << t;
  }
  EXPECT_GT(outside, 500);
  EXPECT_FALSE(same_bits(traj.preview(t_w), twin.preview(t_w)));  // it did move something
}

// bump_start_back: the moved waypoint's bump starts at the bump_start_back-th waypoint before it
// (default 2, a window before µ twice as wide, so a move needs about a quarter of the
// acceleration), the waypoints in between stay hit through compensators, and nothing changes
// before the start, bit for bit. With 1 it starts at the previous waypoint.
TEST(DynamicBump, StartsBumpStartBackWaypointsEarlierAndKeepsTheOnesInBetweenHit) {
  for (const int back : {2, 1}) {
    DynamicTrajectoryOptions o = bump_options();
    if (back != 2) o.tuning.bump.start_back = back;
    ASSERT_EQ(o.tuning.bump.start_back, back);
    DynamicTrajectory traj(start_state(), o);
    DynamicTrajectory twin(start_state(), o);
    traj.set_waypoints(course());
    twin.set_waypoints(course());
    const double t_w = time_of(traj, 5);
    const double now = time_of(traj, 3) - 0.3;  // waypoints 3 and 4 lie between now and t_w
    fly_to(traj, now);
    fly_to(twin, now);
    const ModificationResult r = traj.modify_waypoint(5, target_of(traj, 5) + Vector3d(0, 0.05, 0));
    ASSERT_EQ(r.outcome, ModificationOutcome::modifier) << r.reason;
    ASSERT_EQ(r.limit_action, LimitOutcome::within_limits);
    const double expected_start = time_of(traj, back == 2 ? 3 : 4);
    double start = std::numeric_limits<double>::quiet_NaN();
    for (const BumpModifier& b : traj.live_bumps())
      if (b.mu == t_w) start = b.start;
    EXPECT_EQ(start, expected_start) << "back " << back;
    for (const WaypointTime& w : traj.waypoint_times())
      EXPECT_LE((traj.preview(w.time).position - target_of(traj, w.id)).norm(), 1e-9)
          << "back " << back << " waypoint " << w.id;
    for (double t = now - 1.0; t <= expected_start; t += 0.01)
      EXPECT_TRUE(same_bits(traj.preview(t), twin.preview(t))) << "back " << back << " t " << t;
    EXPECT_FALSE(same_bits(traj.preview(0.5 * (expected_start + t_w)),
                           twin.preview(0.5 * (expected_start + t_w))));
  }
  DynamicTrajectoryOptions bad = bump_options();
  bad.tuning.bump.start_back = 0;
  EXPECT_THROW(DynamicTrajectory(start_state(), bad), dyntraj::InvalidInput);
}

TEST(DynamicBump, OverlappingModificationsKeepEveryWaypointHitAndTheLimits) {
  DynamicTrajectory traj(start_state(), bump_options());
  traj.set_waypoints(course());
  const DynamicTrajectoryOptions& o = traj.options();
  const dyntraj::DynamicLimits limits = o.limits;
  // Early, wide moves of neighbouring waypoints: every window holds other waypoints.
  const struct {
    double t;
    dyntraj::WaypointId id;
    Vector3d move;
  } moves[] = {{1.0, 3, {0, 0.4, 0}}, {1.3, 4, {0, -0.3, 0.2}}, {1.6, 3, {0.1, 0, -0.3}},
               {2.0, 5, {0, 0.5, 0}}, {2.4, 4, {0, 0.2, 0}},    {2.8, 6, {0.2, 0.2, 0.2}}};
  int checked = 0;
  for (const auto& m : moves) {
    fly_to(traj, m.t);
    const Vector3d target = target_of(traj, m.id) + m.move;
    const ModificationResult r = traj.modify_waypoint(m.id, target);
    ASSERT_TRUE(r.accepted()) << r.reason;
    ASSERT_EQ(r.outcome, ModificationOutcome::modifier);
    ASSERT_TRUE(r.limit_action.has_value());
    EXPECT_NE(*r.limit_action, LimitOutcome::rejected);
    for (const WaypointTime& w : traj.waypoint_times()) {
      const double miss = (traj.preview(w.time).position - target_of(traj, w.id)).norm();
      if (w.id == m.id && r.limit_action == LimitOutcome::scaled) {
        EXPECT_NEAR(miss, r.residual_miss, 1e-9) << "scaled: the miss is the one reported";
      } else {
        EXPECT_LE(miss, 1e-9) << "waypoint " << w.id << " after moving " << m.id;
        ++checked;
      }
    }
    const auto [v, a] = sampled_peaks(traj, m.t, m.t + 8.0);
    EXPECT_LE(v, limits.velocity * (1.0 + o.tuning.limit_margin) * (1.0 + 1e-6))
        << "after moving " << m.id;
    EXPECT_LE(a, limits.acceleration * (1.0 + o.tuning.limit_margin) * (1.0 + 1e-6))
        << "after moving " << m.id;
  }
  EXPECT_GT(checked, 20);
  EXPECT_GT(traj.live_bumps().size(), std::size(moves));  // compensators were needed
}

TEST(DynamicBump, BeyondTheLimitsItWidensScalesOrRejectsAndSaysWhich) {
  // A late 3 m move: the window before µ is too short for any amplitude near 3 m.
  DynamicTrajectoryOptions o = bump_options();
  DynamicTrajectory scaled(start_state(), o);
  scaled.set_waypoints(course());
  const double t_w = time_of(scaled, 2);
  fly_to(scaled, t_w - 0.3);
  const Vector3d target = target_of(scaled, 2) + Vector3d(0, 3, 0);
  const ModificationResult r = scaled.modify_waypoint(2, target);
  ASSERT_EQ(r.outcome, ModificationOutcome::modifier) << r.reason;
  ASSERT_EQ(r.limit_action, LimitOutcome::scaled);
  EXPECT_GT(r.residual_miss, 0.5);
  EXPECT_NEAR((scaled.preview(t_w).position - target).norm(), r.residual_miss, 1e-6);
  EXPECT_EQ(target_of(scaled, 2), target);  // the target is what was asked; the next regeneration
  EXPECT_EQ(scaled.stats().modifiers_scaled, 1u);
  const auto [v, a] = sampled_peaks(scaled, t_w - 0.3, t_w + 5.0);
  EXPECT_LE(v, o.limits.velocity * (1.0 + o.tuning.limit_margin) * (1.0 + 1e-6));
  EXPECT_LE(a, o.limits.acceleration * (1.0 + o.tuning.limit_margin) * (1.0 + 1e-6));

  // Scaling not allowed: rejected, the reason names the limit, nothing changed.
  o.tuning.bump.allow_scaling = false;
  DynamicTrajectory rejected(start_state(), o);
  rejected.set_waypoints(course());
  fly_to(rejected, t_w - 0.3);
  const auto before = fingerprint(rejected);
  const ModificationResult q = rejected.modify_waypoint(2, target);
  EXPECT_EQ(q.outcome, ModificationOutcome::rejected);
  EXPECT_EQ(q.limit_action, LimitOutcome::rejected);
  EXPECT_NE(q.reason.find("limits"), std::string::npos) << q.reason;
  EXPECT_TRUE(bitwise_equal(before, fingerprint(rejected)));
  EXPECT_EQ(rejected.stats().modifiers_added, 0u);

  // A moderate early move the symmetric window cannot take but a wider one after µ can (0.8 m:
  // the degree-13 shape takes 0.6 m symmetric).
  o = bump_options();
  DynamicTrajectory widened(start_state(), o);
  widened.set_waypoints(course());
  const double t_3 = time_of(widened, 3);
  fly_to(widened, t_3 - 1.0);
  const ModificationResult w =
      widened.modify_waypoint(3, target_of(widened, 3) + Vector3d(0, 0.8, 0));
  ASSERT_EQ(w.outcome, ModificationOutcome::modifier) << w.reason;
  EXPECT_EQ(w.limit_action, LimitOutcome::widened);
  EXPECT_EQ(w.residual_miss, 0.0);
  EXPECT_LE((widened.preview(t_3).position - target_of(widened, 3)).norm(), 1e-9);
  EXPECT_EQ(widened.stats().modifiers_widened, 1u);
  const auto [vw, aw] = sampled_peaks(widened, t_3 - 1.0, t_3 + 8.0);
  EXPECT_LE(vw, o.limits.velocity * (1.0 + o.tuning.limit_margin) * (1.0 + 1e-6));
  EXPECT_LE(aw, o.limits.acceleration * (1.0 + o.tuning.limit_margin) * (1.0 + 1e-6));
}

// Policy full: a late move the bump must scale (or may not make at all) inside the security zone
// (5 × 0.2 s) but beyond the stitching window (1.5 × 0.2 s) is completed by a regeneration:
// after the swap the waypoint is hit exactly, within the limits. Without the rescue it stays
// missed.
TEST(DynamicBump, AMoveTheLimitsCutIsCompletedByARegenerationWhenThereIsTime) {
  for (const bool allow_scaling : {true, false}) {
    for (const bool rescue : {true, false}) {
      DynamicTrajectoryOptions o = bump_options();
      o.policy = ModificationPolicy::full;
      o.tuning.bump.allow_scaling = allow_scaling;
      o.tuning.bump.rescue = rescue;
      DynamicTrajectory traj(start_state(), o);
      traj.set_waypoints(course());
      const double t_w = time_of(traj, 2);
      fly_to(traj, t_w - 0.95);
      ASSERT_TRUE(traj.in_security_zone() || t_w - traj.now() < traj.security_time());
      const Vector3d target = target_of(traj, 2) + Vector3d(0, 1.5, 0);
      const ModificationResult r = traj.modify_waypoint(2, target);
      SCOPED_TRACE(testing::Message()
                   << "allow_scaling " << allow_scaling << ", rescue " << rescue);
      ASSERT_EQ(r.limit_action, allow_scaling ? LimitOutcome::scaled : LimitOutcome::rejected)
          << r.reason;
      if (!rescue) {
        EXPECT_EQ(r.regeneration, 0u);
        EXPECT_EQ(traj.stats().bump_rescues, 0u);
        if (allow_scaling) EXPECT_GT((traj.preview(t_w).position - target).norm(), 0.1);
        continue;
      }
      EXPECT_EQ(r.outcome,
                allow_scaling ? ModificationOutcome::modifier : ModificationOutcome::regenerate);
      EXPECT_GT(r.regeneration, 0u);
      EXPECT_EQ(traj.stats().bump_rescues, 1u);
      fly_to(traj, traj.now() + 0.5);  // past the stitching window: the regeneration is live
      EXPECT_GE(traj.stats().swaps, 1u)
          << "regenerations " << traj.stats().regenerations << ", failed " << traj.stats().failed
          << ", discarded " << traj.stats().discarded << ": " << traj.stats().last_failure;
      const double t_new = time_of(traj, 2);
      EXPECT_LE((traj.preview(t_new).position - target).norm(), 1e-9);
      // Within what the bump may use (a swapping state can carry a bump's 1 + limit_margin).
      const auto [v, a] = sampled_peaks(traj, traj.now(), t_new + 3.0);
      EXPECT_LE(v, o.limits.velocity * (1.0 + o.tuning.limit_margin) * (1.0 + 1e-6));
      EXPECT_LE(a, o.limits.acceleration * (1.0 + o.tuning.limit_margin) * (1.0 + 1e-6));
    }
  }
}

// A bump move made while a regenerated plan is pending no longer discards it: the plan gets the
// same move (the bumps acting at its switch copied, its waypoints re-aimed from there). The
// reference stays continuous across the swap and every waypoint is hit on the new plan. Waypoint 5
// is seconds ahead (its bumps start after the swap); waypoint 1 is close (they act across it). A
// Gaussian is never zero, so with the Gaussian kind the pending plan is still discarded and redone.
// (Discarding every pending plan starved regenerations while a gate kept sending moves:
// docs/dynamic-trajectory.md, Modifier kinds.)
TEST(DynamicBump, AMoveMadeWhileARegenerationIsPendingIsCarriedOverInsteadOfDiscardingIt) {
  for (const ModifierKind kind : {ModifierKind::bump, ModifierKind::gaussian}) {
    for (const dyntraj::WaypointId moved : {5, 1}) {
      const bool bump = kind == ModifierKind::bump;
      SCOPED_TRACE(testing::Message() << "bump " << bump << ", moved " << moved);
      DynamicTrajectoryOptions o = bump_options();
      o.modifier_kind = kind;
      DynamicTrajectory traj(start_state(), o);
      traj.set_waypoints(course());
      fly_to(traj, 1.0);
      const ModificationResult appended = traj.append_waypoint({7, Vector3d(35, 0, 1)});
      ASSERT_EQ(appended.outcome, ModificationOutcome::regenerate);
      const std::optional<double> swap = traj.swap_time(appended.regeneration);
      ASSERT_TRUE(swap.has_value());
      ASSERT_GT(*swap, traj.now());
      const Vector3d target = target_of(traj, moved) + Vector3d(0, 0.3, 0.1);
      const ModificationResult r = traj.modify_waypoint(moved, target);
      ASSERT_EQ(r.outcome, ModificationOutcome::modifier) << r.reason;
      EXPECT_EQ(traj.stats().carried_over, bump ? 1u : 0u);
      EXPECT_EQ(traj.stats().discarded, bump ? 0u : 1u);
      if (bump) EXPECT_EQ(traj.swap_time(appended.regeneration), swap);
      const std::uint64_t swaps = traj.stats().swaps;
      // Continuity across the swap, sampled as the controller sees it: no step larger than the
      // limits allow (a stale swap state would jump by the bump's value there).
      const double step = 1e-4;
      const auto [worst_position, worst_velocity] = largest_steps(traj, *swap + 0.2, step);
      // Gaussians may exceed the limits (modifier_limit_factor), bumps not.
      const double over = bump ? 1.0 + o.tuning.limit_margin : o.tuning.modifier_limit_factor;
      EXPECT_LE(worst_position, o.limits.velocity * over * step * (1.0 + 1e-3));
      EXPECT_LE(worst_velocity, o.limits.acceleration * over * step * (1.0 + 1e-3));
      if (!bump) continue;  // the Gaussian's regeneration is redone and swaps in later
      EXPECT_EQ(traj.stats().swaps, swaps + 1u);
      EXPECT_LE((traj.preview(time_of(traj, moved)).position - target).norm(), 1e-9);
      EXPECT_LE((traj.preview(time_of(traj, 7)).position - Vector3d(35, 0, 1)).norm(), 1e-9);
      for (const dyntraj::WaypointId other : {1, 2, 3, 4, 5, 6})
        if (other != moved && other != 1)  // 1 may be passed by now
          EXPECT_LE((traj.preview(time_of(traj, other)).position - target_of(traj, other)).norm(),
                    1e-9)
              << other;
      const auto [v, a] = sampled_peaks(traj, traj.now(), time_of(traj, 7));
      EXPECT_LE(v, o.limits.velocity * (1.0 + o.tuning.limit_margin) * (1.0 + 1e-6));
      EXPECT_LE(a, o.limits.acceleration * (1.0 + o.tuning.limit_margin) * (1.0 + 1e-6));
    }
  }
}

// The same on the worker thread: the regeneration is held in its planner while the move is made,
// so the move lands in the job in flight, which finish_job then carries over.
TEST(DynamicBump, AMoveMadeWhileARegenerationRunsOnTheWorkerIsCarriedOverToItsResult) {
  for (const dyntraj::WaypointId moved : {5, 1}) {
    SCOPED_TRACE(testing::Message() << "moved " << moved);
    std::mutex gate;
    std::condition_variable opened;
    bool open = false, entered = false;
    DynamicTrajectoryOptions o = bump_options();
    o.mode = RegenerationMode::worker_thread;
    o.simulated_computation_time.reset();
    o.generator = [&](std::span<const Waypoint> w, const dyntraj::TimeAllocationOptions& a) {
      if (w.size() > 7) {  // a regeneration (the first generation has the start + 6 waypoints)
        std::unique_lock lock(gate);
        entered = true;
        opened.notify_all();
        opened.wait(lock, [&] { return open; });
      }
      return dyntraj::allocate_times(w, a);
    };
    DynamicTrajectory traj(start_state(), o);
    traj.set_waypoints(course());
    fly_to(traj, 1.0);
    const ModificationResult appended = traj.append_waypoint({7, Vector3d(35, 0, 1)});
    ASSERT_EQ(appended.outcome, ModificationOutcome::regenerate);
    {
      std::unique_lock lock(gate);
      opened.wait(lock, [&] { return entered; });
    }
    const Vector3d target = target_of(traj, moved) + Vector3d(0, 0.3, 0.1);
    const ModificationResult r = traj.modify_waypoint(moved, target);
    ASSERT_EQ(r.outcome, ModificationOutcome::modifier) << r.reason;
    {
      std::lock_guard lock(gate);
      open = true;
    }
    opened.notify_all();
    traj.wait_idle();
    EXPECT_EQ(traj.stats().carried_over, 1u);
    EXPECT_EQ(traj.stats().discarded, 0u);
    const std::optional<double> swap = traj.swap_time(appended.regeneration);
    ASSERT_TRUE(swap.has_value());
    const double step = 1e-4;
    const auto [worst_position, worst_velocity] = largest_steps(traj, *swap + 0.2, step);
    EXPECT_LE(worst_position,
              o.limits.velocity * (1.0 + o.tuning.limit_margin) * step * (1.0 + 1e-3));
    EXPECT_LE(worst_velocity,
              o.limits.acceleration * (1.0 + o.tuning.limit_margin) * step * (1.0 + 1e-3));
    EXPECT_GE(traj.stats().swaps, 1u);
    EXPECT_LE((traj.preview(time_of(traj, moved)).position - target).norm(), 1e-9);
    EXPECT_LE((traj.preview(time_of(traj, 7)).position - Vector3d(35, 0, 1)).norm(), 1e-9);
  }
}

TEST(DynamicBump, BadInputIsRejectedUnchangedAndExpiredBumpsAreRetired) {
  DynamicTrajectory traj(start_state(), bump_options());
  traj.set_waypoints(course());
  fly_to(traj, 1.0);
  ASSERT_TRUE(traj.modify_waypoint(2, target_of(traj, 2) + Vector3d(0, 0.2, 0)).accepted());
  const auto before = fingerprint(traj);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(traj.modify_waypoint(3, Vector3d(nan, 0, 0)).outcome, ModificationOutcome::rejected);
  EXPECT_EQ(traj.modify_waypoint(99, Vector3d(1, 0, 0)).outcome, ModificationOutcome::rejected);
  EXPECT_EQ(traj.modify_waypoint(3, Vector3d(1e300, 0, 0)).outcome, ModificationOutcome::rejected);
  EXPECT_TRUE(bitwise_equal(before, fingerprint(traj)));
  ASSERT_FALSE(traj.live_bumps().empty());
  double last_end = 0.0;
  for (const BumpModifier& b : traj.live_bumps()) last_end = std::max(last_end, b.end);
  fly_to(traj, last_end + 0.05);
  EXPECT_TRUE(traj.live_bumps().empty());
}

TEST(DynamicBump, EvaluateDoesNotAllocateAndRunsAreBitForBitRepeatable) {
  const auto run = [] {
    DynamicTrajectory traj(start_state(), bump_options());
    traj.set_waypoints(course());
    for (int k = 0; k < 5; ++k) {
      fly_to(traj, 0.8 + 0.4 * k);
      (void)traj.modify_waypoint(3 + k % 3,
                                 target_of(traj, 3 + k % 3) + Vector3d(0, 0.1 * (k - 2), 0.05));
    }
    return fingerprint(traj);
  };
  EXPECT_TRUE(bitwise_equal(run(), run()));

  DynamicTrajectory traj(start_state(), bump_options());
  traj.set_waypoints(course());
  fly_to(traj, 1.0);
  ASSERT_TRUE(traj.modify_waypoint(3, target_of(traj, 3) + Vector3d(0, 0.3, 0)).accepted());
  const long allocations = dyntraj_test::g_allocations.load();
  const long deallocations = dyntraj_test::g_deallocations.load();
  double sum = 0.0;
  for (int k = 0; k < 20000; ++k) sum += traj.evaluate(1.0 + k * 1e-4).position.x();
  EXPECT_EQ(dyntraj_test::g_allocations.load(), allocations);
  EXPECT_EQ(dyntraj_test::g_deallocations.load(), deallocations);
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace

// Regression (request-ledger property test): a bump on the second-to-last waypoint whose window
// reaches past the last one still moves F after the base ends; F must not stop dead there.
TEST(DynamicBump, ReferenceStaysContinuousWhereABumpOutlastsTheLastWaypoint) {
  DynamicTrajectory traj(start_state(), bump_options());
  traj.set_waypoints(course());
  const double t5 = time_of(traj, 5), t6 = time_of(traj, 6);
  fly_to(traj, t5 - 2.5);
  const ModificationResult r = traj.modify_waypoint(5, target_of(traj, 5) + Vector3d(0, 0.4, 0));
  ASSERT_EQ(r.outcome, ModificationOutcome::modifier) << r.reason;
  double last_end = t6;
  for (const BumpModifier& b : traj.live_bumps()) last_end = std::max(last_end, b.end);
  ASSERT_GT(last_end, t6 + 0.1);  // the case under test: a window past the end of the base
  for (double t = t6 - 0.2; t < last_end + 0.2; t += 1e-3) {
    const State a = traj.preview(t), b = traj.preview(t + 1e-3);
    EXPECT_LT((b.position - a.position).norm(), 5.5e-3) << "t " << t;
    EXPECT_LT((b.velocity - a.velocity).norm(), 8.5e-3) << "t " << t;
  }
  const State rest = traj.preview(last_end + 0.5);
  EXPECT_EQ(rest.velocity.norm(), 0.0);
  EXPECT_LT((rest.position - target_of(traj, 6)).norm(), 1e-9);
}
