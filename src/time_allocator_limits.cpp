// The time allocator's exact limits: maxima by root finding, and the repair of times above them.

#include <algorithm>
#include <cmath>
#include <limits>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/vehicle_limits.hpp"
#include "time_allocator.hpp"

namespace dyntraj::detail {

double free_limit_ratio(const PiecewisePolynomial& p, const DynamicLimits& limits,
                        std::span<const char> is_free, std::vector<double>* per_segment) {
  double worst = 0.0;
  for (int i = 0; i < p.segment_count(); ++i) {
    if (per_segment != nullptr) (*per_segment)[i] = 0.0;
    if (!is_free[i]) continue;
    const double t0 = p.segment_start(i), t1 = t0 + p.segment_duration(i);
    const double r = limit_ratio(limits, max_norm(p, 1, t0, t1).value, max_norm(p, 2, t0, t1).value,
                                 limits.jerk ? max_norm(p, 3, t0, t1).value : 0.0);
    if (per_segment != nullptr) (*per_segment)[i] = r;
    worst = std::max(worst, r);
  }
  return worst;
}

void report_maxima(TimeAllocationResult& result, std::span<const char> is_free) {
  const PiecewisePolynomial& p = result.trajectory;
  result.max_speed = max_norm(p, 1).value;
  result.max_acceleration = max_norm(p, 2).value;
  result.max_jerk = max_norm(p, 3).value;
  if (std::all_of(is_free.begin(), is_free.end(), [](char f) { return f != 0; })) {
    result.free_max_speed = result.max_speed;
    result.free_max_acceleration = result.max_acceleration;
    result.free_max_jerk = result.max_jerk;
    return;
  }
  result.free_max_speed = result.free_max_acceleration = result.free_max_jerk = 0.0;
  for (int i = 0; i < p.segment_count(); ++i) {
    if (!is_free[i]) continue;
    const double t0 = p.segment_start(i), t1 = t0 + p.segment_duration(i);
    result.free_max_speed = std::max(result.free_max_speed, max_norm(p, 1, t0, t1).value);
    result.free_max_acceleration =
        std::max(result.free_max_acceleration, max_norm(p, 2, t0, t1).value);
    result.free_max_jerk = std::max(result.free_max_jerk, max_norm(p, 3, t0, t1).value);
  }
}

void report_vehicle_maxima(TimeAllocationResult& result, const DynamicLimits& limits) {
  const ThrustRange c = thrust_range(result.trajectory, limits.gravity);
  result.min_thrust = c.min;
  result.max_thrust = c.max;
  if (limits.body_rate)
    result.max_body_rate = body_rate_bound(result.trajectory, limits.gravity).upper;
}

template <int S>
bool Allocator<S>::enforce_limits(TimeAllocationResult& result) {
  if (!homogeneous_) return enforce_per_segment(result);
  system_.solve(T_);
  const double needed = limit_time_scale(system_.trajectory(), options_.limits);
  if (!std::isfinite(needed)) return false;
  if (needed <= 1.0 + 1e-12) return true;
  // Overshoot by 1e-12 so that round-off in the re-solve cannot land above a limit.
  const double step = needed * (1.0 + 1e-12);
  for (int i : free_) T_[i] *= step;
  result.time_scale *= step;
  system_.solve(T_);
  return true;
}

template <int S>
bool Allocator<S>::enforce_per_segment(TimeAllocationResult& result) {
  const int segments = static_cast<int>(T_.size());
  std::vector<double> ratio(segments),
      last_ratio(segments, std::numeric_limits<double>::infinity());
  std::vector<int> direction(segments, 1);
  std::vector<char> moved(segments, 0);
  const double start_duration = free_duration();
  std::vector<double> closest = T_;
  double closest_worst = std::numeric_limits<double>::infinity();
  for (int iteration = 0; iteration < 15; ++iteration) {
    const double worst = solved_limit_ratio(&ratio);
    if (!std::isfinite(worst)) break;
    if (worst < closest_worst) {
      closest_worst = worst;
      closest = T_;
    }
    if (worst <= 1.0 + 1e-12) {
      if (iteration == 0 && worst < 0.999) compress(worst);
      result.time_scale *= free_duration() / start_duration;
      return true;
    }
    for (int i : free_) {
      if (!(ratio[i] > 1.0 + 1e-12)) {
        moved[i] = 0;
        continue;
      }
      if (moved[i] && ratio[i] > 0.995 * last_ratio[i]) direction[i] = -direction[i];
      // Just past the ratio when close (exact for homogeneous segments), at most twofold a step.
      const double step = std::min(ratio[i] * (1.0 + 1e-9), 2.0);
      T_[i] = direction[i] > 0 ? T_[i] * step : T_[i] / step;
      moved[i] = 1;
      last_ratio[i] = ratio[i];
      // A segment's maxima also depend on its neighbours' times (through the shared derivatives):
      // the free neighbours within the limits take half the step.
      for (int j : {i - 1, i + 1})
        if (j >= 0 && j < segments && is_free_[j] && !(ratio[j] > 1.0 + 1e-12))
          T_[j] *= std::sqrt(step);
    }
  }
  // The last resort: stretch the free segments of the closest times together. With fixed
  // derivatives a stretch by the worst ratio r removes only part of the excess (measured: 40 %
  // from a swapping state), so the per-segment steps approach the limits from above without
  // reaching them; stretches by r, r², r⁴, … (at most fourfold) get past them.
  if (std::isfinite(closest_worst) && closest_worst > 1.0) {
    const std::vector<double> base = T_ = closest;
    for (double stretch = closest_worst * (1.0 + 1e-9); stretch <= 4.0; stretch *= stretch) {
      for (int i : free_) T_[i] = base[i] * stretch;
      if (solved_limit_ratio(nullptr) <= 1.0 + 1e-12) {
        result.time_scale *= free_duration() / start_duration;
        return true;
      }
    }
  }
  T_ = closest;
  system_.solve(T_);
  return false;
}

template <int S>
double Allocator<S>::solved_limit_ratio(std::vector<double>* per_segment) {
  try {
    system_.solve(T_);
    return free_limit_ratio(system_.trajectory(), options_.limits, is_free_, per_segment);
  } catch (const InvalidInput&) {
    return std::numeric_limits<double>::infinity();
  }
}

template <int S>
void Allocator<S>::compress(double worst) {
  const std::vector<double> kept = T_;
  for (int i : free_) T_[i] *= worst * (1.0 + 1e-9);
  if (solved_limit_ratio(nullptr) <= 1.0 + 1e-12) return;
  T_ = kept;  // keep the times that worked
  system_.solve(T_);
}

template bool Allocator<2>::enforce_limits(TimeAllocationResult&);
template bool Allocator<2>::enforce_per_segment(TimeAllocationResult&);
template double Allocator<2>::solved_limit_ratio(std::vector<double>*);
template void Allocator<2>::compress(double);
template bool Allocator<3>::enforce_limits(TimeAllocationResult&);
template bool Allocator<3>::enforce_per_segment(TimeAllocationResult&);
template double Allocator<3>::solved_limit_ratio(std::vector<double>*);
template void Allocator<3>::compress(double);
template bool Allocator<4>::enforce_limits(TimeAllocationResult&);
template bool Allocator<4>::enforce_per_segment(TimeAllocationResult&);
template double Allocator<4>::solved_limit_ratio(std::vector<double>*);
template void Allocator<4>::compress(double);

}  // namespace dyntraj::detail
