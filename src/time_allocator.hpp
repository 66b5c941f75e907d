#pragma once
// Internal: the optimiser of allocate_times, NLopt L-BFGS over log segment times
// (time_allocator.cpp; the sampled penalty in time_allocator_penalty.cpp, the exact limits in
// time_allocator_limits.cpp). Instantiated for s = 2, 3, 4.

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "dyntraj/detail/minimum_derivative_system.hpp"
#include "dyntraj/time_allocation.hpp"

namespace dyntraj::detail {

/// Exact max ‖p^(k)‖ of the free segments against the limits, as the uniform stretch they need:
/// max over the free segments of max(v/v_max, √(a/a_max), ∛(j/j_max)); `per_segment` (one entry per
/// segment, 0 for fixed ones) gets each free segment's own value when given.
double free_limit_ratio(const PiecewisePolynomial& p, const DynamicLimits& limits,
                        std::span<const char> is_free, std::vector<double>* per_segment);

/// Fills the exact maxima of result.trajectory: over the whole trajectory and over the free
/// segments (the same values when no segment is fixed).
void report_maxima(TimeAllocationResult& result, std::span<const char> is_free);

/// Fills min_thrust, max_thrust (exact) and, with a body-rate limit, max_body_rate of
/// result.trajectory.
void report_vehicle_maxima(TimeAllocationResult& result, const DynamicLimits& limits);

/// Σ ℓ_i² / T_i^{power} (ℓ_i a segment's chord, power = 2s − 1): the size of J for paths of these
/// lengths at these times, never below 1e-300.
double reference_cost(std::span<const Waypoint> waypoints, std::span<const double> T, int power);

/// J is normalised by max(J₀, kZeroCost · reference_cost): a problem whose optimum costs nothing
/// for every T (a cubic meets both ends of a minimum-snap segment) would otherwise divide roundoff
/// by roundoff, and the time term and the limits are left to decide.
inline constexpr double kZeroCost = 1e-9;

template <int S>
class Allocator {
 public:
  using Clock = std::chrono::steady_clock;
  using System = MinimumDerivativeSystem<S>;
  using EndValues = typename System::EndValues;
  static constexpr int kCount = 2 * S;

  Allocator(std::span<const Waypoint> waypoints, const TimeAllocationOptions& options);

  /// f(x) with x = log T of the free segments; gradient if requested.
  double objective(const double* x, double* gradient);

  TimeAllocationResult run();

 private:
  /// The answer to a point not evaluated: no better than any evaluated one, no slope.
  double rejected(double* gradient) const {
    if (gradient != nullptr) std::fill(gradient, gradient + free_.size(), 0.0);
    return std::numeric_limits<double>::max();
  }
  void fill_times(const double* x) {
    for (std::size_t v = 0; v < free_.size(); ++v) T_[free_[v]] = std::exp(x[v]);
  }
  [[nodiscard]] double free_duration() const {
    double sum = 0.0;
    for (int i : free_) sum += T_[i];
    return sum;
  }
  /// Scaled end values z̃ of segment i (row of order k times T^k) and the powers T^k used.
  EndValues scaled_end_values(int i, double* power) const {
    power[0] = 1.0;
    for (int k = 1; k < S; ++k) power[k] = power[k - 1] * T_[i];
    EndValues scaled = system_.end_values(i);
    for (int l = 0; l < kCount; ++l) scaled.row(l) *= power[l % S];
    return scaled;
  }

  [[nodiscard]] double reference_cost() const {
    return detail::reference_cost(waypoints_, T_, 2 * S - 1);
  }

  /// Two cheap shapes for the relative times, each scaled so the limits just bind; the faster one
  /// wins. T_i ∝ d_i/v + 2√(d_i/a) (rest-to-rest per segment) suits sparse waypoints, T_i ∝ √d_i is
  /// kinder to short segments among long ones. Measured on random circuits, the better of the two
  /// is within ~10–60 % of the optimum, where T_i ∝ d_i alone was up to 25× off.
  void initial_guess();

  /// Scales the free segments of the guess, up or down, so the optimiser starts where the limits
  /// just bind: once when the problem is scale invariant, else a few fixed-point steps. The maxima
  /// are the penalty's samples, not exact ones: the guess only has to be close, the exact repair
  /// comes after the optimiser (and costs as much as ten evaluations at six waypoints).
  void scale_to_limits();

  /// max over the free segments' samples of max(‖v‖/v_max, √(‖a‖/a_max), ∛(‖j‖/j_max)).
  double sampled_limit_ratio() const;

  /// One evaluation at the solved times: J/J₀ + ρ·ΣT/ΣT₀ + w·Σ φ over the free segments' samples
  /// of ‖p^(r)‖²/limit_r² − 1. With `with_gradient`, gradient_[i] = ∂f/∂T_i: ∂J/∂T_i by the
  /// envelope theorem, the penalty's explicit part through the sample weights' powers of T and its
  /// implicit part −λᵀ ∂R/∂T_i through the solved derivatives, λ from one adjoint solve A λ =
  /// ∂P/∂x. Everything per segment works on the scaled end values z̃ (hermite.hpp): with y = Q z̃,
  /// J_i = T^{1−2s} z̃ᵀy and ∂J_i/∂T = T^{−2s} ((1−2s) z̃ᵀy + 2 z̃ᵀK y), K = diag(k(l)).
  double evaluate(bool with_gradient);

  void optimise(TimeAllocationResult& result);

  /// Makes the free segments meet every limit by their exact maxima; leaves system_ solved at T_.
  /// Scale invariant problems need one exact stretch; otherwise see enforce_per_segment.
  bool enforce_limits(TimeAllocationResult& result);

  /// With fixed nonzero derivatives (a vehicle's start state) or fixed segments the maxima are not
  /// homogeneous in T: a fixed start acceleration keeps ‖a‖ near |a₀| however long the first
  /// segment, and a long segment from a fixed velocity swings wide. So each free segment above a
  /// limit is stretched by its own ratio, and a segment that a stretch made worse is shrunk instead
  /// (its maxima are U-shaped in T_i). Segments within the limits keep their times, so the
  /// rest of the trajectory does not slow down for one bad segment. If that stalls, the free
  /// segments are stretched together as a last resort. False if nothing meets the limits; T_ then
  /// holds the closest times found.
  bool enforce_per_segment(TimeAllocationResult& result);

  /// Solves at T_ and returns free_limit_ratio of the result (per segment into `per_segment` if
  /// given); +inf for a degenerate time vector, which callers treat as a failed step.
  double solved_limit_ratio(std::vector<double>* per_segment);

  /// Times within the limits with room to spare (the penalty aims inside them): one uniform
  /// compression of the free segments by the worst ratio, kept if the exact maxima still hold.
  void compress(double worst);

  TimeAllocationResult& finish(TimeAllocationResult& result, Clock::time_point start,
                               bool feasible);

  struct WarmCandidate {
    std::vector<double> times;
    double time_scale, cost, duration;
  };

  std::span<const Waypoint> waypoints_;
  const TimeAllocationOptions& options_;
  System system_;
  double limit_[4] = {};
  double penalty_limit_[4] = {};  ///< the limits the penalty aims at
  bool homogeneous_ = false;      ///< all segments free, all fixed derivatives zero
  std::vector<char> is_free_;     ///< per segment: the optimiser moves it, the limits apply to it
  std::vector<double> T_;
  std::vector<int> free_;  ///< indices of the segments the optimiser moves
  std::vector<double> gradient_;
  std::vector<typename System::Rhs> adjoint_;
  std::vector<EndValues> cost_products_;  ///< Q z̃ per segment, from the last evaluate
  double cost_scale_ = 1.0, time_scale_ = 1.0, time_weight_ = 0.0;
  int evaluations_ = 0;
  nlopt_opt opt_ = nullptr;                  ///< the running optimiser, for nlopt_force_stop
  Clock::time_point deadline_;               ///< start + max_wall_time (when > 0)
  std::optional<AllocationStatus> stopped_;  ///< a budget the objective enforced
  double best_value_ = 0.0;                  ///< lowest objective of the running pass
  std::vector<double> best_times_;           ///< and its times
};

}  // namespace dyntraj::detail
