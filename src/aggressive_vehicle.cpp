// The thrust and body-rate terms of the aggressiveness stage (aggressive_vehicle.hpp).

#include "aggressive_vehicle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dyntraj/vehicle_limits.hpp"

namespace dyntraj::detail {
namespace {

/// The stretch k² that puts a point of acceleration a on c = c_max (‖a/k² + g e3‖ = c_max, exact
/// for any stretch of the path): (g a_z + R)/Δ, R = √(g² a_z² + ‖a‖² Δ), Δ = c_max² − g².
double thrust_max_stretch_squared(const Eigen::Vector3d& a, double g, double delta) {
  return (g * a.z() + std::sqrt(g * g * a.z() * a.z() + a.squaredNorm() * delta)) / delta;
}

}  // namespace

VehicleSampleRatios::VehicleSampleRatios(const DynamicLimits& limits, int power)
    : gravity_(limits.gravity),
      thrust_(limits.thrust_min || limits.thrust_max),
      thrust_max_delta_(limits.thrust_max ? (*limits.thrust_max - limits.gravity) *
                                                (*limits.thrust_max + limits.gravity)
                                          : 0.0),
      thrust_min_span_(limits.thrust_min ? limits.gravity - *limits.thrust_min : 0.0),
      body_rate_(limits.body_rate.value_or(0.0)),
      thrust_exponent_(power / 2),
      body_exponent_(power / 6) {}

double VehicleSampleRatios::power_sum(const Eigen::Vector3d& a, const Eigen::Vector3d& j,
                                      Eigen::Vector3d* da, Eigen::Vector3d* dj) const {
  const double g = gravity_;
  Eigen::Vector3d alpha = a;
  alpha.z() += g;
  const double c = std::max(alpha.norm(), 1e-300);
  double sum = 0.0;
  if (thrust_max_delta_ > 0.0) {  // q^p = x^{p/2}, x = k² of thrust_max_stretch_squared
    const double root = std::sqrt(g * g * a.z() * a.z() + a.squaredNorm() * thrust_max_delta_);
    const double x = (g * a.z() + root) / thrust_max_delta_;
    if (x > 0.0 && root > 0.0) {
      const double lower = integer_power(x, thrust_exponent_ - 1);
      sum += lower * x;
      if (da != nullptr) {
        Eigen::Vector3d dx = (thrust_max_delta_ / root) * a;  // Δ ∂x/∂a
        dx.z() += g + g * g * a.z() / root;
        *da += (thrust_exponent_ * lower / thrust_max_delta_) * dx;
      }
    }
  }
  if (thrust_min_span_ > 0.0) {  // q^p = x^{p/2}, x = (g − c)/(g − c_min), none below x = 0
    const double x = (g - c) / thrust_min_span_;
    if (x > 0.0) {
      const double lower = integer_power(x, thrust_exponent_ - 1);
      sum += lower * x;
      if (da != nullptr) *da -= (thrust_exponent_ * lower / (thrust_min_span_ * c)) * alpha;
    }
  }
  if (body_rate_ > 0.0) {  // q^p = x^{p/6}, x = P²/Ω_max², P² = ‖u‖²/(c² α_z²), u = j × α
    const double floor = 1e-3 * g;
    const bool floored = !(alpha.z() > floor);
    const double nz = floored ? floor : alpha.z();
    const Eigen::Vector3d u = j.cross(alpha);
    const double inverse = 1.0 / (c * c * nz * nz * body_rate_ * body_rate_);
    const double x = u.squaredNorm() * inverse;
    const double lower = integer_power(x, body_exponent_ - 1);
    sum += lower * x;
    if (da != nullptr) {
      const double w = body_exponent_ * lower;  // ∂(q^p)/∂x
      Eigen::Vector3d dx = 2.0 * inverse * u.cross(j) - (2.0 * x / (c * c)) * alpha;
      if (!floored) dx.z() -= 2.0 * x / nz;
      *da += w * dx;
      *dj += (w * 2.0 * inverse) * alpha.cross(u);
    }
  }
  return sum;
}

double VehicleSampleRatios::ratio(const Eigen::Vector3d& a, const Eigen::Vector3d& j) const {
  const double g = gravity_;
  Eigen::Vector3d alpha = a;
  alpha.z() += g;
  const double c = alpha.norm();
  double q = 0.0;
  if (thrust_max_delta_ > 0.0)
    q = std::sqrt(std::max(0.0, thrust_max_stretch_squared(a, g, thrust_max_delta_)));
  if (thrust_min_span_ > 0.0) q = std::max(q, std::sqrt(std::max(0.0, (g - c) / thrust_min_span_)));
  if (body_rate_ > 0.0) {
    const double nz = std::max(alpha.z(), 1e-3 * g);
    q = std::max(q, std::cbrt(j.cross(alpha).norm() / (c * nz * body_rate_)));
  }
  return q;
}

bool search_stretch(const std::function<double(double, bool)>& ratio_at, double& stretch) {
  constexpr int kSteps = 8;  // growth and bisection steps
  double ratio = ratio_at(1.0, false);
  double low = 0.0, high = 0.0;  // infeasible, feasible on the samples (0: none yet)
  if (ratio <= 1.0) {
    high = 1.0;
    const double k = std::max(ratio, 0.5);  // the homogeneous answer as a first try
    if (k < 1.0) (ratio_at(k, false) <= 1.0 ? high : low) = k;
  } else {
    double k = 1.0;
    for (int grow = 0; grow < kSteps && high == 0.0; ++grow) {
      low = k;
      k *= std::max(ratio, 1.0 + 1e-3) * (1.0 + 1e-9);
      if (!(k < 1e3)) break;
      ratio = ratio_at(k, false);
      if (ratio <= 1.0) high = k;
    }
    if (high == 0.0) return false;
  }
  for (int step = 0; step < kSteps && low > 0.0 && high > low * (1.0 + 1e-3); ++step) {
    const double k = std::sqrt(low * high);
    (ratio_at(k, false) <= 1.0 ? high : low) = k;
  }
  double k = high;
  for (int grow = 0; grow < kSteps; ++grow) {
    ratio = ratio_at(k, true);
    if (ratio <= 1.0) {
      stretch = k;
      return true;
    }
    k *= std::max(ratio, 1.0 + 1e-9) * (1.0 + 1e-9);
    if (!(k < 1e3)) break;
  }
  return false;
}

double exact_vehicle_stretch(const PiecewisePolynomial& trajectory, const DynamicLimits& limits,
                             double t0, double t1) {
  const double ratio = vehicle_limit_ratio(trajectory, limits, t0, t1);
  if (!std::isfinite(ratio)) return std::numeric_limits<double>::infinity();
  const double g = limits.gravity;
  double thrust = 0.0, stretch = 0.0;  // thrust's share of `ratio`; the stretch estimate
  if (limits.thrust_min || limits.thrust_max) {
    const ThrustRange c = thrust_range(trajectory, g, t0, t1);
    if (limits.thrust_max) {
      // Exact at the maximum's point; the vertical case's bound where a jumps there (s = 2).
      const double c_max = *limits.thrust_max;
      const Eigen::Vector3d a = trajectory.evaluate(c.max_time).acceleration;
      const double k2 = std::max(thrust_max_stretch_squared(a, g, (c_max - g) * (c_max + g)),
                                 (c.max - g) / (c_max - g));
      thrust = std::max(thrust, c.max / c_max);
      stretch = std::max(stretch, std::sqrt(std::max(0.0, k2)));
    }
    if (limits.thrust_min) {
      thrust = std::max(thrust, *limits.thrust_min / c.min);
      stretch = std::max(stretch, std::sqrt(std::max(0.0, (g - c.min) / (g - *limits.thrust_min))));
    }
  }
  if (ratio > thrust) stretch = std::max(stretch, std::cbrt(ratio));  // the body rate's
  return ratio > 1.0 ? std::max(stretch, std::nextafter(1.0, 2.0)) : std::min(stretch, 1.0);
}

}  // namespace dyntraj::detail
