#pragma once
/// Amplitudes of overlapping bump modifiers solved jointly, so that every current waypoint is hit.

#include <Eigen/Core>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dyntraj/bump_modifier.hpp"
#include "dyntraj/error.hpp"

namespace dyntraj {

/// What the new bumps together must add at one waypoint.
struct WaypointCorrection {
  double time = 0.0;  ///< t_j, the waypoint's trajectory time [s]
  Eigen::Vector3d correction =
      Eigen::Vector3d::Zero();  ///< d_j = w̃_j − F(t_j), F with the modifiers already there [m]
};

enum class AmplitudeStatus {
  solved,    ///< every constraint met (residual ≤ 1e-9 m, see AmplitudeSolution::max_residual)
  singular,  ///< the system B·A = D is singular or too ill-conditioned to meet the constraints
};

[[nodiscard]] constexpr std::string_view to_string(AmplitudeStatus status) noexcept {
  return status == AmplitudeStatus::solved ? "solved" : "singular";
}

/// Result of solve_bump_amplitudes / plan_waypoint_bumps.
struct AmplitudeSolution {
  AmplitudeStatus status = AmplitudeStatus::singular;
  std::vector<BumpModifier> bumps;    ///< the bumps with their amplitudes (empty unless solved)
  double reciprocal_condition = 0.0;  ///< LU estimate of 1/cond₁(B)
  double max_residual = 0.0;          ///< max_j ‖Σ_i A_i b_i(t_j) − d_j‖ [m]
  std::string reason;                 ///< why it is singular; empty when solved
};

/// Largest residual accepted as "hit exactly" [m], and the conditioning below which B counts as
/// singular (a relative perturbation of 1e-16 in B then moves A by more than 1e-4 relative).
inline constexpr double kWaypointTolerance = 1e-9;
inline constexpr double kMinReciprocalCondition = 1e-12;

/// Sets the amplitudes of n bumps (windows as given, amplitudes ignored) so that at each of the n
/// constraint times Σ_i A_i b_i(t_j) = d_j. The shape values B_ji = b_i(t_j) are scalars, so one LU
/// factorisation of the n×n matrix B serves the three axes (per-axis systems with a common
/// matrix). B_jj = 1 when bump j is centred at t_j; the bumps' windows overlap other waypoints'
/// times exactly when B has off-diagonal entries. Returns `singular` with a reason (rcond, or the
/// residual it would leave) instead of amplitudes that do not meet the constraints.
/// Throws InvalidInput if the sizes differ, a bump's window is invalid, or an input is not finite.
[[nodiscard]] inline AmplitudeSolution solve_bump_amplitudes(
    std::span<const BumpModifier> bumps, std::span<const WaypointCorrection> constraints) {
  if (bumps.size() != constraints.size())
    throw InvalidInput("bumps (" + std::to_string(bumps.size()) + ") and constraints (" +
                       std::to_string(constraints.size()) + ") must have the same size");
  const auto n = static_cast<Eigen::Index>(bumps.size());
  for (Eigen::Index j = 0; j < n; ++j) {
    const std::string index = std::string(1, '[') + std::to_string(j) +
                              ']';  // not "[" + …: GCC 12 -Wrestrict false positive
    detail::check_finite(constraints[j].time, "constraints" + index + ".time");
    detail::check_finite(constraints[j].correction, "constraints" + index + ".correction");
    BumpModifier unit = bumps[j];
    unit.amplitude = Eigen::Vector3d::Ones();
    BumpModifier::check(unit, ("bumps" + index).c_str());
  }
  AmplitudeSolution result;
  if (n == 0) {
    result.status = AmplitudeStatus::solved;
    result.reciprocal_condition = 1.0;
    return result;
  }
  Eigen::MatrixXd shape(n, n);  // B_ji = b_i(t_j)
  Eigen::MatrixXd corrections(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    BumpModifier unit = bumps[i];
    unit.amplitude = Eigen::Vector3d::UnitX();
    for (Eigen::Index j = 0; j < n; ++j)
      shape(j, i) = unit.evaluate(constraints[j].time).position.x();
  }
  for (Eigen::Index j = 0; j < n; ++j) corrections.row(j) = constraints[j].correction.transpose();
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(shape);
  result.reciprocal_condition = lu.rcond();
  if (!(result.reciprocal_condition >= kMinReciprocalCondition)) {
    result.reason = "bump amplitudes: the waypoint system is singular (rcond " +
                    std::to_string(result.reciprocal_condition) +
                    " < 1e-12): two constrained waypoints are "
                    "too close in time for their windows";
    return result;
  }
  const Eigen::MatrixXd amplitudes = lu.solve(corrections);
  const Eigen::MatrixXd residual = shape * amplitudes - corrections;
  result.max_residual = residual.rowwise().norm().maxCoeff();
  if (!amplitudes.allFinite() || !(result.max_residual <= kWaypointTolerance)) {
    result.reason = "bump amplitudes: the solution misses a waypoint by " +
                    std::to_string(result.max_residual) +
                    " m (> 1e-9 m): the system is too ill-conditioned";
    return result;
  }
  result.bumps.assign(bumps.begin(), bumps.end());
  for (Eigen::Index i = 0; i < n; ++i) {
    BumpModifier& bump = result.bumps[i];
    bump.amplitude = amplitudes.row(i).transpose();
    const double inverse = 1.0 / std::min(bump.width_before(), bump.width_after());
    if (!(bump.amplitude.cwiseAbs().maxCoeff() *
              std::max(1.0, inverse * inverse * inverse * inverse) <=
          detail::kMaxModifierPeak)) {
      result.bumps.clear();
      result.reason = "bump amplitudes: bump " + std::to_string(i) + " would need |A|/w^4 > 1e100";
      return result;
    }
  }
  result.status = AmplitudeStatus::solved;
  return result;
}

/// The bumps that apply corrections d_j at some waypoints while keeping every other waypoint where
/// F already puts it, all zero up to t_mod. `waypoint_times` are the trajectory times of the
/// waypoints, strictly increasing (passed ones, t_j ≤ t_mod, are ignored: a bump is zero before
/// t_mod; moving one throws); `corrections[j]` is w̃_j − F(t_j) (zero for a waypoint that did not
/// move).
///
/// Every moved waypoint gets a bump centred at µ_j = t_j + `peak_delay`·(t_j − t_mod) with window
/// (t_mod, µ_j + w_a), w_a = `width_after`, or µ_j − t_mod when `width_after` ≤ 0 (symmetric);
/// with a delay its amplitude exceeds d_j (b(t_j) < 1) and F passes t_j at a changed velocity. A
/// waypoint that did not move but lies inside one of those windows would be dragged along, so it
/// gets a compensating bump whose window runs from its previous waypoint (or t_mod, whichever is
/// later) to its next one (or as far again after it, for the last): such a window holds no other
/// waypoint, so the compensators change nothing but their own waypoint and the set closes at once
/// (docs/dynamic-trajectory.md says why not the moved bump's window). The
/// amplitudes then come from solve_bump_amplitudes, so F + bumps hits every waypoint: the moved
/// ones at w̃_j, the others where they were, within 1e-9 m; only moved bumps whose windows hold each
/// other's waypoints couple. With no other waypoint inside the window this is the single bump of
/// BumpModifier::from_modification. The price of keeping a waypoint close to a moved one is a
/// sharp compensator (its window is the waypoint spacing); bump_limits.hpp checks what that costs.
/// Throws InvalidInput for non-finite input, peak_delay outside [0, 4], times not increasing or a
/// size mismatch; a singular
/// system (two moved waypoints almost at the same time) comes back as `singular` with a reason.
[[nodiscard]] inline AmplitudeSolution plan_waypoint_bumps(
    std::span<const double> waypoint_times, std::span<const Eigen::Vector3d> corrections,
    double modification_time, double width_after = 0.0, double peak_delay = 0.0) {
  if (waypoint_times.size() != corrections.size())
    throw InvalidInput("waypoint_times and corrections must have the same size");
  detail::check_finite(modification_time, "modification_time");
  detail::check_finite(width_after, "width_after");
  if (!(peak_delay >= 0.0 && peak_delay <= 4.0))
    throw InvalidInput("peak_delay must be in [0, 4], got " + std::to_string(peak_delay));
  const std::size_t n = waypoint_times.size();
  for (std::size_t j = 0; j < n; ++j) {
    detail::check_finite(waypoint_times[j], "waypoint_times[" + std::to_string(j) + "]");
    detail::check_finite(corrections[j], "corrections[" + std::to_string(j) + "]");
    if (j > 0 && !(waypoint_times[j] > waypoint_times[j - 1]))
      throw InvalidInput("waypoint_times[" + std::to_string(j) + "] must be > waypoint_times[" +
                         std::to_string(j - 1) + "] (strictly increasing)");
    if (!(waypoint_times[j] > modification_time) && corrections[j] != Eigen::Vector3d::Zero())
      throw InvalidInput("corrections[" + std::to_string(j) +
                         "] moves a waypoint already passed (waypoint_times[" + std::to_string(j) +
                         "] <= modification_time)");
  }
  std::vector<BumpModifier> bumps;
  std::vector<WaypointCorrection> constraints;
  std::vector<bool> constrained(n, false);
  for (std::size_t j = 0; j < n; ++j)
    if (corrections[j] != Eigen::Vector3d::Zero()) {
      const double t_j = waypoint_times[j];
      BumpModifier bump;
      bump.mu = t_j + peak_delay * (t_j - modification_time);
      bump.start = modification_time;
      bump.end = bump.mu + (width_after > 0.0 ? width_after : bump.mu - modification_time);
      bumps.push_back(bump);
      constraints.push_back({t_j, corrections[j]});
      constrained[j] = true;
    }
  const std::size_t moved = bumps.size();
  for (std::size_t j = 0; j < n; ++j) {
    const double t_j = waypoint_times[j];
    if (constrained[j] || !(t_j > modification_time)) continue;
    bool inside = false;
    for (std::size_t i = 0; i < moved; ++i)
      inside = inside || (t_j > bumps[i].start && t_j < bumps[i].end);
    if (!inside) continue;
    BumpModifier bump;
    bump.mu = t_j;
    bump.start = j > 0 ? std::max(modification_time, waypoint_times[j - 1]) : modification_time;
    bump.end = j + 1 < n ? waypoint_times[j + 1] : t_j + (t_j - bump.start);
    bumps.push_back(bump);
    constraints.push_back({t_j, Eigen::Vector3d::Zero()});
  }
  return solve_bump_amplitudes(bumps, constraints);
}

}  // namespace dyntraj
