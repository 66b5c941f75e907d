// Gate geometry: plane crossing with the whole body inside the opening; gate motion; the track.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "track.hpp"

namespace dyntraj::race {
namespace {

constexpr double kBody = 0.2;

Gate gate_along_x() {
  Gate g;
  g.nominal_centre = {5.0, 0.0, 2.0};
  g.normal = Eigen::Vector3d::UnitX();  // lateral = e3 × e1 = +y
  return g;
}

CrossingResult fly_through(const Gate& g, double lateral, double vertical) {
  const Eigen::Vector3d offset(0.0, lateral, vertical);
  return check_crossing(g, g.nominal_centre, g.nominal_centre + offset - Eigen::Vector3d(0.3, 0, 0),
                        g.nominal_centre + offset + Eigen::Vector3d(0.2, 0, 0), kBody);
}

TEST(RaceGates, CentreIsAPass) {
  const CrossingResult r = fly_through(gate_along_x(), 0.0, 0.0);
  EXPECT_EQ(r.crossing, Crossing::pass);
  EXPECT_NEAR(r.fraction, 0.6, 1e-12);
}

TEST(RaceGates, InsideTheOpeningIsAPass) {
  EXPECT_EQ(fly_through(gate_along_x(), 0.4, -0.4).crossing, Crossing::pass);
  EXPECT_EQ(fly_through(gate_along_x(), -0.5, 0.3).crossing, Crossing::pass);
}

TEST(RaceGates, BodyTouchingTheFrameIsAMiss) {
  // The centre is inside the opening but the 0.2 m body is not: 0.6 > 0.75 − 0.2.
  EXPECT_EQ(fly_through(gate_along_x(), 0.6, 0.0).crossing, Crossing::miss);
  EXPECT_EQ(fly_through(gate_along_x(), 0.0, -0.7).crossing, Crossing::miss);
  EXPECT_EQ(fly_through(gate_along_x(), 0.56, 0.56).crossing, Crossing::miss);
}

TEST(RaceGates, EdgeOfTheAllowedRegion) {
  const double half = 0.75 - kBody;
  EXPECT_EQ(fly_through(gate_along_x(), half - 1e-9, 0.0).crossing, Crossing::pass);
  EXPECT_EQ(fly_through(gate_along_x(), 0.0, half - 1e-9).crossing, Crossing::pass);
  EXPECT_EQ(fly_through(gate_along_x(), half + 1e-9, 0.0).crossing, Crossing::miss);
  EXPECT_EQ(fly_through(gate_along_x(), -half - 1e-9, half - 1e-9).crossing, Crossing::miss);
}

TEST(RaceGates, OutsideTheGateNearbyIsAMiss) {
  EXPECT_EQ(fly_through(gate_along_x(), 2.0, 0.0).crossing, Crossing::miss);
  EXPECT_EQ(fly_through(gate_along_x(), 0.0, -1.5).crossing, Crossing::miss);
}

TEST(RaceGates, FarAwayOrBackwardsIsNoCrossing) {
  const Gate g = gate_along_x();
  EXPECT_EQ(fly_through(g, 10.0, 0.0).crossing, Crossing::none);
  // Backwards through the centre.
  EXPECT_EQ(check_crossing(g, g.nominal_centre, g.nominal_centre + Eigen::Vector3d(0.2, 0, 0),
                           g.nominal_centre - Eigen::Vector3d(0.2, 0, 0), kBody)
                .crossing,
            Crossing::none);
  // A step that stays in front of the plane.
  EXPECT_EQ(check_crossing(g, g.nominal_centre, g.nominal_centre - Eigen::Vector3d(0.5, 0, 0),
                           g.nominal_centre - Eigen::Vector3d(0.1, 0, 0), kBody)
                .crossing,
            Crossing::none);
}

TEST(RaceGates, ObliqueGateUsesItsOwnAxes) {
  Gate g;
  g.nominal_centre = {1.0, 1.0, 1.0};
  g.normal = Eigen::Vector3d(1.0, 1.0, 0.0).normalized();
  const Eigen::Vector3d lateral = g.lateral();
  EXPECT_LT((lateral - Eigen::Vector3d(-1.0, 1.0, 0.0).normalized()).norm(), 1e-15);
  const Eigen::Vector3d through = g.nominal_centre + 0.5 * lateral;
  const CrossingResult r = check_crossing(g, g.nominal_centre, through - 0.1 * g.normal,
                                          through + 0.1 * g.normal, kBody);
  EXPECT_EQ(r.crossing, Crossing::pass);
  EXPECT_NEAR(r.lateral, 0.5, 1e-12);
}

/// A straight step of ±0.1 m along the gate's normal through centre + a·lateral + b·up.
CrossingResult through_tilted(const Gate& g, double a, double b, double direction = 1.0) {
  const Eigen::Vector3d point = g.nominal_centre + a * g.lateral() + b * g.up();
  return check_crossing(g, g.nominal_centre, point - direction * 0.1 * g.normal,
                        point + direction * 0.1 * g.normal, kBody);
}

TEST(RaceGates, TiltedGatesPassAndMissIn3D) {
  const std::vector<Eigen::Vector3d> normals = {
      Eigen::Vector3d(0.6, 0.0, 0.8), Eigen::Vector3d(0.5, -0.5, -0.7).normalized(),
      Eigen::Vector3d::UnitZ(), -Eigen::Vector3d::UnitZ()};
  for (const Eigen::Vector3d& normal : normals) {
    Gate g;
    g.nominal_centre = {3.0, -2.0, 4.0};
    g.normal = normal;
    // The opening's axes are orthonormal and span the gate's plane.
    EXPECT_NEAR(g.lateral().norm(), 1.0, 1e-15);
    EXPECT_NEAR(g.up().norm(), 1.0, 1e-15);
    EXPECT_NEAR(g.lateral().dot(g.normal), 0.0, 1e-15);
    EXPECT_NEAR(g.up().dot(g.normal), 0.0, 1e-15);
    EXPECT_NEAR(g.lateral().dot(g.up()), 0.0, 1e-15);
    const double half = 0.5 * g.opening - kBody;
    EXPECT_EQ(through_tilted(g, 0.0, 0.0).crossing, Crossing::pass) << normal.transpose();
    const CrossingResult corner = through_tilted(g, half - 1e-9, -(half - 1e-9));
    EXPECT_EQ(corner.crossing, Crossing::pass);
    EXPECT_NEAR(corner.lateral, half, 1e-8);
    EXPECT_NEAR(corner.vertical, -half, 1e-8);
    EXPECT_EQ(through_tilted(g, half + 1e-6, 0.0).crossing, Crossing::miss);
    EXPECT_EQ(through_tilted(g, 0.0, -half - 1e-6).crossing, Crossing::miss);
    EXPECT_EQ(through_tilted(g, 0.0, 0.0, -1.0).crossing, Crossing::none);  // the wrong way
  }
}

TEST(RaceGates, StackedGatesFlownInOppositeDirections) {
  // A split-S: the same x-y, 3 m apart in height, one flown along +x, the other along -x.
  Gate upper, lower;
  upper.nominal_centre = {10.0, 0.0, 4.5};
  upper.normal = Eigen::Vector3d::UnitX();
  lower.nominal_centre = {10.0, 0.0, 1.5};
  lower.normal = -Eigen::Vector3d::UnitX();
  const Eigen::Vector3d a = upper.nominal_centre - Eigen::Vector3d(0.1, 0, 0);
  const Eigen::Vector3d b = upper.nominal_centre + Eigen::Vector3d(0.1, 0, 0);
  EXPECT_EQ(check_crossing(upper, upper.nominal_centre, a, b, kBody).crossing, Crossing::pass);
  EXPECT_EQ(check_crossing(lower, lower.nominal_centre, a, b, kBody).crossing, Crossing::none);
  const Eigen::Vector3d c = lower.nominal_centre + Eigen::Vector3d(0.1, 0, 0);
  const Eigen::Vector3d d = lower.nominal_centre - Eigen::Vector3d(0.1, 0, 0);
  EXPECT_EQ(check_crossing(lower, lower.nominal_centre, c, d, kBody).crossing, Crossing::pass);
  EXPECT_EQ(check_crossing(upper, upper.nominal_centre, c, d, kBody).crossing, Crossing::none);
  // Flying the upper gate's plane forwards through the lower opening is a miss of the upper gate.
  EXPECT_EQ(check_crossing(upper, upper.nominal_centre, d, c, kBody).crossing, Crossing::miss);
}

// A gate sliding along its own normal, flown through in fixed steps: each step's signed distances
// are taken at their own instants, so exactly one step crosses, whatever the phase of the steps.
TEST(RaceGates, AGateSlidingAlongItsNormalIsCrossedExactlyOnce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> gate_speed(-0.5, 0.5), phase(0.0, 1.0);
  int missed_by_one_centre = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Gate g = gate_along_x();
    const double vehicle_speed = 8.0, s = gate_speed(rng), dt = 0.001;
    const Eigen::Vector3d start = g.nominal_centre - Eigen::Vector3d(0.5, 0.1, 0.0);
    const double t0 = phase(rng) * dt;
    const auto centre = [&](double t) {
      return Eigen::Vector3d(g.nominal_centre + s * t * g.normal);
    };
    const auto position = [&](double t) {
      return Eigen::Vector3d(start + vehicle_speed * t * g.normal);
    };
    int crossings = 0, one_centre_crossings = 0;
    for (double t = t0; t < 0.2; t += dt) {
      const CrossingResult r =
          check_crossing(g, centre(t), centre(t + dt), position(t), position(t + dt), kBody);
      if (check_crossing(g, centre(t + dt), position(t), position(t + dt), kBody).crossing !=
          Crossing::none)
        ++one_centre_crossings;
      if (r.crossing == Crossing::none) continue;
      ++crossings;
      EXPECT_EQ(r.crossing, Crossing::pass);
      EXPECT_NEAR(r.lateral, -0.1, 1e-9);
    }
    ASSERT_EQ(crossings, 1) << "gate speed " << s << ", step phase " << t0;
    if (one_centre_crossings == 0) ++missed_by_one_centre;
  }
  // The case matters: with the end-of-step centre for both ends some of these flights cross no
  // gate at all (a gate sliding towards the vehicle steps over it at a step boundary).
  EXPECT_GT(missed_by_one_centre, 0);
}

TEST(RaceGates, SineMotionHasItsAmplitudePeakSpeedAndPhase) {
  Gate g = gate_along_x();
  g.dynamic = true;
  g.profile = GateProfile::sine;
  g.amplitude = 0.8;
  g.speed = 0.4;
  g.phase = 0.25;  // a quarter turn: starts at +amplitude
  g.axis = Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(g.offset(0.0), 0.8, 1e-15);
  double peak_speed = 0.0, peak_offset = 0.0;
  const double dt = 1e-3;
  for (int i = 0; i < 20000; ++i) {
    const double t = i * dt;
    peak_speed = std::max(peak_speed, std::abs(g.offset(t + dt) - g.offset(t)) / dt);
    peak_offset = std::max(peak_offset, std::abs(g.offset(t)));
  }
  EXPECT_NEAR(peak_speed, 0.4, 1e-3);
  EXPECT_NEAR(peak_offset, 0.8, 1e-6);
  EXPECT_NEAR((g.centre(0.0) - g.nominal_centre - Eigen::Vector3d(0, 0, 0.8)).norm(), 0.0, 1e-15);
}

TEST(RaceGates, MovingGateSlidesWithinItsAmplitudeAtConstantSpeed) {
  Gate g = gate_along_x();
  g.dynamic = true;
  g.phase = 7.0;
  double previous = g.offset(0.0);
  for (int i = 1; i <= 2000; ++i) {
    const double t = 0.05 * i;
    const double o = g.offset(t);
    EXPECT_LE(std::abs(o), g.amplitude + 1e-12);
    EXPECT_LE(std::abs(o - previous), g.speed * 0.05 + 1e-12);
    previous = o;
  }
  EXPECT_NEAR(g.offset(-g.phase), -g.amplitude, 1e-12);
  EXPECT_NEAR(g.offset(20.0 - g.phase), g.amplitude, 1e-12);
  EXPECT_LT((g.centre(20.0 - g.phase) - g.nominal_centre - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  g.dynamic = false;
  EXPECT_EQ(g.offset(3.0), 0.0);
}

TEST(RaceGates, CircuitHasEightGatesFourDynamicOnALapOf60To100m) {
  const Track a = make_stadium_track(1), b = make_stadium_track(1), c = make_stadium_track(2);
  ASSERT_EQ(a.gates.size(), 8u);
  int dynamic = 0;
  for (const Gate& g : a.gates) dynamic += g.dynamic ? 1 : 0;
  EXPECT_EQ(dynamic, 4);
  EXPECT_GE(a.lap_length(), 60.0);
  EXPECT_LE(a.lap_length(), 100.0);
  EXPECT_EQ(a.gate_instances(), 24);
  for (std::size_t i = 0; i < a.gates.size(); ++i) EXPECT_EQ(a.gates[i].phase, b.gates[i].phase);
  EXPECT_NE(a.gates[0].phase, c.gates[0].phase);
}

}  // namespace
}  // namespace dyntraj::race
