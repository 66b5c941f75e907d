#pragma once
/// The security zone's clock: how long a base regeneration of n waypoints takes, learned online.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iterator>
#include <map>
#include <string>

#include "dyntraj/error.hpp"

namespace dyntraj {

/// T_computation(n): the running mean of the measured generation times for n waypoints (the
/// paper's online average). T_security = C_security · T_computation(n).
///
/// A count never measured is estimated from the nearest measured count, scaled linearly in n
/// (generation is O(n) here); before any measurement the estimate is `initial_seconds`.
/// Invariant: every recorded mean is finite and > 0.
/// Thread-safety: none of its own; DynamicTrajectory calls it under its writer lock.
class ComputationTimeEstimator {
 public:
  /// `initial_seconds` is the estimate before the first measurement (> 0, finite).
  explicit ComputationTimeEstimator(double initial_seconds = 0.01) : initial_(initial_seconds) {
    check_seconds(initial_seconds, "initial_seconds");
  }

  /// Adds one measurement of a generation of `waypoint_count` waypoints.
  /// Throws InvalidInput if seconds is not finite and > 0 (the estimator is then unchanged).
  void record(std::size_t waypoint_count, double seconds) {
    check_seconds(seconds, "seconds");
    Mean& m = means_[waypoint_count];
    m.count += 1;
    m.value += (seconds - m.value) / static_cast<double>(m.count);
  }

  /// Replaces what was learned for `waypoint_count` by `seconds` (counted as one measurement).
  void set(std::size_t waypoint_count, double seconds) {
    check_seconds(seconds, "seconds");
    means_[waypoint_count] = Mean{seconds, 1};
  }

  /// T_computation(n) [s].
  [[nodiscard]] double estimate(std::size_t waypoint_count) const noexcept {
    if (means_.empty()) return initial_;
    const auto above = means_.lower_bound(waypoint_count);
    if (above != means_.end() && above->first == waypoint_count) return above->second.value;
    // The nearest measured count, ties to the larger (the more pessimistic one).
    auto nearest = above;
    if (above == means_.end() ||
        (above != means_.begin() &&
         waypoint_count - std::prev(above)->first < above->first - waypoint_count))
      nearest = std::prev(above);
    const double known = static_cast<double>(std::max<std::size_t>(nearest->first, 1));
    return nearest->second.value * static_cast<double>(std::max<std::size_t>(waypoint_count, 1)) /
           known;
  }

  /// Measurements recorded for exactly `waypoint_count` waypoints.
  [[nodiscard]] std::size_t measurements(std::size_t waypoint_count) const noexcept {
    const auto it = means_.find(waypoint_count);
    return it == means_.end() ? 0 : it->second.count;
  }

 private:
  struct Mean {
    double value = 0.0;  ///< [s]
    std::size_t count = 0;
  };
  static void check_seconds(double seconds, const char* name) {
    if (!std::isfinite(seconds) || seconds <= 0.0)
      throw InvalidInput(std::string(name) + " must be finite and > 0, got " +
                         std::to_string(seconds));
  }
  double initial_;
  std::map<std::size_t, Mean> means_;
};

}  // namespace dyntraj
