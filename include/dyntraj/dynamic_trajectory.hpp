#pragma once
/// The thread-safe façade: a reference that keeps changing while it is flown (the paper's method).

#include <Eigen/Core>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "dyntraj/bump_limits.hpp"
#include "dyntraj/computation_time_estimator.hpp"
#include "dyntraj/detail/snapshot_publisher.hpp"
#include "dyntraj/modifier_kind.hpp"
#include "dyntraj/modifier_set.hpp"
#include "dyntraj/piecewise_polynomial.hpp"
#include "dyntraj/state.hpp"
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
/// swapping points) under `options`. The default is allocate_times; a slower, better planner can
/// take its place, with the modifiers bridging its computation time (paper-notes: "the base
/// planner could be a much slower, better one"). It may throw or fail: the dynamic trajectory
/// then keeps flying the old reference and counts the failure.
using BaseGenerator = std::function<TimeAllocationResult(std::span<const Waypoint> waypoints,
                                                         const TimeAllocationOptions& options)>;

struct DynamicTrajectoryOptions {
  /// Limits, minimised derivative, ρ and budgets of every (re)generation. `fixed_segment_times`,
  /// `initial_segment_times` and `rest_to_rest` are set by the dynamic trajectory itself (stitching
  /// segments, warm start, rest at the last waypoint) and ignored here.
  TimeAllocationOptions allocation;
  double security_factor = 5.0;  ///< C_security: T_security = C_security · T_computation(n)
  /// N_smooth, 0..3: swapping points at t_gen + i·t_offset, i = 1..N, t_offset = α·T_c(n)/N.
  /// 0 disables stitching (the new trajectory starts from F(t_gen) and replaces the old one when
  /// it is ready: the reference jumps; kept to show why stitching matters).
  int n_smooth = 2;
  double alpha = 1.5;  ///< α: the stitching window is α·T_computation(n) long
  RegenerationMode mode = RegenerationMode::worker_thread;
  ModificationPolicy policy = ModificationPolicy::full;
  /// [s] Simulated mode: what each regeneration is charged on the trajectory's clock; empty =
  /// the measured wall time of the computation (not deterministic).
  std::optional<double> simulated_computation_time;
  /// [s] Added to every regeneration's computation time (simulated: charged; worker: the worker
  /// sleeps this long before publishing — a slower computer).
  double added_delay = 0.0;
  /// T_computation before the first measurement [s]; the first generation's time replaces it.
  double initial_computation_time = 0.01;
  /// Generations aim at (1 − limit_margin)·limits, so the reference keeps room below the limits
  /// for modifiers and for regenerating from a state near them (a min-snap segment leaving a state
  /// on the limit overshoots it however long it is). A regeneration that cannot meet the aimed
  /// limits is retried against the full limits before it counts as failed.
  double limit_margin = 0.05;
  /// A modifier whose sampled peak ‖v‖ or ‖a‖ over its window exceeds this factor times the limit
  /// (and the peak without it) is rejected. +∞ disables the check.
  double modifier_limit_factor = 2.0;
  /// Regenerations start the optimiser from the replaced reference's remaining segment times
  /// (TimeAllocationOptions::initial_segment_times). Without it every regeneration re-derives the
  /// timing from a moving state, and waypoint times jump by seconds between regenerations (README,
  /// Race benchmark).
  bool warm_start = true;
  /// Largest fraction of a modifier's amplitude it may put on the other waypoints: σ is capped at
  /// gap/√(−2 ln leak), gap = the time to the nearest other waypoint (passed ones included). The
  /// paper's σ = |t_mod − µ|/3.5 alone leaks e.g. 78 % of A onto a waypoint 1 s away when σ = 1.4 s
  /// (docs/race.md). In (0, 1]; 1 = the paper's σ.
  double modifier_neighbour_leak = 0.01;
  /// The shape of the modifiers added inside the security zone. `gaussian` is the paper's (with
  /// the neighbour-leak σ cap and the limit-factor check above), kept to reproduce it; `bump` is
  /// the compact smoothstep bump (bump_modifier.hpp): amplitudes solved jointly so every current
  /// waypoint stays hit (bump_amplitudes.hpp), limits kept by `bump_limits` (bump_limits.hpp).
  ModifierKind modifier_kind = ModifierKind::gaussian;
  /// Bumps only: the limit policy (widen the window after µ, then scale the amplitude, else
  /// reject). Its `limits` are ignored: the bumps aim at (1 − margin)·(1 + limit_margin)·
  /// allocation.limits, i.e. with margin 0 the reference may exceed the limits by limit_margin at
  /// most. Why above the limits: a regeneration retried against the full limits sits exactly on
  /// them, and aiming at the limits themselves then rejects every move whose window covers that
  /// peak (measured in the race: 323 of 551 moves, 2 gates missed at 20 m/s, 1 s delay).
  BumpLimitOptions bump_limits{.limits = {}, .margin = 0.0};
  /// Bumps under policy `full`: a move the limit policy had to scale down or reject inside the
  /// security zone still requests a regeneration when the waypoint lies beyond the stitching
  /// window (α·T_computation, well inside T_security = C_security·T_computation), so the rest of
  /// the move arrives within the limits before the waypoint does. The scaled bump stays live until
  /// the swap; a rejected move's target is kept for the regeneration (outcome regenerate).
  bool bump_rescue = true;
  /// Bumps only: the moved waypoint's bump starts at the `bump_start_back`-th waypoint before it
  /// (1 = the previous one), or at t_mod if that one is passed (never earlier than t_mod). The
  /// waypoints between its start and µ get compensating bumps, so all stay hit. Why 2: a window
  /// before µ of one waypoint spacing runs out of acceleration at 15–20 m/s, where successive
  /// re-sends of a sliding gate stack in the same window (race sweep, README: Modifier kinds;
  /// 20 m/s, lgm-only: 95.8 % → 98.3 % of the gates). ≥ 1.
  int bump_start_back = 2;
  /// The base planner; empty = allocate_times. Its results are checked before use (status ok, one
  /// finite segment per gap, passing every waypoint, leaving the fixed start state exactly).
  BaseGenerator generator;
};

/// What a modification (or set / append / remove) did.
enum class ModificationOutcome {
  modifier,    ///< a modifier was added to the live trajectory
  regenerate,  ///< a regeneration was requested (or coalesced into a pending one)
  rejected,    ///< nothing changed; `reason` says why
};
[[nodiscard]] std::string_view to_string(ModificationOutcome outcome) noexcept;

struct ModificationResult {
  ModificationOutcome outcome = ModificationOutcome::rejected;
  std::string reason;                   ///< why it was rejected (empty otherwise)
  double time = 0.0;                    ///< [s] the trajectory's time at the call
  double security_time = 0.0;           ///< [s] T_security at the call
  std::optional<double> waypoint_time;  ///< [s] when the live reference reaches the waypoint
  /// Regeneration request number (outcome regenerate), for swap_time(); 0 otherwise.
  std::uint64_t request = 0;
  /// Bump modifiers only (outcome modifier, or rejected by the limit policy): what the limit policy
  /// did. Empty for Gaussians and regenerations.
  std::optional<LimitOutcome> limit_action;
  /// [m] How far F(t_w) stays from the requested position (limit_action scaled; 0 otherwise).
  double residual_miss = 0.0;

  [[nodiscard]] bool accepted() const noexcept { return outcome != ModificationOutcome::rejected; }
};

/// A waypoint and the time the reference reaches (or reached) it.
struct WaypointTime {
  WaypointId id = 0;
  double time = 0.0;  ///< [s]
};

struct DynamicTrajectoryStats {
  std::uint64_t modifiers_added = 0;
  std::uint64_t regenerations = 0;      ///< computations finished (also the discarded ones)
  std::uint64_t swaps = 0;              ///< regenerated trajectories that went live
  std::uint64_t discarded = 0;          ///< results thrown away: overrun or made stale
  std::uint64_t failed = 0;             ///< computations that threw or found no trajectory
  std::uint64_t rejected = 0;           ///< modifications rejected
  std::uint64_t modifiers_widened = 0;  ///< bump modifications whose window was widened
  std::uint64_t modifiers_reshaped =
      0;  ///< bump modifications reshaped (later peak, shorter after µ)
  std::uint64_t modifiers_scaled = 0;  ///< bump modifications scaled down (waypoint missed)
  std::uint64_t bump_rescues = 0;      ///< scaled or rejected bump moves handed to a regeneration
  /// bump moves also applied to a regenerated plan that was pending or in flight, instead of
  /// discarding it (DynamicTrajectory::modify_waypoint)
  std::uint64_t carried_over = 0;
  std::string last_failure;  ///< why the latest failed computation failed
};

/// The reference F(t) = P(t) + Σ modifiers(t) a controller samples, while waypoints keep moving.
///
/// Time is seconds on the trajectory's clock: the largest t given to `evaluate` or `set_time` so
/// far (the paper's coupling: the vehicle's time is the time it samples). Writers (set, append,
/// modify, remove, set_time and every query) are serialised by one mutex; `evaluate` reads an
/// immutable published snapshot and never takes that mutex.
///
/// A modification of waypoint w (reached at t_w) at time t becomes a modifier when
/// t_w − t < T_security = C_security·T_computation(n), otherwise a regeneration: the new base
/// trajectory starts at N_smooth swapping points sampled from the current F (position, velocity,
/// acceleration, and jerk when minimising snap) and goes live at the first swapping point at or
/// after the computation finished, so the reference stays C² (C³ for snap) across the swap.
///
/// Invariants: active waypoints have unique ids and finite values, in flight order; the published
/// snapshot always evaluates to finite values.
/// Thread-safety: `evaluate` and `preview` from any thread at any time (noexcept, no allocation,
/// no lock); everything else from any thread, serialised internally.
class DynamicTrajectory {
 public:
  /// Holds `start` (position; velocity and acceleration if given) until the first trajectory.
  /// Throws InvalidInput naming the field for bad options or a non-finite start.
  explicit DynamicTrajectory(const State& start, DynamicTrajectoryOptions options = {});
  ~DynamicTrajectory();
  DynamicTrajectory(const DynamicTrajectory&) = delete;
  DynamicTrajectory& operator=(const DynamicTrajectory&) = delete;

  // ---- the control loop ----

  /// F(t) with derivatives up to snap; also advances the trajectory's time to t (if later).
  /// Lock-free, allocation-free, noexcept; always finite (a NaN t evaluates at the current time).
  [[nodiscard]] State evaluate(double t) noexcept;
  /// F(t) without advancing the time (e.g. a controller's look-ahead).
  [[nodiscard]] State preview(double t) const noexcept;

  // ---- writers ----

  /// Replaces every waypoint. The first call generates the first trajectory from the start state
  /// at the current time, synchronously; later calls regenerate with stitching.
  /// Throws InvalidInput (empty list, duplicate id, non-finite value) leaving everything unchanged.
  ModificationResult set_waypoints(std::span<const Waypoint> waypoints);
  /// Appends after the last waypoint (regeneration). Throws as set_waypoints (duplicate of an
  /// active id included).
  ModificationResult append_waypoints(std::span<const Waypoint> waypoints);
  ModificationResult append_waypoint(const Waypoint& waypoint) {
    return append_waypoints({&waypoint, 1});
  }
  /// Moves waypoint `id`; a velocity / acceleration given replaces the fixed one (honoured by the
  /// next regeneration; a modifier moves the position only). Rejected, with the state unchanged,
  /// for an unknown or passed id, a non-finite value, or a modifier beyond the limit factor
  /// (Gaussian) or beyond the limits even when widened and scaled down (bump: limit_action).
  ModificationResult modify_waypoint(
      WaypointId id, const Eigen::Vector3d& position,
      const std::optional<Eigen::Vector3d>& velocity = std::nullopt,
      const std::optional<Eigen::Vector3d>& acceleration = std::nullopt);
  /// Removes waypoint `id` (regeneration). Rejected for an unknown or passed id, or the last one.
  ModificationResult remove_waypoint(WaypointId id);
  /// Advances the trajectory's time to t (if later) and, in simulated mode, processes what became
  /// due: finished regenerations, retries of overrun ones, coalesced requests. Non-finite t:
  /// ignored.
  void set_time(double t);
  /// Worker mode: blocks until no regeneration is running or wanted (simulated mode: returns).
  void wait_idle();

  // ---- queries (writer side) ----

  [[nodiscard]] double now() const noexcept { return now_.load(std::memory_order_relaxed); }
  /// Active (not yet passed) waypoints with the time the live reference reaches them; waypoints not
  /// yet in a trajectory (appended, regeneration pending) are left out, and so, after a mid-flight
  /// set_waypoints, are those the live reference passes in another order than the new list.
  [[nodiscard]] std::vector<WaypointTime> waypoint_times();
  /// Waypoints passed so far, with the time they were passed, in order.
  [[nodiscard]] std::vector<WaypointTime> passed_waypoints();
  /// The active waypoints (targets after every accepted modification), in flight order.
  [[nodiscard]] std::vector<Waypoint> waypoints();
  [[nodiscard]] std::optional<WaypointTime> next_waypoint();
  /// True when the next waypoint is reached in less than T_security.
  [[nodiscard]] bool in_security_zone();
  /// T_security for the current waypoint count [s].
  [[nodiscard]] double security_time();
  /// When the regeneration answering `request` went (or goes) live; empty while pending, or if it
  /// was superseded before going live.
  [[nodiscard]] std::optional<double> swap_time(std::uint64_t request);
  [[nodiscard]] DynamicTrajectoryStats stats();
  [[nodiscard]] bool has_trajectory();
  /// T_computation(n) as learned so far [s], and a way to set it (e.g. from a calibration).
  [[nodiscard]] double computation_time(std::size_t waypoint_count);
  void set_computation_time(std::size_t waypoint_count, double seconds);
  [[nodiscard]] const DynamicTrajectoryOptions& options() const noexcept { return options_; }
  /// Times the live reference was swapped to a regenerated trajectory (oldest first; the most
  /// recent 4096 are kept).
  [[nodiscard]] std::vector<double> swap_times();
  /// Modifiers currently live (the plan the vehicle flies now).
  [[nodiscard]] std::vector<GaussianModifier> live_modifiers();
  /// Bump modifiers currently live (modifier_kind bump), sorted by window start.
  [[nodiscard]] std::vector<BumpModifier> live_bumps();

  /// Internal, public so the snapshot type can be named by the publisher.
  struct Composition {
    double switch_time = 0.0;  ///< [s] live from here (until the next composition's switch)
    double base_start = 0.0;   ///< [s] the base's local time 0
    double end_time = 0.0;     ///< [s] base_start + base duration; after it F holds end_position
    std::shared_ptr<const PiecewisePolynomial> base;
    /// Both kinds are summed; only the one of options.modifier_kind is ever filled, so the other
    /// costs one emptiness test per evaluate (simpler than a variant, and no dispatch).
    GaussianModifierSet modifiers;
    BumpModifierSet bumps;
    Eigen::Vector3d end_position = Eigen::Vector3d::Zero();
    [[nodiscard]] State evaluate(double t) const noexcept;
    void refresh_end_position();  ///< after its modifiers changed: base end + modifiers there
  };
  struct Snapshot {
    State hold;                             ///< before any trajectory, and the finite fallback
    std::vector<Composition> compositions;  ///< ascending switch_time
    [[nodiscard]] State evaluate(double t) const noexcept;
  };

 private:
  struct Plan;
  struct Job;
  struct SwapRecord {
    std::uint64_t covers = 0;  ///< requests up to this number
    double time = 0.0;
  };

  // All below: writer lock held.
  void process(double now);
  void prune(double now);
  void request_regeneration(double now);
  void start_job(double now);
  void run_job(Job& job) const;
  void finish_job(Job& job, double ready_time);
  void discard_pending(double now);
  void publish();
  void wake_worker();
  void worker_loop();
  [[nodiscard]] const Plan* live_plan(double now) const;
  [[nodiscard]] Plan* live_plan(double now);
  [[nodiscard]] std::optional<double> time_of(WaypointId id, double now) const;
  [[nodiscard]] double security_time_locked(double now) const;
  [[nodiscard]] std::size_t regeneration_size() const;
  [[nodiscard]] State effective_state(double t) const;
  void advance_time(double t) noexcept;
  void check_new_waypoints(std::span<const Waypoint> waypoints, bool against_active) const;
  ModificationResult make_result(ModificationOutcome outcome, double now) const;
  ModificationResult reject(std::string reason, double now);
  ModificationResult modifier_added(Plan& plan, WaypointId id, double t_w,
                                    std::span<const BumpModifier> added, double now);
  void carry_over(WaypointId id, std::span<const BumpModifier> added, double now);
  std::optional<std::vector<BumpModifier>> move_later_plan(Plan& later, WaypointId id,
                                                           std::span<const BumpModifier> added);
  /// Whether F is continuous where `later` switches in (position and the fixed derivatives).
  [[nodiscard]] bool continues(const Plan& later) const;
  [[nodiscard]] DynamicLimits margin_limits() const;
  /// Bumps for some moves, in the plan's base time (origin), starting at `from`.
  struct BumpPlan {
    LimitedBumps limited;
    double from = 0.0;
    double origin = 0.0;
  };
  [[nodiscard]] BumpPlan plan_bumps(const Plan& plan,
                                    std::span<const std::pair<WaypointId, Eigen::Vector3d>> moves,
                                    double now, const DynamicLimits& limits) const;
  std::vector<BumpModifier> install_bumps(
      Plan& plan, const BumpPlan& bumps) const;  ///< returns them, trajectory time
  ModificationResult add_bumps(Plan& plan, WaypointId id, double t_w,
                               const Eigen::Vector3d& position, double now,
                               const std::function<void()>& commit_target);

  DynamicTrajectoryOptions options_;
  State start_;
  std::atomic<double> now_{0.0};
  detail::SnapshotPublisher<Snapshot> published_;

  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<Waypoint> active_;
  std::vector<WaypointTime> passed_;
  std::vector<Plan> plans_;  ///< ascending switch_time; plans_[0] is (or was) live
  ComputationTimeEstimator estimator_;
  DynamicTrajectoryStats stats_;
  std::vector<SwapRecord> swaps_;
  std::unique_ptr<Job> job_;          ///< the regeneration in flight (at most one)
  bool job_queued_ = false;           ///< worker mode: job_ waits for the worker
  bool regeneration_wanted_ = false;  ///< a request not yet covered by a started job
  std::uint64_t requests_ = 0;        ///< regeneration requests issued
  std::uint64_t epoch_ = 0;           ///< bumped by every change that makes running jobs stale
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace dyntraj
