#pragma once
/// Minimum-acceleration, -jerk and -snap piecewise polynomials through waypoints, for fixed
/// segment times, in O(n) time and memory.

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dyntraj/detail/hermite.hpp"
#include "dyntraj/detail/minimum_derivative_system.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/input_domain.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj {

/// The derivative s whose squared norm is integrated: J = Σ_axes ∫ (p^(s))² dt. Pieces have degree
/// 2s − 1, so 2s coefficients per axis.
enum class Minimize : int { acceleration = 2, jerk = 3, snap = 4 };

[[nodiscard]] inline std::string_view to_string(Minimize m) noexcept {
  switch (m) {
    case Minimize::acceleration:
      return "acceleration";
    case Minimize::jerk:
      return "jerk";
    case Minimize::snap:
      return "snap";
  }
  return "unknown";
}
[[nodiscard]] inline std::optional<Minimize> minimize_from_string(std::string_view name) noexcept {
  for (Minimize m : {Minimize::acceleration, Minimize::jerk, Minimize::snap})
    if (name == to_string(m)) return m;
  return std::nullopt;
}
/// s as an integer (2, 3 or 4).
[[nodiscard]] constexpr int order_of(Minimize m) noexcept { return static_cast<int>(m); }

struct MinimumDerivativeResult {
  PiecewisePolynomial trajectory;     ///< through every waypoint, 2s coefficients per axis
  double cost = 0.0;                  ///< J = Σ_axes ∫ (p^(s))² dt [m²/s^(2s−1)]
  std::vector<double> cost_gradient;  ///< ∂J/∂T_i at the optimum, one per segment
};

/// Throws InvalidInput naming the field unless: at least two waypoints, one time per segment in
/// (0, kMaxMagnitude], every coordinate of a position or fixed derivative within ±kMaxMagnitude
/// (input_domain.hpp), and no fixed derivative of order ≥ s.
inline void validate_minimum_derivative_input(std::span<const Waypoint> waypoints,
                                              std::span<const double> segment_times,
                                              Minimize minimize) {
  const auto field = [](std::size_t i, const char* name) {
    return "waypoints[" + std::to_string(i) + "]." + name;
  };
  if (waypoints.size() < 2)
    throw InvalidInput("waypoints: need at least 2, got " + std::to_string(waypoints.size()));
  if (segment_times.size() != waypoints.size() - 1)
    throw InvalidInput("segment_times: need " + std::to_string(waypoints.size() - 1) +
                       " (one per segment), got " + std::to_string(segment_times.size()));
  for (std::size_t i = 0; i < segment_times.size(); ++i)
    if (!(segment_times[i] > 0.0 && segment_times[i] <= kMaxMagnitude))
      throw InvalidInput("segment_times[" + std::to_string(i) +
                         "] must be > 0 and <= " + detail::describe_number(kMaxMagnitude) +
                         ", got " + detail::describe_number(segment_times[i]));
  static constexpr const char* kNames[] = {"position", "velocity", "acceleration", "jerk"};
  const auto coordinates = [&](const Eigen::Vector3d& v, std::size_t i, int k) {
    detail::expect_coordinates(v, field(i, kNames[k]));
  };
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    coordinates(waypoints[i].position, i, 0);
    for (int k = 1; k <= 3; ++k) {
      const Eigen::Vector3d* d = waypoints[i].fixed_derivative(k);
      if (d == nullptr) continue;
      if (k >= order_of(minimize))
        throw InvalidInput(field(i, kNames[k]) + " is fixed, but minimising " +
                           std::string(to_string(minimize)) +
                           " allows fixing derivatives of order < " +
                           std::to_string(order_of(minimize)) + " only");
      coordinates(*d, i, k);
    }
  }
}

namespace detail {

/// Number of conditions c: positions plus fixed derivative vectors (below s).
template <int S>
int condition_count(std::span<const Waypoint> waypoints) {
  int conditions = 0;
  for (const Waypoint& w : waypoints) {
    ++conditions;
    for (int k = 1; k < S; ++k) conditions += w.fixed_derivative(k) != nullptr;
  }
  return conditions;
}

/// The few-constraint case: with fewer conditions c (positions plus fixed derivatives) than s, the
/// minimum cost 0 is reached by a whole family of polynomials of degree < s. We return the unique
/// one of lowest degree c − 1 (minimum snap, then minimum jerk, … lexicographically: two free
/// waypoints give the straight line at constant speed).
template <int S>
MinimumDerivativeResult solve_low_degree(std::span<const Waypoint> waypoints,
                                         std::span<const double> T) {
  const int n = static_cast<int>(waypoints.size());
  std::vector<double> t(n, 0.0);
  for (int i = 1; i < n; ++i) t[i] = t[i - 1] + T[i - 1];
  const double total = t.back();
  // A fixed zero derivative of an order the polynomial does not reach holds by itself (a jerk of
  // 0 on a quadratic): drop such conditions until every order left is below their count.
  std::vector<std::pair<int, int>> conditions;  // (waypoint, order)
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < S; ++k)
      if (k == 0 || waypoints[i].fixed_derivative(k) != nullptr) conditions.emplace_back(i, k);
  for (bool dropped = true; dropped;) {
    dropped = false;
    const int count = static_cast<int>(conditions.size());
    for (auto it = conditions.begin(); it != conditions.end(); ++it)
      if (it->second >= count && waypoints[it->first].fixed_derivative(it->second)->isZero(0.0)) {
        conditions.erase(it);
        dropped = true;
        break;
      }
  }
  const int c = static_cast<int>(conditions.size());
  // Conditions on g (coefficients in u = t/total, positions relative to the first waypoint).
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(c, c);
  Eigen::MatrixXd rhs(c, 3);
  int row = 0;
  for (const auto& [i, k] : conditions) {
    const double u = t[i] / total;
    {
      const Eigen::Vector3d* d = k == 0 ? &waypoints[i].position : waypoints[i].fixed_derivative(k);
      for (int j = k; j < c; ++j) m(row, j) = kFallingFactorial[j][k] * std::pow(u, j - k);
      rhs.row(row) = k == 0 ? (*d - waypoints[0].position).transpose().eval()
                            : (*d * std::pow(total, k)).transpose().eval();
      ++row;
    }
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(m);
  if (!lu.isInvertible())
    throw InvalidInput(
        "waypoints: the fixed derivatives contradict each other or do not determine a "
        "unique trajectory");
  const Eigen::MatrixXd g = lu.solve(rhs);
  constexpr int kCount = 2 * S;
  std::vector<double> coefficients((n - 1) * 3 * kCount, 0.0);
  for (int i = 0; i + 1 < n; ++i) {
    const double u = t[i] / total;
    for (int axis = 0; axis < 3; ++axis)
      for (int k = 0; k < c; ++k) {
        double value = 0.0;  // d^k/du^k at u_i
        for (int j = k; j < c; ++j)
          value += g(j, axis) * kFallingFactorial[j][k] * std::pow(u, j - k);
        value /= kFallingFactorial[k][k] * std::pow(total, k);  // τ-coefficient: p^(k)(t_i) / k!
        coefficients[(i * 3 + axis) * kCount + k] =
            value + (k == 0 ? waypoints[0].position[axis] : 0.0);
      }
  }
  return {
      PiecewisePolynomial(std::vector<double>(T.begin(), T.end()), kCount, std::move(coefficients)),
      0.0, std::vector<double>(n - 1, 0.0)};
}

/// The banded O(n) solve (see MinimumDerivativeSystem), in a caller-owned workspace.
template <int S>
MinimumDerivativeResult solve_banded(MinimumDerivativeSystem<S>& system,
                                     std::span<const Waypoint> waypoints,
                                     std::span<const double> T) {
  system.set_waypoints(waypoints);
  system.solve(T);
  MinimumDerivativeResult result;
  result.cost = system.cost();
  result.cost_gradient.resize(T.size());
  system.cost_gradient(result.cost_gradient);
  result.trajectory = system.checked_trajectory();
  return result;
}

}  // namespace detail

/// The solver of `solve_minimum_derivative` as an object that keeps its O(n) workspace between
/// calls, so repeated solves (an optimiser loop, a replanner) do not allocate and fault in fresh
/// pages each time. Not thread-safe: one solver per thread.
class MinimumDerivativeSolver {
 public:
  explicit MinimumDerivativeSolver(Minimize minimize = Minimize::snap) : minimize_(minimize) {}

  [[nodiscard]] Minimize minimize() const noexcept { return minimize_; }

  /// See solve_minimum_derivative.
  [[nodiscard]] MinimumDerivativeResult solve(std::span<const Waypoint> waypoints,
                                              std::span<const double> segment_times) {
    validate_minimum_derivative_input(waypoints, segment_times, minimize_);
    switch (minimize_) {
      case Minimize::acceleration:
        return solve_with<2>(acceleration_, waypoints, segment_times);
      case Minimize::jerk:
        return solve_with<3>(jerk_, waypoints, segment_times);
      case Minimize::snap:
        break;
    }
    return solve_with<4>(snap_, waypoints, segment_times);
  }

 private:
  template <int S>
  static MinimumDerivativeResult solve_with(detail::MinimumDerivativeSystem<S>& system,
                                            std::span<const Waypoint> waypoints,
                                            std::span<const double> T) {
    return detail::condition_count<S>(waypoints) < S
               ? detail::solve_low_degree<S>(waypoints, T)
               : detail::solve_banded<S>(system, waypoints, T);
  }

  Minimize minimize_;
  detail::MinimumDerivativeSystem<2> acceleration_;
  detail::MinimumDerivativeSystem<3> jerk_;
  detail::MinimumDerivativeSystem<4> snap_;
};

/// Minimises J = Σ_axes ∫_0^{ΣT} (p^(s)(t))² dt over piecewise polynomials of degree 2s − 1 that
/// pass every waypoint's position at t_i = T_0 + … + T_{i−1} and meet every fixed derivative there.
/// Free derivatives (the two ends included) take their natural, optimal values, which makes the
/// result C^{2s−2} at every waypoint where only the position is fixed. O(n) time and memory.
///
/// When the conditions (positions plus fixed derivatives) number fewer than s, zero cost is reached
/// by a family of polynomials; the result is then the unique one of lowest degree (e.g. the
/// straight line at constant speed through two free waypoints).
///
/// Throws InvalidInput naming the field for bad input (see validate_minimum_derivative_input),
/// when the constraints do not determine a unique optimum, and when the result would miss the
/// tolerances of docs/accuracy.md in double precision (segment times too disparate,
/// detail::accuracy_problem): never a trajectory that is silently out of tolerance.
[[nodiscard]] inline MinimumDerivativeResult solve_minimum_derivative(
    std::span<const Waypoint> waypoints, std::span<const double> segment_times,
    Minimize minimize = Minimize::snap) {
  return MinimumDerivativeSolver(minimize).solve(waypoints, segment_times);
}

/// The same with the times as a braced list: `solve_minimum_derivative(waypoints, {2.0, 1.5})`
/// (a braced list does not convert to std::span before C++26).
[[nodiscard]] inline MinimumDerivativeResult solve_minimum_derivative(
    std::span<const Waypoint> waypoints, std::initializer_list<double> segment_times,
    Minimize minimize = Minimize::snap) {
  return solve_minimum_derivative(
      waypoints, std::span<const double>(segment_times.begin(), segment_times.size()), minimize);
}

}  // namespace dyntraj
