// Compact bump modifiers: exact values at µ and at the window ends, derivatives against
// finite differences, switch-on continuity, the set against the brute-force sum, the joint
// amplitude solve that keeps every waypoint, exact peaks against sampling, and the limit policies.

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "allocation_counter.hpp"
#include "dyntraj/bump_amplitudes.hpp"
#include "dyntraj/bump_limits.hpp"
#include "dyntraj/bump_modifier.hpp"
#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/modifier_kind.hpp"
#include "dyntraj/modifier_set.hpp"
#include "modifier_fixtures.hpp"

using dyntraj_test::g_allocations;

namespace {

using dyntraj::AmplitudeStatus;
using dyntraj::BumpLimitOptions;
using dyntraj::BumpModifier;
using dyntraj::BumpModifierSet;
using dyntraj::InvalidInput;
using dyntraj::LimitOutcome;
using dyntraj::PiecewisePolynomial;
using dyntraj::State;
using Eigen::Vector3d;

constexpr double kEps = std::numeric_limits<double>::epsilon();

using dyntraj::test::log_uniform;
using dyntraj::test::random_vector;

BumpModifier random_bump(std::mt19937& rng, double width_lo, double width_hi) {
  std::uniform_real_distribution<double> mu(0.0, 30.0);
  BumpModifier m;
  m.amplitude = random_vector(rng, 2.0);
  m.mu = mu(rng);
  m.start = m.mu - log_uniform(rng, width_lo, width_hi);
  m.end = m.mu + log_uniform(rng, width_lo, width_hi);
  return m;
}

void expect_zero_state(const State& s, const std::string& where) {
  for (int k = 0; k < 5; ++k)
    EXPECT_EQ(s.derivative(k), Vector3d::Zero()) << "order " << k << " " << where;
}

State sum_states(const State& a, const State& b) {
  State s = a;
  for (int k = 0; k < 5; ++k) s.derivative(k) += b.derivative(k);
  return s;
}

/// A rest-to-rest minimum-snap trajectory through `count` random waypoints, 0.8 .. 2 s segments.
struct Course {
  PiecewisePolynomial base;
  std::vector<double> times;        ///< waypoint times t_j [s]
  std::vector<Vector3d> positions;  ///< base positions at t_j [m]
};

Course random_course(std::mt19937& rng, int count) {
  std::uniform_real_distribution<double> segment(0.8, 2.0);
  std::vector<dyntraj::Waypoint> waypoints(count);
  for (int i = 0; i < count; ++i) {
    waypoints[i].id = i;
    waypoints[i].position =
        i == 0 ? Vector3d::Zero() : Vector3d(waypoints[i - 1].position + random_vector(rng, 2.0));
  }
  for (dyntraj::Waypoint* w : {&waypoints.front(), &waypoints.back()}) {
    w->velocity = Vector3d::Zero();
    w->acceleration = Vector3d::Zero();
    w->jerk = Vector3d::Zero();
  }
  std::vector<double> durations(count - 1);
  for (double& d : durations) d = segment(rng);
  Course c;
  c.base =
      dyntraj::solve_minimum_derivative(waypoints, durations, dyntraj::Minimize::snap).trajectory;
  c.times.push_back(0.0);
  for (double d : durations) c.times.push_back(c.times.back() + d);
  for (int i = 0; i < count; ++i) c.positions.push_back(waypoints[i].position);
  return c;
}

// ---------------------------------------------------------------------------------------------
// The shape

TEST(BumpModifier, ValueAtMuIsAmplitudeAndDerivativesZeroExactly) {
  std::mt19937 rng(101);
  for (int trial = 0; trial < 1000; ++trial) {
    const BumpModifier m = random_bump(rng, 1e-3, 10.0);
    const State s = m.evaluate(m.mu);
    EXPECT_EQ(s.position, m.amplitude);
    for (int k = 1; k < 5; ++k) EXPECT_EQ(s.derivative(k), Vector3d::Zero()) << "order " << k;
  }
}

TEST(BumpModifier, ExactlyZeroAtAndOutsideTheWindowEnds) {
  std::mt19937 rng(102);
  std::uniform_real_distribution<double> beyond(0.0, 5.0);
  for (int trial = 0; trial < 1000; ++trial) {
    const BumpModifier m = random_bump(rng, 1e-3, 10.0);
    expect_zero_state(m.evaluate(m.start), "at start");
    expect_zero_state(m.evaluate(m.end), "at end");
    expect_zero_state(m.evaluate(std::nextafter(m.start, -1e300)), "below start");
    expect_zero_state(m.evaluate(std::nextafter(m.end, 1e300)), "above end");
    expect_zero_state(m.evaluate(m.start - beyond(rng) * m.width_before()), "before");
    expect_zero_state(m.evaluate(m.end + beyond(rng) * m.width_after()), "after");
    expect_zero_state(m.evaluate(std::nan("")), "NaN");
  }
}

// The one-sided limits at both ends are zero: near an end, ε = distance/width, derivative k is
// A·800·5!/(5−k)!·ε^(5−k)/w^k to leading order (b = (1−u)⁵·P(u), P(1) = 800), so it vanishes at
// the end for k ≤ 4. Checked as that bound (10 % slack for the next order) at ε = 1e-3 .. 1e-12.
TEST(BumpModifier, DerivativesVanishAtTheEndsWithFifthOrderContact) {
  std::mt19937 rng(103);
  const double factor[5] = {800.0, 800.0 * 5, 800.0 * 20, 800.0 * 60, 800.0 * 120};
  for (int trial = 0; trial < 500; ++trial) {
    const BumpModifier m = random_bump(rng, 1e-2, 10.0);
    for (const double epsilon : {1e-3, 1e-6, 1e-9, 1e-12}) {
      const double wb = m.width_before(), wa = m.width_after();
      const State near_start = m.evaluate(m.start + epsilon * wb);
      const State near_end = m.evaluate(m.end - epsilon * wa);
      for (int k = 0; k < 5; ++k) {
        const double bound = 1.1 * factor[k] * std::pow(epsilon, 5 - k) * m.amplitude.norm();
        // the relative rounding of start + ε·w is ~1e-16·|t|/(ε·w): allow it in the ε that is
        // realised
        const double slack = 1.0 + 64 * kEps * (std::abs(m.start) + wb) / (epsilon * wb);
        EXPECT_LE(near_start.derivative(k).norm() * std::pow(wb, k), bound * std::pow(slack, 5 - k))
            << "order " << k << " eps " << epsilon;
        const double slack_end = 1.0 + 64 * kEps * (std::abs(m.end) + wa) / (epsilon * wa);
        EXPECT_LE(near_end.derivative(k).norm() * std::pow(wa, k),
                  bound * std::pow(slack_end, 5 - k))
            << "order " << k << " eps " << epsilon;
      }
    }
  }
}

// Derivative k against the fourth-order central difference of derivative k − 1,
// (8(f(t+h) − f(t−h)) − (f(t+2h) − f(t−2h)))/12h, step h = 1e-4 of the narrower width: truncation
// ≤ h⁴/30·max|b^(k+4)| ≲ 1e-16/30·1e9 relative to |A|/w^k, rounding ~1e-10/1e-4. (The two-point
// difference with h = 1e-5 has truncation h²/6·max|b^(6)|, ~1e-4 for the snap of the degree-13
// shape.) Points whose stencil crosses µ or an end are skipped: b^(5) jumps there.
TEST(BumpModifier, DerivativesMatchCentralFiniteDifferences) {
  std::mt19937 rng(104);
  std::uniform_real_distribution<double> where(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const BumpModifier m = random_bump(rng, 1e-2, 5.0);
    const double x = where(rng);
    const double t = m.mu + (x < 0 ? x * m.width_before() : x * m.width_after());
    const double w = x < 0 ? m.width_before() : m.width_after();
    const double h = 1e-4 * std::min(m.width_before(), m.width_after());
    if (std::abs(t - m.mu) < 3 * h || t - m.start < 3 * h || m.end - t < 3 * h) continue;
    ++checked;
    const State p1 = m.evaluate(t + h), m1 = m.evaluate(t - h), s = m.evaluate(t);
    const State p2 = m.evaluate(t + 2 * h), m2 = m.evaluate(t - 2 * h);
    for (int k = 1; k <= 4; ++k) {
      const Vector3d difference = (8.0 * (p1.derivative(k - 1) - m1.derivative(k - 1)) -
                                   (p2.derivative(k - 1) - m2.derivative(k - 1))) /
                                  (12 * h);
      const double scale = m.amplitude.norm() /
                           std::pow(std::min(w, std::min(m.width_before(), m.width_after())), k);
      EXPECT_LE((s.derivative(k) - difference).norm(), 1e-5 * scale) << "order " << k << " x " << x;
    }
  }
  EXPECT_GT(checked, 1900);
}

// The peaks per metre of A the class doc quotes (and the argument for the shape): speed 2.145/w,
// acceleration 6.096/w², jerk 65.37/w³, snap 1174/w⁴, against the Gaussian with σ = w/3.5. The
// acceleration is the one the limits cut: it must stay well below the degree-9 smoothstep's
// 9.372/w² that this shape replaced (race sweep, docs/dynamic-trajectory.md: Modifier kinds).
TEST(BumpModifier, PeakDerivativesPerMetreAsDocumented) {
  BumpModifier m{Vector3d(1.0, 0.0, 0.0), 0.0, -1.0, 1.0};
  double peak[5] = {};
  for (int i = -200000; i <= 200000; ++i) {
    const State s = m.evaluate(i * 5e-6);
    for (int k = 1; k < 5; ++k) peak[k] = std::max(peak[k], s.derivative(k).norm());
  }
  EXPECT_NEAR(peak[1], 2.1451, 1e-4);
  EXPECT_NEAR(peak[2], 6.0961, 1e-3);
  EXPECT_LT(peak[2], 0.66 * 9.372);
  EXPECT_NEAR(peak[3], 65.367, 1e-2);
  EXPECT_NEAR(peak[4], 1173.76, 1e-1);
  const dyntraj::GaussianModifier g{Vector3d(1.0, 0.0, 0.0), 0.0, 1.0 / 3.5};
  EXPECT_NEAR(g.evaluate(-g.sigma).velocity.norm(), 2.1229, 1e-4);  // 1 % below the bump
  EXPECT_NEAR(g.evaluate(0.0).acceleration.norm(), 12.25, 1e-9);    // twice the bump's
}

TEST(BumpModifier, FromModificationSwitchesOnAtModificationTime) {
  const BumpModifier m =
      BumpModifier::from_modification(Vector3d(1, 2, 3), Vector3d(1.5, 2, 2), 4.0, 3.0);
  EXPECT_EQ(m.amplitude, Vector3d(0.5, 0, -1));
  EXPECT_EQ(m.mu, 4.0);
  EXPECT_EQ(m.start, 3.0);
  EXPECT_EQ(m.end, 5.0);
  const BumpModifier wide =
      BumpModifier::from_modification(Vector3d(1, 2, 3), Vector3d(1.5, 2, 2), 4.0, 3.0, 2.5);
  EXPECT_EQ(wide.end, 6.5);
  EXPECT_EQ(to_string(dyntraj::ModifierKind::bump), "bump");
  EXPECT_EQ(to_string(dyntraj::ModifierKind::gaussian), "gaussian");
}

TEST(BumpModifierErrors, NameTheField) {
  const auto message = [](auto&& call) -> std::string {
    try {
      call();
    } catch (const InvalidInput& e) {
      return e.what();
    }
    return "<no throw>";
  };
  const double nan = std::nan("");
  const Vector3d ok(1, 2, 3);
  EXPECT_NE(message([&] {
              (void)BumpModifier::from_modification(Vector3d(nan, 0, 0), ok, 2, 1);
            }).find("current_position_at_waypoint[0]"),
            std::string::npos);
  EXPECT_NE(message([&] {
              (void)BumpModifier::from_modification(ok, ok, 2, 2);
            }).find("modification_time must be <"),
            std::string::npos);
  EXPECT_NE(message([&] {
              (void)BumpModifier::from_modification(ok, ok, 2, 3);
            }).find("modification_time must be <"),
            std::string::npos);
  EXPECT_NE(message([&] {
              (void)BumpModifier::from_modification(ok, ok, 2, 1, nan);
            }).find("width_after"),
            std::string::npos);
  BumpModifierSet set;
  const std::vector<std::pair<BumpModifier, std::string>> cases = {
      {{Vector3d(0, nan, 0), 1.0, 0.0, 2.0}, "modifier.amplitude[1]"},
      {{ok, 1.0, 1.0, 2.0}, "modifier.start must be < mu"},
      {{ok, 1.0, 0.0, 1.0}, "modifier.end must be > mu"},
      {{ok, 1.0, 0.0, nan}, "modifier.end"},
      {{ok, 0.0, -1e-30, 2.0}, "too narrow"},
  };
  for (const auto& [modifier, field] : cases) {
    try {
      set.add(modifier);
      ADD_FAILURE() << "no throw for " << field;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
    EXPECT_TRUE(set.empty());
  }
}

// ---------------------------------------------------------------------------------------------
// The set

TEST(BumpModifierSet, MatchesBruteForceAndIsExactlyZeroOutsideEveryWindow) {
  for (const int size : {1, 2, 8, 64, 512}) {
    std::mt19937 rng(200 + size);
    std::vector<BumpModifier> bumps;
    BumpModifierSet set;
    for (int i = 0; i < size; ++i) {
      bumps.push_back(random_bump(rng, 1e-3, 10.0));
      set.add(bumps.back());
    }
    std::uniform_real_distribution<double> anywhere(-60.0, 90.0);
    for (int sample = 0; sample < 2000; ++sample) {
      const BumpModifier& pick = bumps[rng() % bumps.size()];
      const double t = sample % 3 == 0 ? anywhere(rng) : sample % 3 == 1 ? pick.start : pick.end;
      State brute;
      double scale = 0.0;
      bool inside_any = false;
      for (const BumpModifier& m : bumps) {
        brute = sum_states(brute, m.evaluate(t));
        scale += m.amplitude.norm() / std::pow(std::min(m.width_before(), m.width_after()), 4);
        inside_any = inside_any || (t > m.start && t < m.end);
      }
      const State fast = set.evaluate(t);
      if (!inside_any) expect_zero_state(fast, "outside every window");
      for (int k = 0; k < 5; ++k)
        EXPECT_LE((fast.derivative(k) - brute.derivative(k)).norm(),
                  64 * kEps * std::max(scale, 1.0))
            << "size " << size << " order " << k;
    }
  }
}

// The packed, sorted storage: modifiers() is the stable sort of the adds by start (ties in
// insertion order), bit for bit, and evaluate is exactly the plain in-order sum over the bumps
// whose window contains t.
TEST(BumpModifierSet, EqualsTheStableSortAndItsWindowedSumExactly) {
  std::mt19937 rng(211);
  std::vector<BumpModifier> added;
  for (int i = 0; i < 300; ++i) {
    BumpModifier b = random_bump(rng, 1e-2, 1.0);
    if (i % 4 == 3) b.start = added[rng() % added.size()].start;  // a tie
    if (!(b.start < b.mu)) b.start = b.mu - 0.5;
    added.push_back(b);
  }
  BumpModifierSet set;
  for (const BumpModifier& b : added) set.add(b);
  std::vector<BumpModifier> sorted = added;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const BumpModifier& a, const BumpModifier& b) { return a.start < b.start; });
  const std::vector<BumpModifier> held = set.modifiers();
  ASSERT_EQ(held.size(), sorted.size());
  for (std::size_t i = 0; i < held.size(); ++i) {
    EXPECT_EQ(held[i].amplitude, sorted[i].amplitude) << "index " << i;
    EXPECT_EQ(held[i].mu, sorted[i].mu) << "index " << i;
    EXPECT_EQ(held[i].start, sorted[i].start) << "index " << i;
    EXPECT_EQ(held[i].end, sorted[i].end) << "index " << i;
  }
  std::uniform_real_distribution<double> time(-5.0, 35.0);
  for (int sample = 0; sample < 600; ++sample) {
    const BumpModifier& pick = sorted[rng() % sorted.size()];
    const double t = sample % 3 == 0 ? time(rng) : sample % 3 == 1 ? pick.start : pick.mu;
    State slow;
    for (const BumpModifier& b : sorted)
      if (b.start < t && t < b.end) slow = sum_states(slow, b.evaluate(t));
    const State fast = set.evaluate(t);
    for (int k = 0; k < 5; ++k)
      EXPECT_EQ(fast.derivative(k), slow.derivative(k)) << "order " << k << " t " << t;
  }
}

// add() first tries a division-free test that must never accept what the full test rejects: near
// its edges (narrow side about 1e-20, |A| about 1e100·w⁴ or 1e100, µ next to start or end) add
// accepts exactly what detail::check_bump_fields accepts.
TEST(BumpModifierSet, QuickValidationAcceptsExactlyWhatTheFullCheckAccepts) {
  std::mt19937 rng(213);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> wobble(-1e-11, 1e-11);
  int accepted = 0, rejected = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const int kind = trial % 3;
    const double narrow = kind == 0   ? 1e-20 * std::exp(4.0 * (unit(rng) - 0.5))
                          : kind == 1 ? std::exp(-40.0 * unit(rng))
                                      : std::exp(40.0 * unit(rng));
    BumpModifier m;
    m.mu = 5.0 * unit(rng);
    m.start = m.mu - (trial % 2 == 0 ? narrow : 2.0 * narrow + 1.0);
    m.end = m.mu + (trial % 2 == 0 ? 3.0 * narrow + 1.0 : narrow);
    const double w = std::min(m.width_before(), m.width_after());
    const double bound = 1e100 * std::min(1.0, std::pow(w, 4));
    m.amplitude = Vector3d(0.1, -0.2, 0.3) * unit(rng);
    m.amplitude[trial % 3] = (trial % 5 < 2 ? 1.0 : -1.0) * bound * (1.0 + wobble(rng));
    const bool full =
        dyntraj::test::accepts([&] { dyntraj::detail::check_bump_fields(m, "modifier"); });
    BumpModifierSet set;
    const bool quick = dyntraj::test::accepts([&] { set.add(m); });
    EXPECT_EQ(quick, full) << "start " << m.start << " mu " << m.mu << " end " << m.end << " A "
                           << m.amplitude.transpose();
    (full ? accepted : rejected) += 1;
  }
  EXPECT_GT(accepted, 1000);
  EXPECT_GT(rejected, 1000);
}

TEST(BumpModifierSet, EvaluateDoesNotAllocate) {
  std::mt19937 rng(210);
  BumpModifierSet set;
  for (int i = 0; i < 512; ++i) set.add(random_bump(rng, 1e-3, 10.0));
  std::vector<double> times(1000);
  std::uniform_real_distribution<double> time(-10.0, 40.0);
  for (double& t : times) t = time(rng);
  Vector3d checksum = Vector3d::Zero();
  const long before = g_allocations.load();
  for (const double t : times) checksum += set.evaluate(t).snap;
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_TRUE(checksum.allFinite());
}

// ---------------------------------------------------------------------------------------------
// Switch-on continuity and the joint amplitudes, on flown courses

struct Flight {
  Course course;
  BumpModifierSet set;
  std::vector<Vector3d> targets;  ///< where each waypoint must be now
  State evaluate(double t) const { return sum_states(course.base.evaluate(t), set.evaluate(t)); }
};

/// Checks that adding `bumps` at t_mod changes nothing at and before t_mod (every derivative
/// bit-identical) and that the change right after it is of fifth order (so the one-sided limits
/// at t_mod agree up to snap).
void expect_smooth_switch_on(const Flight& flight, const std::vector<BumpModifier>& bumps,
                             double t_mod, const std::string& where) {
  BumpModifierSet after = flight.set;
  for (const BumpModifier& b : bumps) after.add(b);
  for (const double t : {t_mod, std::nextafter(t_mod, -1e300), t_mod - 1e-3, t_mod - 0.5}) {
    const State a = flight.set.evaluate(t), b = after.evaluate(t);
    for (int k = 0; k < 5; ++k)
      ASSERT_EQ(a.derivative(k), b.derivative(k)) << where << " order " << k << " t " << t;
  }
  double amplitude = 0.0, width = std::numeric_limits<double>::infinity();
  for (const BumpModifier& b : bumps) {
    amplitude += b.amplitude.norm();
    width = std::min(width, b.width_before());
  }
  const double factor[5] = {800.0, 4000.0, 16000.0, 48000.0, 96000.0};
  const double epsilon = 1e-6;
  const double t = t_mod + epsilon * width;
  const State a = flight.set.evaluate(t), b = after.evaluate(t);
  for (int k = 0; k < 5; ++k) {
    const double jump = (b.derivative(k) - a.derivative(k)).norm() * std::pow(width, k);
    EXPECT_LE(jump, 1.1 * factor[k] * std::pow(epsilon, 5 - k) * amplitude + 1e-9 * amplitude)
        << where << " order " << k;
  }
  // The figure: the position jump right at switch-on is ≤ 1e-12·|A|.
  const State tiny = after.evaluate(t_mod + 1e-3 * width);
  EXPECT_LE((tiny.position - flight.set.evaluate(t_mod + 1e-3 * width).position).norm(),
            1e-12 * std::max(amplitude, 1e-300))
      << where;
}

class OverlappingModifications : public testing::TestWithParam<unsigned> {};

// A seeded random flight: 5..12 waypoints, 1..8 moves, each decided 0.05 .. 2.5 s before one of
// the next three waypoints and moving it up to 1 m, windows symmetric or widened after µ (so they
// often contain other waypoints' times). After every move all waypoints still ahead must be at
// their targets within 1e-9 m, the passed ones unchanged, and the switch-on smooth.
TEST_P(OverlappingModifications, EveryWaypointHitAfterEachMove) {
  std::mt19937 rng(GetParam());
  std::uniform_int_distribution<int> waypoint_count(5, 12), move_count(1, 8), ahead(0, 2),
      shape(0, 2);
  std::uniform_real_distribution<double> lead(0.05, 2.5), widen(1.0, 4.0);
  Flight flight{random_course(rng, waypoint_count(rng)), {}, {}};
  flight.targets = flight.course.positions;
  const std::vector<double>& times = flight.course.times;
  double t_now = 0.0;
  int overlaps = 0;
  const int moves = move_count(rng);
  for (int step = 0; step < moves; ++step) {
    const auto next =
        static_cast<int>(std::upper_bound(times.begin(), times.end(), t_now) - times.begin());
    if (next >= static_cast<int>(times.size())) break;
    const int moved = std::min<int>(static_cast<int>(times.size()) - 1, next + ahead(rng));
    const double t_mod = std::max(t_now, times[moved] - lead(rng));
    if (!(t_mod < times[moved])) continue;
    flight.targets[moved] += random_vector(rng, 1.0);
    std::vector<Vector3d> corrections(times.size(), Vector3d::Zero());
    corrections[moved] = flight.targets[moved] - flight.evaluate(times[moved]).position;
    const int kind = shape(rng);
    const double width_after = kind == 0 ? 0.0 : (times[moved] - t_mod) * widen(rng);
    const dyntraj::AmplitudeSolution plan =
        dyntraj::plan_waypoint_bumps(times, corrections, t_mod, width_after);
    ASSERT_EQ(plan.status, AmplitudeStatus::solved) << plan.reason;
    EXPECT_LE(plan.max_residual, 1e-9);
    overlaps += plan.bumps.size() > 1 ? 1 : 0;
    const std::string where =
        "seed " + std::to_string(GetParam()) + " step " + std::to_string(step);
    expect_smooth_switch_on(flight, plan.bumps, t_mod, where);
    std::vector<State> passed;
    for (std::size_t j = 0; j < times.size(); ++j) passed.push_back(flight.evaluate(times[j]));
    for (const BumpModifier& b : plan.bumps) flight.set.add(b);
    for (std::size_t j = 0; j < times.size(); ++j) {
      if (times[j] > t_mod) {
        EXPECT_LE((flight.evaluate(times[j]).position - flight.targets[j]).norm(), 1e-9)
            << where << " waypoint " << j;
      } else {
        EXPECT_EQ(flight.evaluate(times[j]).position, passed[j].position)
            << where << " passed waypoint " << j;
      }
    }
    t_now = t_mod;
  }
  RecordProperty("overlapping_moves", overlaps);
}

INSTANTIATE_TEST_SUITE_P(Seeds, OverlappingModifications, testing::Range(1000u, 1240u));

// The suite above must actually exercise overlap: count moves whose window held another waypoint.
TEST(OverlappingModificationsCoverage, ManyMovesNeedCompensatingBumps) {
  std::mt19937 rng(300);
  int overlapping = 0, total = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Course course = random_course(rng, 8);
    const int moved = 2 + static_cast<int>(rng() % 5);
    std::uniform_real_distribution<double> lead(0.05, 2.5), widen(1.0, 4.0);
    const double t_mod = std::max(0.0, course.times[moved] - lead(rng));
    std::vector<Vector3d> corrections(course.times.size(), Vector3d::Zero());
    corrections[moved] = random_vector(rng, 1.0);
    const auto plan = dyntraj::plan_waypoint_bumps(course.times, corrections, t_mod,
                                                   (course.times[moved] - t_mod) * widen(rng));
    ASSERT_EQ(plan.status, AmplitudeStatus::solved);
    ++total;
    overlapping += plan.bumps.size() > 1 ? 1 : 0;
    // Every constrained waypoint is inside the union of windows or moved; nothing else is touched.
    for (std::size_t j = 0; j < course.times.size(); ++j) {
      Vector3d sum = Vector3d::Zero();
      for (const BumpModifier& b : plan.bumps) sum += b.evaluate(course.times[j]).position;
      EXPECT_LE((sum - corrections[j]).norm(), 1e-9) << "trial " << trial << " waypoint " << j;
    }
  }
  EXPECT_GT(overlapping, total / 4);
}

TEST(BumpAmplitudes, SingularSystemIsReportedWithAReason) {
  // Two moved waypoints 1e-15 s apart inside each other's windows: rows of B equal to rounding.
  const std::vector<double> times = {1.0, 2.0, 2.0 + 1e-15, 4.0};
  std::vector<Vector3d> corrections(4, Vector3d::Zero());
  corrections[1] = Vector3d(0.3, 0.0, 0.0);
  corrections[2] = Vector3d(0.0, 0.3, 0.0);
  const auto plan = dyntraj::plan_waypoint_bumps(times, corrections, 1.5, 1.0);
  EXPECT_EQ(plan.status, AmplitudeStatus::singular);
  EXPECT_NE(plan.reason.find("singular"), std::string::npos) << plan.reason;
  EXPECT_TRUE(plan.bumps.empty());
  EXPECT_EQ(to_string(plan.status), "singular");
  // The same windows given directly to the solver.
  const std::vector<BumpModifier> bumps = {{Vector3d::Zero(), 2.0, 1.0, 3.0},
                                           {Vector3d::Zero(), 2.0, 1.0, 3.0}};
  const std::vector<dyntraj::WaypointCorrection> constraints = {{2.0, Vector3d(1, 0, 0)},
                                                                {2.0, Vector3d(0, 1, 0)}};
  EXPECT_EQ(dyntraj::solve_bump_amplitudes(bumps, constraints).status, AmplitudeStatus::singular);
  // A fixed (unmoved) waypoint that close is kept by a very sharp compensator instead: solvable.
  corrections[2] = Vector3d::Zero();
  const auto sharp = dyntraj::plan_waypoint_bumps(times, corrections, 1.5, 1.0);
  EXPECT_EQ(sharp.status, AmplitudeStatus::solved) << sharp.reason;
}

TEST(BumpAmplitudes, BadInputThrowsNamingTheField) {
  const std::vector<double> times = {1.0, 2.0};
  const std::vector<Vector3d> corrections = {Vector3d::Zero(), Vector3d(std::nan(""), 0, 0)};
  EXPECT_THROW((void)dyntraj::plan_waypoint_bumps(times, corrections, 0.5), InvalidInput);
  try {
    (void)dyntraj::plan_waypoint_bumps(times, corrections, 0.5);
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("corrections[1]"), std::string::npos) << e.what();
  }
  const std::vector<Vector3d> passed = {Vector3d(1, 0, 0), Vector3d::Zero()};
  EXPECT_THROW((void)dyntraj::plan_waypoint_bumps(times, passed, 1.5), InvalidInput);
  const std::vector<Vector3d> one = {Vector3d::Zero()};
  EXPECT_THROW((void)dyntraj::plan_waypoint_bumps(times, one, 0.5), InvalidInput);
  const std::vector<double> unordered = {2.0, 1.0};
  const std::vector<Vector3d> two(2, Vector3d::Zero());
  EXPECT_THROW((void)dyntraj::plan_waypoint_bumps(unordered, two, 0.5), InvalidInput);
  const std::vector<BumpModifier> bumps(2);
  const std::vector<dyntraj::WaypointCorrection> constraints(1);
  EXPECT_THROW((void)dyntraj::solve_bump_amplitudes(bumps, constraints), InvalidInput);
}

// ---------------------------------------------------------------------------------------------
// Exact peaks

// The composed piecewise polynomial equals base + bumps evaluated directly, derivatives 0..4.
TEST(ComposeWithBumps, MatchesDirectEvaluation) {
  std::mt19937 rng(400);
  for (int trial = 0; trial < 200; ++trial) {
    const Course course = random_course(rng, 6);
    BumpModifierSet set;
    std::vector<BumpModifier> added;
    std::uniform_real_distribution<double> where(0.0, course.base.duration());
    for (int i = 0; i < 6; ++i) {
      BumpModifier b;
      b.mu = where(rng);
      b.start = b.mu - log_uniform(rng, 0.05, 2.0);
      b.end = b.mu + log_uniform(rng, 0.05, 3.0);
      b.amplitude = random_vector(rng, 1.0);
      if (i % 2 == 0)
        set.add(b);
      else
        added.push_back(b);
    }
    const double t0 = where(rng) * 0.5, t1 = course.base.duration() + 1.0;
    const PiecewisePolynomial f =
        dyntraj::compose_with_bumps(course.base, set.modifiers(), added, t0, t1);
    BumpModifierSet all = set;
    for (const BumpModifier& b : added) all.add(b);
    std::uniform_real_distribution<double> inside(t0, t1);
    for (int sample = 0; sample < 100; ++sample) {
      const double t = inside(rng);
      const State direct = sum_states(course.base.evaluate(t), all.evaluate(t));
      const State composed = f.evaluate(t - t0);
      // Rounding is relative to the terms summed: the shape's Taylor coefficients (monomials up
      // to 1.2e5, alternating) cancel, so each bump counts with its own size |A|/w^k, and the
      // degree-13 shape loses about one digit more than the degree-9 one did (1e-7, was 1e-8).
      for (int k = 0; k < 5; ++k) {
        double terms = 1.0 + direct.derivative(k).norm();
        for (const BumpModifier& b : all.modifiers())
          if (t > b.start && t < b.end)
            terms += b.amplitude.norm() / std::pow(std::min(b.width_before(), b.width_after()), k);
        EXPECT_LE((composed.derivative(k) - direct.derivative(k)).norm(), 1e-7 * terms)
            << "trial " << trial << " order " << k << " t " << t;
      }
    }
  }
}

// Exact: F reaches the reported value at the reported time, and no sample exceeds it.
TEST(PeakNorms, ExactAgainstDenseSampling) {
  std::mt19937 rng(401);
  for (int trial = 0; trial < 200; ++trial) {
    const Course course = random_course(rng, 6);
    std::vector<BumpModifier> added;
    std::uniform_real_distribution<double> where(0.5, course.base.duration() - 0.5);
    for (int i = 0; i < 3; ++i) {
      BumpModifier b;
      b.mu = where(rng);
      b.start = b.mu - log_uniform(rng, 0.1, 1.5);
      b.end = b.mu + log_uniform(rng, 0.1, 2.0);
      b.amplitude = random_vector(rng, 1.0);
      added.push_back(b);
    }
    const double t0 = 0.3, t1 = course.base.duration() - 0.3;
    const dyntraj::BumpPeaks peaks = dyntraj::peak_norms(course.base, {}, added, t0, t1, true);
    BumpModifierSet set;
    for (const BumpModifier& b : added) set.add(b);
    const auto f = [&](double t) { return sum_states(course.base.evaluate(t), set.evaluate(t)); };
    const std::array<dyntraj::NormMaximum, 3> reported = {peaks.speed, peaks.acceleration,
                                                          *peaks.jerk};
    for (int k = 1; k <= 3; ++k) {
      const auto& r = reported[k - 1];
      // 1e-8: the composition rounds the degree-13 shape's alternating monomial coefficients
      // (up to 1.2e5) to ~3e-9 relative (1e-9 sufficed for the degree-9 smoothstep).
      EXPECT_NEAR(f(r.time).derivative(k).norm(), r.value, 1e-8 * (1.0 + r.value)) << "order " << k;
      double sampled = 0.0;
      for (int i = 0; i <= 20000; ++i)
        sampled = std::max(sampled, f(t0 + (t1 - t0) * i / 20000.0).derivative(k).norm());
      EXPECT_LE(sampled, r.value * (1 + 1e-8) + 1e-12) << "trial " << trial << " order " << k;
      // The grid (0.4 ms) misses a sharp peak by a little; it must not miss a different, higher
      // one.
      EXPECT_GE(sampled, r.value * (1 - 2e-2)) << "trial " << trial << " order " << k;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Limit policies

struct PolicyCounts {
  int within = 0, widened = 0, reshaped = 0, scaled = 0, rejected = 0;
};

/// Max of ‖v‖, ‖a‖ of base + set over [t0, t1] by dense sampling (independent of the exact path).
std::array<double, 2> sampled_peaks(const Course& course, const BumpModifierSet& set, double t0,
                                    double t1) {
  std::array<double, 2> peak = {0.0, 0.0};
  for (int i = 0; i <= 3000; ++i) {
    const double t = t0 + (t1 - t0) * i / 3000.0;
    const State s = sum_states(course.base.evaluate(t), set.evaluate(t));
    peak[0] = std::max(peak[0], s.velocity.norm());
    peak[1] = std::max(peak[1], s.acceleration.norm());
  }
  return peak;
}

// 240 seeded random moves of a waypoint 0.1 .. 1.5 s ahead by up to 1.5 m with limits just above
// the base trajectory's own peaks, half of them on top of an earlier (overlapping) move: every
// outcome occurs, accepted bumps respect the limits (exact and sampled), the waypoints are hit
// (exactly, or the moved one missed by the reported residual when scaled), a rejection gives a
// reason and is justified (the plan as asked does exceed the limits).
TEST(LimitAwareBumps, RespectLimitsOrSayWhy) {
  std::mt19937 rng(500);
  PolicyCounts counts;
  for (int trial = 0; trial < 240; ++trial) {
    const Course course = random_course(rng, 7);
    const std::vector<double>& times = course.times;
    std::uniform_real_distribution<double> lead(0.1, 1.5), headroom(1.05, 2.0), move(0.1, 1.5);
    const int moved = 2 + static_cast<int>(rng() % 4);
    const double t_mod = times[moved] - lead(rng);
    BumpModifierSet existing;
    if (trial % 2 ==
        1) {  // an earlier move of the same or the next waypoint, decided 0.3 s before t_mod
      std::vector<Vector3d> earlier(times.size(), Vector3d::Zero());
      earlier[std::min<std::size_t>(moved + rng() % 2, times.size() - 1)] = random_vector(rng, 0.3);
      const auto plan = dyntraj::plan_waypoint_bumps(times, earlier, t_mod - 0.3);
      ASSERT_EQ(plan.status, AmplitudeStatus::solved);
      for (const BumpModifier& b : plan.bumps) existing.add(b);
    }
    const auto f = [&](double t) {
      return sum_states(course.base.evaluate(t), existing.evaluate(t));
    };
    BumpLimitOptions options;
    const double v0 = dyntraj::max_norm(course.base, 1).value,
                 a0 = dyntraj::max_norm(course.base, 2).value;
    options.limits = {.velocity = v0 * headroom(rng), .acceleration = a0 * headroom(rng)};
    options.margin = 0.02;
    options.max_width_after = 6.0;
    options.allow_widening = trial % 5 != 0;
    options.allow_scaling = trial % 7 != 0;
    options.allow_reshaping = trial % 3 != 0;
    std::vector<Vector3d> corrections(times.size(), Vector3d::Zero());
    const Vector3d target =
        f(times[moved]).position + random_vector(rng, 1.0).normalized() * move(rng);
    corrections[moved] = target - f(times[moved]).position;
    const auto result = dyntraj::limit_aware_bumps(course.base, existing.modifiers(), times,
                                                   corrections, t_mod, 0.0, options);
    const std::string where =
        "trial " + std::to_string(trial) + " outcome " + std::string(to_string(result.outcome));
    BumpModifierSet set = existing;
    for (const BumpModifier& b : result.bumps) set.add(b);
    const double aim = 1.0 - options.margin;
    switch (result.outcome) {
      case LimitOutcome::within_limits:
        ++counts.within;
        break;
      case LimitOutcome::widened:
        ++counts.widened;
        break;
      case LimitOutcome::reshaped:
        ++counts.reshaped;
        break;
      case LimitOutcome::scaled:
        ++counts.scaled;
        break;
      case LimitOutcome::rejected:
        ++counts.rejected;
        break;
    }
    if (result.outcome == LimitOutcome::rejected) {
      EXPECT_TRUE(result.bumps.empty()) << where;
      EXPECT_FALSE(result.reason.empty()) << where;
      const auto plan = dyntraj::plan_waypoint_bumps(times, corrections, t_mod);
      if (plan.status != AmplitudeStatus::solved) continue;
      BumpModifierSet asked = existing;
      for (const BumpModifier& b : plan.bumps) asked.add(b);
      double end = t_mod;
      for (const BumpModifier& b : plan.bumps) end = std::max(end, b.end);
      const auto peak = sampled_peaks(course, asked, t_mod, end);
      EXPECT_GT(std::max(peak[0] / options.limits.velocity, peak[1] / options.limits.acceleration),
                aim * (1 - 1e-3))
          << where;
      EXPECT_NE(result.reason.find("limits"), std::string::npos) << where << ": " << result.reason;
      continue;
    }
    EXPECT_TRUE(result.reason.empty()) << where;
    ASSERT_FALSE(result.bumps.empty()) << where;
    EXPECT_LE(result.peaks.speed.value, aim * options.limits.velocity * (1 + 1e-12)) << where;
    EXPECT_LE(result.peaks.acceleration.value, aim * options.limits.acceleration * (1 + 1e-12))
        << where;
    const auto peak = sampled_peaks(course, set, t_mod, result.window_end);
    EXPECT_LE(peak[0], aim * options.limits.velocity * (1 + 1e-9)) << where;
    EXPECT_LE(peak[1], aim * options.limits.acceleration * (1 + 1e-9)) << where;
    if (result.outcome == LimitOutcome::widened) {
      EXPECT_TRUE(options.allow_widening);
      EXPECT_GT(result.width_after, times[moved] - t_mod) << where;
      EXPECT_LE(result.width_after, options.max_width_after) << where;
    }
    if (result.outcome == LimitOutcome::reshaped) {
      EXPECT_TRUE(options.allow_reshaping);
      EXPECT_GE(result.peak_delay, 0.0) << where;
      EXPECT_TRUE(result.peak_delay > 0.0 || result.width_after < times[moved] - t_mod) << where;
    }
    if (result.outcome == LimitOutcome::scaled) {
      EXPECT_TRUE(options.allow_scaling);
      EXPECT_GT(result.amplitude_scale, 0.0);
      EXPECT_LT(result.amplitude_scale, 1.0);
    }
    for (std::size_t j = 0; j < times.size(); ++j) {
      if (!(times[j] > t_mod)) continue;
      const Vector3d wanted = f(times[j]).position + corrections[j];
      const double miss =
          (course.base.evaluate(times[j]).position + set.evaluate(times[j]).position - wanted)
              .norm();
      const double expected = static_cast<int>(j) == moved ? result.residual_miss : 0.0;
      EXPECT_NEAR(miss, expected, 1e-9) << where << " waypoint " << j;
    }
  }
  EXPECT_GT(counts.within, 0);
  EXPECT_GT(counts.widened, 0);
  EXPECT_GT(counts.reshaped, 0);
  EXPECT_GT(counts.scaled, 0);
  EXPECT_GT(counts.rejected, 0);
  RecordProperty("within", counts.within);
  RecordProperty("widened", counts.widened);
  RecordProperty("reshaped", counts.reshaped);
  RecordProperty("scaled", counts.scaled);
  RecordProperty("rejected", counts.rejected);
}

// Straight flight at 1 m/s along x, waypoints every second; waypoint 5 pulled back 0.5 m, decided
// 1 s before. Before µ the bump slows the vehicle, after µ it speeds it up by up to 2.145·0.5/w_a:
// symmetric (w_a = 1 s) that is 2.07 m/s, over the 1.9 m/s limit, so the window after µ must
// widen. Waypoint 6 then lies inside it and is kept by a compensator that must undo most of the
// move within 1 s, so the peak speed is not monotone in w_a (measured 1.914 / 1.877 / 1.847 /
// 1.764 / 1.796 / 1.895 m/s at w_a = 1.2 / 1.3 / 1.4 / 1.7 / 2 / 2.5 s): the smallest sufficient
// width is ≈ 1.35 s.
TEST(LimitAwareBumps, WidensTheWindowAfterMuWhenThatSide) {
  const PiecewisePolynomial base({30.0}, 2, {0.0, 1.0, 0.0, 0.0, 0.0, 0.0});
  std::vector<double> times;
  for (int i = 1; i <= 9; ++i) times.push_back(i);
  std::vector<Vector3d> corrections(times.size(), Vector3d::Zero());
  corrections[4] = Vector3d(-0.5, 0.0, 0.0);  // waypoint at t = 5
  BumpLimitOptions options;
  options.limits = {.velocity = 1.9, .acceleration = 100.0};
  options.margin = 0.02;
  const auto result = dyntraj::limit_aware_bumps(base, {}, times, corrections, 4.0, 0.0, options);
  ASSERT_EQ(result.outcome, LimitOutcome::widened) << result.reason;
  EXPECT_GT(result.width_after, 1.3);
  EXPECT_LT(result.width_after, 1.4);
  EXPECT_EQ(result.bumps.size(), 2u);  // the move and waypoint 6's compensator
  EXPECT_LE(result.peaks.speed.value, 0.98 * 1.9 * (1 + 1e-12));
  EXPECT_GT(result.peaks.speed.value, 0.99 * 0.98 * 1.9);  // the smallest width: at the limit
  BumpModifierSet set;
  for (const BumpModifier& b : result.bumps) set.add(b);
  for (std::size_t j = 0; j < times.size(); ++j)
    EXPECT_LE((set.evaluate(times[j]).position - corrections[j]).norm(), 1e-9) << "waypoint " << j;
  // Without widening or reshaping it scales instead, and says by how much it misses.
  options.allow_widening = false;
  options.allow_reshaping = false;
  const auto scaled = dyntraj::limit_aware_bumps(base, {}, times, corrections, 4.0, 0.0, options);
  ASSERT_EQ(scaled.outcome, LimitOutcome::scaled);
  EXPECT_NEAR(scaled.residual_miss, 0.5 * (1.0 - scaled.amplitude_scale), 1e-12);
  EXPECT_GT(scaled.residual_miss, 0.05);
  options.allow_scaling = false;
  const auto rejected = dyntraj::limit_aware_bumps(base, {}, times, corrections, 4.0, 0.0, options);
  EXPECT_EQ(rejected.outcome, LimitOutcome::rejected);
  EXPECT_NE(rejected.reason.find("speed"), std::string::npos) << rejected.reason;
}

// Already over the limits without any modifier: rejected, and the reason says so.
TEST(LimitAwareBumps, RejectsWhenTheTrajectoryIsAlreadyOverTheLimits) {
  std::mt19937 rng(501);
  const Course course = random_course(rng, 6);
  BumpLimitOptions options;
  options.limits = {.velocity = 0.5 * dyntraj::max_norm(course.base, 1).value, .acceleration = 1e3};
  std::vector<Vector3d> corrections(course.times.size(), Vector3d::Zero());
  corrections[3] = Vector3d(0.01, 0.0, 0.0);
  const double t_mod = 0.5 * (course.times[2] + course.times[3]);
  // The window must include the base's speed peak: make it cover the whole course.
  const auto result =
      dyntraj::limit_aware_bumps(course.base, {}, course.times, corrections, t_mod, 0.0, options);
  if (dyntraj::max_norm(course.base, 1, t_mod, result.window_end).value > options.limits.velocity) {
    EXPECT_EQ(result.outcome, LimitOutcome::rejected);
    EXPECT_NE(result.reason.find("already exceeded"), std::string::npos) << result.reason;
  }
  EXPECT_THROW((void)dyntraj::limit_aware_bumps(course.base, {}, course.times, corrections, t_mod,
                                                0.0, BumpLimitOptions{}),
               InvalidInput);
}

// A small move with generous limits is accepted as planned: one bump equal to from_modification's.
TEST(LimitAwareBumps, SmallMoveWithinLimitsIsTheSingleBump) {
  std::mt19937 rng(502);
  const Course course = random_course(rng, 6);
  BumpLimitOptions options;
  options.limits = {.velocity = 100.0, .acceleration = 1000.0};
  std::vector<Vector3d> corrections(course.times.size(), Vector3d::Zero());
  corrections[3] = Vector3d(0.05, -0.02, 0.01);
  const double t_mod = course.times[3] - 0.3;
  ASSERT_GT(t_mod, course.times[2]);
  const auto result =
      dyntraj::limit_aware_bumps(course.base, {}, course.times, corrections, t_mod, 0.0, options);
  ASSERT_EQ(result.outcome, LimitOutcome::within_limits);
  ASSERT_EQ(result.bumps.size(), 1u);
  const BumpModifier single =
      BumpModifier::from_modification(Vector3d::Zero(), corrections[3], course.times[3], t_mod);
  EXPECT_EQ(result.bumps[0].mu, single.mu);
  EXPECT_EQ(result.bumps[0].start, single.start);
  EXPECT_EQ(result.bumps[0].end, single.end);
  EXPECT_LE((result.bumps[0].amplitude - single.amplitude).norm(), 1e-15);
}

}  // namespace
