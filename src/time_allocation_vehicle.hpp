#pragma once
// Internal: the vehicle-limit stage of allocate_times (vehicle_allocation.cpp).

#include <span>

#include "dyntraj/time_allocation.hpp"

namespace dyntraj::detail {

/// Reports min_thrust, max_thrust (and max_body_rate when limited) of `result`, and when a thrust
/// or body-rate limit is set stretches the free segments (re-solving position and heading) until
/// those limits hold on them together with every other limit; infeasible when no stretch does.
/// No-op on an infeasible result.
void attach_vehicle_limits(TimeAllocationResult& result, std::span<const Waypoint> waypoints,
                           const TimeAllocationOptions& options);

}  // namespace dyntraj::detail
