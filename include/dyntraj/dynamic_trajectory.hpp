#pragma once
/// The thread-safe façade: a reference that keeps changing while it is flown (the paper's method).

#include <Eigen/Core>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "dyntraj/computation_time_estimator.hpp"
#include "dyntraj/detail/composition.hpp"
#include "dyntraj/detail/snapshot_publisher.hpp"
#include "dyntraj/dynamic_events.hpp"
#include "dyntraj/dynamic_trajectory_options.hpp"
#include "dyntraj/dynamic_trajectory_results.hpp"
#include "dyntraj/state.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj {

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
/// Every accepted writer call is a request (ModificationResult::request_id) that ends with exactly
/// one terminal event: flown (the live reference reflects it), superseded (a later move of the same
/// waypoint, or a new list, replaced it) or dropped (with a reason). A regeneration that fails or
/// overruns is retried from a later state; a move it cannot deliver in time falls back to a
/// modifier once its waypoint is inside the security zone or the stitching window.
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
  /// Lock-free, allocation-free, noexcept; always finite. A non-finite t leaves the time unchanged:
  /// NaN evaluates at the current time, ±inf at the reference's end or start (no exception on the
  /// control loop's call: a caller that may pass non-finite times checks them first).
  [[nodiscard]] State evaluate(double t) noexcept;
  /// F(t) without advancing the time (e.g. a controller's look-ahead).
  [[nodiscard]] State preview(double t) const noexcept;
  /// evaluate(t) and preview(t), same results, for a caller that samples nearby times in turn: the
  /// live base tries the hinted segment first (PiecewisePolynomial::evaluate(t, hint)). One hint
  /// per control loop, never shared between threads; any value is safe, a regeneration only costs
  /// the lookup once.
  [[nodiscard]] State evaluate(double t, PiecewisePolynomial::SegmentHint& hint) noexcept;
  [[nodiscard]] State preview(double t, PiecewisePolynomial::SegmentHint& hint) const noexcept;

  // ---- writers ----

  /// Replaces every waypoint. The first call generates the first trajectory from the start state
  /// at the current time, synchronously; later calls regenerate with stitching.
  /// Throws InvalidInput (empty list, duplicate id, a value outside input_domain.hpp, on the first
  /// call a first waypoint at the start position) leaving everything unchanged.
  ModificationResult set_waypoints(std::span<const Waypoint> waypoints);
  /// Appends after the last waypoint (regeneration). Throws as set_waypoints (duplicate of an
  /// active id included).
  ModificationResult append_waypoints(std::span<const Waypoint> waypoints);
  ModificationResult append_waypoint(const Waypoint& waypoint) {
    return append_waypoints({&waypoint, 1});
  }
  /// Moves waypoint `id`; a velocity / acceleration given replaces the fixed one (honoured by the
  /// next regeneration; a modifier moves the position only); a yaw [rad] given replaces the
  /// heading there (a regeneration plans it, a modifier of the same kind turns F's heading at t_w
  /// the short way to it, exactly). Rejected, with the state unchanged, for an unknown or passed
  /// id, a non-finite value, or a modifier beyond the limit factor (Gaussian) or beyond the limits
  /// even when widened and scaled down (bump: limit_action; a heading modifier beyond the yaw
  /// limits, docs/heading.md).
  ModificationResult modify_waypoint(
      WaypointId id, const Eigen::Vector3d& position,
      const std::optional<Eigen::Vector3d>& velocity = std::nullopt,
      const std::optional<Eigen::Vector3d>& acceleration = std::nullopt,
      const std::optional<double>& yaw = std::nullopt);
  /// Removes waypoint `id` (regeneration). Rejected for an unknown or passed id, or the last one.
  ModificationResult remove_waypoint(WaypointId id);
  /// Advances the trajectory's time to t (if later) and processes what became due: passed
  /// waypoints, swaps, deferred regenerations, fallbacks, and in simulated mode finished
  /// regenerations and retries. Throws InvalidInput for a non-finite t, changing nothing.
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
  /// When regeneration `regeneration` (ModificationResult::regeneration) went (or goes) live;
  /// empty while pending, or if it was superseded before going live.
  [[nodiscard]] std::optional<double> swap_time(std::uint64_t regeneration);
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

  /// Events since the last call, oldest first (the most recent 65 536 are kept; stats().events_lost
  /// counts the others). Every accepted request ends with exactly one terminal event.
  [[nodiscard]] std::vector<DynamicEvent> drain_events();

 private:
  struct Plan;
  struct Job;
  struct Request;
  struct SwapRecord {
    std::uint64_t covers = 0;  ///< regenerations up to this number
    double time = 0.0;
  };

  // All below: writer lock held.
  // Timeline (dynamic_timeline.cpp).
  void process(double now);
  void prune(double now);
  void discard_pending(double now);
  void publish();
  [[nodiscard]] const Plan* live_plan(double now) const;
  [[nodiscard]] Plan* live_plan(double now);
  [[nodiscard]] std::optional<double> time_of(WaypointId id, double now) const;
  [[nodiscard]] double security_time_locked() const;
  [[nodiscard]] std::size_t regeneration_size() const;
  [[nodiscard]] State effective_state(double t) const;
  [[nodiscard]] bool continues(const Plan& later) const;
  void pass_waypoint(const WaypointTime& passed, const detail::Snapshot& flown, double now);
  // Regeneration jobs and the worker (dynamic_regeneration.cpp).
  std::uint64_t request_regeneration(double now);
  void maybe_start_job(double now);
  /// [s] The earliest time ≥ now at which a regeneration may start clear of a waypoint and, if
  /// `of_bumps`, of a decaying bump (now if none is in the way or the hold is off).
  [[nodiscard]] double clear_time(double now, bool of_bumps) const;
  /// [s] The longest a regeneration is deferred for a clear start.
  [[nodiscard]] double max_deferral() const;
  /// [s] The end of the stitching window of a regeneration started now, plus the hold.
  [[nodiscard]] double hold_horizon(double now) const;
  void start_job(double now);
  void run_job(Job& job) const;
  void finish_job(Job& job, double ready_time);
  /// Emits what became of `job` and retries or falls back after a failure or an overrun: at once in
  /// worker mode, when the job is due in simulated mode.
  void settle_job(const Job& job, double now);
  /// After every attempt failed: the waypoints after the last one a plan passes (appended) get a
  /// plan of their own from the latest plan's end, at rest, where F already holds still; the
  /// requests for them then end when it goes live. False (nothing changed) when there are none or
  /// that generation fails too (dynamic_extension.cpp).
  bool extend_plan(double now, std::uint64_t covers, const std::string& why);
  void first_generation(std::span<const Waypoint> waypoints, double now);
  void wake_worker();
  void worker_loop();
  // Modifiers (dynamic_modifiers.cpp, dynamic_bumps.cpp). The target is committed only when the
  // result is accepted; `rescue` is set when a bump move wants a regeneration for its rest.
  ModificationResult add_modifier(WaypointId id, const Eigen::Vector3d& position,
                                  const std::optional<double>& yaw, double now,
                                  const std::function<void()>& commit_target, bool rescuable,
                                  bool& rescue);
  ModificationResult add_gaussian(Plan& plan, WaypointId id, double t_w,
                                  const Eigen::Vector3d& position, double now,
                                  const std::function<void()>& commit_target);
  ModificationResult add_bumps(Plan& plan, WaypointId id, double t_w,
                               const Eigen::Vector3d& position, double now,
                               const std::function<void()>& commit_target, bool rescuable,
                               bool& rescue);
  ModificationResult modifier_added(Plan& plan, WaypointId id, double t_w,
                                    std::span<const BumpModifier> added, double now);
  void carry_over(WaypointId id, std::span<const BumpModifier> added, double now);
  std::optional<std::vector<BumpModifier>> move_later_plan(Plan& later, WaypointId id,
                                                           std::span<const BumpModifier> added);
  [[nodiscard]] DynamicLimits margin_limits() const;
  /// [s] The largest σ that leaves at most tuning.modifier_neighbour_leak of a Gaussian at t_w on
  /// the nearest other waypoint (infinite when the leak is not limited).
  [[nodiscard]] double neighbour_sigma(const Plan& plan, WaypointId id, double t_w) const;
  // Heading modifiers (dynamic_heading.cpp).
  struct HeadingModifier {
    ModifierKind kind = ModifierKind::bump;
    GaussianModifier gaussian;  ///< kind gaussian: on ψ, amplitude (Δψ, 0, 0) [rad]
    BumpModifier bump;          ///< kind bump: likewise
  };
  /// The modifier that turns F's heading at t_w the short way to `yaw` (empty when it is there).
  /// Throws InvalidInput with the reason when the heading limits do not allow it.
  [[nodiscard]] std::optional<HeadingModifier> heading_modifier(const Plan& plan, WaypointId id,
                                                                double t_w, double yaw,
                                                                double now) const;
  /// Installs `m` on `plan` and discards the plans and the job stitched to the heading before it.
  void install_heading_modifier(Plan& plan, const HeadingModifier& m, double now);
  /// Bumps for some moves, in the plan's base time (origin), starting at `from`.
  struct BumpPlan {
    LimitedBumps limited;
    double from = 0.0;
    double origin = 0.0;
  };
  [[nodiscard]] BumpPlan plan_bumps(const Plan& plan,
                                    std::span<const std::pair<WaypointId, Eigen::Vector3d>> moves,
                                    double now, const DynamicLimits& limits) const;
  std::vector<BumpModifier> install_bumps(Plan& plan, const BumpPlan& bumps) const;
  // The request ledger and events (dynamic_ledger.cpp).
  enum class RequestKind { set, append, modify, remove };
  /// What an open request waits for; `extension`: the plan extend_plan made for it going live.
  enum class Await { nothing, regeneration, remainder, extension };
  /// Numbers an accepted request, emits request_accepted, supersedes what it replaces, and keeps it
  /// open unless it awaits nothing (then the caller closes it at once with fly_now).
  std::uint64_t open_request(RequestKind kind, WaypointId waypoint, double now,
                             std::string_view call, Await await,
                             std::span<const Waypoint> appended = {});
  void fly_now(std::uint64_t request, double now);
  void emit_modifier(std::uint64_t request, WaypointId waypoint, const ModificationResult& r,
                     double now);
  void emit(DynamicEvent event);
  void close_request(std::size_t index, EventKind kind, double now, std::string reason = {},
                     double miss = 0.0, std::uint64_t by = 0);
  void supersede(WaypointId waypoint, std::uint64_t by, double now);
  void requests_flown(std::uint64_t seen, double now);
  void requests_at_passing(WaypointId waypoint, double miss, double now);
  /// Requests a regeneration cannot deliver in time fall back to a modifier: those whose waypoint
  /// is inside the security zone or the stitching window, or all of them once `exhausted`; the
  /// others are then dropped with `why`, and the waypoints no plan flies leave the list.
  void fall_back(double now, bool exhausted, double window_end, const std::string& why);
  /// Whether some plan (live or pending) passes waypoint `id`.
  [[nodiscard]] bool timed(WaypointId id) const;
  [[nodiscard]] bool fallback_due(double t_w, double now, bool exhausted, double window_end,
                                  bool has_modifier) const;
  void retry_remainders(double now);
  ModificationResult make_result(ModificationOutcome outcome, double now) const;
  ModificationResult reject(std::string reason, double now);
  void check_new_waypoints(std::span<const Waypoint> waypoints, bool against_active) const;
  void advance_time(double t) noexcept;

  DynamicTrajectoryOptions options_;
  State start_;
  std::atomic<double> now_{0.0};
  detail::SnapshotPublisher<detail::Snapshot> published_;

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
  std::uint64_t regenerations_ = 0;   ///< regeneration requests issued
  std::uint64_t epoch_ = 0;           ///< bumped by every change that makes running jobs stale
  int attempts_ = 0;                  ///< attempts of the regeneration being tried
  std::optional<double> hold_since_;  ///< [s] when the wanted regeneration was first deferred
  std::vector<Request> open_;         ///< accepted requests not yet flown, superseded or dropped
  std::uint64_t requests_ = 0;        ///< requests accepted (the last request_id)
  std::deque<DynamicEvent> events_;
  bool stopping_ = false;
  std::thread worker_;
};

}  // namespace dyntraj
