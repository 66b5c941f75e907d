#pragma once
/// Which modifier shape a late waypoint move becomes.

#include <string_view>

namespace dyntraj {

/// The shape of a modifier (gaussian_modifier.hpp, bump_modifier.hpp).
enum class ModifierKind {
  gaussian,  ///< the paper's A·exp(−(t−µ)²/(2σ²)), σ = (t_w − t_mod)/3.5: never exactly zero
  bump,  ///< compact C⁴ bump, exactly zero before t_mod and after its window, limit-aware
};

[[nodiscard]] constexpr std::string_view to_string(ModifierKind kind) noexcept {
  switch (kind) {
    case ModifierKind::gaussian:
      return "gaussian";
    case ModifierKind::bump:
      return "bump";
  }
  return "unknown";
}

}  // namespace dyntraj
