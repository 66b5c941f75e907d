#pragma once
/// Cholesky factorisation of a tiny fixed-size SPD block (m ≤ 3 here) with plain loops, instead of
/// Eigen's general LLT (docs/design.md, Decisions).

#include <Eigen/Core>
#include <cmath>

namespace dyntraj::detail {

template <int M>
class SmallCholesky {
 public:
  using Matrix = Eigen::Matrix<double, M, M>;

  /// Factors A = L Lᵀ. Returns false if a pivot is not positive.
  bool compute(const Matrix& a) {
    for (int j = 0; j < M; ++j) {
      double d = a(j, j);
      for (int k = 0; k < j; ++k) d -= l_(j, k) * l_(j, k);
      if (!(d > 0.0)) return false;
      l_(j, j) = std::sqrt(d);
      inverse_diagonal_[j] = 1.0 / l_(j, j);
      for (int i = j + 1; i < M; ++i) {
        double v = a(i, j);
        for (int k = 0; k < j; ++k) v -= l_(i, k) * l_(j, k);
        l_(i, j) = v * inverse_diagonal_[j];
      }
    }
    return true;
  }

  /// The pivot L_jj² of row j.
  [[nodiscard]] double pivot(int j) const noexcept { return l_(j, j) * l_(j, j); }

  /// B ← A⁻¹ B in place, for any number of columns.
  template <typename Derived>
  void solve_in_place(Eigen::MatrixBase<Derived>& b) const {
    for (int c = 0; c < b.cols(); ++c) {
      for (int i = 0; i < M; ++i) {  // L y = b
        double v = b(i, c);
        for (int k = 0; k < i; ++k) v -= l_(i, k) * b(k, c);
        b(i, c) = v * inverse_diagonal_[i];
      }
      for (int i = M - 1; i >= 0; --i) {  // Lᵀ x = y
        double v = b(i, c);
        for (int k = i + 1; k < M; ++k) v -= l_(k, i) * b(k, c);
        b(i, c) = v * inverse_diagonal_[i];
      }
    }
  }
  template <typename Derived>
  [[nodiscard]] typename Derived::PlainObject solve(const Eigen::MatrixBase<Derived>& b) const {
    typename Derived::PlainObject x = b;
    solve_in_place(x);
    return x;
  }

 private:
  Matrix l_ = Matrix::Zero();
  double inverse_diagonal_[M] = {};
};

}  // namespace dyntraj::detail
