// Heading planning: the unwrapped yaw targets, a one-axis minimum-derivative solve between the
// waypoints that give one, and its re-expression on the position trajectory's segments.

#include "dyntraj/yaw.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "dyntraj/feasibility.hpp"

namespace dyntraj {

namespace {

/// Replaces the m ascending coefficients of c(τ) by those of c(τ + δ) (repeated synthetic
/// division).
void taylor_shift(double* c, int m, double delta) {
  for (int k = 0; k + 1 < m; ++k)
    for (int j = m - 2; j >= k; --j) c[j] += delta * c[j + 1];
}

/// Time at which waypoint i is reached: the start of segment i, the end for the last.
double time_of_waypoint(const PiecewisePolynomial& p, int i) {
  return i >= p.segment_count() ? p.duration() : p.segment_start(i);
}

/// ψ as a 3-D trajectory (ψ, 0, 0) with the position's segments, for the exact maxima.
PiecewisePolynomial yaw_as_trajectory(const PiecewisePolynomial& p) {
  const int count = p.yaw_coefficient_count();
  std::vector<double> c(static_cast<std::size_t>(p.segment_count()) * 3 * count, 0.0);
  for (int i = 0; i < p.segment_count(); ++i)
    std::copy_n(p.yaw_coefficients(i), count,
                c.begin() + static_cast<std::ptrdiff_t>(i) * 3 * count);
  return PiecewisePolynomial(p.segment_durations(), count, std::move(c));
}

}  // namespace

double shortest_turn(double from, double to) noexcept {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  // fmod is exact, so reducing each angle first keeps a huge one from swallowing the other.
  double d = std::fmod(std::fmod(to, kTwoPi) - std::fmod(from, kTwoPi), kTwoPi);  // (−2π, 2π)
  if (d > std::numbers::pi) d -= kTwoPi;
  if (d <= -std::numbers::pi) d += kTwoPi;
  return d;
}

bool gives_yaw(std::span<const Waypoint> waypoints) noexcept {
  return std::any_of(waypoints.begin(), waypoints.end(),
                     [](const Waypoint& w) { return w.yaw.has_value(); });
}

PiecewisePolynomial plan_yaw(const PiecewisePolynomial& trajectory,
                             std::span<const Waypoint> waypoints,
                             const YawPlanningOptions& options) {
  const int n = static_cast<int>(waypoints.size());
  if (trajectory.empty() || n != trajectory.segment_count() + 1)
    throw InvalidInput("waypoints: need one per segment boundary (" +
                       std::to_string(trajectory.segment_count() + 1) + "), got " +
                       std::to_string(n));
  std::vector<int> knots;  // waypoints that give a yaw
  for (int i = 0; i < n; ++i) {
    const Waypoint& w = waypoints[i];
    const std::string field = "waypoints[" + std::to_string(i) + "].";
    if (w.yaw_rate && !w.yaw) throw InvalidInput(field + "yaw_rate is given without a yaw");
    if (w.yaw_acceleration && !w.yaw)
      throw InvalidInput(field + "yaw_acceleration is given without a yaw");
    if (w.yaw_jerk && !w.yaw) throw InvalidInput(field + "yaw_jerk is given without a yaw");
    if (w.yaw && !std::isfinite(*w.yaw)) throw InvalidInput(field + "yaw is not finite");
    if (w.yaw && !(std::abs(*w.yaw) <= kMaxYawMagnitude))
      throw InvalidInput(field + "yaw is beyond ±1e6 rad");
    if (w.yaw_rate && !std::isfinite(*w.yaw_rate))
      throw InvalidInput(field + "yaw_rate is not finite");
    if (w.yaw_acceleration && !std::isfinite(*w.yaw_acceleration))
      throw InvalidInput(field + "yaw_acceleration is not finite");
    if (w.yaw_jerk && !std::isfinite(*w.yaw_jerk))
      throw InvalidInput(field + "yaw_jerk is not finite");
    if (w.yaw_acceleration && order_of(options.minimize) <= 2)
      throw InvalidInput(field +
                         "yaw_acceleration is fixed, but minimising the yaw's acceleration allows "
                         "fixing its rate only");
    if (w.yaw_jerk && order_of(options.minimize) <= 3)
      throw InvalidInput(field + "yaw_jerk is fixed, but minimising the yaw's " +
                         std::string(to_string(options.minimize)) +
                         " allows fixing derivatives below it only");
    if (w.yaw) knots.push_back(i);
  }
  if (knots.empty()) return trajectory.without_yaw();

  const int s = order_of(options.minimize);
  const int count = 2 * s;
  const std::size_t k = knots.size();
  // Unwrapped targets: each turn the short way from the previous one.
  std::vector<double> psi(k);
  psi[0] = *waypoints[knots[0]].yaw;
  for (std::size_t j = 1; j < k; ++j)
    psi[j] = psi[j - 1] + shortest_turn(psi[j - 1], *waypoints[knots[j]].yaw);

  // Coefficients of ψ between consecutive knots, in local time from the earlier knot.
  std::vector<double> between;
  if (k >= 2) {
    std::vector<Waypoint> problem(k);
    std::vector<double> T(k - 1);
    for (std::size_t j = 0; j < k; ++j) {
      const Waypoint& w = waypoints[knots[j]];
      problem[j].position = Eigen::Vector3d(psi[j], 0.0, 0.0);
      if (w.yaw_rate) problem[j].velocity = Eigen::Vector3d(*w.yaw_rate, 0.0, 0.0);
      if (w.yaw_acceleration)
        problem[j].acceleration = Eigen::Vector3d(*w.yaw_acceleration, 0.0, 0.0);
      if (w.yaw_jerk) problem[j].jerk = Eigen::Vector3d(*w.yaw_jerk, 0.0, 0.0);
      const bool end = knots[j] == 0 || knots[j] == n - 1;
      if (options.rest_to_rest && end) {  // what the waypoint leaves free stops
        if (!problem[j].velocity) problem[j].velocity = Eigen::Vector3d::Zero();
        if (s > 2 && !problem[j].acceleration) problem[j].acceleration = Eigen::Vector3d::Zero();
        if (s > 3 && !problem[j].jerk) problem[j].jerk = Eigen::Vector3d::Zero();
      }
      if (j + 1 < k)
        T[j] = time_of_waypoint(trajectory, knots[j + 1]) - time_of_waypoint(trajectory, knots[j]);
    }
    const MinimumDerivativeResult r = solve_minimum_derivative(problem, T, options.minimize);
    between.resize((k - 1) * count);
    for (std::size_t j = 0; j + 1 < k; ++j)
      std::copy_n(r.trajectory.coefficients(static_cast<int>(j), 0), count,
                  between.begin() + static_cast<std::ptrdiff_t>(j * count));
  }
  // Outside the knots: the Taylor polynomial of degree < s at the first and at the last knot
  // (their natural end conditions make the derivatives s … 2s − 2 vanish there, so ψ stays
  // C^(2s−2) across them).
  std::vector<double> before(count, 0.0), after(count, 0.0);
  if (k == 1) {
    const Waypoint& w = waypoints[knots[0]];
    before[0] = psi[0];
    if (w.yaw_rate && s > 1) before[1] = *w.yaw_rate;
    if (w.yaw_acceleration && s > 2) before[2] = 0.5 * *w.yaw_acceleration;
    if (w.yaw_jerk && s > 3) before[3] = *w.yaw_jerk / 6.0;
    after = before;
  } else {
    std::copy_n(between.begin(), s, before.begin());
    std::copy_n(between.end() - count, count, after.begin());
    taylor_shift(
        after.data(), count,
        time_of_waypoint(trajectory, knots[k - 1]) - time_of_waypoint(trajectory, knots[k - 2]));
    std::fill(after.begin() + s, after.end(), 0.0);
  }
  // Each position segment takes the piece it lies in, re-expressed from its own start.
  std::vector<double> yaw(static_cast<std::size_t>(trajectory.segment_count()) * count);
  std::size_t j = 0;  // the knot interval of segment i
  for (int i = 0; i < trajectory.segment_count(); ++i) {
    double* c = yaw.data() + static_cast<std::ptrdiff_t>(i) * count;
    const double t = trajectory.segment_start(i);
    if (i < knots.front()) {
      std::copy(before.begin(), before.end(), c);
      taylor_shift(c, count, t - time_of_waypoint(trajectory, knots.front()));
    } else if (i >= knots.back()) {
      std::copy(after.begin(), after.end(), c);
      taylor_shift(c, count, t - time_of_waypoint(trajectory, knots.back()));
    } else {
      while (knots[j + 1] <= i) ++j;
      std::copy_n(between.begin() + static_cast<std::ptrdiff_t>(j * count), count, c);
      taylor_shift(c, count, t - time_of_waypoint(trajectory, knots[j]));
    }
  }
  return trajectory.with_yaw(count, std::move(yaw));
}

YawMaxima yaw_maxima(const PiecewisePolynomial& trajectory, double from, double to) {
  if (!trajectory.has_yaw()) return {};
  const PiecewisePolynomial psi = yaw_as_trajectory(trajectory);
  return {max_norm(psi, 1, from, to).value, max_norm(psi, 2, from, to).value};
}

YawMaxima yaw_maxima(const PiecewisePolynomial& trajectory) {
  return yaw_maxima(trajectory, 0.0, trajectory.duration());
}

}  // namespace dyntraj
