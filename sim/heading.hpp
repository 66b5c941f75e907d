#pragma once
/// Heading policies of the race: which yaw each gate waypoint asks of the planner.

#include <optional>
#include <string_view>
#include <vector>

#include "track.hpp"

namespace dyntraj::race {

/// Where the vehicle's nose (its forward camera, body x) points during a race.
enum class HeadingPolicy {
  constant,   ///< a fixed heading; 0 rad plans no heading at all (ψ ≡ 0, the race's original)
  velocity,   ///< along the direction of travel: each gate's yaw is that of its normal
  next_gate,  ///< at each gate, halfway between its travel direction and the following gate
};

/// "constant" | "velocity" | "next-gate".
[[nodiscard]] std::string_view heading_name(HeadingPolicy policy) noexcept;
/// The policy named `text`; throws InvalidInput naming `field` for any other text.
[[nodiscard]] HeadingPolicy parse_heading(std::string_view text,
                                          std::string_view field = "--heading");

/// The yaws [rad, in (−π, π]] a race gives its planner. Empty entries are free (the planner
/// interpolates them); all empty and start_yaw 0 means no heading is planned.
struct HeadingPlan {
  double start_yaw = 0.0;                    ///< the vehicle's heading at rest at the start
  std::vector<std::optional<double>> gates;  ///< one per gate instance (waypoint id)
  std::optional<double> finish;              ///< at the finish point
};

/// The plan of `policy` on `track`'s geometry at time `t` (the gates' centres then). `velocity`:
/// atan2 of the normal's horizontal part (free where it is shorter than 0.1: within ~6° of
/// vertical); `next-gate`: the bisector of that and the horizontal direction from the gate's centre
/// to the next instance's (the finish after the last), or that direction alone for a (nearly)
/// vertical normal or a following gate straight behind, free where the two centres are within
/// 0.5 m horizontally. Both start facing
/// the first gate from the start (0 when it is within 0.5 m horizontally). `constant`: every entry
/// and the start `constant_yaw`, or all free when it is 0. The finish is free except for constant.
[[nodiscard]] HeadingPlan plan_heading(const Track& track, HeadingPolicy policy,
                                       double constant_yaw = 0.0, double t = 0.0);

/// atan2(d_y, d_x) when the horizontal part of `d` is longer than `min_length`, else empty.
[[nodiscard]] std::optional<double> horizontal_yaw(const Eigen::Vector3d& d, double min_length);

}  // namespace dyntraj::race
