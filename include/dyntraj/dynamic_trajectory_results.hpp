#pragma once
/// What a dynamic trajectory's writer calls return, and its counters.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "dyntraj/bump_limits.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj {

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
  /// The request's number in the event stream (DynamicEvent::request); 0 when rejected.
  std::uint64_t request_id = 0;
  /// The regeneration that answers it (outcome regenerate), for swap_time(); 0 otherwise.
  std::uint64_t regeneration = 0;
  /// Bump modifiers only: what the limit policy did. Empty for Gaussians and regenerations.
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
  std::uint64_t regenerations = 0;  ///< computations finished (also the discarded ones)
  std::uint64_t swaps = 0;          ///< regenerated trajectories that went live
  std::uint64_t discarded = 0;      ///< results thrown away: overrun or made stale
  std::uint64_t failed = 0;         ///< computations that threw or found no trajectory
  std::uint64_t retries = 0;        ///< failed or overrun regenerations tried again
  std::uint64_t deferred = 0;       ///< regenerations held back (tuning.regeneration_hold)
  std::uint64_t fallbacks = 0;      ///< requests flown by a modifier after all
  /// plans extended from the end at rest for appended waypoints regenerations could not add
  std::uint64_t extensions = 0;
  std::uint64_t changes_dropped = 0;     ///< requests ended by change_dropped
  std::uint64_t rejected = 0;            ///< modifications rejected
  std::uint64_t modifiers_widened = 0;   ///< bump modifications whose window was widened
  std::uint64_t modifiers_reshaped = 0;  ///< bump modifications reshaped (later peak)
  std::uint64_t modifiers_scaled = 0;    ///< bump modifications scaled down (waypoint missed)
  std::uint64_t bump_rescues = 0;        ///< scaled or rejected bump moves handed to a regeneration
  /// bump moves also applied to a regenerated plan that was pending or in flight
  std::uint64_t carried_over = 0;
  std::uint64_t events_lost = 0;  ///< oldest events overwritten before being drained
  std::string last_failure;       ///< why the latest failed computation failed
};

}  // namespace dyntraj
