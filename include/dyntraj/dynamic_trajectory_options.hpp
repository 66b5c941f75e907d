#pragma once
/// What a user decides about a dynamic trajectory: limits, objective, policy, clock.

#include <functional>
#include <optional>
#include <span>
#include <string_view>

#include "dyntraj/dynamic_trajectory_tuning.hpp"
#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/modifier_kind.hpp"
#include "dyntraj/time_allocation.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj {

/// Where regenerations run.
enum class RegenerationMode {
  worker_thread,    ///< on a thread the object owns; the swap happens on the trajectory's own time
  simulated_clock,  ///< inline in the writer call; the result "takes" its charged computation
                    ///< time on the trajectory's clock (tests, replay, simulation: deterministic)
};

/// How modifications are turned into changes of the reference.
enum class ModificationPolicy {
  full,             ///< the paper: regenerate outside the security zone, modifier inside it
  regenerate_only,  ///< always regenerate, also inside the security zone (a plain replanner)
  modifiers_only,   ///< after the first trajectory, modifications only ever add modifiers
};
[[nodiscard]] std::string_view to_string(RegenerationMode mode) noexcept;
[[nodiscard]] std::string_view to_string(ModificationPolicy policy) noexcept;

/// Computes a base trajectory through `waypoints` (the first ones fully fixed: the start or the
/// swapping points) under `options`; default allocate_times. It may throw or fail: the dynamic
/// trajectory then keeps flying the old reference and retries.
using BaseGenerator = std::function<TimeAllocationResult(std::span<const Waypoint> waypoints,
                                                         const TimeAllocationOptions& options)>;

struct DynamicTrajectoryOptions {
  DynamicLimits limits;                ///< v_max, a_max (required, > 0), optional j_max
  Minimize minimize = Minimize::snap;  ///< the derivative every (re)generation minimises
  /// TimeAllocationOptions::aggressiveness of every (re)generation, in [0, 1]: 0 the default
  /// trade-off, 1 as fast as the limits allow (also from a moving state).
  double aggressiveness = 0.0;
  /// The derivative of the heading ψ minimised where waypoints give a yaw; empty = `minimize`,
  /// so that the swaps keep ψ continuous to the same order as the position (C³ under snap).
  std::optional<Minimize> yaw_minimize;
  ModificationPolicy policy = ModificationPolicy::full;
  /// The shape of the modifiers added inside the security zone: `bump` keeps the reference within
  /// (1 + tuning.limit_margin)·limits; the paper's `gaussian` is kept to reproduce it.
  ModifierKind modifier_kind = ModifierKind::bump;
  double security_factor = 5.0;  ///< C_security: T_security = C_security · T_computation(n), ≥ 0
  /// N_smooth, 0..3: swapping points at t_gen + i·t_offset, i = 1..N, t_offset = α·T_c(n)/N.
  /// 0 disables stitching (the reference jumps at a swap; kept to show why stitching matters).
  int n_smooth = 2;
  double alpha = 1.5;  ///< α: the stitching window is α·T_computation(n) long, > 0
  RegenerationMode mode = RegenerationMode::worker_thread;
  /// [s] Simulated mode: what each regeneration is charged on the trajectory's clock; empty =
  /// its measured wall time (not deterministic).
  std::optional<double> simulated_computation_time;
  /// [s] Added to every regeneration's computation time (simulated: charged; worker: the worker
  /// waits this long before publishing, as a slower computer would), ≥ 0.
  double added_delay = 0.0;
  /// The base planner; empty = allocate_times. Its results are checked before use.
  BaseGenerator generator;
  DynamicTrajectoryTuning tuning;  ///< internal knobs with documented defaults
};

}  // namespace dyntraj
