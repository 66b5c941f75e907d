#pragma once
// Internal: derivatives of the unit-segment Hermite interpolant at evenly spaced samples, for the
// sampled limit penalties of the time allocator and of the aggressiveness stage.

#include <Eigen/Core>
#include <cmath>

#include "dyntraj/detail/hermite.hpp"

namespace dyntraj::detail {

/// Sample weights: with scaled end values z̃_l = T^{k(l)} z_l (hermite.hpp), the derivative of
/// order r (1..3) at the K samples u_k = k/(K−1), both ends included, is T^{−r} · at[r] z̃ (one row
/// per sample u_k).
template <int S, int K>
struct HermiteSampleRows {
  using Matrix = Eigen::Matrix<double, K, 2 * S>;
  Matrix at[4];
  HermiteSampleRows() {
    const auto& map = hermite_tables<S>().coefficient_map;
    for (int r = 1; r <= 3; ++r) {
      Matrix basis = Matrix::Zero();  // d^r/du^r u^j at u_k
      for (int k = 0; k < K; ++k) {
        const double u = static_cast<double>(k) / (K - 1);
        for (int j = r; j < 2 * S; ++j) basis(k, j) = kFallingFactorial[j][r] * std::pow(u, j - r);
      }
      at[r] = basis * map;
    }
  }
  /// The rows, built once per (S, K).
  static const HermiteSampleRows& get() {
    static const HermiteSampleRows rows;
    return rows;
  }
};

}  // namespace dyntraj::detail
