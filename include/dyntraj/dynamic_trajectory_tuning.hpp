#pragma once
/// Internal knobs of the dynamic trajectory, with defaults that suit most users
/// (docs/dynamic-trajectory.md, "Tuning", gives the measurements behind each default).

namespace dyntraj {

/// Bump modifiers only: how the limit policy searches (bump_limits.hpp) and where a bump starts.
struct BumpTuning {
  /// Bumps aim at (1 − margin)·(1 + limit_margin)·limits: with 0 the reference may exceed the
  /// limits by limit_margin at most. In [0, 1).
  double margin = 0.0;
  double max_width_after = 10.0;  ///< [s] widest window after µ tried, > 0
  double width_tolerance = 0.01;  ///< relative precision of the smallest sufficient width, (0, 1)
  double scale_tolerance = 1e-4;  ///< precision of the largest sufficient amplitude scale, (0, 1)
  bool allow_scaling = true;      ///< scale a move down to the limits (false: reject it instead)
  /// Policy `full`: a move the limit policy scaled down or rejected still requests a regeneration
  /// when its waypoint lies beyond the stitching window, which delivers the rest of the move.
  bool rescue = true;
  /// A moved waypoint's bump starts at the `start_back`-th waypoint before it (or at the call's
  /// time if that one is passed); the waypoints in between get compensating bumps. ≥ 1.
  int start_back = 2;
};

/// Knobs of the dynamic trajectory that a user rarely changes.
struct DynamicTrajectoryTuning {
  double time_weight = 30.0;   ///< ρ of every (re)generation (TimeAllocationOptions::time_weight)
  int max_evaluations = 40;    ///< optimiser evaluations per (re)generation, ≥ 0
  double max_wall_time = 0.0;  ///< [s] optimiser budget per (re)generation, 0 = none
  /// Generations aim at (1 − limit_margin)·limits, leaving room for modifiers and for regenerating
  /// from a state near the limits; the reference stays within (1 + limit_margin)·limits with bump
  /// modifiers. In [0, 1).
  double limit_margin = 0.05;
  /// [s] T_computation assumed before the first measurement; > 0.
  double initial_computation_time = 0.01;
  /// Regenerations start the optimiser from the replaced reference's remaining segment times.
  bool warm_start = true;
  /// Gaussians only: one whose sampled peak ‖v‖ or ‖a‖ exceeds this factor times the limit (and
  /// the peak without it) is rejected. > 0; +∞ disables the check.
  double modifier_limit_factor = 2.0;
  /// Gaussians only: the largest fraction of its amplitude a Gaussian may put on another waypoint
  /// (caps σ). In (0, 1]; 1 = the paper's σ.
  double modifier_neighbour_leak = 0.01;
  BumpTuning bump;
  /// Attempts of a regeneration (the first included) that fails or overruns its stitching window
  /// before its requests fall back to modifiers or are dropped (each with an event). ≥ 1.
  int max_regeneration_attempts = 5;
  /// [s] A regeneration whose stitching window would end within this time before a waypoint, or
  /// inside a decaying bump, is deferred until it would end clear of both, if that comes within
  /// 3× this time (docs/dynamic-trajectory.md). 0 = never defer.
  double regeneration_hold = 0.6;
  /// [s] A bump move the limits allowed only in part is retried this often (every writer call or
  /// set_time at least this much later), until the rest fits, its waypoint is passed, or a later
  /// move replaces it. > 0.
  double remainder_retry_interval = 0.05;
};

}  // namespace dyntraj
