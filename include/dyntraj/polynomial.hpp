#pragma once
/// A polynomial in one variable, coefficients in ascending powers: p(τ) = Σ c_j τ^j.

#include <algorithm>
#include <array>
#include <cstddef>
#include <utility>
#include <vector>

namespace dyntraj {

namespace detail {

/// Falling factorials j!/(j−k)! for j, k < 16 (0 where k > j): the factor a derivative of order k
/// puts on τ^j. k runs as far as j so that any derivative of a degree-15 polynomial has its factor
/// (PiecewisePolynomial::derivative(k) takes k up to the coefficient count).
inline constexpr auto kFallingFactorial = [] {
  std::array<std::array<double, 16>, 16> f{};
  for (int j = 0; j < 16; ++j) {
    double v = 1.0;
    for (int k = 0; k < 16; ++k) {
      f[j][k] = k <= j ? v : 0.0;
      v *= static_cast<double>(j - k);
    }
  }
  return f;
}();

/// k-th derivative at x of Σ_{j<count} c[j] x^j, by Horner's rule. Needs count ≤ 16 and k < 16.
[[nodiscard]] inline double horner(const double* c, int count, double x, int k) noexcept {
  double r = 0.0;
  for (int j = count - 1; j >= k; --j) r = r * x + c[j] * kFallingFactorial[j][k];
  return r;
}

}  // namespace detail

/// A real polynomial p(τ) = Σ_j c_j τ^j, coefficients stored in ascending powers.
class Polynomial {
 public:
  Polynomial() = default;
  explicit Polynomial(std::vector<double> coefficients) : c_(std::move(coefficients)) {}

  /// Coefficients c_0, c_1, ... (ascending powers).
  [[nodiscard]] const std::vector<double>& coefficients() const noexcept { return c_; }
  /// Number of stored coefficients minus one (trailing zeros are not trimmed).
  [[nodiscard]] int degree() const noexcept { return static_cast<int>(c_.size()) - 1; }

  /// p^(order)(τ).
  [[nodiscard]] double evaluate(double tau, int order = 0) const noexcept {
    double r = 0.0;
    for (std::size_t j = c_.size(); j-- > static_cast<std::size_t>(order);) {
      double factor = 1.0;
      for (int i = 0; i < order; ++i) factor *= static_cast<double>(j - i);
      r = r * tau + c_[j] * factor;
    }
    return r;
  }

  /// The polynomial p^(order).
  [[nodiscard]] Polynomial derivative(int order = 1) const {
    if (order >= static_cast<int>(c_.size())) return Polynomial({0.0});
    std::vector<double> d(c_.size() - order);
    for (std::size_t j = 0; j < d.size(); ++j) {
      double factor = 1.0;
      for (int i = 1; i <= order; ++i) factor *= static_cast<double>(j + i);
      d[j] = c_[j + order] * factor;
    }
    return Polynomial(std::move(d));
  }

  /// p · q.
  [[nodiscard]] friend Polynomial operator*(const Polynomial& p, const Polynomial& q) {
    if (p.c_.empty() || q.c_.empty()) return Polynomial();
    std::vector<double> r(p.c_.size() + q.c_.size() - 1, 0.0);
    for (std::size_t i = 0; i < p.c_.size(); ++i)
      for (std::size_t j = 0; j < q.c_.size(); ++j) r[i + j] += p.c_[i] * q.c_[j];
    return Polynomial(std::move(r));
  }
  /// p + q.
  [[nodiscard]] friend Polynomial operator+(const Polynomial& p, const Polynomial& q) {
    std::vector<double> r(std::max(p.c_.size(), q.c_.size()), 0.0);
    for (std::size_t i = 0; i < p.c_.size(); ++i) r[i] += p.c_[i];
    for (std::size_t i = 0; i < q.c_.size(); ++i) r[i] += q.c_[i];
    return Polynomial(std::move(r));
  }

 private:
  std::vector<double> c_;
};

}  // namespace dyntraj
