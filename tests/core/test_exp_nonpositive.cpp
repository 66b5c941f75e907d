// detail::exp_nonpositive, the two-wide exp behind every Gaussian weight, against std::exp: a dense
// sweep of the range GaussianModifierSet uses, random points over the whole fast range, the table
// seams, and the scalar form equal to the batched one bit for bit.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "dyntraj/detail/exp_nonpositive.hpp"
#include "dyntraj/gaussian_modifier.hpp"

namespace {

using dyntraj::detail::exp_nonpositive;
using dyntraj::detail::kExpNonpositiveLowest;

std::int64_t bits(double v) {
  std::int64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

/// Distance in units in the last place between two positive finite doubles.
std::int64_t ulps(double a, double b) {
  const std::int64_t d = bits(a) - bits(b);
  return d < 0 ? -d : d;
}

struct Worst {
  std::int64_t ulps = 0;
  double relative = 0.0;
  double at = 0.0;
};

/// Runs the batched form over xs and compares each result with std::exp.
void compare_with_std_exp(const std::vector<double>& xs, Worst& worst) {
  std::vector<double> out(xs.size());
  exp_nonpositive(xs.data(), out.data(), static_cast<std::ptrdiff_t>(xs.size()));
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const double expected = std::exp(xs[i]);
    const std::int64_t u = ulps(out[i], expected);
    if (u > worst.ulps) worst = {u, std::abs(out[i] - expected) / expected, xs[i]};
  }
}

// Every argument GaussianModifierSet passes is −x²/2 with |x| ≤ W (a few ulps more from rounding):
// 2^24 evenly spaced points cover it, about every 2e-6.
TEST(ExpNonpositive, WithinTwoUlpOfStdExpOverTheGaussianWindow) {
  constexpr double kW = dyntraj::GaussianModifier::kWindowSigmas;
  const double lowest = -0.5 * kW * kW * (1.0 + 1e-12);
  constexpr int kPoints = 1 << 24;
  constexpr int kChunk = 1 << 16;
  Worst worst;
  std::vector<double> xs(kChunk);
  for (int first = 0; first < kPoints; first += kChunk) {
    for (int i = 0; i < kChunk; ++i)
      xs[i] = lowest * (static_cast<double>(first + i) / (kPoints - 1));
    compare_with_std_exp(xs, worst);
  }
  EXPECT_LE(worst.ulps, 2) << "at x = " << worst.at;
  EXPECT_LE(worst.relative, 1e-15) << "at x = " << worst.at;
}

// Random points over the whole fast range, log-spread so small |x| (where exp is close to 1 and
// an absolute error would show most) is sampled as densely as large |x|.
TEST(ExpNonpositive, WithinTwoUlpOfStdExpOverTheWholeFastRange) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> exponent(-30.0, std::log(-kExpNonpositiveLowest));
  std::vector<double> xs(1 << 21);
  for (double& x : xs) x = -std::exp(exponent(rng));
  xs.front() = kExpNonpositiveLowest;
  xs.back() = 0.0;
  Worst worst;
  compare_with_std_exp(xs, worst);
  EXPECT_LE(worst.ulps, 2) << "at x = " << worst.at;
  EXPECT_LE(worst.relative, 1e-15) << "at x = " << worst.at;
}

// The reduction switches table entry at x = (k + 1/2)·ln2/32 and the power of two every 32
// entries: the neighbours of each seam (±1, ±8 ulps) over the Gaussian range.
TEST(ExpNonpositive, WithinTwoUlpAtTheTableSeams) {
  const double step = std::log(2.0) / 32.0;
  std::vector<double> xs;
  for (int k = 0; k >= -1700; --k)
    for (const double seam : {k * step, (k - 0.5) * step})
      for (int offset = -8; offset <= 8; ++offset) {
        const double x = seam + offset * std::numeric_limits<double>::epsilon() * std::abs(seam);
        if (x <= 0.0 && x >= kExpNonpositiveLowest) xs.push_back(x);
      }
  Worst worst;
  compare_with_std_exp(xs, worst);
  EXPECT_LE(worst.ulps, 2) << "at x = " << worst.at;
}

TEST(ExpNonpositive, ExactAtZero) {
  EXPECT_EQ(exp_nonpositive(0.0), 1.0);
  EXPECT_EQ(exp_nonpositive(-0.0), 1.0);
}

// GaussianModifier::evaluate calls the scalar form, GaussianModifierSet the batched one; they must
// agree to the bit, for odd counts too (the last one goes through a half-used pair).
TEST(ExpNonpositive, ScalarEqualsBatchedBitForBit) {
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> x(kExpNonpositiveLowest, 0.0);
  for (const int n : {1, 2, 3, 7, 32, 1001}) {
    std::vector<double> xs(n), out(n);
    for (double& v : xs) v = x(rng);
    exp_nonpositive(xs.data(), out.data(), n);
    for (int i = 0; i < n; ++i)
      EXPECT_EQ(bits(out[i]), bits(exp_nonpositive(xs[i]))) << "x " << xs[i];
  }
}

// Outside the fast range the scalar form is std::exp (the untruncated Gaussian far out is 0, NaN
// stays NaN); the batched form clamps, so whatever it is given it returns a finite value.
TEST(ExpNonpositive, OutsideTheFastRange) {
  const double inf = std::numeric_limits<double>::infinity();
  for (const double x : {-707.5, -745.0, -1e10, -inf, 0.5, 3.0})
    EXPECT_EQ(bits(exp_nonpositive(x)), bits(std::exp(x))) << "x " << x;
  EXPECT_TRUE(std::isnan(exp_nonpositive(std::nan(""))));
  const std::vector<double> xs = {std::nan(""), -inf, inf, -1e300, 1e300, 2.0};
  std::vector<double> out(xs.size());
  exp_nonpositive(xs.data(), out.data(), static_cast<std::ptrdiff_t>(xs.size()));
  for (std::size_t i = 0; i < xs.size(); ++i) {
    EXPECT_TRUE(std::isfinite(out[i])) << "x " << xs[i];
    EXPECT_GT(out[i], 0.0) << "x " << xs[i];
    EXPECT_LE(out[i], 1.0) << "x " << xs[i];
  }
}

}  // namespace
