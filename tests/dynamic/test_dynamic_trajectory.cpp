// DynamicTrajectory on the simulated clock (deterministic) and on its worker thread: first
// generation, the security zone's decision, modifiers hitting the moved waypoint, stitching
// continuity (also after overrun and coalescing), bad input leaving everything unchanged, and an
// allocation-free evaluate.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <span>
#include <vector>

#include "allocation_counter.hpp"
#include "dynamic_fixtures.hpp"
#include "dyntraj/dyntraj.hpp"
#include "expect_invalid_input.hpp"

namespace {

using dyntraj::ComputationTimeEstimator;
using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using dyntraj::InvalidInput;
using dyntraj::Minimize;
using dyntraj::ModificationOutcome;
using dyntraj::ModificationPolicy;
using dyntraj::RegenerationMode;
using dyntraj::State;
using dyntraj::Waypoint;
using dyntraj::WaypointTime;
using dyntraj::test::expect_invalid_input;
using Eigen::Vector3d;
using namespace dyntraj::test;  // course, fly_to, time_of, target_of, fingerprint
                                // (dynamic_fixtures.hpp)

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

DynamicTrajectoryOptions simulated(double computation_time = 0.2) {
  DynamicTrajectoryOptions o;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 5.0;
  o.mode = RegenerationMode::simulated_clock;
  o.simulated_computation_time = computation_time;
  return o;
}

void expect_near(const Vector3d& a, const Vector3d& b, double tolerance, const char* what) {
  EXPECT_LE((a - b).norm(), tolerance) << what << ": " << a.transpose() << " vs " << b.transpose();
}

/// The p, v, a (and j) jump of `modified` against the unmodified twin at its swap time.
void expect_continuous_at(DynamicTrajectory& modified, DynamicTrajectory& twin, double swap,
                          int orders) {
  const State after = modified.preview(swap);
  const State before = twin.preview(swap);
  for (int order = 0; order < orders; ++order)
    EXPECT_LE((after.derivative(order) - before.derivative(order)).norm(),
              1e-9 * (1.0 + before.derivative(order).norm()))
        << "order " << order << " jumps at the swap t = " << swap;
}

// ---- ComputationTimeEstimator ----------------------------------------------------------------

TEST(ComputationTimeEstimator, RunningMeanPerCountAndNearestScaling) {
  ComputationTimeEstimator e(0.5);
  EXPECT_EQ(e.estimate(10), 0.5);  // the seed, before any measurement
  e.record(10, 1.0);
  e.record(10, 3.0);
  EXPECT_DOUBLE_EQ(e.estimate(10), 2.0);
  EXPECT_EQ(e.measurements(10), 2u);
  EXPECT_DOUBLE_EQ(e.estimate(20), 4.0);  // linear in n from the nearest measured count
  EXPECT_DOUBLE_EQ(e.estimate(5), 1.0);
  e.record(30, 6.0);
  EXPECT_DOUBLE_EQ(e.estimate(24), 6.0 * 24 / 30);  // 30 is nearer than 10
  EXPECT_DOUBLE_EQ(e.estimate(20), 6.0 * 20 / 30);  // a tie goes to the larger count
  e.set(10, 0.25);
  EXPECT_DOUBLE_EQ(e.estimate(10), 0.25);
  EXPECT_EQ(e.measurements(10), 1u);
}

TEST(ComputationTimeEstimator, RejectsBadMeasurementsUnchanged) {
  ComputationTimeEstimator e;
  e.record(4, 0.1);
  for (double bad : {0.0, -1.0, kNaN, std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(e.record(4, bad), InvalidInput);
    EXPECT_THROW(e.set(4, bad), InvalidInput);
  }
  EXPECT_DOUBLE_EQ(e.estimate(4), 0.1);
  EXPECT_THROW(ComputationTimeEstimator(0.0), InvalidInput);
}

// ---- first trajectory --------------------------------------------------------------------------

TEST(DynamicTrajectory, HoldsTheStartStateUntilTheFirstTrajectory) {
  State start = start_state();
  start.velocity = Vector3d(1, 0, 0);
  DynamicTrajectory traj(start, simulated());
  EXPECT_FALSE(traj.has_trajectory());
  for (double t : {-1.0, 0.0, 3.0, kNaN, std::numeric_limits<double>::infinity()}) {
    const State s = traj.evaluate(t);
    expect_near(s.position, start.position, 0.0, "position");
    expect_near(s.velocity, start.velocity, 0.0, "velocity");
  }
}

TEST(DynamicTrajectory, FirstTrajectoryPassesEveryWaypointWithinTheLimits) {
  DynamicTrajectory traj(start_state(), simulated());
  const auto r = traj.set_waypoints(course());
  EXPECT_EQ(r.outcome, ModificationOutcome::regenerate);
  ASSERT_TRUE(traj.has_trajectory());
  const auto times = traj.waypoint_times();
  ASSERT_EQ(times.size(), 6u);
  double previous = 0.0;
  for (std::size_t i = 0; i < times.size(); ++i) {
    EXPECT_EQ(times[i].id, course()[i].id);
    EXPECT_GT(times[i].time, previous);
    previous = times[i].time;
    expect_near(traj.preview(times[i].time).position, course()[i].position, 1e-9, "waypoint");
  }
  expect_near(traj.preview(0.0).position, start_state().position, 1e-12, "start");
  double v = 0, a = 0;
  for (double t = 0; t <= previous; t += 1e-3) {
    const State s = traj.preview(t);
    v = std::max(v, s.velocity.norm());
    a = std::max(a, s.acceleration.norm());
  }
  EXPECT_LE(v, 5.0 * (1 + 1e-9));
  EXPECT_LE(a, 5.0 * (1 + 1e-9));
  // The first generation seeded the estimator with its (charged) computation time.
  EXPECT_DOUBLE_EQ(traj.computation_time(7), 0.2);
  EXPECT_DOUBLE_EQ(traj.security_time(), 5.0 * 0.2 * (6 + 2) / 7);
}

TEST(DynamicTrajectory, AfterTheLastWaypointHoldsItsPositionAtRest) {
  DynamicTrajectory traj(start_state(), simulated());
  traj.set_waypoints(course());
  const double end = traj.waypoint_times().back().time;
  fly_to(traj, end + 1.0, 0.05);
  for (double t : {end + 1.0, end + 100.0}) {
    const State s = traj.evaluate(t);
    expect_near(s.position, course().back().position, 1e-9, "final position");
    EXPECT_EQ(s.velocity.norm() + s.acceleration.norm() + s.jerk.norm(), 0.0);
  }
  EXPECT_EQ(traj.passed_waypoints().size(), 6u);
  EXPECT_TRUE(traj.waypoints().empty());
}

// ---- the security zone's decision
// ----------------------------------------------------------------

struct PolicyCase {
  ModificationPolicy policy;
  const char* name;
};

class SecurityZoneDecision : public testing::TestWithParam<PolicyCase> {};

TEST_P(SecurityZoneDecision, FollowsTheRuleAtRandomTimes) {
  std::mt19937 rng(7);
  int modifiers = 0, regenerations = 0;
  for (int trial = 0; trial < 40; ++trial) {
    DynamicTrajectoryOptions o = simulated(0.15);
    o.policy = GetParam().policy;
    o.tuning.modifier_limit_factor =
        std::numeric_limits<double>::infinity();  // the rule alone, here
    DynamicTrajectory traj(start_state(), o);
    traj.set_waypoints(course());
    const double duration = traj.waypoint_times().back().time;
    fly_to(traj, std::uniform_real_distribution<double>(0.0, 0.9 * duration)(rng), 0.05);
    const auto ahead = traj.waypoint_times();
    ASSERT_FALSE(ahead.empty());
    // Half the trials move the next waypoint (often inside the zone), half any waypoint ahead.
    const WaypointTime w =
        trial % 2 == 0
            ? ahead.front()
            : ahead[std::uniform_int_distribution<std::size_t>(0, ahead.size() - 1)(rng)];
    const double security = traj.security_time();
    const auto r = traj.modify_waypoint(w.id, target_of(traj, w.id) + Vector3d(0, 0.3, 0));
    ASSERT_TRUE(r.accepted()) << r.reason;
    EXPECT_DOUBLE_EQ(r.security_time, security);
    ASSERT_TRUE(r.waypoint_time.has_value());
    EXPECT_DOUBLE_EQ(*r.waypoint_time, w.time);
    const bool inside = w.time - r.time < security;
    ModificationOutcome expected =
        inside ? ModificationOutcome::modifier : ModificationOutcome::regenerate;
    if (GetParam().policy == ModificationPolicy::regenerate_only)
      expected = ModificationOutcome::regenerate;
    if (GetParam().policy == ModificationPolicy::modifiers_only)
      expected = ModificationOutcome::modifier;
    EXPECT_EQ(r.outcome, expected)
        << "t = " << r.time << ", t_w = " << w.time << ", T_security = " << security;
    (r.outcome == ModificationOutcome::modifier ? modifiers : regenerations) += 1;
  }
  if (GetParam().policy == ModificationPolicy::full) {  // both branches were exercised
    EXPECT_GT(modifiers, 3);
    EXPECT_GT(regenerations, 3);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Policies, SecurityZoneDecision,
    testing::Values(PolicyCase{ModificationPolicy::full, "full"},
                    PolicyCase{ModificationPolicy::regenerate_only, "regenerate_only"},
                    PolicyCase{ModificationPolicy::modifiers_only, "modifiers_only"}),
    [](const auto& info) { return std::string(info.param.name); });

// ---- modifiers
// -----------------------------------------------------------------------------------

TEST(DynamicTrajectory, ModifiersPutTheMovedWaypointExactlyOnTheReference) {
  std::mt19937 rng(11);
  std::normal_distribution<double> move(0.0, 0.3);
  DynamicTrajectoryOptions o = simulated();
  o.policy = ModificationPolicy::modifiers_only;
  o.modifier_kind = dyntraj::ModifierKind::gaussian;                         // the paper's kind
  o.tuning.modifier_limit_factor = std::numeric_limits<double>::infinity();  // late, sharp ones too
  DynamicTrajectory traj(start_state(), o);
  traj.set_waypoints(course());
  const double t_w = time_of(traj, 4);
  double now = 0.5;
  for (int k = 0; k < 12; ++k, now += (t_w - now) * 0.2) {
    fly_to(traj, now);
    const State before = traj.preview(now);
    const Vector3d target = target_of(traj, 4) + Vector3d(move(rng), move(rng), move(rng));
    const auto r = traj.modify_waypoint(4, target);
    ASSERT_EQ(r.outcome, ModificationOutcome::modifier) << r.reason;
    expect_near(traj.preview(t_w).position, target, 1e-9, "F(t_w) after the modifier");
    expect_near(target_of(traj, 4), target, 0.0, "stored target");
    // Switched on at t_mod with at most exp(-3.5²/2) ≈ 0.22 % of A (the paper's Gaussian).
    const Vector3d amplitude = traj.live_modifiers().back().amplitude;
    EXPECT_LE((traj.preview(now).position - before.position).norm(), 0.003 * amplitude.norm());
  }
  EXPECT_EQ(traj.stats().modifiers_added, 12u);
  EXPECT_EQ(traj.stats().regenerations, 1u);  // only the first generation
}

// modifier_neighbour_leak: a waypoint moved long before it is reached gets the paper's wide σ,
// which would bend the reference at its neighbours too; capped, the neighbours move by ≤ leak·|A|,
// and with leak = 1 the modifier is the paper's.
TEST(DynamicTrajectory, ModifierWidthIsCappedSoNeighboursStayWhereTheyWere) {
  for (const double leak : {0.01, 1.0}) {
    DynamicTrajectoryOptions o = simulated();
    o.policy = ModificationPolicy::modifiers_only;
    o.modifier_kind = dyntraj::ModifierKind::gaussian;
    o.tuning.modifier_neighbour_leak = leak;
    DynamicTrajectory traj(start_state(), o);
    traj.set_waypoints(course());
    fly_to(traj, 0.2);
    const double t3 = time_of(traj, 3), t4 = time_of(traj, 4), t5 = time_of(traj, 5);
    const Vector3d at3 = traj.preview(t3).position, at5 = traj.preview(t5).position;
    const Vector3d target = target_of(traj, 4) + Vector3d(0, 0.5, 0);
    ASSERT_EQ(traj.modify_waypoint(4, target).outcome, ModificationOutcome::modifier);
    expect_near(traj.preview(t4).position, target, 1e-9, "moved waypoint");
    const double paper_sigma = (t4 - 0.2) / 3.5;
    const double sigma = traj.live_modifiers().back().sigma;
    const double shift = std::max((traj.preview(t3).position - at3).norm(),
                                  (traj.preview(t5).position - at5).norm());
    if (leak < 1.0) {
      EXPECT_NEAR(sigma, std::min(t4 - t3, t5 - t4) / std::sqrt(-2.0 * std::log(leak)), 1e-12);
      EXPECT_LE(shift, leak * 0.5 * (1.0 + 1e-9));
    } else {
      EXPECT_EQ(sigma, paper_sigma);
      EXPECT_GT(shift, 0.1);  // the paper's Gaussian leaks: what the cap is for
    }
  }
}

TEST(DynamicTrajectory, ModifierFarBeyondTheLimitsIsRejectedAndChangesNothing) {
  DynamicTrajectoryOptions o = simulated();
  o.modifier_kind = dyntraj::ModifierKind::gaussian;  // the paper's kind: rejected by its peak
  DynamicTrajectory traj(start_state(), o);
  traj.set_waypoints(course());
  const double t_w = time_of(traj, 2);
  fly_to(traj, t_w - 0.1);
  const auto before = fingerprint(traj);
  const auto r = traj.modify_waypoint(2, target_of(traj, 2) + Vector3d(0, 20, 0));
  EXPECT_EQ(r.outcome, ModificationOutcome::rejected);
  EXPECT_NE(r.reason.find("peak"), std::string::npos) << r.reason;
  EXPECT_TRUE(bitwise_equal(before, fingerprint(traj)));
  EXPECT_EQ(traj.stats().modifiers_added, 0u);
}

// ---- regeneration and stitching ----------------------------------------------------------------

struct StitchCase {
  Minimize minimize;
  int n_smooth;
  int continuous_orders;  ///< p, v, a, (j): what the swapping points fix
};

class Stitching : public testing::TestWithParam<StitchCase> {};

TEST_P(Stitching, SwapIsContinuousAndTheNewTrajectoryHitsTheMovedWaypoint) {
  std::mt19937 rng(
      static_cast<unsigned>(GetParam().n_smooth * 10 + dyntraj::order_of(GetParam().minimize)));
  for (int trial = 0; trial < 8; ++trial) {
    DynamicTrajectoryOptions o = simulated(std::uniform_real_distribution<double>(0.02, 0.3)(rng));
    o.modifier_kind = dyntraj::ModifierKind::gaussian;  // the paper's kind
    o.n_smooth = GetParam().n_smooth;
    o.minimize = GetParam().minimize;
    DynamicTrajectory modified(start_state(), o), twin(start_state(), o);
    modified.set_waypoints(course());
    twin.set_waypoints(course());
    const double t0 = std::uniform_real_distribution<double>(0.2, 2.0)(rng);
    fly_to(modified, t0);
    fly_to(twin, t0);
    const Vector3d target = target_of(modified, 5) + Vector3d(0.0, 0.8, -0.3);
    const auto r = modified.modify_waypoint(5, target);
    ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
    fly_to(modified, t0 + 2.0);
    fly_to(twin, t0 + 2.0);
    const auto swap = modified.swap_time(r.regeneration);
    const auto stats = modified.stats();
    ASSERT_TRUE(swap.has_value()) << "trial " << trial << " at t0 = " << t0 << ": "
                                  << stats.regenerations << " regenerations, " << stats.failed
                                  << " failed, " << stats.discarded << " discarded; "
                                  << stats.last_failure;
    EXPECT_GE(*swap, t0);
    expect_continuous_at(modified, twin, *swap, GetParam().continuous_orders);
    expect_near(modified.preview(time_of(modified, 5)).position, target, 1e-9, "moved waypoint");
    for (dyntraj::WaypointId id : {6})
      expect_near(modified.preview(time_of(modified, id)).position, target_of(modified, id), 1e-9,
                  "other waypoint");
    EXPECT_EQ(modified.stats().swaps, 1u);
  }
}

INSTANTIATE_TEST_SUITE_P(Orders, Stitching,
                         testing::Values(StitchCase{Minimize::snap, 1, 4},
                                         StitchCase{Minimize::snap, 2, 4},
                                         StitchCase{Minimize::snap, 3, 4},
                                         StitchCase{Minimize::jerk, 2, 3},
                                         StitchCase{Minimize::acceleration, 2, 2}),
                         [](const auto& info) {
                           return std::string(dyntraj::to_string(info.param.minimize)) + "_n" +
                                  std::to_string(info.param.n_smooth);
                         });

// options.aggressiveness = 1: the first plan and every regeneration (from a moving state, with
// the stitching window's fixed times) fly faster than at 0, stay within the limits, swap
// continuously to the objective's order and pass the moved waypoint.
TEST(DynamicTrajectory, AggressiveRegenerationsAreFasterWithinTheLimitsAndContinuous) {
  for (const Minimize minimize : {Minimize::snap, Minimize::jerk}) {
    SCOPED_TRACE(std::string(dyntraj::to_string(minimize)));
    std::mt19937 rng(17);
    int faster = 0, trials = 0;
    for (int trial = 0; trial < 6; ++trial) {
      DynamicTrajectoryOptions o = simulated(0.1);
      o.minimize = minimize;
      o.policy = ModificationPolicy::regenerate_only;
      o.tuning.regeneration_hold = 0.0;
      DynamicTrajectoryOptions slow = o;
      o.aggressiveness = 1.0;
      DynamicTrajectory fast(start_state(), o), twin(start_state(), o), base(start_state(), slow);
      for (DynamicTrajectory* t : {&fast, &twin, &base}) t->set_waypoints(course());
      EXPECT_LT(fast.waypoint_times().back().time, base.waypoint_times().back().time);
      const double t0 = std::uniform_real_distribution<double>(0.5, 2.0)(rng);
      for (DynamicTrajectory* t : {&fast, &twin, &base}) fly_to(*t, t0);
      const Vector3d target = target_of(fast, 5) + Vector3d(0.0, 0.8, -0.3);
      const auto r = fast.modify_waypoint(5, target);
      ASSERT_EQ(r.outcome, ModificationOutcome::regenerate) << r.reason;
      ASSERT_EQ(base.modify_waypoint(5, target).outcome, ModificationOutcome::regenerate);
      for (DynamicTrajectory* t : {&fast, &twin, &base}) fly_to(*t, t0 + 2.0);
      const auto swap = fast.swap_time(r.regeneration);
      ASSERT_TRUE(swap.has_value()) << "trial " << trial << ": " << fast.stats().last_failure;
      expect_continuous_at(fast, twin, *swap, dyntraj::order_of(minimize));
      expect_near(fast.preview(time_of(fast, 5)).position, target, 1e-9, "moved waypoint");
      double v = 0.0, a = 0.0;
      for (double t = t0; t <= fast.waypoint_times().back().time; t += 1e-3) {
        const State s = fast.preview(t);
        v = std::max(v, s.velocity.norm());
        a = std::max(a, s.acceleration.norm());
      }
      EXPECT_LE(v, o.limits.velocity * (1.0 + 1e-6)) << "trial " << trial;
      EXPECT_LE(a, o.limits.acceleration * (1.0 + 1e-6)) << "trial " << trial;
      ++trials;
      if (fast.waypoint_times().back().time < base.waypoint_times().back().time) ++faster;
    }
    EXPECT_EQ(faster, trials);
  }
}

// From a moving state: a waypoint moved sideways by up to 1 m 0.6–1.2 s before it is reached,
// beyond the security zone. The regeneration may arrive later, but must stay within the limits.
// Measured: 30 of 32 flown so with g++ Release, 28 with clang RelWithDebInfo + sanitizers (the
// optimiser's path depends on round-off); the test asks for 24. The others would need more than
// the limits allow from that state: their regeneration fails and the old reference, within the
// limits, stays live (the target is kept for the next attempt). A plain replanner without a hold,
// so that every move is regenerated at once and no fallback modifier takes over. Before the
// allocator started from the warm start repaired to the limits, regenerations like these failed or
// flew the old timing at up to 2× the limits (which the peak checks below catch).
TEST(DynamicTrajectory, LateMovesBeyondTheSecurityZoneAreRegeneratedWithinTheLimits) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> lead(0.6, 1.2), side(-1.0, 1.0), computation(0.03, 0.1);
  int flown = 0;
  for (int trial = 0; trial < 32; ++trial) {
    DynamicTrajectoryOptions o = simulated(computation(rng));
    o.policy = dyntraj::ModificationPolicy::regenerate_only;
    o.tuning.regeneration_hold = 0.0;
    DynamicTrajectory traj(start_state(), o);
    traj.set_waypoints(course());
    const dyntraj::WaypointId id = 2 + trial % 4;
    const double t_w = time_of(traj, id);
    fly_to(traj, t_w - lead(rng));
    const Vector3d move(0.0, side(rng), 0.3 * side(rng));
    const Vector3d target = target_of(traj, id) + move;
    const auto r = traj.modify_waypoint(id, target);
    SCOPED_TRACE(testing::Message()
                 << "trial " << trial << ": waypoint " << id << " moved by " << move.transpose()
                 << " at " << traj.now() << " s, " << t_w - traj.now() << " s ahead");
    ASSERT_EQ(r.outcome, ModificationOutcome::regenerate) << r.reason;
    const double now = traj.now();
    fly_to(traj, now + 0.5);
    const bool swapped = traj.swap_time(r.regeneration).has_value();
    if (swapped) {
      expect_near(traj.preview(time_of(traj, id)).position, target, 1e-9, "moved waypoint");
      ++flown;
    } else {
      EXPECT_GE(traj.stats().failed, 1u);
      EXPECT_EQ(target_of(traj, id), target) << "the target is kept for the next regeneration";
    }
    double v = 0.0, a = 0.0;
    for (double t = now; t <= now + 15.0; t += 1e-3) {
      const State s = traj.preview(t);
      v = std::max(v, s.velocity.norm());
      a = std::max(a, s.acceleration.norm());
    }
    EXPECT_LE(v, o.limits.velocity * (1.0 + 1e-6)) << (swapped ? "flown" : "old reference");
    EXPECT_LE(a, o.limits.acceleration * (1.0 + 1e-6)) << (swapped ? "flown" : "old reference");
  }
  EXPECT_GE(flown, 24);
}

// The last resort of a regeneration, the old timing as it is, may exceed the limits only as far
// as modifiers may have pushed the old F: modifier_limit_factor (2×) with a live Gaussian, the
// margin (1.05×) without any. Every other attempt is made to fail (a plugged-in planner), and a
// waypoint 2.5 s ahead is moved 4 m sideways: its old timing then needs 1.26× the limits.
// Before, a regen-only race flew such a fallback at 1.9× a_max without any modifier and the
// vehicle lost the reference (race sweep, gate speed 0.5, 15 m/s, 1 s delay, seed 2).
TEST(DynamicTrajectory, TheOldTimingFallbackIsBoundedByWhatModifiersMayHaveDone) {
  double flown_peak_ratio = 0.0;  // of the fallback with a modifier live
  for (const bool with_modifier : {true, false}) {
    SCOPED_TRACE(with_modifier ? "with a live Gaussian modifier" : "without modifiers");
    DynamicTrajectoryOptions o = simulated(0.3);
    o.modifier_kind = dyntraj::ModifierKind::gaussian;  // the bound under test is the Gaussian's
    // Without a modifier: a plain replanner, so that no fallback modifier follows the failures.
    if (!with_modifier) o.policy = dyntraj::ModificationPolicy::regenerate_only;
    bool armed = false;
    o.generator = [&armed](std::span<const Waypoint> w, const dyntraj::TimeAllocationOptions& a) {
      const bool old_timing =
          !a.fixed_segment_times.empty() &&
          std::all_of(a.fixed_segment_times.begin(), a.fixed_segment_times.end(),
                      [](double T) { return T > 0.0; });
      if (armed && !old_timing) {
        dyntraj::TimeAllocationResult r;
        r.status = dyntraj::AllocationStatus::infeasible;
        r.message = "infeasible (injected)";
        return r;
      }
      return dyntraj::allocate_times(w, a);
    };
    DynamicTrajectory traj(start_state(), o);
    traj.set_waypoints(course());
    fly_to(traj, time_of(traj, 3) - 1.2);
    if (with_modifier) {  // waypoint 3, inside the security zone (1.5 s): a Gaussian
      const auto r = traj.modify_waypoint(3, target_of(traj, 3) + Vector3d(0, 0.05, 0));
      ASSERT_EQ(r.outcome, ModificationOutcome::modifier) << r.reason;
    }
    armed = true;
    const double now = traj.now();
    const auto r = traj.modify_waypoint(5, target_of(traj, 5) + Vector3d(0, 4.0, 0));
    ASSERT_EQ(r.outcome, ModificationOutcome::regenerate) << r.reason;
    fly_to(traj, now + (with_modifier ? 1.0 : 4.0));  // without: every attempt has failed by then
    double v = 0.0, a = 0.0;
    for (double t = now; t <= now + 12.0; t += 1e-3) {
      const State s = traj.preview(t);
      v = std::max(v, s.velocity.norm());
      a = std::max(a, s.acceleration.norm());
    }
    const double ratio = std::max(v / o.limits.velocity, a / o.limits.acceleration);
    if (with_modifier) {
      ASSERT_TRUE(traj.swap_time(r.regeneration).has_value()) << traj.stats().last_failure;
      flown_peak_ratio = ratio;
      EXPECT_LE(ratio, o.tuning.modifier_limit_factor * (1.0 + 1e-6));
    } else {
      EXPECT_FALSE(traj.swap_time(r.regeneration).has_value());
      EXPECT_EQ(traj.stats().failed,
                static_cast<std::uint64_t>(o.tuning.max_regeneration_attempts));
      EXPECT_LE(ratio, 1.0 + 1e-6);  // the old reference, within the limits, stays live
    }
  }
  EXPECT_GT(flown_peak_ratio, 1.0 + DynamicTrajectoryOptions{}.tuning.limit_margin)
      << "the case does not test the bound";
}

TEST(DynamicTrajectory, SwapHappensAtTheFirstSwappingPointAfterTheComputation) {
  DynamicTrajectoryOptions o = simulated(0.2);
  o.n_smooth = 3;
  DynamicTrajectory traj(start_state(), o);
  traj.set_waypoints(course());
  fly_to(traj, 0.5);
  const double estimate = traj.computation_time(traj.waypoints().size() + 3);
  const auto r = traj.modify_waypoint(6, target_of(traj, 6) + Vector3d(0, 1, 0));
  fly_to(traj, 2.0);
  const double offset = 1.5 * estimate / 3;
  // Swapping points at t + i·offset; the computation is ready at t + 0.2.
  const double expected = 0.5 + std::ceil(0.2 / offset - 1e-12) * offset;
  ASSERT_TRUE(traj.swap_time(r.regeneration).has_value());
  EXPECT_NEAR(*traj.swap_time(r.regeneration), expected, 1e-12);
}

TEST(DynamicTrajectory, OverrunIsDiscardedLearnedAndRetried) {
  DynamicTrajectoryOptions o = simulated(0.5);
  DynamicTrajectory modified(start_state(), o), twin(start_state(), o);
  for (DynamicTrajectory* t : {&modified, &twin}) {
    t->set_waypoints(course());
    for (std::size_t n = 1; n <= 10; ++n) t->set_computation_time(n, 0.05);  // far too optimistic
    fly_to(*t, 0.3);
  }
  const Vector3d target = target_of(modified, 6) + Vector3d(0, -1, 0.5);
  const auto r = modified.modify_waypoint(6, target);
  ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  fly_to(modified, 4.0);
  fly_to(twin, 4.0);
  const auto stats = modified.stats();
  EXPECT_GE(stats.discarded, 1u);
  EXPECT_EQ(stats.swaps, 1u);
  EXPECT_GT(modified.computation_time(8), 0.05);  // it learned the longer time
  const auto swap = modified.swap_time(r.regeneration);
  ASSERT_TRUE(swap.has_value());
  EXPECT_GT(*swap, 0.3 + 0.5);  // not before the first retry could finish
  expect_continuous_at(modified, twin, *swap, 4);
  expect_near(modified.preview(time_of(modified, 6)).position, target, 1e-9, "moved waypoint");
}

TEST(DynamicTrajectory, ModificationsDuringARegenerationAreCoalescedNotLost) {
  DynamicTrajectoryOptions o = simulated(0.3);
  DynamicTrajectory traj(start_state(), o);
  traj.set_waypoints(course());
  fly_to(traj, 0.2);
  const Vector3d t5 = target_of(traj, 5) + Vector3d(0, 0.5, 0);
  const Vector3d t6 = target_of(traj, 6) + Vector3d(0, -0.5, 0);
  const Vector3d t6b = t6 + Vector3d(0.2, 0, 0);
  const auto r1 = traj.modify_waypoint(5, t5);
  fly_to(traj, 0.3);  // the first regeneration is still running (ready at 0.5)
  const auto r2 = traj.modify_waypoint(6, t6);
  const auto r3 = traj.modify_waypoint(6, t6b);
  for (const auto& r : {r1, r2, r3}) ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  fly_to(traj, 3.0);
  ASSERT_TRUE(traj.swap_time(r1.regeneration) && traj.swap_time(r3.regeneration));
  EXPECT_LT(*traj.swap_time(r1.regeneration), *traj.swap_time(r3.regeneration));
  EXPECT_EQ(*traj.swap_time(r2.regeneration),
            *traj.swap_time(r3.regeneration));  // one regeneration for both
  EXPECT_EQ(traj.stats().regenerations, 3u);    // first + two
  EXPECT_EQ(traj.stats().swaps, 2u);
  expect_near(traj.preview(time_of(traj, 5)).position, t5, 1e-9, "waypoint 5");
  expect_near(traj.preview(time_of(traj, 6)).position, t6b, 1e-9, "waypoint 6");
}

TEST(DynamicTrajectory, ModifierDuringAPendingRegenerationRedoesItFromTheModifiedReference) {
  DynamicTrajectoryOptions o = simulated(0.3);
  o.modifier_kind = dyntraj::ModifierKind::gaussian;  // the paper's kind
  o.tuning.regeneration_hold = 0.0;  // the regeneration starts at once (waypoint 2 is near)
  DynamicTrajectory traj(start_state(), o), twin(start_state(), o);
  for (DynamicTrajectory* t : {&traj, &twin}) {
    t->set_waypoints(course());
    fly_to(*t, time_of(*t, 2) - 0.8);  // waypoint 2 is inside the security zone
  }
  const Vector3d far = target_of(traj, 6) + Vector3d(0, 1, 0);
  const auto regen = traj.modify_waypoint(6, far);
  ASSERT_EQ(regen.outcome, ModificationOutcome::regenerate);
  const Vector3d near = target_of(traj, 2) + Vector3d(0, 0.2, 0);
  ASSERT_EQ(traj.modify_waypoint(2, near).outcome, ModificationOutcome::modifier);
  ASSERT_EQ(twin.modify_waypoint(2, near).outcome, ModificationOutcome::modifier);
  const double t_near = time_of(traj, 2);
  // Not far past waypoint 2: expired modifiers are retired, which rewrites the past.
  fly_to(traj, t_near + 0.3);
  fly_to(twin, t_near + 0.3);
  const auto stats = traj.stats();
  EXPECT_GE(stats.discarded, 1u);
  const auto swap = traj.swap_time(regen.regeneration);
  ASSERT_TRUE(swap.has_value()) << stats.regenerations << " regenerations, " << stats.failed
                                << " failed, " << stats.discarded << " discarded, " << stats.swaps
                                << " swaps; " << stats.last_failure;
  expect_continuous_at(traj, twin, *swap, 4);
  expect_near(traj.preview(time_of(traj, 6)).position, far, 1e-9, "far waypoint");
  expect_near(twin.preview(t_near).position, near, 1e-9, "near waypoint");
}

// Regression (race benchmark): a regeneration started while an earlier one is pending must not aim
// at a waypoint the pending one dropped inside its stitching window, or the reference flies a loop
// back to a waypoint it has passed.
TEST(DynamicTrajectory, RegenerationDuringAPendingSwapSkipsTheWaypointsItDropped) {
  DynamicTrajectoryOptions o = simulated(0.3);
  DynamicTrajectory traj(start_state(), o);
  traj.set_waypoints(course());
  const double t1 = time_of(traj, 1);
  const double first_t2 = time_of(traj, 2);
  // T_c = 0.3 s: swapping points at t0 + 0.225 and t0 + 0.45, ready at t0 + 0.3; waypoint 1 at
  // t0 + 0.4 lies inside this window and is dropped.
  const double t0 = t1 - 0.4;
  fly_to(traj, t0);
  ASSERT_EQ(traj.modify_waypoint(6, target_of(traj, 6) + Vector3d(0, 0.3, 0)).outcome,
            ModificationOutcome::regenerate);
  fly_to(traj, t0 + 0.1);  // coalesced: starts when the first is ready, before its swap
  ASSERT_EQ(traj.modify_waypoint(5, target_of(traj, 5) + Vector3d(0, 0.3, 0)).outcome,
            ModificationOutcome::regenerate);
  fly_to(traj, t0 + 1.2);  // past both swaps (the second at t0 + 0.3 + 0.75), before waypoint 2
  ASSERT_LT(t0 + 1.2, first_t2);
  EXPECT_EQ(traj.stats().swaps, 2u);  // both regenerations went live
  int passes_of_1 = 0;
  for (const WaypointTime& w : traj.passed_waypoints()) passes_of_1 += w.id == 1;
  EXPECT_EQ(passes_of_1, 1);
  for (const WaypointTime& w : traj.waypoint_times())
    EXPECT_NE(w.id, 1) << "passed waypoint targeted again";
  // Flying on towards waypoint 2, not back to 1: its time moves by far less than a detour takes.
  EXPECT_NEAR(time_of(traj, 2), first_t2, 0.3);
}

TEST(DynamicTrajectory, AppendAndRemoveRegenerate) {
  DynamicTrajectory traj(start_state(), simulated(0.1));
  traj.set_waypoints(course());
  fly_to(traj, 0.5);
  const Waypoint extra{7, Vector3d(35, 0, 1)};
  const auto a = traj.append_waypoint(extra);
  EXPECT_EQ(a.outcome, ModificationOutcome::regenerate);
  const auto r = traj.remove_waypoint(4);
  EXPECT_EQ(r.outcome, ModificationOutcome::regenerate);
  fly_to(traj, 2.0);
  const auto times = traj.waypoint_times();
  std::vector<dyntraj::WaypointId> ids;
  for (const auto& w : times) ids.push_back(w.id);
  EXPECT_EQ(ids, (std::vector<dyntraj::WaypointId>{1, 2, 3, 5, 6, 7}));
  expect_near(traj.preview(time_of(traj, 7)).position, extra.position, 1e-9, "appended waypoint");
  fly_to(traj, time_of(traj, 7) + 1.0, 0.05);
  expect_near(traj.evaluate(traj.now()).position, extra.position, 1e-9, "final hold");
}

// ---- bad input
// -----------------------------------------------------------------------------------

TEST(DynamicTrajectory, BadInputIsRejectedAndLeavesEverythingUnchanged) {
  DynamicTrajectory traj(start_state(), simulated());
  traj.set_waypoints(course());
  fly_to(traj, time_of(traj, 1) + 0.1);  // waypoint 1 passed
  const auto before = fingerprint(traj);
  const auto stats_before = traj.stats();
  const Vector3d ok(20, -2, 1);
  struct Case {
    const char* what;
    dyntraj::ModificationResult result;
    const char* reason;
  };
  const Case cases[] = {
      {"unknown id", traj.modify_waypoint(42, ok), "unknown"},
      {"passed id", traj.modify_waypoint(1, ok), "passed"},
      {"NaN position", traj.modify_waypoint(4, Vector3d(kNaN, 0, 0)), "position"},
      {"Inf velocity",
       traj.modify_waypoint(4, ok, Vector3d(0, std::numeric_limits<double>::infinity(), 0)),
       "velocity"},
      {"remove unknown", traj.remove_waypoint(42), "unknown"},
      {"remove passed", traj.remove_waypoint(1), "passed"},
      {"huge position", traj.modify_waypoint(4, Vector3d(0, 1e300, 0)),
       "position[1] must be within [-1e+06, 1e+06], got 1e+300"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(c.result.outcome, ModificationOutcome::rejected) << c.what;
    EXPECT_NE(c.result.reason.find(c.reason), std::string::npos)
        << c.what << ": " << c.result.reason;
  }
  std::vector<Waypoint> duplicate = course();
  duplicate[3].id = duplicate[1].id;
  std::vector<Waypoint> nan = course();
  nan[2].position.y() = kNaN;
  std::vector<Waypoint> jerk = course();
  jerk[1].acceleration = Vector3d::Zero();
  EXPECT_THROW(traj.set_waypoints({}), InvalidInput);
  EXPECT_THROW(traj.set_waypoints(duplicate), InvalidInput);
  EXPECT_THROW(traj.set_waypoints(nan), InvalidInput);
  EXPECT_THROW(traj.append_waypoint(Waypoint{3, ok}), InvalidInput);  // id 3 is active
  EXPECT_THROW(traj.append_waypoints({}), InvalidInput);
  std::vector<Waypoint> huge = course();
  huge[2].position.x() = -3e6;
  expect_invalid_input([&] { traj.set_waypoints(huge); },
                       "waypoints[2].position[0] must be within [-1e+06, 1e+06], got -3e+06");
  {
    DynamicTrajectory fresh(start_state(), simulated());
    std::vector<Waypoint> from_start = course();
    from_start.front().position = start_state().position;
    expect_invalid_input(
        [&] { fresh.set_waypoints(from_start); },
        "waypoints[0] (id " + std::to_string(from_start.front().id) + ") is at the start position");
    EXPECT_FALSE(fresh.has_trajectory());
  }
  const double time = traj.now();
  for (double bad :
       {kNaN, std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()})
    expect_invalid_input([&] { traj.set_time(bad); }, "set_time: t must be finite");
  EXPECT_EQ(traj.now(), time);
  EXPECT_TRUE(bitwise_equal(before, fingerprint(traj)));
  const auto stats_after = traj.stats();
  EXPECT_EQ(stats_after.rejected, stats_before.rejected + 7);
  EXPECT_EQ(stats_after.regenerations, stats_before.regenerations);
  EXPECT_EQ(stats_after.modifiers_added, stats_before.modifiers_added);
}

TEST(DynamicTrajectory, BadOptionsThrowNamingTheField) {
  const auto throws_naming = [](DynamicTrajectoryOptions o, const char* field) {
    try {
      DynamicTrajectory traj(start_state(), o);
      ADD_FAILURE() << field << " accepted";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  DynamicTrajectoryOptions o = simulated();
  o.n_smooth = 4;
  throws_naming(o, "n_smooth");
  o = simulated();
  o.alpha = 0;
  throws_naming(o, "alpha");
  o = simulated();
  o.limits.velocity = -1;
  throws_naming(o, "velocity");
  o = simulated();
  o.simulated_computation_time = kNaN;
  throws_naming(o, "simulated_computation_time");
  o = simulated();
  o.limits.yaw_rate = 0.0;
  throws_naming(o, "options.limits.yaw_rate");
  o = simulated();
  o.limits.yaw_acceleration = kNaN;
  throws_naming(o, "options.limits.yaw_acceleration");
  o = simulated();
  o.limits.thrust_max = 9.0;  // below hover
  throws_naming(o, "options.limits.thrust_max");
  o = simulated();
  o.limits.body_rate = -1.0;
  throws_naming(o, "options.limits.body_rate");
  for (double bad_aggressiveness : {-0.1, 1.5, kNaN}) {
    o = simulated();
    o.aggressiveness = bad_aggressiveness;
    throws_naming(o, "options.aggressiveness");
  }
  State bad = start_state();
  bad.position.x() = kNaN;
  EXPECT_THROW(DynamicTrajectory(bad, simulated()), InvalidInput);
}

// ---- the control loop's call
// ---------------------------------------------------------------------

/// Exactly the same state, field by field.
void expect_same(const State& a, const State& b, double t) {
  for (int order = 0; order < 5; ++order)
    for (int axis = 0; axis < 3; ++axis)
      ASSERT_EQ(a.derivative(order)[axis], b.derivative(order)[axis])
          << "order " << order << " axis " << axis << " at t = " << t;
  ASSERT_EQ(a.yaw, b.yaw) << t;
  ASSERT_EQ(a.yaw_rate, b.yaw_rate) << t;
  ASSERT_EQ(a.yaw_acceleration, b.yaw_acceleration) << t;
  ASSERT_EQ(a.yaw_jerk, b.yaw_jerk) << t;
}

// A control loop carrying one hint through regenerations (the base changes under it) and
// modifiers gets exactly what evaluate(t) gives, and so does any hint at a random time; the
// hinted call advances the time like the plain one.
TEST(DynamicTrajectory, HintedEvaluationEqualsThePlainOneThroughRegenerationsAndModifiers) {
  DynamicTrajectory traj(start_state(), simulated(0.1));
  traj.set_waypoints(course());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> side(-0.5, 0.5), anywhen(-1.0, 25.0);
  std::uniform_int_distribution<int> anysegment(-3, 40);
  dyntraj::PiecewisePolynomial::SegmentHint carried;
  int regenerations = 0, modifiers = 0;
  for (int k = 0; k <= 16000; ++k) {
    const double t = k * 1e-3;
    traj.set_time(t);
    const State hinted = traj.evaluate(t, carried);
    ASSERT_EQ(traj.now(), t);
    expect_same(hinted, traj.preview(t), t);
    if (k % 500 == 250) {  // every 0.5 s a move: far ahead regenerates, the next one modifies
      for (const WaypointTime& w : traj.waypoint_times()) {
        if (w.time <= t + 0.2) continue;
        const auto r = traj.modify_waypoint(
            w.id, target_of(traj, w.id) + Vector3d(0.0, side(rng), 0.2 * side(rng)));
        regenerations += r.outcome == ModificationOutcome::regenerate;
        modifiers += r.outcome == ModificationOutcome::modifier;
        break;
      }
    }
    if (k % 97 == 0) {
      const double when = anywhen(rng);
      dyntraj::PiecewisePolynomial::SegmentHint any{anysegment(rng), anywhen(rng)};
      expect_same(traj.preview(when, any), traj.preview(when), when);
      expect_same(traj.preview(when, carried), traj.preview(when), when);
    }
  }
  expect_same(traj.preview(kNaN, carried), traj.preview(kNaN), kNaN);
  EXPECT_GE(regenerations, 3);
  EXPECT_GE(modifiers, 3);
  EXPECT_GE(traj.stats().swaps, 3u) << "the base changed under the hint";
}

TEST(DynamicTrajectory, EvaluateDoesNotAllocate) {
  DynamicTrajectoryOptions o = simulated(0.2);
  DynamicTrajectory traj(start_state(), o);
  traj.set_waypoints(course());
  fly_to(traj, 1.0);
  traj.modify_waypoint(6, target_of(traj, 6) + Vector3d(0, 1, 0));  // a pending swap
  traj.modify_waypoint(2, target_of(traj, 2) + Vector3d(0, 0.1, 0));
  const long allocations = dyntraj_test::g_allocations.load();
  const long deallocations = dyntraj_test::g_deallocations.load();
  double sum = 0.0;
  dyntraj::PiecewisePolynomial::SegmentHint hint;
  for (int k = 0; k < 20000; ++k) {
    sum += traj.evaluate(1.0 + k * 1e-3).position.x();
    sum += traj.evaluate(1.0 + k * 1e-3, hint).position.x();
  }
  EXPECT_EQ(dyntraj_test::g_allocations.load(), allocations);
  EXPECT_EQ(dyntraj_test::g_deallocations.load(), deallocations);
  EXPECT_TRUE(std::isfinite(sum));
}

// ---- worker thread
// -------------------------------------------------------------------------------

TEST(DynamicTrajectoryWorker, RegeneratesOnItsThreadAndSwapsContinuously) {
  DynamicTrajectoryOptions o = simulated();
  o.mode = RegenerationMode::worker_thread;
  o.simulated_computation_time.reset();
  DynamicTrajectory traj(start_state(), o);
  traj.set_waypoints(course());
  traj.set_time(0.5);
  const Vector3d target = target_of(traj, 5) + Vector3d(0, 0.7, 0);
  const auto r = traj.modify_waypoint(5, target);
  ASSERT_EQ(r.outcome, ModificationOutcome::regenerate);
  traj.wait_idle();
  const auto swap = traj.swap_time(r.regeneration);
  ASSERT_TRUE(swap.has_value());
  EXPECT_GE(*swap, 0.5);
  traj.set_time(*swap);  // the vehicle reaches the swap: the new plan is live
  expect_near(traj.preview(time_of(traj, 5)).position, target, 1e-9, "moved waypoint");
}

TEST(DynamicTrajectoryWorker, DestroyingWhileARegenerationRunsIsSafe) {
  for (int k = 0; k < 20; ++k) {
    DynamicTrajectoryOptions o = simulated();
    o.mode = RegenerationMode::worker_thread;
    o.added_delay = k % 2 == 0 ? 0.0 : 5.0;  // the worker sleeps: destruction must interrupt it
    o.policy = ModificationPolicy::regenerate_only;
    DynamicTrajectory traj(start_state(), o);
    traj.set_waypoints(course());
    EXPECT_EQ(traj.modify_waypoint(6, Vector3d(30, 3, 1.5)).outcome,
              ModificationOutcome::regenerate);
  }  // a deadlock fails by the test's timeout, a use after free under ASan / TSan
}

}  // namespace
