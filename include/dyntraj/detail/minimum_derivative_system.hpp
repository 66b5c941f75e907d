#pragma once
/// The banded optimality system of the minimum-derivative problem, kept alive between solves so
/// time allocation can reuse its factorisation for gradients (one adjoint solve, docs/design.md).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "dyntraj/detail/hermite.hpp"
#include "dyntraj/detail/small_cholesky.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj::detail {

/// Tolerance of docs/accuracy.md: the trajectory at every waypoint time within this of the
/// waypoint, relative to max(1 m, largest |coordinate|).
inline constexpr double kWaypointTolerance = 1e-9;

/// Empty if the trajectory of a minimum-derivative solve (pieces of degree 2s − 1 through
/// `positions`) passes its last waypoint within kWaypointTolerance when evaluated as its users do
/// (Horner on the stored coefficients over the stored duration); otherwise why not. Every other
/// waypoint is a segment's constant term, exact by construction. Round-off, not the method, is what
/// can fail: with segment times spanning decades, the derivatives a short segment forces along the
/// chain give the last polynomial terms c_j·T^j far above its extent, so the sum at its far end is
/// not representable to the tolerance in double.
/// (Continuity of the high derivatives is not checked here: derivatives that are ~0 everywhere
/// have relative jumps of pure round-off, and no robust scale for them was found yet.)
template <int S>
std::string accuracy_problem(const PiecewisePolynomial& p,
                             std::span<const Eigen::Vector3d> positions) {
  static constexpr const char* kNames[] = {"", "", "acceleration", "jerk", "snap"};
  const int last = p.segment_count() - 1;
  if (last < 0) return {};
  double scale = 1.0;
  for (const Eigen::Vector3d& w : positions) scale = std::max(scale, w.cwiseAbs().maxCoeff());
  const double T = p.segment_duration(last);
  Eigen::Vector3d end;
  for (int axis = 0; axis < 3; ++axis) {
    const double* c = p.coefficients(last, axis);
    double value = 0.0;
    for (int j = 2 * S - 1; j >= 0; --j) value = value * T + c[j];
    end[axis] = value;
  }
  const double error = (end - positions[last + 1]).norm() / scale;
  if (error <= kWaypointTolerance) return {};
  char text[400];
  std::snprintf(
      text, sizeof text,
      "segment_times: too disparate for minimum %s: the position at waypoint %d (t = %.9g s) "
      "would be off by %.1e relative (tolerance %.0e) in double precision; keep the segment "
      "times within fewer decades of each other, neighbours closer",
      kNames[S], last + 1, p.duration(), error, kWaypointTolerance);
  return std::string(text);
}

/// Unknowns: the derivatives of orders 1..s−1 at every waypoint, m = s−1 per waypoint, one column
/// per axis (the three axes share one matrix). Segment i couples only waypoints i and i+1, so the
/// normal equations ∂J/∂x = 0 are block tridiagonal (m×m blocks) and symmetric positive definite;
/// they are solved by one block-Cholesky sweep in O(n). A fixed derivative keeps its row as the
/// identity equation x = value with its column moved to the right-hand side: the block size stays
/// m, the matrix stays SPD, and the adjoint of a fixed entry is exactly zero.
///
/// Storage: diagonal_[i] holds the Schur complement D'_i after `solve`, upper_[i] = A_{i,i+1}
/// (unchanged), factor_[i] = chol(D'_i), x_[i] the solution: O(n) blocks in all.
template <int S>
class MinimumDerivativeSystem {
 public:
  static constexpr int m = S - 1;
  static constexpr int kCount = 2 * S;
  using Block = Eigen::Matrix<double, m, m>;
  using Rhs = Eigen::Matrix<double, m, 3>;
  using SegmentMatrix = typename HermiteTables<S>::Matrix;
  /// End values of one segment, unscaled: rows [p(0) … p^(s−1)(0), p(T) … p^(s−1)(T)] with the
  /// positions taken relative to the segment's first waypoint (row 0 is zero).
  using EndValues = Eigen::Matrix<double, kCount, 3>;

  /// Copies positions and fixed derivatives; input must already be validated.
  void set_waypoints(std::span<const Waypoint> waypoints) {
    n_ = static_cast<int>(waypoints.size());
    origin_.resize(n_);
    fixed_.assign(n_, Rhs::Zero());
    is_fixed_.assign(n_ * m, 0);
    for (int i = 0; i < n_; ++i) {
      origin_[i] = waypoints[i].position;
      for (int k = 1; k < S; ++k)
        if (const Eigen::Vector3d* v = waypoints[i].fixed_derivative(k)) {
          fixed_[i].row(k - 1) = v->transpose();
          is_fixed_[i * m + k - 1] = 1;
        }
    }
    diagonal_.resize(n_);
    upper_.resize(n_ - 1);
    x_.resize(n_);
    factor_.resize(n_);
  }

  [[nodiscard]] int waypoint_count() const noexcept { return n_; }
  [[nodiscard]] bool is_fixed(int waypoint, int order) const noexcept {
    return is_fixed_[waypoint * m + order - 1];
  }

  /// Assembles, factors and solves for segment times T (validated: finite, > 0). Throws
  /// InvalidInput when a pivot vanishes: the constraints then leave a zero-cost direction and the
  /// minimiser is not unique (a Birkhoff-singular configuration).
  void solve(std::span<const double> T) {
    T_.assign(T.begin(), T.end());
    std::vector<Rhs>& rhs = x_;  // solved in place
    for (int i = 0; i < n_; ++i) {
      diagonal_[i].setZero();
      rhs[i].setZero();
    }
    for (int i = 0; i + 1 < n_; ++i) {
      const SegmentMatrix q = segment_cost_matrix(T_[i]);
      // A constant has zero cost, so the position columns act on Δp only: 1e4 m coordinates cost
      // no digits.
      const Eigen::RowVector3d dp = (origin_[i + 1] - origin_[i]).transpose();
      diagonal_[i] += q.template block<m, m>(1, 1);
      diagonal_[i + 1] += q.template block<m, m>(S + 1, S + 1);
      upper_[i] = q.template block<m, m>(1, S + 1);
      rhs[i] -= q.template block<m, 1>(1, S) * dp;
      rhs[i + 1] -= q.template block<m, 1>(S + 1, S) * dp;
    }
    for (int i = 0; i < n_; ++i)
      for (int r = 0; r < m; ++r) {
        if (!is_fixed_[i * m + r]) continue;
        const Eigen::RowVector3d value = fixed_[i].row(r);
        rhs[i] -= diagonal_[i].col(r) * value;
        if (i > 0) rhs[i - 1] -= upper_[i - 1].col(r) * value;
        if (i + 1 < n_) rhs[i + 1] -= upper_[i].row(r).transpose() * value;
        diagonal_[i].row(r).setZero();
        diagonal_[i].col(r).setZero();
        diagonal_[i](r, r) = 1.0;
        if (i > 0) upper_[i - 1].col(r).setZero();
        if (i + 1 < n_) upper_[i].row(r).setZero();
      }
    for (int i = 0; i < n_; ++i)
      for (int r = 0; r < m; ++r)
        if (is_fixed_[i * m + r]) rhs[i].row(r) = fixed_[i].row(r);

    for (int i = 0; i < n_; ++i) {
      const Eigen::Matrix<double, m, 1> before = diagonal_[i].diagonal();
      if (i > 0)
        diagonal_[i].noalias() -= upper_[i - 1].transpose() * factor_[i - 1].solve(upper_[i - 1]);
      bool degenerate = !factor_[i].compute(diagonal_[i]);
      for (int k = 0; k < m && !degenerate; ++k)
        degenerate = !(factor_[i].pivot(k) > 1e-12 * before[k]);
      if (degenerate)
        throw InvalidInput("waypoints: the constraints around waypoint " + std::to_string(i) +
                           " do not determine a unique minimum-derivative trajectory; fix or free "
                           "a derivative there");
    }
    substitute(rhs);
  }

  /// Solves A y = rhs in place with the factorisation of the last `solve` (the adjoint system:
  /// A is symmetric).
  void substitute(std::vector<Rhs>& rhs) const {
    for (int i = 1; i < n_; ++i)
      rhs[i].noalias() -= upper_[i - 1].transpose() * factor_[i - 1].solve(rhs[i - 1]);
    factor_[n_ - 1].solve_in_place(rhs[n_ - 1]);
    for (int i = n_ - 2; i >= 0; --i) {
      rhs[i].noalias() -= upper_[i] * rhs[i + 1];
      factor_[i].solve_in_place(rhs[i]);
    }
  }

  /// Derivatives 1..s−1 at waypoint i (rows) per axis (columns), after `solve`.
  [[nodiscard]] const Rhs& derivatives(int i) const noexcept { return x_[i]; }
  [[nodiscard]] double segment_time(int i) const noexcept { return T_[i]; }

  [[nodiscard]] EndValues end_values(int i) const {
    EndValues z;
    z.row(0).setZero();
    z.row(S) = (origin_[i + 1] - origin_[i]).transpose();
    z.template middleRows<m>(1) = x_[i];
    z.template middleRows<m>(S + 1) = x_[i + 1];
    return z;
  }

  /// Q(T)_jl = Q_jl · T^{k(j)+k(l)+1−2s} (k(j) = j mod s): the segment's cost in unscaled values,
  /// computed as T^{1−2s} · D Q D with D = diag(T^{k(j)}).
  [[nodiscard]] static SegmentMatrix segment_cost_matrix(double T) {
    Eigen::Matrix<double, kCount, 1> d;
    d[0] = 1.0;
    for (int k = 1; k < S; ++k) d[k] = d[k - 1] * T;
    d.template tail<S>() = d.template head<S>();
    double base = 1.0 / T;  // T^{1−2s}
    for (int e = 1; e < 2 * S - 1; ++e) base /= T;
    return (base * d * d.transpose()).cwiseProduct(hermite_tables<S>().cost);
  }
  /// dQ(T)/dT = Q(T) ∘ (k(j)+k(l)+1−2s) / T.
  [[nodiscard]] static SegmentMatrix segment_cost_matrix_derivative(double T) {
    return segment_cost_matrix(T).cwiseProduct(hermite_tables<S>().cost_exponent) / T;
  }

  /// J = Σ_axes Σ_i z_iᵀ Q(T_i) z_i.
  [[nodiscard]] double cost() const {
    // Evaluated as T^{1−2s} · a_hᵀ H_h a_h from the coefficients a_h of u^s … u^{2s−1} (a = A z̃),
    // not as zᵀQ(T)z: that form cancels terms of size |z|ᵀ|Q||z| down to J and lost up to 1e−8
    // relative (and the sign when J ≈ 0); H_h, the Gram matrix of (u^j)^(s), is positive definite.
    const SegmentMatrix& a1 = hermite_tables<S>().coefficient_map;
    Eigen::Matrix<double, S, S> h;  // H_h = ∫_0^1 (u^{s+j})^(s) (u^{s+l})^(s) du
    for (int j = 0; j < S; ++j)
      for (int l = 0; l < S; ++l)
        h(j, l) = kFallingFactorial[S + j][S] * kFallingFactorial[S + l][S] /
                  static_cast<double>(j + l + 1);
    double J = 0.0;
    for (int i = 0; i + 1 < n_; ++i) {
      EndValues z = end_values(i);  // scaled to z̃: row of order k times T^k
      double power = 1.0;
      for (int k = 1; k < S; ++k) {
        power *= T_[i];
        z.row(k) *= power;
        z.row(S + k) *= power;
      }
      const Eigen::Matrix<double, S, 3> a = a1.template bottomRows<S>() * z;
      // A sum of squares: round-off must not make it negative.
      J += std::max(0.0, (a.transpose() * h * a).trace()) / std::pow(T_[i], 2 * S - 1);
    }
    return J;
  }
  /// ∂J*/∂T_i by the envelope theorem: the partial derivative of segment i's closed-form cost with
  /// its end values held at the optimum (no extra solve).
  void cost_gradient(std::span<double> gradient) const {
    for (int i = 0; i + 1 < n_; ++i) {
      const EndValues z = end_values(i);
      gradient[i] = (z.transpose() * segment_cost_matrix_derivative(T_[i]) * z).trace();
    }
  }

  /// The trajectory of the last `solve`: coefficients a = A z̃ in u = τ/T, then c_j = a_j / T^j.
  [[nodiscard]] PiecewisePolynomial trajectory() const {
    const SegmentMatrix& a1 = hermite_tables<S>().coefficient_map;
    std::vector<double> coefficients((n_ - 1) * 3 * kCount);
    for (int i = 0; i + 1 < n_; ++i) {
      double power[kCount];
      power[0] = 1.0;
      for (int j = 1; j < kCount; ++j) power[j] = power[j - 1] * T_[i];
      EndValues z = end_values(i);
      for (int j = 0; j < kCount; ++j) z.row(j) *= power[j % S];
      const EndValues a = a1 * z;
      for (int axis = 0; axis < 3; ++axis) {
        double* c = coefficients.data() + (i * 3 + axis) * kCount;
        c[0] = origin_[i][axis];
        for (int j = 1; j < kCount; ++j) c[j] = a(j, axis) / power[j];
      }
    }
    return PiecewisePolynomial(T_, kCount, std::move(coefficients));
  }

  /// `trajectory()` for results that leave the library: throws InvalidInput unless it meets the
  /// waypoint tolerance of docs/accuracy.md (see accuracy_problem). Kept out of `solve`, which time
  /// allocation calls ~50 times per generation; results that leave the library go through it.
  [[nodiscard]] PiecewisePolynomial checked_trajectory() const {
    PiecewisePolynomial p = trajectory();
    if (const std::string problem = accuracy_problem<S>(p, origin_); !problem.empty())
      throw InvalidInput(problem);
    return p;
  }

 private:
  int n_ = 0;
  std::vector<Eigen::Vector3d> origin_;  ///< waypoint positions [m]
  std::vector<Rhs> fixed_;               ///< fixed derivative values (rows by order − 1)
  std::vector<char> is_fixed_;           ///< [waypoint · m + order − 1]
  std::vector<double> T_;
  std::vector<Block> diagonal_;
  std::vector<Block> upper_;
  std::vector<SmallCholesky<m>> factor_;
  std::vector<Rhs> x_;
};

}  // namespace dyntraj::detail
