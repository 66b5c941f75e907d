// DynamicTrajectory keeps the position box of its limits through regenerations, swaps and both
// modifier kinds: seeded random low courses with random late moves, the flown reference sampled
// densely; the same flights without the box go below the floor (so the property can fail).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dynamic_fixtures.hpp"
#include "dyntraj/dyntraj.hpp"

namespace {

using dyntraj::DynamicTrajectory;
using dyntraj::DynamicTrajectoryOptions;
using dyntraj::ModificationPolicy;
using dyntraj::ModificationResult;
using dyntraj::ModifierKind;
using dyntraj::RegenerationMode;
using dyntraj::State;
using dyntraj::Waypoint;
using Eigen::Vector3d;

constexpr double kFloor = 0.3;

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53);
}

struct Flight {
  double lowest = 1e300;  ///< lowest z of the reference, sampled every 5 ms up to its end
  int accepted = 0;
  int rejected = 0;
};

Flight fly(ModifierKind kind, ModificationPolicy policy, bool bounded, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  DynamicTrajectoryOptions o;
  o.limits.velocity = 8.0;
  o.limits.acceleration = 14.0;
  o.mode = RegenerationMode::simulated_clock;
  o.simulated_computation_time = 0.01;
  o.policy = policy;
  o.modifier_kind = kind;
  if (bounded) {
    o.limits.position_min[2] = kFloor;
    o.limits.position_max[2] = 4.0;
  }
  State start;
  start.position = Vector3d(0, 0, 1);
  DynamicTrajectory traj(start, o);
  std::vector<Waypoint> course;
  Vector3d p = start.position;
  double heading = 0.0;
  for (int i = 0; i < 7; ++i) {
    heading += (i % 2 ? 1 : -1) * uniform(rng, 0.5 * M_PI, 0.9 * M_PI);
    p += Vector3d(4.0 * std::cos(heading), 4.0 * std::sin(heading), 0.0);
    p.z() = uniform(rng, 0.45, 1.2);
    course.push_back({i + 1, p});
  }
  traj.set_waypoints(course);
  Flight f;
  const auto sample = [&] {
    const double end = traj.now() + 30.0;
    for (double t = traj.now(); t < end; t += 0.005)
      f.lowest = std::min(f.lowest, traj.preview(t).position.z());
  };
  sample();
  double now = 0.0;
  for (int step = 0; step < 8; ++step) {
    now += uniform(rng, 0.3, 0.8);
    dyntraj::test::fly_to(traj, now);
    const std::vector<Waypoint> ahead = traj.waypoints();
    if (ahead.empty()) break;
    const Waypoint& w = ahead[rng() % std::min<std::size_t>(ahead.size(), 2)];
    // Down towards the floor and sideways: late moves near the ground.
    const Vector3d to = w.position + Vector3d(uniform(rng, -1.5, 1.5), uniform(rng, -1.5, 1.5),
                                              -uniform(rng, 0.0, 0.6));
    const ModificationResult r =
        traj.modify_waypoint(w.id, Vector3d(to.x(), to.y(), std::max(to.z(), kFloor + 0.05)));
    (r.accepted() ? f.accepted : f.rejected) += 1;
    sample();
  }
  return f;
}

struct Case {
  ModifierKind kind;
  ModificationPolicy policy;
};

class BoxedFlights : public ::testing::TestWithParam<Case> {};

TEST_P(BoxedFlights, TheReferenceNeverLeavesTheBox) {
  const Case c = GetParam();
  int below_without = 0, accepted = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Flight open = fly(c.kind, c.policy, false, seed);
    if (open.lowest < kFloor - 1e-3) ++below_without;
    const Flight boxed = fly(c.kind, c.policy, true, seed);
    EXPECT_GE(boxed.lowest, kFloor - 1e-9) << "seed " << seed;
    accepted += boxed.accepted;
  }
  EXPECT_GT(below_without, 0) << "no flight went below the floor without the box: proves nothing";
  EXPECT_GT(accepted, 0) << "every move refused: the box would be kept trivially";
}

INSTANTIATE_TEST_SUITE_P(
    Policies, BoxedFlights,
    ::testing::Values(Case{ModifierKind::gaussian, ModificationPolicy::modifiers_only},
                      Case{ModifierKind::bump, ModificationPolicy::modifiers_only},
                      Case{ModifierKind::bump, ModificationPolicy::regenerate_only},
                      Case{ModifierKind::bump, ModificationPolicy::full},
                      Case{ModifierKind::gaussian, ModificationPolicy::full}));

TEST(DynamicBox, OutsideTheBoxIsRefusedByNameAndChangesNothing) {
  DynamicTrajectoryOptions o;
  o.limits.velocity = 5.0;
  o.limits.acceleration = 8.0;
  o.mode = RegenerationMode::simulated_clock;
  o.limits.position_min[2] = kFloor;
  State start;
  start.position = Vector3d(0, 0, 1);
  DynamicTrajectory traj(start, o);
  std::vector<Waypoint> low = dyntraj::test::course();
  low[2].position.z() = 0.1;
  try {
    traj.set_waypoints(low);
    ADD_FAILURE() << "a waypoint below the floor was accepted";
  } catch (const dyntraj::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("waypoints[2].position"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("position_min[2]"), std::string::npos) << e.what();
  }
  traj.set_waypoints(dyntraj::test::course());
  dyntraj::test::fly_to(traj, 0.5);
  const std::vector<double> before = dyntraj::test::fingerprint(traj);
  const ModificationResult r = traj.modify_waypoint(4, Vector3d(20, -3, 0.2));
  EXPECT_FALSE(r.accepted());
  EXPECT_NE(r.reason.find("position_min[2]"), std::string::npos) << r.reason;
  EXPECT_TRUE(dyntraj::test::bitwise_equal(before, dyntraj::test::fingerprint(traj)));
  State below;
  below.position = Vector3d(0, 0, 0.1);
  EXPECT_THROW(DynamicTrajectory(below, o), dyntraj::InvalidInput);
  o.limits.position_max[2] = 0.2;
  EXPECT_THROW(DynamicTrajectory(start, o), dyntraj::InvalidInput);
}

}  // namespace
