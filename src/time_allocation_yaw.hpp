#pragma once
// Internal: the heading stage of allocate_times (yaw_allocation.cpp).

#include <span>

#include "dyntraj/time_allocation.hpp"

namespace dyntraj::detail {

/// Throws InvalidInput naming the limit unless each given yaw limit is finite and > 0.
void validate_yaw_limits(const DynamicLimits& limits);

/// Plans ψ on `result`'s segment times through the waypoints that give a yaw (`waypoints` as the
/// allocator solved them) and stretches the free segments until the yaw limits hold exactly,
/// updating every field of `result`; infeasible when no stretch keeps both position and heading
/// within the limits. No-op when no waypoint gives a yaw or the result is infeasible.
void attach_yaw(TimeAllocationResult& result, std::span<const Waypoint> waypoints,
                const TimeAllocationOptions& options);

}  // namespace dyntraj::detail
