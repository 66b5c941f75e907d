#pragma once
/// The input domain: the magnitudes inside which every result is finite in double precision.

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "dyntraj/error.hpp"

namespace dyntraj {

/// Largest |coordinate| of a position [m] or fixed derivative [m/s, m/s², m/s³], largest segment
/// time [s] and largest limit. Far beyond any quadrotor, and far enough from overflow that T⁷,
/// ‖p⁽ᵏ⁾‖² and the cost stay finite (docs/reliability.md).
inline constexpr double kMaxMagnitude = 1e6;
/// Smallest speed, acceleration or jerk limit [m/s, m/s², m/s³].
inline constexpr double kMinLimit = 1e-3;

namespace detail {

/// `x` in the fewest significant digits that read back as x ("1e+300", "0.1"), for error messages.
inline std::string describe_number(double x) {
  char text[32];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(text, sizeof text, "%.*g", digits, x);
    if (std::strtod(text, nullptr) == x || !std::isfinite(x)) break;
  }
  return text;
}

/// Throws InvalidInput "<name> must be within [low, high], got x" unless low ≤ x ≤ high (NaN
/// fails).
inline void expect_within(double x, double low, double high, const std::string& name) {
  if (!(x >= low && x <= high)) {
    char range[64];
    std::snprintf(range, sizeof range, "[%g, %g]", low, high);
    throw InvalidInput(name + " must be within " + range + ", got " + describe_number(x));
  }
}

/// Throws InvalidInput naming "<name>[axis]" unless every coordinate is within ±kMaxMagnitude.
inline void expect_coordinates(const Eigen::Vector3d& v, const std::string& name) {
  for (int axis = 0; axis < 3; ++axis)
    expect_within(v[axis], -kMaxMagnitude, kMaxMagnitude, name + "[" + std::to_string(axis) + "]");
}

/// The message expect_coordinates would throw, or "" when v is inside the domain.
inline std::string coordinates_problem(const Eigen::Vector3d& v, const std::string& name) {
  try {
    expect_coordinates(v, name);
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return {};
}

}  // namespace detail
}  // namespace dyntraj
