#pragma once
/// Closed-form pieces of the Hermite formulation of the minimum-derivative problem (DESIGN.md).
///
/// On one segment of duration T with end values z = [p(0), p'(0) … p^(s−1)(0), p(T) … p^(s−1)(T)],
/// the minimiser of ∫_0^T (p^(s))² dτ is the unique degree-(2s−1) Hermite interpolant. With
/// u = τ/T and scaled end values z̃_j = T^{k(j)} z_j (k(j) = j mod s, the derivative order of entry
/// j) everything reduces to two constant 2s×2s matrices of the unit segment:
///   coefficients in u:  a = A z̃,           p(τ) = Σ a_j (τ/T)^j
///   cost:               J = T^{1−2s} · z̃ᵀ Q z̃,   Q = Aᵀ H A,  H_jl = ∫_0^1 u^(j)_s u^(l)_s du
/// so Q(T)_jl = Q_jl · T^{k(j)+k(l)+1−2s} and ∂J/∂T = T^{−2s} Σ_jl (k(j)+k(l)+1−2s) Q_jl z̃_j z̃_l.

#include <Eigen/Core>
#include <Eigen/LU>

#include "dyntraj/polynomial.hpp"

namespace dyntraj::detail {

template <int S>
struct HermiteTables {
  static constexpr int kSize = 2 * S;
  using Matrix = Eigen::Matrix<double, kSize, kSize>;
  Matrix coefficient_map;  ///< A: scaled end values → coefficients in u
  Matrix cost;             ///< Q: scaled end values → ∫_0^1 (q^(s))² du
  Matrix cost_exponent;    ///< k(j) + k(l) + 1 − 2s: Q(T)_jl ∝ T^{cost_exponent_jl}

  HermiteTables() {
    Matrix end_values = Matrix::Zero();  // M: coefficients in u → scaled end values
    for (int k = 0; k < S; ++k)
      for (int j = 0; j < kSize; ++j) {
        end_values(k, j) = j == k ? kFallingFactorial[j][k] : 0.0;  // at u = 0
        end_values(S + k, j) = kFallingFactorial[j][k];             // at u = 1
      }
    coefficient_map = end_values.fullPivLu().inverse();
    Matrix h = Matrix::Zero();
    for (int j = S; j < kSize; ++j)
      for (int l = S; l < kSize; ++l)
        h(j, l) = kFallingFactorial[j][S] * kFallingFactorial[l][S] / static_cast<double>(j + l - 2 * S + 1);
    const Matrix q = coefficient_map.transpose() * h * coefficient_map;
    cost = 0.5 * (q + q.transpose());
    for (int j = 0; j < kSize; ++j)
      for (int l = 0; l < kSize; ++l) cost_exponent(j, l) = j % S + l % S + 1 - 2 * S;
  }
};

/// The tables of order s, computed once (thread-safe static initialisation).
template <int S>
[[nodiscard]] const HermiteTables<S>& hermite_tables() {
  static const HermiteTables<S> tables;
  return tables;
}

}  // namespace dyntraj::detail
