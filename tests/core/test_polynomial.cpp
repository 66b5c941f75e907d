// Polynomial: Horner evaluation of any derivative, derivative(k), products and sums, checked
// against values worked out by hand (chosen to be exact in binary so equality is exact).

#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <random>
#include <vector>

#include "dyntraj/polynomial.hpp"

namespace dyntraj {
namespace {

// p(τ) = 1 + 2τ − 3τ² + τ³/2 + τ⁴ and its derivatives, by hand:
//   p'    = 2 − 6τ + 3τ²/2 + 4τ³
//   p''   = −6 + 3τ + 12τ²
//   p'''  = 3 + 24τ
//   p'''' = 24
Polynomial quartic() { return Polynomial({1.0, 2.0, -3.0, 0.5, 1.0}); }

TEST(Polynomial, StoresAscendingCoefficientsAndDegree) {
  const Polynomial p = quartic();
  EXPECT_EQ(p.degree(), 4);
  EXPECT_EQ(p.coefficients(), (std::vector<double>{1.0, 2.0, -3.0, 0.5, 1.0}));
  // Trailing zeros count towards the degree (documented: not trimmed).
  EXPECT_EQ(Polynomial({1.0, 0.0, 0.0}).degree(), 2);
}

TEST(Polynomial, EvaluatesEveryDerivativeAtHandComputedValues) {
  const Polynomial p = quartic();
  // τ = 2
  EXPECT_DOUBLE_EQ(p.evaluate(2.0), 13.0);
  EXPECT_DOUBLE_EQ(p.evaluate(2.0, 0), 13.0);
  EXPECT_DOUBLE_EQ(p.evaluate(2.0, 1), 28.0);
  EXPECT_DOUBLE_EQ(p.evaluate(2.0, 2), 48.0);
  EXPECT_DOUBLE_EQ(p.evaluate(2.0, 3), 51.0);
  EXPECT_DOUBLE_EQ(p.evaluate(2.0, 4), 24.0);
  EXPECT_DOUBLE_EQ(p.evaluate(2.0, 5), 0.0);
  EXPECT_DOUBLE_EQ(p.evaluate(2.0, 9), 0.0);
  // τ = −1.5 (negative argument: every odd power changes sign)
  EXPECT_DOUBLE_EQ(p.evaluate(-1.5), -5.375);
  EXPECT_DOUBLE_EQ(p.evaluate(-1.5, 1), 0.875);  // 2 + 9 + 3.375 − 13.5
  EXPECT_DOUBLE_EQ(p.evaluate(-1.5, 2), 16.5);   // −6 − 4.5 + 27
  EXPECT_DOUBLE_EQ(p.evaluate(-1.5, 3), -33.0);  // 3 − 36
  EXPECT_DOUBLE_EQ(p.evaluate(-1.5, 4), 24.0);
  // τ = 0 returns k!·c_k.
  EXPECT_DOUBLE_EQ(p.evaluate(0.0, 0), 1.0);
  EXPECT_DOUBLE_EQ(p.evaluate(0.0, 1), 2.0);
  EXPECT_DOUBLE_EQ(p.evaluate(0.0, 2), -6.0);
  EXPECT_DOUBLE_EQ(p.evaluate(0.0, 3), 3.0);
  EXPECT_DOUBLE_EQ(p.evaluate(0.0, 4), 24.0);
}

TEST(Polynomial, DerivativeHasHandComputedCoefficients) {
  const Polynomial p = quartic();
  EXPECT_EQ(p.derivative(0).coefficients(), p.coefficients());
  EXPECT_EQ(p.derivative().coefficients(), (std::vector<double>{2.0, -6.0, 1.5, 4.0}));
  EXPECT_EQ(p.derivative(1).coefficients(), (std::vector<double>{2.0, -6.0, 1.5, 4.0}));
  EXPECT_EQ(p.derivative(2).coefficients(), (std::vector<double>{-6.0, 3.0, 12.0}));
  EXPECT_EQ(p.derivative(3).coefficients(), (std::vector<double>{3.0, 24.0}));
  EXPECT_EQ(p.derivative(4).coefficients(), (std::vector<double>{24.0}));
  // Beyond the degree the derivative is the zero polynomial.
  EXPECT_EQ(p.derivative(5).coefficients(), (std::vector<double>{0.0}));
  EXPECT_EQ(p.derivative(12).coefficients(), (std::vector<double>{0.0}));
}

TEST(Polynomial, ProductAndSum) {
  const Polynomial a({1.0, 1.0});   // 1 + τ
  const Polynomial b({1.0, -1.0});  // 1 − τ
  EXPECT_EQ((a * b).coefficients(), (std::vector<double>{1.0, 0.0, -1.0}));
  EXPECT_EQ((a + b).coefficients(), (std::vector<double>{2.0, 0.0}));
  // Different lengths: the shorter one is padded with zeros.
  EXPECT_EQ((quartic() + a).coefficients(), (std::vector<double>{2.0, 3.0, -3.0, 0.5, 1.0}));
  EXPECT_EQ((quartic() * Polynomial({2.0})).coefficients(),
            (std::vector<double>{2.0, 4.0, -6.0, 1.0, 2.0}));
  EXPECT_TRUE((Polynomial() * a).coefficients().empty());
}

TEST(Polynomial, EmptyEvaluatesToZero) {
  const Polynomial p;
  EXPECT_EQ(p.degree(), -1);
  EXPECT_EQ(p.evaluate(3.0), 0.0);
  EXPECT_EQ(p.evaluate(3.0, 2), 0.0);
}

// Property: for random degree-≤15 polynomials, evaluate(τ, k), derivative(k).evaluate(τ) and the
// table-driven detail::horner agree, and the product rule holds. Tolerances are relative to the
// sum of the absolute values of the terms (what rounding is proportional to).
struct RandomPolynomialCase {
  int coefficient_count;
  unsigned seed;
};
void PrintTo(const RandomPolynomialCase& c, std::ostream* os) {
  *os << "{coefficient_count=" << c.coefficient_count << ", seed=" << c.seed << "}";
}

class PolynomialProperty : public ::testing::TestWithParam<RandomPolynomialCase> {};

TEST_P(PolynomialProperty, EvaluateDerivativeAndHornerAgree) {
  const RandomPolynomialCase param = GetParam();
  std::mt19937 rng(param.seed);
  std::uniform_real_distribution<double> coefficient(-2.0, 2.0);
  std::uniform_real_distribution<double> argument(-1.5, 1.5);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<double> c(param.coefficient_count);
    for (double& v : c) v = coefficient(rng);
    const Polynomial p(c);
    const double tau = argument(rng);
    for (int k = 0; k < 8; ++k) {
      // |terms| of the k-th derivative, an upper bound of what rounding is relative to.
      double magnitude = 0.0;
      for (int j = k; j < param.coefficient_count; ++j) {
        double factor = 1.0;
        for (int i = 0; i < k; ++i) factor *= j - i;
        magnitude += std::abs(c[j]) * factor * std::pow(std::abs(tau), j - k);
      }
      const double tolerance = 1e-14 * (magnitude + 1.0);
      const double value = p.evaluate(tau, k);
      EXPECT_NEAR(p.derivative(k).evaluate(tau), value, tolerance) << "k=" << k;
      EXPECT_NEAR(detail::horner(c.data(), param.coefficient_count, tau, k), value, tolerance)
          << "k=" << k;
      // A brute-force sum of the power series as the third opinion.
      double series = 0.0;
      for (int j = k; j < param.coefficient_count; ++j) {
        double factor = 1.0;
        for (int i = 0; i < k; ++i) factor *= j - i;
        series += c[j] * factor * std::pow(tau, j - k);
      }
      EXPECT_NEAR(series, value, tolerance) << "k=" << k;
    }
    // Product rule (pq)' = p'q + pq' on a second random polynomial.
    std::vector<double> d(1 + trial % 5);
    for (double& v : d) v = coefficient(rng);
    const Polynomial q(d);
    const double lhs = (p * q).evaluate(tau, 1);
    const double rhs = p.evaluate(tau, 1) * q.evaluate(tau) + p.evaluate(tau) * q.evaluate(tau, 1);
    EXPECT_NEAR(lhs, rhs, 1e-11 * (1.0 + std::abs(rhs)));
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, PolynomialProperty,
                         ::testing::Values(RandomPolynomialCase{1, 11u},
                                           RandomPolynomialCase{4, 12u},
                                           RandomPolynomialCase{6, 13u},
                                           RandomPolynomialCase{8, 14u},
                                           RandomPolynomialCase{16, 15u}));

}  // namespace
}  // namespace dyntraj
