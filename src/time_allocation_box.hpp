#pragma once
// Internal: the position-bound stage of allocate_times (position_allocation.cpp).

#include <span>
#include <string>

#include "dyntraj/time_allocation.hpp"

namespace dyntraj::detail {

/// Reports min_position / max_position of `result`; with a position box in the limits, bends the
/// free segments that leave it back inside (free waypoint derivatives moved, times kept), then
/// stretches the free segments if that shape exceeds another limit. Infeasible, with the reason,
/// when a waypoint touching a free segment is outside the box or no bent shape meets every limit.
/// No-op on an infeasible result.
void keep_inside_box(TimeAllocationResult& result, std::span<const Waypoint> waypoints,
                     const TimeAllocationOptions& options);

/// Why a waypoint touching a free segment lies outside the box (beyond the tolerance), or "".
[[nodiscard]] std::string waypoint_outside_box(std::span<const Waypoint> waypoints,
                                               const TimeAllocationOptions& options);

}  // namespace dyntraj::detail
