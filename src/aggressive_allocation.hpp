#pragma once
// Internal: the aggressiveness stage of allocate_times (aggressive_allocation.cpp).

#include <span>

#include "dyntraj/time_allocation.hpp"

namespace dyntraj::detail {

/// Re-optimises `result` (the allocator's, feasible) over the free segment times and the free
/// waypoint derivatives of orders 1..s−1 together, each segment the Hermite polynomial of its end
/// values (C^{s−1} at the waypoints), and replaces it when the outcome is exactly within the
/// limits on the free segments and shorter. Fixed segment times and fixed derivatives are kept.
/// With thrust or body-rate limits it starts from and must beat α = 0's answer after the heading
/// and vehicle stages, which it returns otherwise. Keeps `result` when options.aggressiveness or
/// max_evaluations is 0, when it is infeasible, when every segment time is fixed, or with yaw
/// limits (their stretch re-solves minimum snap).
void make_aggressive(TimeAllocationResult& result, std::span<const Waypoint> waypoints,
                     const TimeAllocationOptions& options);

}  // namespace dyntraj::detail
