#pragma once
/// Test oracles for the minimum-derivative solver, written independently of its Hermite/banded
/// formulation: a dense KKT solve over all polynomial coefficients, Gauss–Legendre cost
/// integration, a Hermite interpolant built from end values by a small dense solve, and random
/// problems.

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <ostream>
#include <random>
#include <vector>

#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj::test {

/// One minimum-derivative problem, printable as a reproducer (17 significant digits).
struct Problem {
  Minimize minimize = Minimize::snap;
  std::vector<Waypoint> waypoints;
  std::vector<double> segment_times;

  [[nodiscard]] int s() const { return order_of(minimize); }
  [[nodiscard]] int segment_count() const { return static_cast<int>(segment_times.size()); }
};

inline std::ostream& operator<<(std::ostream& os, const Problem& p) {
  const auto vec = [&](const Eigen::Vector3d& v) {
    os << "[" << v[0] << ", " << v[1] << ", " << v[2] << "]";
  };
  const auto old_precision = os.precision(17);
  os << "{\"minimize\": \"" << to_string(p.minimize) << "\", \"waypoints\": [";
  static constexpr const char* kNames[] = {"position", "velocity", "acceleration", "jerk"};
  for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
    const Waypoint& w = p.waypoints[i];
    os << (i ? ", " : "") << "{\"position\": ";
    vec(w.position);
    for (int k = 1; k <= 3; ++k)
      if (const Eigen::Vector3d* d = w.fixed_derivative(k)) {
        os << ", \"" << kNames[k] << "\": ";
        vec(*d);
      }
    os << "}";
  }
  os << "], \"segment_times\": [";
  for (std::size_t i = 0; i < p.segment_times.size(); ++i)
    os << (i ? ", " : "") << p.segment_times[i];
  os << "]}";
  os.precision(old_precision);
  return os;
}

/// j!/(j−k)! (0 for k > j), computed here rather than taken from the library's table.
[[nodiscard]] inline double falling(int j, int k) {
  if (k > j) return 0.0;
  double r = 1.0;
  for (int i = 0; i < k; ++i) r *= j - i;
  return r;
}

/// Global start time of every waypoint.
[[nodiscard]] inline std::vector<double> waypoint_times(const Problem& p) {
  std::vector<double> t(p.waypoints.size(), 0.0);
  for (std::size_t i = 1; i < t.size(); ++i) t[i] = t[i - 1] + p.segment_times[i - 1];
  return t;
}

/// The fixed value of derivative k (0 = position) at waypoint i, or nullptr.
[[nodiscard]] inline const Eigen::Vector3d* condition(const Problem& p, int i, int k) {
  return k == 0 ? &p.waypoints[i].position : p.waypoints[i].fixed_derivative(k);
}

/// Positions plus fixed derivatives.
[[nodiscard]] inline int condition_count(const Problem& p) {
  int c = 0;
  for (std::size_t i = 0; i < p.waypoints.size(); ++i)
    for (int k = 0; k < p.s(); ++k) c += condition(p, static_cast<int>(i), k) != nullptr;
  return c;
}

/// Smallest over largest singular value of the homogeneous conditions applied to one polynomial of
/// degree < s over the whole time span. A zero-cost direction of the problem is exactly such a
/// polynomial (pieces of degree < s, glued with continuous derivatives 0..s−1, are one polynomial),
/// so a value near 0 means the minimiser is not unique and the dense KKT matrix is singular.
[[nodiscard]] inline double zero_cost_direction_margin(const Problem& p) {
  const int s = p.s();
  const std::vector<double> t = waypoint_times(p);
  const double total = t.back();
  Eigen::MatrixXd rows(condition_count(p), s);
  int r = 0;
  for (std::size_t i = 0; i < p.waypoints.size(); ++i)
    for (int k = 0; k < s; ++k) {
      if (condition(p, static_cast<int>(i), k) == nullptr) continue;
      const double u = t[i] / total;  // derivative k in u = t/total, up to the factor total^k
      for (int j = 0; j < s; ++j) rows(r, j) = falling(j, k) * (j >= k ? std::pow(u, j - k) : 0.0);
      ++r;
    }
  if (rows.rows() < s) return 0.0;
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(rows).singularValues();
  return sv[s - 1] / sv[0];
}

/// Coefficients of a trajectory in the normalised local time u = τ/T_i of each segment:
/// a[(i·3 + axis)·2s + j] = c_j · T_i^j. These are O(segment extent) whatever T_i is, which makes
/// them the natural quantity to compare.
[[nodiscard]] inline std::vector<double> normalised_coefficients(const PiecewisePolynomial& p) {
  std::vector<double> a(p.coefficients().size());
  const int count = p.coefficient_count();
  for (int i = 0; i < p.segment_count(); ++i)
    for (int axis = 0; axis < 3; ++axis) {
      const double* c = p.coefficients(i, axis);
      double power = 1.0;
      for (int j = 0; j < count; ++j, power *= p.segment_duration(i))
        a[(i * 3 + axis) * count + j] = c[j] * power;
    }
  return a;
}

/// H_jl = ∫_0^1 (u^j)^(s) (u^l)^(s) du in closed form: the cost Hessian of one unit segment.
[[nodiscard]] inline Eigen::MatrixXd unit_cost_hessian(int s) {
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(2 * s, 2 * s);
  for (int j = s; j < 2 * s; ++j)
    for (int l = s; l < 2 * s; ++l) h(j, l) = falling(j, s) * falling(l, s) / (j + l - 2 * s + 1);
  return h;
}

/// The dense reference: unknowns are all 2s coefficients (in u) of every segment, the cost is
/// Σ_i T_i^{1−2s} a_iᵀ H a_i, the equality constraints are the positions at both ends of every
/// segment, the fixed derivatives, and continuity of derivatives 1..s−1 at interior waypoints
/// (what the Hermite form shares; the optimality conditions must produce the rest). Solved as one
/// KKT system (equilibrated, LU with iterative refinement). Returns normalised coefficients (see
/// above), or nothing if the answer is not finite. The caller must exclude singular problems
/// (zero_cost_direction_margin): the KKT matrix is regular exactly when no zero-cost direction
/// exists, since these constraint rows are always independent.
[[nodiscard]] inline std::optional<std::vector<double>> solve_dense_kkt(const Problem& p) {
  const int s = p.s(), count = 2 * s, segments = p.segment_count();
  const int unknowns = segments * count;
  const Eigen::MatrixXd h = unit_cost_hessian(s);
  const auto var = [&](int segment, int j) { return segment * count + j; };
  const Eigen::Vector3d origin = p.waypoints[0].position;  // positions relative to it

  std::vector<Eigen::VectorXd> rows;
  std::vector<Eigen::RowVector3d> values;
  const auto add = [&](Eigen::VectorXd row, const Eigen::Vector3d& value) {
    rows.push_back(std::move(row));
    values.push_back(value.transpose());
  };
  // Derivative k (in τ, times T^k) of segment i at u = 0 or u = 1, as a row.
  const auto derivative_row = [&](int i, int k, bool at_end) {
    Eigen::VectorXd row = Eigen::VectorXd::Zero(unknowns);
    for (int j = k; j < count; ++j)
      if (at_end || j == k) row[var(i, j)] = falling(j, k);
    return row;
  };
  for (int i = 0; i < segments; ++i) {
    add(derivative_row(i, 0, false), p.waypoints[i].position - origin);
    add(derivative_row(i, 0, true), p.waypoints[i + 1].position - origin);
  }
  for (int i = 1; i < segments; ++i)
    for (int k = 1; k < s; ++k) {
      // p_{i−1}^(k)(T_{i−1}) = p_i^(k)(0); both sides multiplied by h^k, h = min(T), for scale.
      const double h_scale = std::min(p.segment_times[i - 1], p.segment_times[i]);
      const Eigen::VectorXd row =
          derivative_row(i - 1, k, true) * std::pow(h_scale / p.segment_times[i - 1], k) -
          derivative_row(i, k, false) * std::pow(h_scale / p.segment_times[i], k);
      add(row, Eigen::Vector3d::Zero());
    }
  for (int i = 0; i <= segments; ++i)
    for (int k = 1; k < s; ++k) {
      const Eigen::Vector3d* v = p.waypoints[i].fixed_derivative(k);
      if (v == nullptr) continue;
      const int segment = i < segments ? i : segments - 1;
      add(derivative_row(segment, k, i == segments), *v * std::pow(p.segment_times[segment], k));
    }

  const int constraints = static_cast<int>(rows.size());
  const int size = unknowns + constraints;
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(size, size);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(size, 3);
  for (int i = 0; i < segments; ++i)
    kkt.block(var(i, 0), var(i, 0), count, count) =
        2.0 * std::pow(p.segment_times[i], 1 - 2 * s) * h;
  for (int r = 0; r < constraints; ++r) {
    kkt.block(unknowns + r, 0, 1, unknowns) = rows[r].transpose();
    kkt.block(0, unknowns + r, unknowns, 1) = rows[r];
    rhs.row(unknowns + r) = values[r];
  }
  // The Hessian blocks span T^{1−2s} (≈ 1e8 between 0.2 s and 3 s segments for snap) against O(1)
  // constraint rows, which leaves the raw KKT matrix with a condition number near 1/ε. Symmetric
  // Ruiz equilibration (scale row and column r by 1/√max|row r|, repeated) removes that spread
  // without changing the solution: solve (D K D) y = D b, x = D y. Partial-pivoting LU plus two
  // steps of iterative refinement is both faster and, measured, ~4× more accurate here than
  // full-pivoting LU alone.
  Eigen::VectorXd d = Eigen::VectorXd::Ones(size);
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::VectorXd row_max =
        (d.asDiagonal() * kkt * d.asDiagonal()).cwiseAbs().rowwise().maxCoeff();
    d = d.cwiseQuotient(row_max.cwiseSqrt());
  }
  const Eigen::MatrixXd scaled = d.asDiagonal() * kkt * d.asDiagonal();
  const Eigen::MatrixXd b = d.asDiagonal() * rhs;
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(scaled);
  Eigen::MatrixXd y = lu.solve(b);
  for (int refinement = 0; refinement < 2; ++refinement) y += lu.solve(b - scaled * y);
  const Eigen::MatrixXd solution = d.asDiagonal() * y;
  if (!solution.allFinite()) return std::nullopt;
  std::vector<double> a(segments * 3 * count);
  for (int i = 0; i < segments; ++i)
    for (int axis = 0; axis < 3; ++axis)
      for (int j = 0; j < count; ++j)
        a[(i * 3 + axis) * count + j] = solution(var(i, j), axis) + (j == 0 ? origin[axis] : 0.0);
  return a;
}

/// n-point Gauss–Legendre nodes and weights on [0, 1], by Newton's method on P_n.
struct GaussLegendre {
  std::vector<double> nodes, weights;
  explicit GaussLegendre(int n) {
    for (int i = 0; i < n; ++i) {
      double x = std::cos(std::numbers::pi * (i + 0.75) / (n + 0.5));  // classical initial guess
      double derivative = 0.0;
      for (int iteration = 0; iteration < 100; ++iteration) {
        double p0 = 1.0, p1 = x;  // P_0, P_1, then the three-term recurrence up to P_n
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        derivative = n * (x * p1 - p0) / (x * x - 1.0);
        const double step = p1 / derivative;
        x -= step;
        if (std::abs(step) < 1e-16) break;
      }
      nodes.push_back(0.5 * (1.0 - x));
      weights.push_back(1.0 / ((1.0 - x * x) * derivative * derivative));  // 2/(…) halved for [0,1]
    }
  }
};

/// Σ_axes ∫ (p^(s))² dt by 8-point Gauss–Legendre per segment: exact for the degree 2(s−1) ≤ 6
/// integrand up to round-off, and computed from the trajectory's own τ-coefficients.
[[nodiscard]] inline double integrated_cost(const PiecewisePolynomial& p, int s) {
  static const GaussLegendre rule(8);
  double cost = 0.0;
  for (int i = 0; i < p.segment_count(); ++i) {
    const double T = p.segment_duration(i);
    for (int axis = 0; axis < 3; ++axis) {
      const Polynomial poly = p.polynomial(i, axis);
      for (std::size_t q = 0; q < rule.nodes.size(); ++q) {
        const double value = poly.evaluate(rule.nodes[q] * T, s);
        cost += rule.weights[q] * T * value * value;
      }
    }
  }
  return cost;
}

/// Derivatives 0..s−1 at every waypoint (rows: waypoint·s + order), read off a trajectory: the
/// right segment at τ = 0, the last waypoint from the last segment's end.
[[nodiscard]] inline Eigen::MatrixXd end_values(const PiecewisePolynomial& p, int s) {
  const int n = p.segment_count() + 1;
  Eigen::MatrixXd x(n * s, 3);
  for (int i = 0; i < n; ++i) {
    const int segment = std::min(i, n - 2);
    const double tau = i < n - 1 ? 0.0 : p.segment_duration(segment);
    for (int axis = 0; axis < 3; ++axis)
      for (int k = 0; k < s; ++k) x(i * s + k, axis) = p.polynomial(segment, axis).evaluate(tau, k);
  }
  return x;
}

/// The piecewise Hermite interpolant of degree 2s−1 with the given end values (as from
/// end_values), each segment from its own 2s×2s solve in u = τ/T.
[[nodiscard]] inline PiecewisePolynomial hermite_trajectory(const std::vector<double>& T,
                                                            const Eigen::MatrixXd& x, int s) {
  const int count = 2 * s, segments = static_cast<int>(T.size());
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(count, count);
  for (int k = 0; k < s; ++k)
    for (int j = k; j < count; ++j) {
      if (j == k) m(k, j) = falling(j, k);
      m(s + k, j) = falling(j, k);
    }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(m);
  std::vector<double> c(segments * 3 * count);
  for (int i = 0; i < segments; ++i) {
    Eigen::MatrixXd rhs(count, 3);
    for (int k = 0; k < s; ++k) {
      rhs.row(k) = x.row(i * s + k) * std::pow(T[i], k);
      rhs.row(s + k) = x.row((i + 1) * s + k) * std::pow(T[i], k);
    }
    const Eigen::MatrixXd a = lu.solve(rhs);
    for (int axis = 0; axis < 3; ++axis)
      for (int j = 0; j < count; ++j)
        c[(i * 3 + axis) * count + j] = a(j, axis) / std::pow(T[i], j);
  }
  return PiecewisePolynomial(T, count, std::move(c));
}

/// Shape of random problems.
struct RandomShape {
  int min_waypoints = 2;
  int max_waypoints = 40;
  double min_time = 0.2;  ///< [s]
  double max_time = 3.0;  ///< [s]
  double extent = 10.0;   ///< positions uniform in [−extent, extent]³ [m]
  bool log_uniform_times = false;
};

/// A random problem with mixed random fixed derivatives (orders < s), at least s conditions, and
/// no zero-cost direction (so the minimiser is unique and the dense KKT matrix regular).
[[nodiscard]] inline Problem random_problem(std::mt19937& rng, Minimize minimize,
                                            const RandomShape& shape = {}) {
  const int s = order_of(minimize);
  std::uniform_int_distribution<int> size(shape.min_waypoints, shape.max_waypoints);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> uniform01(0.0, 1.0);
  const double fix_probability[] = {0.0, 0.15, 0.5};  // per problem: none, a few, many fixed
  for (;;) {
    Problem p;
    p.minimize = minimize;
    const int n = size(rng);
    for (int i = 0; i + 1 < n; ++i) {
      const double f = uniform01(rng);
      p.segment_times.push_back(shape.log_uniform_times
                                    ? shape.min_time * std::pow(shape.max_time / shape.min_time, f)
                                    : shape.min_time + (shape.max_time - shape.min_time) * f);
    }
    const double probability = fix_probability[std::uniform_int_distribution<int>(0, 2)(rng)];
    for (int i = 0; i < n; ++i) {
      Waypoint w;
      w.id = i;
      w.position = shape.extent * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
      // Derivative magnitudes typical of the adjacent segment: extent / T^k.
      const double T = p.segment_times[std::min(i, n - 2)];
      for (int k = 1; k < s; ++k) {
        if (uniform01(rng) >= probability) continue;
        const Eigen::Vector3d v =
            0.3 * shape.extent / std::pow(T, k) * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
        (k == 1 ? w.velocity : k == 2 ? w.acceleration : w.jerk) = v;
      }
      p.waypoints.push_back(w);
    }
    if (condition_count(p) < s) continue;  // the low-degree case is tested on its own
    if (zero_cost_direction_margin(p) < 1e-6) continue;
    return p;
  }
}

}  // namespace dyntraj::test
