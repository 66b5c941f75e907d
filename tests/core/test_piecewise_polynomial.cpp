// PiecewisePolynomial: layout, segment lookup at breakpoints, evaluation of every derivative,
// clamping outside [0, duration], derivative(k) and the constructor's input checks.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <ostream>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "dyntraj/error.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "expect_invalid_input.hpp"

namespace dyntraj {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Three segments of durations 1, 2 and 0.5 s, quartics (5 coefficients). The x axis holds the
// coefficients below; y = 2x and z = −x, so one set of hand-computed values checks all axes.
const std::vector<double> kDurations = {1.0, 2.0, 0.5};
const std::vector<std::vector<double>> kX = {{1.0, 2.0, 3.0, 4.0, 5.0},     // segment 0
                                             {-1.0, 0.5, 0.0, 0.0, 0.25},   // segment 1
                                             {4.0, -1.0, 0.5, 2.0, -1.0}};  // segment 2
const Eigen::Vector3d kAxisFactor(1.0, 2.0, -1.0);

PiecewisePolynomial three_segments() {
  std::vector<double> c;
  for (const std::vector<double>& x : kX)
    for (int axis = 0; axis < 3; ++axis)
      for (double v : x) c.push_back(kAxisFactor[axis] * v);
  return PiecewisePolynomial(kDurations, 5, c);
}

// Hand-computed x values [p, v, a, j, snap] at a few global times.
//   segment 0 at τ = 0.5:  p = 1 + 1 + 0.75 + 0.5 + 0.3125, v = 2 + 3 + 3 + 2.5, a = 6 + 12 + 15,
//                          j = 24 + 60, snap = 120
//   segment 1 at τ = 0:    p = −1, v = 0.5, a = 0, j = 0, snap = 24 · 0.25
//   segment 2 at τ = 0.5:  p = 4 − 0.5 + 0.125 + 0.25 − 0.0625, v = −1 + 0.5 + 1.5 − 0.5,
//                          a = 1 + 6 − 3, j = 12 − 12, snap = −24
struct HandValue {
  double t;
  double derivative[5];
};
const HandValue kHandValues[] = {
    {0.0, {1.0, 2.0, 6.0, 24.0, 120.0}},
    {0.5, {3.5625, 10.5, 33.0, 84.0, 120.0}},
    {1.0, {-1.0, 0.5, 0.0, 0.0, 6.0}},  // a breakpoint belongs to the segment it starts
    {3.5, {3.8125, 0.5, 4.0, 0.0, -24.0}},
};

void expect_state_eq(const State& actual, const State& expected) {
  for (int k = 0; k < 5; ++k)
    for (int axis = 0; axis < 3; ++axis)
      EXPECT_EQ(actual.derivative(k)[axis], expected.derivative(k)[axis])
          << "order " << k << ", axis " << axis;
}

using test::expect_invalid_input;

TEST(PiecewisePolynomial, LayoutAndAccessors) {
  const PiecewisePolynomial p = three_segments();
  EXPECT_FALSE(p.empty());
  EXPECT_EQ(p.segment_count(), 3);
  EXPECT_EQ(p.coefficient_count(), 5);
  EXPECT_DOUBLE_EQ(p.duration(), 3.5);
  EXPECT_DOUBLE_EQ(p.segment_start(0), 0.0);
  EXPECT_DOUBLE_EQ(p.segment_start(1), 1.0);
  EXPECT_DOUBLE_EQ(p.segment_start(2), 3.0);
  EXPECT_DOUBLE_EQ(p.segment_duration(1), 2.0);
  EXPECT_EQ(p.segment_durations(), kDurations);
  ASSERT_EQ(p.coefficients().size(), 3u * 3u * 5u);
  for (int i = 0; i < 3; ++i)
    for (int axis = 0; axis < 3; ++axis) {
      const std::vector<double> poly = p.polynomial(i, axis).coefficients();
      ASSERT_EQ(poly.size(), 5u);
      for (int j = 0; j < 5; ++j) {
        EXPECT_EQ(p.coefficients(i, axis)[j], kAxisFactor[axis] * kX[i][j]);
        EXPECT_EQ(poly[j], kAxisFactor[axis] * kX[i][j]);
      }
    }
}

TEST(PiecewisePolynomial, SegmentLookupAtAndAroundBreakpoints) {
  const PiecewisePolynomial p = three_segments();
  EXPECT_EQ(p.segment_index(0.0), 0);
  EXPECT_EQ(p.segment_index(0.5), 0);
  EXPECT_EQ(p.segment_index(std::nextafter(1.0, 0.0)), 0);
  EXPECT_EQ(p.segment_index(1.0), 1);  // a breakpoint starts the next segment
  EXPECT_EQ(p.segment_index(std::nextafter(3.0, 0.0)), 1);
  EXPECT_EQ(p.segment_index(3.0), 2);
  EXPECT_EQ(p.segment_index(3.5), 2);  // the end belongs to the last segment
  // Outside the range the index is clamped to the first and last segment.
  EXPECT_EQ(p.segment_index(-1.0), 0);
  EXPECT_EQ(p.segment_index(-kInf), 0);
  EXPECT_EQ(p.segment_index(10.0), 2);
  EXPECT_EQ(p.segment_index(kInf), 2);
}

/// n segments with durations drawn by `kind`: 0 uniform in [0.5, 1.5], 1 log-uniform over six
/// decades, 2 runs of segments a thousand times shorter than their neighbours (several breakpoints
/// per lookup bucket), 3 durations around 1e6 s (round-off in the bucket arithmetic).
PiecewisePolynomial random_segments(int n, int kind, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<double> T(n);
  for (int i = 0; i < n; ++i) {
    const double u = unit(rng);
    T[i] = kind == 0   ? 0.5 + u
           : kind == 1 ? std::pow(10.0, 6.0 * u - 3.0)
           : kind == 2 ? ((i / 4) % 2 ? 1e-3 * (0.5 + u) : 0.5 + u)
                       : 1e6 * (0.5 + u);
  }
  std::vector<double> c(n * 3 * 8);
  for (double& x : c) x = 2.0 * unit(rng) - 1.0;
  return PiecewisePolynomial(T, 8, c);
}

/// std::upper_bound over the interior breakpoints: the definition segment_index must match.
int reference_index(const PiecewisePolynomial& p, double t) {
  std::vector<double> interior;
  for (int i = 1; i < p.segment_count(); ++i) interior.push_back(p.segment_start(i));
  return static_cast<int>(std::upper_bound(interior.begin(), interior.end(), t) - interior.begin());
}

TEST(PiecewisePolynomial, SegmentLookupMatchesBinarySearchAtAnyTime) {
  std::mt19937 rng(11);
  for (int kind = 0; kind < 4; ++kind)
    for (int n : {1, 2, 7, 100, 1000}) {
      const PiecewisePolynomial p = random_segments(n, kind, rng);
      std::vector<double> times;
      std::uniform_real_distribution<double> when(0.0, p.duration());
      for (int k = 0; k < 2000; ++k) times.push_back(when(rng));
      for (int i = 0; i <= n; ++i) {  // every breakpoint and its neighbours
        const double b = i < n ? p.segment_start(i) : p.duration();
        times.insert(times.end(), {b, std::nextafter(b, -kInf), std::nextafter(b, kInf)});
      }
      for (double t : times) {
        if (!(t > 0.0) || t >= p.duration()) continue;
        ASSERT_EQ(p.segment_index(t), reference_index(p, t))
            << "kind " << kind << ", n " << n << ", t " << t;
      }
    }
}

TEST(PiecewisePolynomial, HintedEvaluationEqualsEvaluateAndTracksTheSegment) {
  std::mt19937 rng(12);
  for (int kind = 0; kind < 4; ++kind) {
    const PiecewisePolynomial p = random_segments(50, kind, rng);
    std::uniform_real_distribution<double> when(-0.1 * p.duration(), 1.1 * p.duration());
    std::uniform_int_distribution<int> any_hint(-5, 60);
    PiecewisePolynomial::SegmentHint carried;  // one hint over a monotone pass, then random times
    std::vector<double> times;
    for (int k = 0; k <= 3000; ++k) times.push_back(p.duration() * (k / 3000.0));
    for (int k = 0; k < 3000; ++k) times.push_back(when(rng));
    times.insert(times.end(), {kNaN, -kInf, kInf, 0.0, p.duration()});
    for (double t : times) {
      PiecewisePolynomial::SegmentHint fresh{any_hint(rng)};  // stale or out of range
      // A start that is not its segment's (another segment's, or another trajectory's): refused.
      const int j = std::uniform_int_distribution<int>(0, p.segment_count() - 1)(rng);
      PiecewisePolynomial::SegmentHint wrong_start{j, p.segment_start((j + 1) % p.segment_count())};
      PiecewisePolynomial::SegmentHint foreign{j, p.segment_start(j) + 1e-9};
      for (PiecewisePolynomial::SegmentHint* hint : {&carried, &fresh, &wrong_start, &foreign}) {
        expect_state_eq(p.evaluate(t, *hint), p.evaluate(t));
        if (t > 0.0 && t < p.duration()) EXPECT_EQ(hint->segment, p.segment_index(t)) << t;
      }
    }
  }
}

TEST(PiecewisePolynomial, KnownSegmentEvaluationIsEvaluateInsideTheSegment) {
  std::mt19937 rng(13);
  const PiecewisePolynomial p = random_segments(20, 1, rng);
  std::uniform_real_distribution<double> when(0.0, p.duration());
  for (int k = 0; k < 500; ++k) {
    const double t = when(rng);
    const int i = reference_index(p, t);
    expect_state_eq(p.evaluate_segment(i, t - p.segment_start(i)), p.evaluate(t));
  }
}

TEST(PiecewisePolynomial, EvaluatesHandComputedValuesOnEveryAxis) {
  const PiecewisePolynomial p = three_segments();
  for (const HandValue& h : kHandValues) {
    const State s = p.evaluate(h.t);
    for (int k = 0; k < 5; ++k)
      for (int axis = 0; axis < 3; ++axis) {
        const double expected = kAxisFactor[axis] * h.derivative[k];
        EXPECT_DOUBLE_EQ(s.derivative(k)[axis], expected) << "t=" << h.t << " order " << k;
        EXPECT_DOUBLE_EQ(p.evaluate(h.t, k)[axis], expected) << "t=" << h.t << " order " << k;
      }
  }
  // Orders 5..7 of a quartic vanish; orders outside 0..7 are answered with zero.
  for (int k : {5, 6, 7, 8, -1}) EXPECT_EQ(p.evaluate(0.5, k), Eigen::Vector3d::Zero()) << k;
}

TEST(PiecewisePolynomial, BeforeStartAndNaNGiveTheStartStateWithAllDerivatives) {
  const PiecewisePolynomial p = three_segments();
  const State start = p.evaluate(0.0);
  // The start state really has non-zero derivatives, so the checks below can tell them from zero.
  for (int k = 0; k < 5; ++k) ASSERT_NE(start.derivative(k)[0], 0.0) << k;
  for (double t : {-1e-12, -1.0, -1e9, -kInf, kNaN}) {
    expect_state_eq(p.evaluate(t), start);
    for (int k = 0; k < 5; ++k) EXPECT_EQ(p.evaluate(t, k), start.derivative(k)) << "t=" << t;
  }
}

TEST(PiecewisePolynomial, AfterEndGivesFinalPositionAndZeroDerivatives) {
  const PiecewisePolynomial p = three_segments();
  const State end = p.evaluate(p.duration());
  // At the end itself nothing is clamped yet: the last segment's full state at τ = T.
  ASSERT_NE(end.velocity[0], 0.0);
  ASSERT_NE(end.snap[0], 0.0);
  State expected;
  expected.position = end.position;
  for (double t : {std::nextafter(3.5, 4.0), 3.6, 1e9, kInf}) {
    expect_state_eq(p.evaluate(t), expected);
    EXPECT_EQ(p.evaluate(t, 0), end.position) << "t=" << t;
    for (int k = 1; k < 8; ++k) EXPECT_EQ(p.evaluate(t, k), Eigen::Vector3d::Zero()) << "t=" << t;
  }
}

TEST(PiecewisePolynomial, EmptyTrajectoryEvaluatesToZero) {
  const PiecewisePolynomial p;
  EXPECT_TRUE(p.empty());
  EXPECT_EQ(p.segment_count(), 0);
  EXPECT_EQ(p.duration(), 0.0);
  for (double t : {-1.0, 0.0, 1.0, kNaN}) {
    expect_state_eq(p.evaluate(t), State{});
    EXPECT_EQ(p.evaluate(t, 0), Eigen::Vector3d::Zero());
  }
}

// Brute-force k-th derivative of Σ c_j τ^j, independent of the library's tables.
double series(const double* c, int count, double tau, int k) {
  double r = 0.0;
  for (int j = k; j < count; ++j) {
    double factor = 1.0;
    for (int i = 0; i < k; ++i) factor *= j - i;
    r += c[j] * factor * std::pow(tau, j - k);
  }
  return r;
}

TEST(PiecewisePolynomial, DerivativeOfHandExample) {
  const PiecewisePolynomial p = three_segments();
  EXPECT_EQ(p.derivative(0).coefficients(), p.coefficients());
  const PiecewisePolynomial d1 = p.derivative(1);
  EXPECT_EQ(d1.coefficient_count(), 4);
  EXPECT_EQ(d1.segment_durations(), kDurations);
  // x on segment 0: 2 + 6τ + 12τ² + 20τ³.
  EXPECT_EQ(std::vector<double>(d1.coefficients(0, 0), d1.coefficients(0, 0) + 4),
            (std::vector<double>{2.0, 6.0, 12.0, 20.0}));
  const PiecewisePolynomial d4 = p.derivative(4);
  EXPECT_EQ(d4.coefficient_count(), 1);
  EXPECT_EQ(d4.coefficients(2, 1)[0], 2.0 * -24.0);  // y = 2x on segment 2, 24 · (−1)
  // At or beyond the coefficient count: one zero coefficient per axis and segment.
  for (int order : {5, 7}) {
    const PiecewisePolynomial z = p.derivative(order);
    EXPECT_EQ(z.coefficient_count(), 1);
    EXPECT_EQ(z.coefficients(), std::vector<double>(9, 0.0)) << order;
  }
  for (const HandValue& h : kHandValues)
    for (int k = 0; k < 5; ++k)
      EXPECT_DOUBLE_EQ(p.derivative(k).evaluate(h.t, 0)[0], h.derivative[k]) << h.t << " " << k;
}

struct DerivativeCase {
  int coefficient_count;
  unsigned seed;
};
void PrintTo(const DerivativeCase& c, std::ostream* os) {
  *os << "{coefficient_count=" << c.coefficient_count << ", seed=" << c.seed << "}";
}
class PiecewiseDerivative : public ::testing::TestWithParam<DerivativeCase> {};

// Every order k < coefficient_count, up to degree 15 (the largest the type accepts): derivative(k)
// evaluated inside each segment equals the brute-force series, and evaluate(t, k) does for k ≤ 7.
TEST_P(PiecewiseDerivative, MatchesBruteForceForEveryOrder) {
  const DerivativeCase param = GetParam();
  std::mt19937 rng(param.seed);
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  std::uniform_real_distribution<double> duration(0.3, 1.2);
  const int count = param.coefficient_count;
  std::vector<double> durations(4);
  for (double& T : durations) T = duration(rng);
  std::vector<double> c(durations.size() * 3 * count);
  for (double& v : c) v = value(rng);
  const PiecewisePolynomial p(durations, count, c);
  for (int k = 0; k < count; ++k) {
    const PiecewisePolynomial d = p.derivative(k);
    ASSERT_EQ(d.coefficient_count(), count - k);
    // Worst relative errors over all segments, sample times and axes (one report per order).
    double derivative_error = 0.0, evaluate_error = 0.0;
    for (int i = 0; i < p.segment_count(); ++i)
      for (double fraction : {0.0, 0.3, 0.9}) {
        const double tau = fraction * durations[i];
        const double t = p.segment_start(i) + tau;
        const Eigen::Vector3d dk = d.evaluate(t, 0);
        for (int axis = 0; axis < 3; ++axis) {
          const double expected = series(p.coefficients(i, axis), count, tau, k);
          const double scale = 1.0 + std::abs(expected);
          derivative_error = std::max(derivative_error, std::abs(dk[axis] - expected) / scale);
          if (k <= PiecewisePolynomial::kMaxDerivative)
            evaluate_error =
                std::max(evaluate_error, std::abs(p.evaluate(t, k)[axis] - expected) / scale);
        }
      }
    EXPECT_LE(derivative_error, 1e-12) << "derivative(" << k << ")";
    EXPECT_LE(evaluate_error, 1e-12) << "evaluate(t, " << k << ")";
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, PiecewiseDerivative,
                         ::testing::Values(DerivativeCase{2, 21u}, DerivativeCase{6, 22u},
                                           DerivativeCase{8, 23u}, DerivativeCase{12, 24u},
                                           DerivativeCase{16, 25u}));

TEST(PiecewisePolynomial, ConstructorRejectsBadDurations) {
  const auto make = [](std::vector<double> durations) {
    return [durations] {
      return PiecewisePolynomial(durations, 2, std::vector<double>(durations.size() * 6, 0.0));
    };
  };
  expect_invalid_input(make({}), "segment_durations");
  expect_invalid_input(make({1.0, 0.0}), "segment_durations[1]");
  expect_invalid_input(make({1.0, 1.0, -2.0}), "segment_durations[2]");
  expect_invalid_input(make({kNaN, 1.0}), "segment_durations[0]");
  expect_invalid_input(make({1.0, kInf}), "segment_durations[1]");
  expect_invalid_input(make({-0.0}), "segment_durations[0]");
}

TEST(PiecewisePolynomial, ConstructorRejectsBadSizesAndNonFiniteCoefficients) {
  const std::vector<double> two = {1.0, 2.0};
  expect_invalid_input([&] { return PiecewisePolynomial(two, 0, {}); }, "coefficient_count");
  expect_invalid_input([&] { return PiecewisePolynomial(two, 17, std::vector<double>(102)); },
                       "coefficient_count");
  expect_invalid_input([&] { return PiecewisePolynomial(two, 4, std::vector<double>(23)); },
                       "coefficients");
  expect_invalid_input([&] { return PiecewisePolynomial(two, 4, std::vector<double>(25)); },
                       "expected 24");
  std::vector<double> c(24, 1.0);
  c[5] = kNaN;
  expect_invalid_input([&] { return PiecewisePolynomial(two, 4, c); }, "coefficients[5]");
  c[5] = 1.0;
  c[23] = -kInf;
  expect_invalid_input([&] { return PiecewisePolynomial(two, 4, c); }, "coefficients[23]");
  // The limits themselves are accepted.
  EXPECT_NO_THROW(PiecewisePolynomial(two, 1, std::vector<double>(6, 0.0)));
  EXPECT_NO_THROW(PiecewisePolynomial(two, 16, std::vector<double>(96, 0.0)));
}

}  // namespace
}  // namespace dyntraj
