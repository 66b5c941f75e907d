#pragma once
// Writer-side records of the dynamic trajectory, shared by its implementation units.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "dyntraj/dynamic_trajectory.hpp"

namespace dyntraj {

struct DynamicTrajectory::Plan {
  detail::Composition composition;
  std::vector<WaypointTime> times;    ///< the waypoints this base passes, absolute times
  std::vector<WaypointTime> dropped;  ///< waypoints inside its stitching window: passed on swap
  std::uint64_t covers = 0;           ///< regenerations it answers (up to this number)
  std::uint64_t requests_seen = 0;    ///< requests up to this id were committed when it started
  std::vector<std::uint64_t> flies;   ///< further requests flown when it goes live (extend_plan)
  bool live = false;                  ///< has become the live plan
};

struct DynamicTrajectory::Job {
  // Input, fixed when the job starts.
  std::vector<Waypoint> input;  ///< swapping points, then the remaining waypoints
  TimeAllocationOptions allocation;
  std::vector<double> swap_points;  ///< [s] candidate switch times (N = 0: empty)
  double base_start = 0.0;          ///< [s] trajectory time of input[0]
  std::size_t swap_count = 0;       ///< leading entries of `input` that are swapping points
  std::vector<WaypointTime> dropped;
  /// The segment times of the reference being replaced, for the same waypoints (empty: unknown).
  /// A feasible fallback when the allocation finds nothing: the old F met the limits on them.
  std::vector<double> previous_times;
  /// How far above the limits (×) the last-resort fallback may go: as far as modifiers may have
  /// pushed the old F.
  double fallback_factor = 1.0;
  std::uint64_t epoch = 0;
  std::uint64_t covers = 0;
  std::uint64_t requests_seen = 0;
  int attempt = 1;
  double start_time = 0.0;
  /// Bump moves made while it ran (carry_over): the waypoint and the bumps added to the plan it
  /// was stitched to. finish_job applies them to its result.
  std::vector<std::pair<WaypointId, std::vector<BumpModifier>>> late_moves;
  bool finished = false;  ///< finish_job ran (simulated clock: at once; the job then waits)
  /// Set by finish_job when the job failed or overran: what settle_job reports and retries.
  std::optional<std::string> failure;
  bool overran = false;      ///< the failure is an overrun of the stitching window
  double switch_time = 0.0;  ///< [s] when its plan goes live (succeeded)
  // Output.
  std::optional<TimeAllocationResult> result;
  std::string error;
  double charged = 0.0;     ///< [s] computation time as the security zone sees it
  double ready_time = 0.0;  ///< [s] simulated mode: when the result becomes available
};

struct DynamicTrajectory::Request {
  std::uint64_t id = 0;
  RequestKind kind = RequestKind::modify;
  WaypointId waypoint = -1;          ///< modify, remove; −1 for lists
  std::vector<WaypointId> appended;  ///< append: the new ids (dropped again if never flown)
  /// regeneration: a regeneration that started after it; remainder: a bump move the limits allowed
  /// only in part, whose rest is retried (retry_remainders) until it fits or its waypoint passes.
  Await await = Await::regeneration;
  double opened = 0.0;        ///< [s] when it was accepted
  double last_try = 0.0;      ///< [s] remainder, list: the latest modifier attempt
  bool has_modifier = false;  ///< a bump already took part of the move (a rescue)
};

namespace detail {

/// [m] A request is flown, and a waypoint counts as hit, within this distance of its target.
inline constexpr double kFlownTolerance = 1e-3;
/// [rad] A heading within this of its target (modulo 2π) is met.
inline constexpr double kYawTolerance = 1e-9;
/// Events kept for drain_events.
inline constexpr std::size_t kMaxEvents = 65536;

std::string format_number(double value);
void add_to(State& sum, const State& term) noexcept;
/// Adds the x components of a heading modifier's sum (ψ [rad] and its derivatives) to sum's ψ.
void add_yaw(State& sum, const State& heading_term) noexcept;
bool all_finite(const State& s) noexcept;
/// The waypoint every (re)generation starts from: the state `s`, fixed in every derivative the
/// minimised order allows (velocity; acceleration from s = 3; jerk from s = 4).
/// With `heading`, also fixed in ψ, ψ̇ and the derivatives of ψ below the one `yaw_minimize` names.
Waypoint fixed_state_waypoint(WaypointId id, const State& s, Minimize minimize,
                              bool heading = false, Minimize yaw_minimize = Minimize::jerk);
/// Throws InvalidInput naming the first bad field of `options`.
void validate(const DynamicTrajectoryOptions& options);
/// Why a generated result cannot be flown ("" if it can): segments, waypoints, swapping states.
std::string check_generated(const TimeAllocationResult& r, std::span<const Waypoint> input,
                            std::size_t fixed_states, const TimeAllocationOptions& options);
/// A free segment far longer than the replaced reference took for it ("" if none).
std::string find_detour(const TimeAllocationResult& r, const TimeAllocationOptions& o);
/// The options of every (re)generation.
TimeAllocationOptions allocation_options(const DynamicTrajectoryOptions& options);

}  // namespace detail
}  // namespace dyntraj
