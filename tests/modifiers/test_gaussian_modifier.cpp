// Local Gaussian Modifiers: closed-form values, Hermite derivatives against finite differences,
// the paper's construction rule, and GaussianModifierSet's windowed sum against the brute-force
// sum.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <ostream>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "allocation_counter.hpp"
#include "dyntraj/dyntraj.hpp"
#include "modifier_fixtures.hpp"

using dyntraj_test::g_allocations;

namespace {

using dyntraj::GaussianModifier;
using dyntraj::GaussianModifierSet;
using dyntraj::InvalidInput;
using dyntraj::State;
using Eigen::Vector3d;

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kW = GaussianModifier::kWindowSigmas;

using dyntraj::test::log_uniform;
using dyntraj::test::random_vector;

GaussianModifier random_modifier(std::mt19937& rng, double sigma_lo, double sigma_hi) {
  std::uniform_real_distribution<double> mu(0.0, 30.0);
  GaussianModifier m;
  m.amplitude = random_vector(rng, 2.0);
  m.mu = mu(rng);
  m.sigma = log_uniform(rng, sigma_lo, sigma_hi);
  return m;
}

/// Σ m.evaluate(t) over every modifier, untruncated: the oracle for GaussianModifierSet.
State brute_force_sum(const std::vector<GaussianModifier>& modifiers, double t) {
  State sum;
  for (const GaussianModifier& m : modifiers) {
    const State s = m.evaluate(t);
    for (int k = 0; k < 5; ++k) sum.derivative(k) += s.derivative(k);
  }
  return sum;
}

/// A 3-segment cubic with seeded random coefficients: a simple base trajectory P(t).
dyntraj::PiecewisePolynomial random_base(std::mt19937& rng) {
  std::uniform_real_distribution<double> c(-3.0, 3.0);
  std::vector<double> coefficients(3 * 3 * 4);
  for (double& v : coefficients) v = c(rng);
  return dyntraj::PiecewisePolynomial({2.0, 3.0, 4.0}, 4, coefficients);
}

TEST(GaussianModifier, ValueAtMuIsAmplitudeExactly) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 1000; ++trial) {
    const GaussianModifier m = random_modifier(rng, 1e-3, 10.0);
    const State s = m.evaluate(m.mu);
    EXPECT_EQ(s.position, m.amplitude);
    EXPECT_EQ(s.velocity, Vector3d::Zero());
    EXPECT_EQ(s.jerk, Vector3d::Zero());
  }
}

// He_2(0) = −1: the −1/σ² term the paper's code dropped. Snap at µ is He_4(0) = 3 → 3A/σ⁴.
TEST(GaussianModifier, AccelerationAtMuIsMinusAmplitudeOverSigmaSquared) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 1000; ++trial) {
    const GaussianModifier m = random_modifier(rng, 1e-3, 10.0);
    const State s = m.evaluate(m.mu);
    const Vector3d expected_acceleration = -m.amplitude / (m.sigma * m.sigma);
    const Vector3d expected_snap = 3.0 * m.amplitude / std::pow(m.sigma, 4);
    EXPECT_LE((s.acceleration - expected_acceleration).norm(),
              8 * kEps * expected_acceleration.norm());
    EXPECT_LE((s.snap - expected_snap).norm(), 16 * kEps * expected_snap.norm());
  }
}

TEST(GaussianModifier, ValueAtModificationTimeBelowPointThreePercent) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> lead(1e-3, 5.0);
  const double expected_ratio = std::exp(-0.5 * 3.5 * 3.5);  // e^−6.125 ≈ 0.22 %
  for (int trial = 0; trial < 1000; ++trial) {
    const double t_w = 10.0;
    const double t_mod = t_w + (trial % 2 == 0 ? -lead(rng) : lead(rng));
    const GaussianModifier m = GaussianModifier::from_modification(
        random_vector(rng, 2.0), random_vector(rng, 2.0), t_w, t_mod);
    const double ratio = m.evaluate(t_mod).position.norm() / m.amplitude.norm();
    EXPECT_LT(ratio, 0.003);
    EXPECT_NEAR(ratio, expected_ratio, 1e-12);
  }
}

// Derivative k against the central difference of derivative k − 1, step 1e-4·σ. Truncation error
// ≤ h²/6·max|He_{k+2}| ≈ 3e-8 and rounding ≈ 1e-11, both relative to |A|/σ^k.
TEST(GaussianModifier, DerivativesMatchCentralFiniteDifferences) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> offset(-6.0, 6.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const GaussianModifier m = random_modifier(rng, 1e-2, 5.0);
    const double t = m.mu + offset(rng) * m.sigma;
    const double h = 1e-4 * m.sigma;
    const State plus = m.evaluate(t + h);
    const State minus = m.evaluate(t - h);
    const State s = m.evaluate(t);
    for (int k = 1; k <= 4; ++k) {
      const Vector3d difference = (plus.derivative(k - 1) - minus.derivative(k - 1)) / (2 * h);
      const double scale = m.amplitude.norm() / std::pow(m.sigma, k);
      EXPECT_LE((s.derivative(k) - difference).norm(), 1e-6 * scale)
          << "order " << k << " sigma " << m.sigma << " x " << (t - m.mu) / m.sigma;
    }
  }
}

// Outside the window every derivative is below 1e-12·|A|/σ^k; just inside (8.4σ) snap is not, so
// the window is no wider than it must be.
TEST(GaussianModifier, NeglectedPartOutsideWindowBelowTolerance) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> beyond(0.0, 20.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const GaussianModifier m = random_modifier(rng, 1e-3, 10.0);
    const double x = (trial < 2 ? 0.0 : beyond(rng)) + kW;
    for (const double t : {m.mu + x * m.sigma, m.mu - x * m.sigma}) {
      const State s = m.evaluate(t);
      for (int k = 0; k <= 4; ++k)
        EXPECT_LT(s.derivative(k).norm() * std::pow(m.sigma, k), 1e-12 * m.amplitude.norm())
            << "order " << k << " x " << x;
    }
    const State inside = m.evaluate(m.mu + 8.4 * m.sigma);
    EXPECT_GT(inside.snap.norm() * std::pow(m.sigma, 4), 1e-12 * m.amplitude.norm());
  }
  const GaussianModifier m{Vector3d(1.0, -2.0, 0.5), 3.0, 0.25};
  EXPECT_DOUBLE_EQ(m.window_start(), 3.0 - kW * 0.25);
  EXPECT_DOUBLE_EQ(m.window_end(), 3.0 + kW * 0.25);
}

// A random sequence of modifications of one waypoint (several stacked on it, plus modifiers of
// neighbouring waypoints that leak into it): after each, base + all modifiers hits w̃ at t_w.
TEST(GaussianModifier, FromModificationStackedHitsNewPositionAtWaypointTime) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> lead(0.05, 2.0);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> count(1, 12);
  for (int trial = 0; trial < 300; ++trial) {
    const bool constant_base = trial % 3 == 0;
    const dyntraj::PiecewisePolynomial base = random_base(rng);
    const Vector3d constant = random_vector(rng, 5.0);
    auto base_position = [&](double t) -> Vector3d {
      return constant_base ? constant : base.evaluate(t).position;
    };
    const std::vector<double> waypoint_times = {1.5, 3.0, 4.3, 6.0, 8.0};
    const double t_w = waypoint_times[2];
    GaussianModifierSet set;
    const int modifications = count(rng);
    for (int j = 0; j < modifications; ++j) {
      // Mostly the tracked waypoint, sometimes a neighbour whose modifier overlaps it.
      const double waypoint = unit(rng) < 0.7 ? t_w : waypoint_times[rng() % waypoint_times.size()];
      const double t_mod = waypoint - lead(rng);
      const Vector3d current = base_position(waypoint) + set.evaluate(waypoint).position;
      const Vector3d target = current + random_vector(rng, 1.5);
      set.add(GaussianModifier::from_modification(current, target, waypoint, t_mod));
      const Vector3d reached = base_position(waypoint) + set.evaluate(waypoint).position;
      EXPECT_LE((reached - target).norm(), 1e-12 * std::max(1.0, target.norm()))
          << "trial " << trial << " step " << j;
    }
  }
}

struct SetCase {
  int size;
  unsigned seed;
};
void PrintTo(const SetCase& c, std::ostream* os) { *os << "size " << c.size << " seed " << c.seed; }

class ModifierSetMatchesBruteForce : public testing::TestWithParam<SetCase> {};

// Windowed sum vs the full sum: the difference is the truncated tails (each < 1e-12·|A|/σ^k) plus
// rounding. σ spans 1e-3 .. 10 s so windows range from 0.017 s to 170 s.
TEST_P(ModifierSetMatchesBruteForce, AtRandomTimes) {
  const SetCase c = GetParam();
  std::mt19937 rng(c.seed);
  std::vector<GaussianModifier> modifiers;
  GaussianModifierSet set;
  for (int i = 0; i < c.size; ++i) {
    modifiers.push_back(random_modifier(rng, 1e-3, 10.0));
    set.add(modifiers.back());
  }
  ASSERT_EQ(set.size(), modifiers.size());
  for (std::size_t i = 1; i < set.size(); ++i)
    EXPECT_LE(set.modifiers()[i - 1].switch_on_time(), set.modifiers()[i].switch_on_time());
  double tolerance[5] = {};
  for (const GaussianModifier& m : modifiers)
    for (int k = 0; k < 5; ++k) tolerance[k] += m.amplitude.norm() / std::pow(m.sigma, k);
  std::uniform_real_distribution<double> anywhere(-60.0, 90.0);
  std::uniform_real_distribution<double> near(-10.0, 10.0);
  for (int sample = 0; sample < 400; ++sample) {
    // Half the times near a random modifier's window, so window edges are hit.
    const GaussianModifier& pick = modifiers[rng() % modifiers.size()];
    const double t = sample % 2 == 0 ? anywhere(rng) : pick.mu + near(rng) * pick.sigma;
    const State fast = set.evaluate(t);
    const State slow = brute_force_sum(modifiers, t);
    for (int k = 0; k < 5; ++k) {
      ASSERT_TRUE(fast.derivative(k).allFinite());
      // 1e-12 per truncated tail, plus summation rounding (at most a few ulps of the sum of terms).
      EXPECT_LE((fast.derivative(k) - slow.derivative(k)).norm(),
                (1e-12 + 64 * kEps) * tolerance[k])
          << "order " << k << " t " << t;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, ModifierSetMatchesBruteForce,
                         testing::Values(SetCase{1, 11}, SetCase{2, 12}, SetCase{8, 13},
                                         SetCase{33, 14}, SetCase{64, 15}, SetCase{200, 16},
                                         SetCase{512, 17}, SetCase{512, 18}));

TEST(GaussianModifierSet, EmptyAndNonFiniteTimesGiveZero) {
  GaussianModifierSet set;
  EXPECT_TRUE(set.empty());
  EXPECT_EQ(set.evaluate(1.0).position, Vector3d::Zero());
  set.add(GaussianModifier{Vector3d(1.0, 2.0, 3.0), 1.0, 0.5});
  EXPECT_FALSE(set.empty());
  EXPECT_EQ(set.evaluate(1.0).position, Vector3d(1.0, 2.0, 3.0));
  for (const double t : {std::nan(""), std::numeric_limits<double>::infinity(),
                         -std::numeric_limits<double>::infinity()}) {
    const State s = set.evaluate(t);
    for (int k = 0; k < 5; ++k) EXPECT_EQ(s.derivative(k), Vector3d::Zero());
  }
  set.clear();
  EXPECT_TRUE(set.empty());
}

// The extremes add() accepts still evaluate to finite values everywhere.
TEST(GaussianModifierSet, ExtremeValidModifiersStayFinite) {
  GaussianModifierSet set;
  // |A|/σ⁴ = 1e99, just inside the limit; t near µ = 0 so that x spans the whole window.
  for (int i = 0; i < 512; ++i) set.add(GaussianModifier{Vector3d(1e3, -1e3, 1e3), 0.0, 1e-24});
  set.add(GaussianModifier{Vector3d(1e100, 0.0, -1e100), 1.0, 1.0});
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> near(-9e-24, 9e-24);
  for (int sample = 0; sample < 200; ++sample) {
    const State s = set.evaluate(near(rng));
    for (int k = 0; k < 5; ++k) EXPECT_TRUE(s.derivative(k).allFinite());
  }
  const State at_mu = set.evaluate(0.0);
  for (int k = 0; k < 5; ++k) EXPECT_TRUE(at_mu.derivative(k).allFinite());
}

TEST(GaussianModifierSet, RemoveExpiredKeepsLaterEvaluationUnchanged) {
  std::mt19937 rng(20);
  std::uniform_real_distribution<double> cut(-5.0, 40.0);
  std::uniform_real_distribution<double> later(0.0, 40.0);
  for (int trial = 0; trial < 50; ++trial) {
    GaussianModifierSet set;
    for (int i = 0; i < 200; ++i) set.add(random_modifier(rng, 1e-3, 3.0));
    const double t_remove = cut(rng);
    GaussianModifierSet pruned = set;
    pruned.remove_expired(t_remove);
    std::size_t alive = 0;
    for (const GaussianModifier& m : set.modifiers()) alive += m.window_end() >= t_remove ? 1 : 0;
    EXPECT_EQ(pruned.size(), alive);
    for (const GaussianModifier& m : pruned.modifiers()) EXPECT_GE(m.window_end(), t_remove);
    for (int sample = 0; sample < 100; ++sample) {
      const double t = t_remove + (sample == 0 ? 0.0 : later(rng));
      const State a = set.evaluate(t);
      const State b = pruned.evaluate(t);
      for (int k = 0; k < 5; ++k) EXPECT_EQ(a.derivative(k), b.derivative(k)) << "t " << t;
    }
  }
}

TEST(GaussianModifierSet, AddIntoReservedStorageDoesNotAllocate) {
  std::mt19937 rng(22);
  std::vector<GaussianModifier> modifiers;
  for (int i = 0; i < 256; ++i) modifiers.push_back(random_modifier(rng, 1e-3, 10.0));
  GaussianModifierSet set;
  set.reserve(modifiers.size());
  const long before = g_allocations.load();
  for (const GaussianModifier& m : modifiers) set.add(m);
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_EQ(set.size(), modifiers.size());
}

TEST(GaussianModifierSet, EvaluateDoesNotAllocate) {
  std::mt19937 rng(21);
  GaussianModifierSet set;
  for (int i = 0; i < 512; ++i) set.add(random_modifier(rng, 1e-3, 10.0));
  std::uniform_real_distribution<double> time(-10.0, 40.0);
  std::vector<double> times(1000);
  for (double& t : times) t = time(rng);
  Vector3d checksum = Vector3d::Zero();
  const long before = g_allocations.load();
  for (const double t : times) checksum += set.evaluate(t).snap;
  const long after = g_allocations.load();
  EXPECT_EQ(after, before);
  EXPECT_TRUE(checksum.allFinite());
}

/// What GaussianModifierSet must return, bit for bit: modifiers() in window-start order (ties in
/// insertion order, i.e. a stable sort of the adds) and, at t, Σ m.evaluate(t) in that order over
/// the modifiers whose window contains t.
std::vector<GaussianModifier> stably_sorted(std::vector<GaussianModifier> modifiers) {
  std::stable_sort(modifiers.begin(), modifiers.end(),
                   [](const GaussianModifier& a, const GaussianModifier& b) {
                     return a.switch_on_time() < b.switch_on_time();
                   });
  return modifiers;
}

State windowed_sum_in_order(const std::vector<GaussianModifier>& sorted, double t) {
  State sum;
  for (const GaussianModifier& m : sorted) {
    if (!(m.window_start() <= t && t <= m.window_end())) continue;
    const State s = m.evaluate(t);
    for (int k = 0; k < 5; ++k) sum.derivative(k) += s.derivative(k);
  }
  return sum;
}

void expect_same_modifiers(const std::vector<GaussianModifier>& actual,
                           const std::vector<GaussianModifier>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < actual.size(); ++i) {
    EXPECT_EQ(actual[i].amplitude, expected[i].amplitude) << "index " << i;
    EXPECT_EQ(actual[i].mu, expected[i].mu) << "index " << i;
    EXPECT_EQ(actual[i].sigma, expected[i].sigma) << "index " << i;
  }
}

// Random order (long insertion shifts) and arrival order (short ones), with repeated windows so
// that ties occur: the packed, sorted storage gives back the modifiers exactly and sums exactly
// what the plain loop over them sums.
TEST(GaussianModifierSet, EqualsTheStableSortAndItsWindowedSumExactly) {
  std::mt19937 rng(23);
  for (const bool time_ordered : {false, true}) {
    std::vector<GaussianModifier> added;
    for (int i = 0; i < 300; ++i) {
      if (i % 5 == 4) {
        GaussianModifier repeat = added[rng() % added.size()];  // same window, new amplitude
        repeat.amplitude = random_vector(rng, 2.0);
        added.push_back(repeat);
      } else {
        added.push_back(random_modifier(rng, 1e-2, 1.0));
      }
    }
    if (time_ordered)
      std::stable_sort(added.begin(), added.end(),
                       [](const GaussianModifier& a, const GaussianModifier& b) {
                         return a.switch_on_time() < b.switch_on_time();
                       });
    GaussianModifierSet set;
    for (const GaussianModifier& m : added) set.add(m);
    const std::vector<GaussianModifier> sorted = stably_sorted(added);
    expect_same_modifiers(set.modifiers(), sorted);
    std::uniform_real_distribution<double> time(-5.0, 35.0);
    for (int sample = 0; sample < 300; ++sample) {
      // Every third time is a window edge, where inclusion is decided by one comparison.
      const GaussianModifier& pick = sorted[rng() % sorted.size()];
      const double t =
          sample % 3 == 0 ? time(rng) : (sample % 3 == 1 ? pick.window_start() : pick.window_end());
      const State fast = set.evaluate(t);
      const State slow = windowed_sum_in_order(sorted, t);
      for (int k = 0; k < 5; ++k)
        EXPECT_EQ(fast.derivative(k), slow.derivative(k)) << "order " << k << " t " << t;
    }
  }
}

TEST(GaussianModifierSet, TiesKeepInsertionOrder) {
  GaussianModifierSet set;
  // Same µ and σ, hence the same window start; a later-starting and an earlier-starting one around.
  set.add(GaussianModifier{Vector3d(1.0, 0.0, 0.0), 5.0, 0.5});
  set.add(GaussianModifier{Vector3d(9.0, 0.0, 0.0), 9.0, 0.5});
  set.add(GaussianModifier{Vector3d(2.0, 0.0, 0.0), 5.0, 0.5});
  set.add(GaussianModifier{Vector3d(0.5, 0.0, 0.0), 1.0, 0.5});
  set.add(GaussianModifier{Vector3d(3.0, 0.0, 0.0), 5.0, 0.5});
  const std::vector<GaussianModifier> m = set.modifiers();
  ASSERT_EQ(m.size(), 5u);
  const double expected_x[] = {0.5, 1.0, 2.0, 3.0, 9.0};
  for (std::size_t i = 0; i < m.size(); ++i)
    EXPECT_EQ(m[i].amplitude.x(), expected_x[i]) << "index " << i;
}

// Adding after remove_expired (which compacts in place) gives the set built from scratch.
TEST(GaussianModifierSet, AddAfterRemoveExpiredEqualsAFreshSet) {
  std::mt19937 rng(24);
  std::vector<GaussianModifier> first;
  for (int i = 0; i < 150; ++i) first.push_back(random_modifier(rng, 1e-2, 1.0));
  GaussianModifierSet set;
  for (const GaussianModifier& m : first) set.add(m);
  const double t_remove = 15.0;
  set.remove_expired(t_remove);
  std::vector<GaussianModifier> expected;
  for (const GaussianModifier& m : stably_sorted(first))
    if (m.window_end() >= t_remove) expected.push_back(m);
  std::vector<GaussianModifier> second;
  for (int i = 0; i < 150; ++i) second.push_back(random_modifier(rng, 1e-2, 1.0));
  for (const GaussianModifier& m : second) {
    set.add(m);
    expected.push_back(m);
  }
  GaussianModifierSet fresh;
  for (const GaussianModifier& m : expected) fresh.add(m);
  expect_same_modifiers(set.modifiers(), fresh.modifiers());
  for (double t = t_remove; t < 32.0; t += 0.0137) {
    const State a = set.evaluate(t);
    const State b = fresh.evaluate(t);
    for (int k = 0; k < 5; ++k) EXPECT_EQ(a.derivative(k), b.derivative(k)) << "t " << t;
  }
}

// The validation fast path sums the fields; when a valid modifier's sum overflows the full test
// must still accept it.
TEST(GaussianModifierSet, AcceptsValidModifierWhoseFieldsSumPastDoubleMax) {
  GaussianModifierSet set;
  const GaussianModifier far{Vector3d(1.0, -1.0, 1.0), 1.7e308, 1.0};
  set.add(far);
  ASSERT_EQ(set.size(), 1u);
  expect_same_modifiers(set.modifiers(), {far});
}

TEST(GaussianModifierErrors, FromModificationNamesTheField) {
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  auto message = [](auto&& call) -> std::string {
    try {
      call();
    } catch (const InvalidInput& e) {
      return e.what();
    }
    return "<no throw>";
  };
  const Vector3d ok(1.0, 2.0, 3.0);
  EXPECT_NE(message([&] {
              (void)GaussianModifier::from_modification(Vector3d(0, nan, 0), ok, 2.0, 1.0);
            }).find("current_position_at_waypoint[1]"),
            std::string::npos);
  EXPECT_NE(message([&] {
              (void)GaussianModifier::from_modification(ok, Vector3d(0, 0, inf), 2.0, 1.0);
            }).find("new_position[2]"),
            std::string::npos);
  EXPECT_NE(message([&] {
              (void)GaussianModifier::from_modification(ok, ok, nan, 1.0);
            }).find("waypoint_time"),
            std::string::npos);
  EXPECT_NE(message([&] {
              (void)GaussianModifier::from_modification(ok, ok, 2.0, -inf);
            }).find("modification_time"),
            std::string::npos);
  EXPECT_NE(message([&] {
              (void)GaussianModifier::from_modification(ok, ok, 2.0, 2.0);
            }).find("modification_time equals waypoint_time"),
            std::string::npos);
  // σ ≈ 3e-301: |A|/σ⁴ would overflow.
  EXPECT_NE(message([&] {
              (void)GaussianModifier::from_modification(ok, Vector3d::Zero(), 0.0, 1e-300);
            }).find("modification_time is too close"),
            std::string::npos);
  EXPECT_THROW((void)GaussianModifier::from_modification(ok, ok, 2.0, 2.0), std::invalid_argument);
}

TEST(GaussianModifierErrors, AddNamesTheFieldAndLeavesSetUnchanged) {
  GaussianModifierSet set;
  set.add(GaussianModifier{Vector3d(1.0, 0.0, 0.0), 1.0, 0.1});
  const double nan = std::nan("");
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::pair<GaussianModifier, std::string>> cases = {
      {{Vector3d(0.0, 0.0, nan), 1.0, 0.1}, "modifier.amplitude[2]"},
      {{Vector3d(1.0, 0.0, 0.0), inf, 0.1}, "modifier.mu"},
      {{Vector3d(1.0, 0.0, 0.0), 1.0, 0.0}, "modifier.sigma"},
      {{Vector3d(1.0, 0.0, 0.0), 1.0, -0.1}, "modifier.sigma"},
      {{Vector3d(1.0, 0.0, 0.0), 1.0, nan}, "modifier.sigma"},
      {{Vector3d(1.0, 0.0, 0.0), 1.0, 1e-40}, "modifier.sigma"},
      {{Vector3d(1.0, 0.0, 0.0), 1e308, 1e307}, "modifier.mu"},
  };
  for (const auto& [modifier, field] : cases) {
    try {
      set.add(modifier);
      ADD_FAILURE() << "no throw for " << field;
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
    EXPECT_EQ(set.size(), 1u);
  }
}

// add() first tries a division-free test that must never accept what the full test rejects. Near
// its edges (σ about 1e-20, |A| about 1e100·σ⁴, |A| about 1e100, huge µ and σ) add must accept
// exactly what detail::check_modifier_fields accepts.
TEST(GaussianModifierSet, QuickValidationAcceptsExactlyWhatTheFullCheckAccepts) {
  std::mt19937 rng(27);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_real_distribution<double> wobble(-1e-11, 1e-11);
  int accepted = 0, rejected = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    GaussianModifier m;
    const int kind = trial % 4;
    const double sigma = kind == 0   ? 1e-20 * std::exp(4.0 * (unit(rng) - 0.5))
                         : kind == 1 ? std::exp(-40.0 * unit(rng))
                         : kind == 2 ? std::exp(40.0 * unit(rng))
                                     : 1e300 * std::exp(2.0 * (unit(rng) - 0.5));
    m.sigma = sigma;
    const double bound = 1e100 * std::min(1.0, std::pow(sigma, 4));
    m.amplitude = Vector3d(0.1, -0.2, 0.3) * unit(rng);
    m.amplitude[trial % 3] = (trial % 2 == 0 ? 1.0 : -1.0) * bound * (1.0 + wobble(rng));
    m.mu = kind == 3 ? 1e300 * (unit(rng) - 0.5) * 4.0 : 10.0 * unit(rng);
    const bool full =
        dyntraj::test::accepts([&] { dyntraj::detail::check_modifier_fields(m, "modifier"); });
    GaussianModifierSet set;
    const bool quick = dyntraj::test::accepts([&] { set.add(m); });
    EXPECT_EQ(quick, full) << "sigma " << m.sigma << " amplitude " << m.amplitude.transpose()
                           << " mu " << m.mu;
    (full ? accepted : rejected) += 1;
  }
  EXPECT_GT(accepted, 1000);  // both sides of every edge were reached
  EXPECT_GT(rejected, 1000);
}

}  // namespace
