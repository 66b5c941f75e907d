#pragma once
// Internal: the thrust and body-rate terms of the aggressiveness stage (aggressive_allocation.cpp),
// as ratios that a time stretch k divides by about k, and its stretch search onto the exact limits
// (method: docs/time-allocation.md, "Aggressiveness under vehicle limits").

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <functional>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/piecewise_polynomial.hpp"

namespace dyntraj::detail {

/// x^e for e ≥ 0 by squaring.
inline double integer_power(double x, int e) {
  double r = 1.0;
  for (; e > 0; e >>= 1, x *= x)
    if (e & 1) r *= x;
  return r;
}

/// Sampled vehicle-limit ratios q of a point with acceleration a and jerk j (α = a + g e3,
/// c = ‖α‖), each ≤ 1 exactly when its limit holds: the stretch k of the path that gives c = c_max
/// (‖a/k² + g e3‖ = c_max, exact), √((g − c)/(g − c_min)) and (P/Ω_max)^{1/3} with
/// P = ‖j × α‖/(c α_z), the body-rate bound of docs/vehicle-limits.md without heading rate (α_z
/// floored at 1e-3 g); the last two about the stretch that meets the limit.
class VehicleSampleRatios {
 public:
  /// `power` p (a multiple of 6) of the smooth maximum Σ q^p.
  VehicleSampleRatios(const DynamicLimits& limits, int power);

  [[nodiscard]] bool active() const noexcept { return thrust_ || body_rate_ > 0.0; }
  /// Highest derivative order the ratios read: 3 with a body-rate limit, else 2.
  [[nodiscard]] int order() const noexcept { return body_rate_ > 0.0 ? 3 : 2; }

  /// Σ q^p of one point; adds ∂/∂a and ∂/∂j to *da, *dj when they are not null.
  double power_sum(const Eigen::Vector3d& a, const Eigen::Vector3d& j, Eigen::Vector3d* da,
                   Eigen::Vector3d* dj) const;

  /// max q of one point.
  [[nodiscard]] double ratio(const Eigen::Vector3d& a, const Eigen::Vector3d& j) const;

  /// Σ q^p over the points (rows) of a and j (null: none, without a body-rate limit); adds the
  /// slopes to *slope_a, *slope_j when they are not null.
  template <int K>
  double power_sum(const Eigen::Matrix<double, K, 3>& a, const Eigen::Matrix<double, K, 3>* j,
                   Eigen::Matrix<double, K, 3>* slope_a,
                   Eigen::Matrix<double, K, 3>* slope_j) const {
    double sum = 0.0;
    for (int k = 0; k < K; ++k) {
      Eigen::Vector3d da = Eigen::Vector3d::Zero(), dj = Eigen::Vector3d::Zero();
      sum +=
          power_sum(a.row(k).transpose(),
                    j != nullptr ? Eigen::Vector3d(j->row(k).transpose()) : Eigen::Vector3d::Zero(),
                    slope_a != nullptr ? &da : nullptr, &dj);
      if (slope_a != nullptr) slope_a->row(k) += da.transpose();
      if (slope_j != nullptr) slope_j->row(k) += dj.transpose();
    }
    return sum;
  }

  /// max q over the points (rows) of a and j (as power_sum).
  template <int K>
  [[nodiscard]] double ratio(const Eigen::Matrix<double, K, 3>& a,
                             const Eigen::Matrix<double, K, 3>* j) const {
    double q = 0.0;
    for (int k = 0; k < K; ++k)
      q = std::max(q,
                   ratio(a.row(k).transpose(), j != nullptr ? Eigen::Vector3d(j->row(k).transpose())
                                                            : Eigen::Vector3d::Zero()));
    return q;
  }

 private:
  double gravity_ = 9.81;
  bool thrust_ = false;
  double thrust_max_delta_ = 0.0;  ///< c_max² − g², 0 without thrust_max [m²/s⁴]
  double thrust_min_span_ = 0.0;   ///< g − c_min, 0 without thrust_min [m/s²]
  double body_rate_ = 0.0;         ///< Ω_max, 0 without [rad/s]
  int thrust_exponent_ = 0;        ///< p/2
  int body_exponent_ = 0;          ///< p/6
};

/// The smallest stretch k found that meets the limits, `ratio(k, exact)` giving the limit ratio
/// at k (about the stretch still needed; ≤ 1 within the limits) on the samples or exactly. On the
/// samples: k grows by the ratio until they meet the limits, then geometric bisection towards the
/// smallest such k; then exactly: k grows by the exact ratio until the exact check passes, the last
/// call being the one at `stretch`. False when no stretch up to 1e3 passes.
bool search_stretch(const std::function<double(double, bool)>& ratio, double& stretch);

/// The exact vehicle limits over global times [t0, t1] (body rate with the trajectory's heading):
/// ≤ 1 exactly when vehicle_limit_ratio is, and above 1 about the stretch that meets them (the
/// ratios above, from the exact thrust range and the body-rate bound).
[[nodiscard]] double exact_vehicle_stretch(const PiecewisePolynomial& trajectory,
                                           const DynamicLimits& limits, double t0, double t1);

}  // namespace dyntraj::detail
