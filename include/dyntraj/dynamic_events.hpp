#pragma once
/// What a dynamic trajectory did, as typed events the caller drains
/// (DynamicTrajectory::drain_events).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "dyntraj/bump_limits.hpp"
#include "dyntraj/modifier_kind.hpp"
#include "dyntraj/waypoint.hpp"

namespace dyntraj {

/// Every accepted writer call is a request with a number; it ends with exactly one terminal event
/// (request_flown, request_superseded or change_dropped).
enum class EventKind {
  request_accepted,        ///< `request` accepted; `waypoint` (−1: a list); `reason` = the call
  modifier_added,          ///< for `request`: `modifier`, `limit_action`, `miss` = residual [m]
  regeneration_started,    ///< `regeneration` begun (`attempt` 1, 2, ...)
  regeneration_finished,   ///< `regeneration` computed; it goes live at `at`
  regeneration_failed,     ///< `regeneration` found no usable trajectory; `reason`
  regeneration_discarded,  ///< `regeneration`'s result thrown away; `reason` (stale, overran)
  regeneration_retried,    ///< `regeneration` is tried again (`attempt` = the next attempt)
  swap,                    ///< the live reference switched to `regeneration` at `at`
  waypoint_passed,         ///< `waypoint` passed at `at`, `miss` [m] from its target
  request_flown,           ///< terminal: the live reference reflects `request`
  request_superseded,      ///< terminal: `by` (a later move of the same waypoint) replaced it
  change_dropped,          ///< terminal: `request` cannot be honoured; `reason`, `miss` [m]
  /// `regeneration` failed every attempt; its appended waypoints are flown by a plan from the
  /// end of the flown one, at rest, live `at`; `reason` = the last failure
  plan_extended,
};
[[nodiscard]] std::string_view to_string(EventKind kind) noexcept;
/// True for the kinds that end a request.
[[nodiscard]] constexpr bool is_terminal(EventKind kind) noexcept {
  return kind == EventKind::request_flown || kind == EventKind::request_superseded ||
         kind == EventKind::change_dropped;
}

/// One event. Fields a kind does not use keep their defaults.
struct DynamicEvent {
  EventKind kind = EventKind::request_accepted;
  double time = 0.0;               ///< [s] the trajectory's time when it happened
  std::uint64_t request = 0;       ///< the request it concerns (0: none)
  std::uint64_t regeneration = 0;  ///< the regeneration it concerns (0: none)
  WaypointId waypoint = -1;        ///< the waypoint it concerns (−1: none or several)
  double at = 0.0;                 ///< [s] swap time, passing time, or a modifier's waypoint time
  double miss = 0.0;               ///< [m] residual miss (modifier_added, waypoint_passed, drop)
  int attempt = 0;                 ///< regeneration attempt (started, retried)
  std::uint64_t by = 0;            ///< request_superseded: the request that replaced it
  std::optional<ModifierKind> modifier;      ///< modifier_added
  std::optional<LimitOutcome> limit_action;  ///< modifier_added, bumps only
  std::string reason;                        ///< the call (accepted), why (failed, dropped, ...)
};

}  // namespace dyntraj
