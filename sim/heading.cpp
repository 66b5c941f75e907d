#include "heading.hpp"

#include <cmath>
#include <string>

#include "dyntraj/error.hpp"

namespace dyntraj::race {

namespace {

/// A normal this close to vertical (horizontal part below sin 6°) gives no travel heading.
constexpr double kMinHorizontalNormal = 0.1;
/// [m] Gates closer than this horizontally give no direction to face.
constexpr double kMinHorizontalDistance = 0.5;
/// Travel and the direction ahead more than ~174° apart (their unit sum shorter than 2 cos 87°)
/// have no bisector to speak of: the gate ahead is faced.
constexpr double kMinBisector = 0.1;

}  // namespace

std::string_view heading_name(HeadingPolicy policy) noexcept {
  switch (policy) {
    case HeadingPolicy::constant:
      return "constant";
    case HeadingPolicy::velocity:
      return "velocity";
    case HeadingPolicy::next_gate:
      return "next-gate";
  }
  return "constant";
}

HeadingPolicy parse_heading(std::string_view text, std::string_view field) {
  for (HeadingPolicy p :
       {HeadingPolicy::constant, HeadingPolicy::velocity, HeadingPolicy::next_gate})
    if (text == heading_name(p)) return p;
  throw InvalidInput(std::string(field) + ": unknown heading policy \"" + std::string(text) +
                     "\" (expected constant, velocity or next-gate)");
}

std::optional<double> horizontal_yaw(const Eigen::Vector3d& d, double min_length) {
  if (!(std::hypot(d.x(), d.y()) > min_length)) return std::nullopt;
  return std::atan2(d.y(), d.x());
}

HeadingPlan plan_heading(const Track& track, HeadingPolicy policy, double constant_yaw, double t) {
  const int instances = track.gate_instances();
  HeadingPlan plan;
  plan.gates.resize(static_cast<std::size_t>(instances));
  if (policy == HeadingPolicy::constant) {
    if (constant_yaw == 0.0) return plan;
    plan.start_yaw = constant_yaw;
    for (auto& yaw : plan.gates) yaw = constant_yaw;
    plan.finish = constant_yaw;
    return plan;
  }
  const auto centre = [&](int k) {
    return k < instances ? track.gate_of(k).centre(t) : track.finish;
  };
  if (instances > 0)
    plan.start_yaw = horizontal_yaw(centre(0) - track.start, kMinHorizontalDistance).value_or(0.0);
  for (int k = 0; k < instances; ++k) {
    const Eigen::Vector3d& normal = track.gate_of(k).normal;
    std::optional<double>& yaw = plan.gates[static_cast<std::size_t>(k)];
    if (policy == HeadingPolicy::velocity) {
      yaw = horizontal_yaw(normal, kMinHorizontalNormal);
      continue;
    }
    // Halfway between the gate's travel direction and the following gate.
    const Eigen::Vector3d to_next = centre(k + 1) - centre(k);
    if (!horizontal_yaw(to_next, kMinHorizontalDistance)) continue;
    const Eigen::Vector2d ahead = to_next.head<2>().normalized();
    const Eigen::Vector2d travel = normal.head<2>();
    Eigen::Vector2d facing =
        travel.norm() > kMinHorizontalNormal ? Eigen::Vector2d(ahead + travel.normalized()) : ahead;
    if (facing.norm() < kMinBisector) facing = ahead;  // the following gate straight behind
    yaw = std::atan2(facing.y(), facing.x());
  }
  return plan;
}

}  // namespace dyntraj::race
