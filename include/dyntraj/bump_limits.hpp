#pragma once
/// Limit-aware bump modifiers: the exact peak speed and acceleration of F = base + bumps, and the
/// policies that keep a late waypoint move within the limits (widen the window after µ, scale the
/// amplitude down, or reject).

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dyntraj/bump_amplitudes.hpp"
#include "dyntraj/bump_modifier.hpp"
#include "dyntraj/error.hpp"
#include "dyntraj/feasibility.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/polynomial.hpp"
#include "dyntraj/position_bounds.hpp"
#include "dyntraj/vehicle_limits.hpp"

namespace dyntraj {

/// F = base + Σ bumps on [t0, t1] as one piecewise polynomial in local time t − t0.
///
/// Each bump is a degree-13 polynomial on (start, µ) and on (µ, end), the base a polynomial per
/// segment, so cutting [t0, t1] at every base breakpoint and every bump's start, µ and end leaves
/// pieces on which F is one polynomial: its coefficients are the Taylor coefficients at the
/// piece's start, c_j = f^(j)(s)/j!, summed over the base and the bumps active there. That makes
/// feasibility.hpp's exact maxima apply to F unchanged. Cuts closer than 1e-12·max(1, |t0|, |t1|)
/// merge. The base is clamped as PiecewisePolynomial::evaluate clamps it (after its end: the final
/// position at rest; before 0: the start position at rest). Bumps not overlapping [t0, t1] are
/// skipped. Throws InvalidInput unless t0 < t1 are finite and apart by more than the merge
/// distance.
[[nodiscard]] inline PiecewisePolynomial compose_with_bumps(const PiecewisePolynomial& base,
                                                            std::span<const BumpModifier> existing,
                                                            std::span<const BumpModifier> added,
                                                            double t0, double t1) {
  detail::check_finite(t0, "t0");
  detail::check_finite(t1, "t1");
  const double merge = 1e-12 * std::max({1.0, std::abs(t0), std::abs(t1)});
  if (!(t1 - t0 > merge)) throw InvalidInput("t1 must be > t0 (by more than 1e-12 relative)");
  std::vector<const BumpModifier*> active;
  std::vector<double> cuts = {t0, t1};
  const auto cut_at = [&](double t) {
    if (t > t0 && t < t1) cuts.push_back(t);
  };
  for (const std::span<const BumpModifier> list : {existing, added})
    for (const BumpModifier& m : list)
      if (m.end > t0 && m.start < t1) {
        active.push_back(&m);
        cut_at(m.start);
        cut_at(m.mu);
        cut_at(m.end);
      }
  if (!base.empty()) {
    for (int i = 0; i <= base.segment_count(); ++i)
      cut_at(i < base.segment_count() ? base.segment_start(i) : base.duration());
  }
  std::sort(cuts.begin(), cuts.end());
  std::vector<double> kept = {cuts.front()};
  for (std::size_t k = 1; k < cuts.size(); ++k) {
    if (cuts[k] - kept.back() > merge)
      kept.push_back(cuts[k]);
    else if (cuts[k] == t1)
      kept.back() = t1;  // t1 stays the end
  }

  const int count =
      std::max(base.empty() ? 1 : base.coefficient_count(), detail::kBumpCoefficients);
  const std::size_t pieces = kept.size() - 1;
  std::vector<double> durations(pieces);
  std::vector<double> coefficients(pieces * 3 * count, 0.0);
  for (std::size_t k = 0; k < pieces; ++k) {
    const double s = kept[k];
    const double mid = 0.5 * (kept[k] + kept[k + 1]);
    durations[k] = kept[k + 1] - kept[k];
    double* c = coefficients.data() + k * 3 * count;  // c[axis·count + j]
    if (!base.empty()) {
      if (mid <= 0.0 || mid >= base.duration()) {
        const Eigen::Vector3d hold = base.evaluate(mid <= 0.0 ? 0.0 : base.duration(), 0);
        for (int axis = 0; axis < 3; ++axis) c[axis * count] += hold[axis];
      } else {
        const int i = base.segment_index(mid);
        const double shift = s - base.segment_start(i);
        for (int axis = 0; axis < 3; ++axis)
          for (int j = 0; j < base.coefficient_count(); ++j)
            c[axis * count + j] +=
                detail::horner(base.coefficients(i, axis), base.coefficient_count(), shift, j) /
                detail::kFallingFactorial[j][j];
      }
    }
    for (const BumpModifier* m : active) {
      if (!(mid > m->start && mid < m->end)) continue;
      // u = α + β·τ on this piece: u = (µ − t)/w_b before µ, (t − µ)/w_a after.
      const bool before = mid < m->mu;
      const double width = before ? m->width_before() : m->width_after();
      const double alpha = before ? (m->mu - s) / width : (s - m->mu) / width;
      const double beta = (before ? -1.0 : 1.0) / width;
      double power = 1.0;  // β^j
      for (int j = 0; j < detail::kBumpCoefficients; ++j, power *= beta) {
        const double taylor =
            detail::horner(detail::kBumpShape, detail::kBumpCoefficients, alpha, j) /
            detail::kFallingFactorial[j][j] * power;
        for (int axis = 0; axis < 3; ++axis) c[axis * count + j] += m->amplitude[axis] * taylor;
      }
    }
  }
  return PiecewisePolynomial(durations, count, std::move(coefficients));
}

/// Exact peaks of F over a window (global times).
struct BumpPeaks {
  NormMaximum speed;                  ///< max ‖v‖ [m/s]
  NormMaximum acceleration;           ///< max ‖a‖ [m/s²]
  std::optional<NormMaximum> jerk;    ///< max ‖j‖ [m/s³], when asked for
  std::optional<ThrustRange> thrust;  ///< exact range of c [m/s²], with a thrust limit
  std::optional<double> body_rate;    ///< proven bound on ‖Ω‖ [rad/s], with a body-rate limit
  BoxViolation box;                   ///< farthest excursion outside the position box (exact)
};

namespace detail {
/// F (compose_with_bumps' pieces, local time t − t0) with the heading of `base` attached: bumps
/// move the position only. F itself when the base has no heading.
[[nodiscard]] PiecewisePolynomial with_base_yaw(const PiecewisePolynomial& f,
                                                const PiecewisePolynomial& base, double t0);
}  // namespace detail

/// Exact max ‖v‖, ‖a‖ (and ‖j‖ if `with_jerk`) of base + existing + added over [t0, t1]
/// (compose_with_bumps, then max_norm); with `vehicle`, also the thrust range and the body-rate
/// bound (vehicle_limits.hpp, heading of the base) for the vehicle limits it sets, and the
/// excursion outside its position box. Throws as compose_with_bumps.
[[nodiscard]] inline BumpPeaks peak_norms(const PiecewisePolynomial& base,
                                          std::span<const BumpModifier> existing,
                                          std::span<const BumpModifier> added, double t0, double t1,
                                          bool with_jerk = false,
                                          const DynamicLimits* vehicle = nullptr) {
  const PiecewisePolynomial f = compose_with_bumps(base, existing, added, t0, t1);
  const auto global = [t0](NormMaximum m) {
    m.time += t0;
    return m;
  };
  BumpPeaks peaks;
  peaks.speed = global(max_norm(f, 1));
  peaks.acceleration = global(max_norm(f, 2));
  if (with_jerk) peaks.jerk = global(max_norm(f, 3));
  if (vehicle != nullptr && (vehicle->thrust_min || vehicle->thrust_max)) {
    peaks.thrust = thrust_range(f, vehicle->gravity);
    peaks.thrust->min_time += t0;
    peaks.thrust->max_time += t0;
  }
  if (vehicle != nullptr && vehicle->body_rate)
    peaks.body_rate = body_rate_bound(detail::with_base_yaw(f, base, t0), vehicle->gravity).upper;
  if (vehicle != nullptr && has_position_bounds(*vehicle)) {
    peaks.box = box_violation(f, *vehicle, 0.0, f.duration());
    peaks.box.time += t0;
  }
  return peaks;
}

/// What limit_aware_bumps did.
enum class LimitOutcome {
  within_limits,  ///< the bumps as planned respect the limits
  widened,        ///< the window after µ was widened until they do; waypoints still hit exactly
  reshaped,  ///< the moved bumps peak after µ (peak_delay) or are shorter after it (width_after);
             ///< waypoints still hit exactly, the moved ones at a changed velocity
  scaled,    ///< amplitudes scaled down by amplitude_scale < 1; the moved waypoints are missed by
             ///< residual_miss
  rejected,  ///< no bumps; reason says why
};

[[nodiscard]] constexpr std::string_view to_string(LimitOutcome outcome) noexcept {
  switch (outcome) {
    case LimitOutcome::within_limits:
      return "within_limits";
    case LimitOutcome::widened:
      return "widened";
    case LimitOutcome::reshaped:
      return "reshaped";
    case LimitOutcome::scaled:
      return "scaled";
    case LimitOutcome::rejected:
      return "rejected";
  }
  return "unknown";
}

/// Policies for limit_aware_bumps.
struct BumpLimitOptions {
  /// v_max, a_max (> 0), optional j_max; optional thrust_min, thrust_max, body_rate (checked on
  /// F with the base's heading; margin applies to them as to the others: c ≤ (1 − margin)·f_max,
  /// c ≥ f_min/(1 − margin), bound ≤ (1 − margin)·ω_max); the position box, exactly (no margin).
  DynamicLimits limits;
  double margin = 0.05;           ///< aim at (1 − margin)·limits, in [0, 1)
  bool allow_widening = true;     ///< try wider windows after µ first
  double max_width_after = 10.0;  ///< widest window after µ tried [s]
  double width_tolerance = 0.01;  ///< relative precision of the smallest sufficient width
  bool allow_reshaping = false;   ///< then try later peaks and shorter windows after µ
  bool allow_scaling = true;      ///< then scale the amplitudes down
  double scale_tolerance = 1e-4;  ///< precision of the largest sufficient amplitude scale
};

/// Result of limit_aware_bumps.
struct LimitedBumps {
  LimitOutcome outcome = LimitOutcome::rejected;
  std::vector<BumpModifier> bumps;  ///< to add to the set (empty when rejected)
  double width_after = 0.0;         ///< window after µ used [s] (≤ 0: each bump symmetric)
  double peak_delay = 0.0;  ///< moved bumps peak this many (t_j − t_mod) after t_j (reshaped)
  double amplitude_scale = 1.0;  ///< factor on the planned amplitudes, in [0, 1]
  /// max over moved waypoints of ‖w̃_j − F(t_j)‖ with the bumps [m]
  double residual_miss = 0.0;
  /// exact peaks over the bumps' window with them (rejected: with the plan as asked)
  BumpPeaks peaks;
  double window_end = 0.0;  ///< end of the window the peaks cover, which starts at t_mod [s]
  int evaluations = 0;      ///< exact peak computations made
  std::string reason;       ///< why rejected; empty otherwise
};

/// Plans the bumps for waypoint corrections decided at t_mod (plan_waypoint_bumps: every
/// waypoint hit exactly) and makes them respect the limits on F = base + existing + bumps over the
/// bumps' window (t_mod, end), with exact maxima:
///  1. as planned (`width_after`, ≤ 0 meaning symmetric): within (1 − margin)·limits
///     → within_limits;
///  2. if allowed, the common window after µ is widened: doubled from w₀ (`width_after`, or the
///     widest before-µ width of a moved waypoint) up to max_width_after, then bisected to
///     width_tolerance: the smallest width found that meets the limits → widened. This lowers only
///     the after-µ part: a violation before µ (t_w − t_mod too short) is not cured by it;
///  3. if allowed, the moved bumps are reshaped (plan_waypoint_bumps' peak_delay): peaks later than
///     µ by f = ¼, ½, 1, 2 times t_j − t_mod, each with the window after the peak as wide as before
///     it, half or a quarter of that; the first that meets the limits → reshaped. A later peak
///     spreads the move over a longer rise (peak acceleration per metre 6.10/w² at f = 0, 3.33/w²
///     at f = ½, for w = t_j − t_mod) and moves its braking past the waypoint; a shorter window
///     after it keeps the bump off a peak of the trajectory there. Either changes the velocity at
///     the waypoint, which still is hit exactly;
///  4. if allowed, the amplitudes (of the plan with the lowest peak ratio seen) are scaled by the
///     largest s ∈ [0, 1] (to scale_tolerance) that meets the limits → scaled, with
///     residual_miss = (1 − s)·max‖d_j‖. Unmoved waypoints stay exact (their constraints are
///     zero, so s·A still meets them). The peaks are convex in s (‖v₀(t) + s·v_b(t)‖ is), so
///     the feasible s form an interval: bisection (with thrust_min or body_rate set they need
///     not; the s kept is checked within the limits, maybe not the largest);
///  5. otherwise (or if even s = 0 exceeds a limit: the trajectory was over them already, or the
///     system is singular) → rejected with the reason.
/// Throws InvalidInput for invalid limits or options, and as plan_waypoint_bumps.
[[nodiscard]] inline LimitedBumps limit_aware_bumps(const PiecewisePolynomial& base,
                                                    std::span<const BumpModifier> existing,
                                                    std::span<const double> waypoint_times,
                                                    std::span<const Eigen::Vector3d> corrections,
                                                    double modification_time, double width_after,
                                                    const BumpLimitOptions& options) {
  const DynamicLimits& limits = options.limits;
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(limits.velocity))
    throw InvalidInput("options.limits.velocity must be finite and > 0");
  if (!positive(limits.acceleration))
    throw InvalidInput("options.limits.acceleration must be finite and > 0");
  if (limits.jerk && !positive(*limits.jerk))
    throw InvalidInput("options.limits.jerk must be finite and > 0");
  detail::validate_vehicle_limits(limits, "options.limits.");
  if (!(options.margin >= 0.0 && options.margin < 1.0))
    throw InvalidInput("options.margin must be in [0, 1)");
  if (!positive(options.max_width_after))
    throw InvalidInput("options.max_width_after must be finite and > 0");
  if (!(options.width_tolerance > 0.0 && options.width_tolerance < 1.0))
    throw InvalidInput("options.width_tolerance must be in (0, 1)");
  if (!(options.scale_tolerance > 0.0 && options.scale_tolerance < 1.0))
    throw InvalidInput("options.scale_tolerance must be in (0, 1)");
  const double aim = 1.0 - options.margin;
  const bool with_jerk = limits.jerk.has_value();
  detail::validate_position_bounds(limits, "options.limits.");
  const DynamicLimits* vehicle =
      limits.thrust_min || limits.thrust_max || limits.body_rate || has_position_bounds(limits)
          ? &limits
          : nullptr;

  LimitedBumps result;
  // Worst peak / limit: ≤ aim is feasible.
  const auto ratio = [&](const BumpPeaks& p) {
    double r =
        std::max(p.speed.value / limits.velocity, p.acceleration.value / limits.acceleration);
    if (with_jerk) r = std::max(r, p.jerk->value / *limits.jerk);
    if (p.thrust && limits.thrust_max) r = std::max(r, p.thrust->max / *limits.thrust_max);
    if (p.thrust && limits.thrust_min)
      r = std::max(r, p.thrust->min > 0.0 ? *limits.thrust_min / p.thrust->min
                                          : std::numeric_limits<double>::infinity());
    if (p.body_rate) r = std::max(r, *p.body_rate / *limits.body_rate);
    if (p.box.axis >= 0) {  // outside the box (no margin): infeasible, the farther the worse
      const double bound =
          p.box.below ? *limits.position_min[p.box.axis] : *limits.position_max[p.box.axis];
      if (p.box.distance > kBoxTolerance * std::max(1.0, std::abs(bound)))
        r = std::max(r, 1.0 + p.box.distance);
    }
    return r;
  };
  const auto describe = [&](const BumpPeaks& p) {
    const auto part = [&](const char* name, const NormMaximum& m, double limit, const char* unit) {
      return std::string(name) + " " + std::to_string(m.value) + " " + unit +
             " at t = " + std::to_string(m.time) + " (limit " + std::to_string(limit) + ", aim " +
             std::to_string(aim * limit) + ")";
    };
    std::string text = part("speed", p.speed, limits.velocity, "m/s") + ", " +
                       part("acceleration", p.acceleration, limits.acceleration, "m/s^2");
    if (with_jerk) text += ", " + part("jerk", *p.jerk, *limits.jerk, "m/s^3");
    if (p.thrust)
      text += ", thrust in [" + std::to_string(p.thrust->min) + ", " +
              std::to_string(p.thrust->max) + "] m/s^2 (limits " +
              std::to_string(limits.thrust_min.value_or(0.0)) + ", " +
              (limits.thrust_max ? std::to_string(*limits.thrust_max) : std::string("none")) + ")";
    if (p.body_rate)
      text += ", body rate <= " + std::to_string(*p.body_rate) + " rad/s (limit " +
              std::to_string(*limits.body_rate) + ")";
    if (p.box.axis >= 0)
      text += ", " + std::to_string(p.box.distance) + " m " +
              (p.box.below ? "below position_min[" : "above position_max[") +
              std::to_string(p.box.axis) + "] at t = " + std::to_string(p.box.time);
    return text;
  };
  const auto window_end_of = [&](const std::vector<BumpModifier>& bumps) {
    double end = modification_time;
    for (const BumpModifier& b : bumps) end = std::max(end, b.end);
    return end;
  };
  struct Trial {
    AmplitudeSolution plan;
    BumpPeaks peaks;
    double end = 0.0;
    double ratio = std::numeric_limits<double>::infinity();
  };
  const auto trial = [&](double width, double delay = 0.0) {
    Trial t{plan_waypoint_bumps(waypoint_times, corrections, modification_time, width, delay),
            {},
            0.0,
            std::numeric_limits<double>::infinity()};
    if (t.plan.status != AmplitudeStatus::solved || t.plan.bumps.empty()) return t;
    t.end = window_end_of(t.plan.bumps);
    t.peaks =
        peak_norms(base, existing, t.plan.bumps, modification_time, t.end, with_jerk, vehicle);
    ++result.evaluations;
    t.ratio = ratio(t.peaks);
    return t;
  };
  const auto accept = [&](const Trial& t, LimitOutcome outcome, double width) {
    result.outcome = outcome;
    result.bumps = t.plan.bumps;
    result.width_after = width;
    result.peaks = t.peaks;
    result.window_end = t.end;
    return result;
  };

  const Trial first = trial(width_after);
  if (first.plan.status != AmplitudeStatus::solved) {
    result.reason = first.plan.reason;
    return result;
  }
  if (first.plan.bumps.empty())
    return accept(first, LimitOutcome::within_limits, width_after);  // nothing moves
  if (first.ratio <= aim) return accept(first, LimitOutcome::within_limits, width_after);

  Trial best = first;  // lowest ratio seen
  double best_width = width_after;
  double best_delay = 0.0;
  double rise = 0.0;  // t_j − t_mod of the moved waypoints, widest
  for (std::size_t j = 0; j < waypoint_times.size(); ++j)
    if (corrections[j] != Eigen::Vector3d::Zero())
      rise = std::max(rise, waypoint_times[j] - modification_time);
  if (options.allow_widening) {
    const double w0 = width_after > 0.0 ? width_after : rise;
    double low = w0;  // infeasible
    std::optional<double> high;
    Trial feasible;
    for (double w = std::min(2.0 * w0, options.max_width_after); w > low;
         w = std::min(2.0 * w, options.max_width_after)) {
      Trial t = trial(w);
      if (t.ratio < best.ratio) {
        best = t;
        best_width = w;
      }
      if (t.ratio <= aim) {
        high = w;
        feasible = std::move(t);
        break;
      }
      low = w;
    }
    if (high) {
      while (*high - low > options.width_tolerance * *high) {
        const double w = 0.5 * (low + *high);
        Trial t = trial(w);
        if (t.ratio <= aim) {
          high = w;
          feasible = std::move(t);
        } else {
          low = w;
        }
      }
      return accept(feasible, LimitOutcome::widened, *high);
    }
  }

  if (options.allow_reshaping) {
    for (const double delay : {0.0, 0.25, 0.5, 1.0, 2.0})
      for (const double after : {1.0, 0.5, 0.25}) {
        if (delay == 0.0 && after == 1.0) continue;  // the plan as asked
        const double width = after * (1.0 + delay) * rise;
        Trial t = trial(width, delay);
        if (t.ratio < best.ratio) {
          best = t;
          best_width = width;
          best_delay = delay;
        }
        if (t.ratio <= aim) {
          result.peak_delay = delay;
          return accept(t, LimitOutcome::reshaped, width);
        }
      }
  }

  // s = 0: the trajectory without the new bumps, over the same window.
  const BumpPeaks unmodified =
      peak_norms(base, existing, {}, modification_time, best.end, with_jerk, vehicle);
  ++result.evaluations;
  result.peaks = best.peaks;
  result.window_end = best.end;
  result.width_after = best_width;
  result.peak_delay = best_delay;
  if (!options.allow_scaling || ratio(unmodified) > aim) {
    result.peaks = first.peaks;
    result.window_end = first.end;
    result.width_after = width_after;
    result.peak_delay = 0.0;
    result.reason = ratio(unmodified) > aim
                        ? "limits already exceeded without the modifier: " + describe(unmodified)
                        : "modifier exceeds the limits: " + describe(first.peaks) +
                              (options.allow_widening
                                   ? "; widening the window after mu up to " +
                                         std::to_string(options.max_width_after) + " s did not help"
                                   : "");
    return result;
  }
  double max_correction = 0.0;
  for (const Eigen::Vector3d& d : corrections) max_correction = std::max(max_correction, d.norm());
  const auto scaled = [&](double s) {
    std::vector<BumpModifier> bumps = best.plan.bumps;
    for (BumpModifier& b : bumps) b.amplitude *= s;
    return bumps;
  };
  double low = 0.0, high = 1.0;  // low feasible, high infeasible
  BumpPeaks low_peaks = unmodified;
  while (high - low > options.scale_tolerance) {
    const double s = 0.5 * (low + high);
    const BumpPeaks p =
        peak_norms(base, existing, scaled(s), modification_time, best.end, with_jerk, vehicle);
    ++result.evaluations;
    if (ratio(p) <= aim) {
      low = s;
      low_peaks = p;
    } else {
      high = s;
    }
  }
  result.outcome = LimitOutcome::scaled;
  result.bumps = scaled(low);
  result.amplitude_scale = low;
  result.residual_miss = (1.0 - low) * max_correction;
  result.peaks = low_peaks;
  if (low == 0.0) {  // nothing left to add
    result.outcome = LimitOutcome::rejected;
    result.bumps.clear();
    result.reason = "modifier exceeds the limits at any amplitude: " + describe(best.peaks);
  }
  return result;
}

}  // namespace dyntraj
