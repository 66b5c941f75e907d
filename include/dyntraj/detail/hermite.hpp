#pragma once
/// Closed-form pieces of the Hermite formulation of the minimum-derivative problem
/// (docs/design.md).
///
/// On one segment of duration T with end values z = [p(0), p'(0) … p^(s−1)(0), p(T) … p^(s−1)(T)],
/// the minimiser of ∫_0^T (p^(s))² dτ is the unique degree-(2s−1) Hermite interpolant. With
/// u = τ/T and scaled end values z̃_j = T^{k(j)} z_j (k(j) = j mod s, the derivative order of entry
/// j) everything reduces to two constant 2s×2s matrices of the unit segment:
///   coefficients in u:  a = A z̃,           p(τ) = Σ a_j (τ/T)^j
///   cost:               J = T^{1−2s} · z̃ᵀ Q z̃,   Q = Aᵀ H A,  H_jl = ∫_0^1 u^(j)_s u^(l)_s du
/// so Q(T)_jl = Q_jl · T^{k(j)+k(l)+1−2s} and ∂J/∂T = T^{−2s} Σ_jl (k(j)+k(l)+1−2s) Q_jl z̃_j z̃_l.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <utility>

#include "dyntraj/polynomial.hpp"

namespace dyntraj::detail {

/// An exact fraction of 64-bit integers, only for building the tables below.
struct Rational {
  std::int64_t num = 0, den = 1;

  static Rational of(std::int64_t n, std::int64_t d = 1) {
    if (d < 0) n = -n, d = -d;
    const std::int64_t g = std::gcd(n, d);
    return {n / g, d / g};
  }
  static std::int64_t checked(std::int64_t a, std::int64_t b, bool multiply) {
    std::int64_t r;
    if (multiply ? __builtin_mul_overflow(a, b, &r) : __builtin_add_overflow(a, b, &r))
      throw std::overflow_error("dyntraj: Hermite table entry overflows 64-bit fractions");
    return r;
  }
  friend Rational operator*(Rational a, Rational b) {
    return of(checked(a.num, b.num, true), checked(a.den, b.den, true));
  }
  friend Rational operator+(Rational a, Rational b) {
    return of(checked(checked(a.num, b.den, true), checked(b.num, a.den, true), false),
              checked(a.den, b.den, true));
  }
  friend Rational operator-(Rational a) { return {-a.num, a.den}; }
  friend Rational operator/(Rational a, Rational b) { return a * of(b.den, b.num); }
  [[nodiscard]] double value() const { return static_cast<double>(num) / static_cast<double>(den); }
};

template <int S>
struct HermiteTables {
  static constexpr int kSize = 2 * S;
  using Matrix = Eigen::Matrix<double, kSize, kSize>;
  Matrix coefficient_map;  ///< A: scaled end values → coefficients in u
  Matrix cost;             ///< Q: scaled end values → ∫_0^1 (q^(s))² du
  Matrix cost_exponent;    ///< k(j) + k(l) + 1 − 2s: Q(T)_jl ∝ T^{cost_exponent_jl}

  // A and Q are computed in exact rational arithmetic and rounded once. Inverting M and forming
  // AᵀHA in double left entries of Q (up to 1e5) off by ~3e-9 for minimum snap; the optimality
  // equations inherited that error and the sweep's order-6 jumps reached 6e-8 (docs/accuracy.md).
  HermiteTables() {
    using Exact = std::array<std::array<Rational, kSize>, kSize>;
    const auto falling = [](int j, int k) {
      return static_cast<std::int64_t>(kFallingFactorial[j][k]);
    };
    Exact m{}, a{};  // M: coefficients in u → scaled end values; A = M⁻¹ by Gauss–Jordan
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kSize; ++j) {
        m[k][j] = Rational::of(j == k ? falling(j, k) : 0);  // at u = 0
        m[S + k][j] = Rational::of(falling(j, k));           // at u = 1
      }
    for (int i = 0; i < kSize; ++i) a[i][i] = Rational::of(1);
    for (int col = 0; col < kSize; ++col) {
      int pivot = col;
      while (m[pivot][col].num == 0) ++pivot;  // M is invertible: a nonzero pivot exists
      std::swap(m[pivot], m[col]);
      std::swap(a[pivot], a[col]);
      const Rational inverse = Rational::of(1) / m[col][col];
      for (int j = 0; j < kSize; ++j)
        m[col][j] = m[col][j] * inverse, a[col][j] = a[col][j] * inverse;
      for (int row = 0; row < kSize; ++row) {
        if (row == col || m[row][col].num == 0) continue;
        const Rational factor = -m[row][col];
        for (int j = 0; j < kSize; ++j) {
          m[row][j] = m[row][j] + factor * m[col][j];
          a[row][j] = a[row][j] + factor * a[col][j];
        }
      }
    }
    Exact h{};  // H_jl = ∫_0^1 (u^j)^(s) (u^l)^(s) du
    for (int j = S; j < kSize; ++j)
      for (int l = S; l < kSize; ++l)
        h[j][l] = Rational::of(falling(j, S) * falling(l, S), j + l - 2 * S + 1);
    for (int j = 0; j < kSize; ++j)
      for (int l = 0; l < kSize; ++l) {
        Rational q = Rational::of(0);  // (AᵀHA)_jl
        for (int r = S; r < kSize; ++r)
          for (int c = S; c < kSize; ++c) q = q + a[r][j] * h[r][c] * a[c][l];
        cost(j, l) = q.value();
        coefficient_map(j, l) = a[j][l].value();
        cost_exponent(j, l) = j % S + l % S + 1 - 2 * S;
      }
  }
};

/// The tables of order s, computed once (thread-safe static initialisation).
template <int S>
[[nodiscard]] const HermiteTables<S>& hermite_tables() {
  static const HermiteTables<S> tables;
  return tables;
}

}  // namespace dyntraj::detail
