// Time allocation: NLopt over log segment times (see time_allocation.hpp for the method).

#include "dyntraj/time_allocation.hpp"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

#include "dyntraj/detail/minimum_derivative_system.hpp"

namespace dyntraj {

std::string_view to_string(AllocationStatus status) noexcept {
  switch (status) {
    case AllocationStatus::converged: return "converged";
    case AllocationStatus::evaluation_limit: return "evaluation_limit";
    case AllocationStatus::time_limit: return "time_limit";
    case AllocationStatus::optimizer_failed: return "optimizer_failed";
    case AllocationStatus::infeasible: return "infeasible";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;

/// Penalty samples per segment, at u = k/(K−1): both ends included, because the peak speed of a
/// fast pass often sits at a waypoint.
constexpr int kSamples = 12;
/// Weight of the limit penalty relative to the (normalised) objective.
constexpr double kPenaltyWeight = 1e4;

/// Sample weights: with scaled end values z̃_l = T^{k(l)} z_l (hermite.hpp), the derivative of
/// order r at the samples is T^{−r} · W_r z̃ (one row per sample u_k).
template <int S>
struct SampleWeights {
  using Matrix = Eigen::Matrix<double, kSamples, 2 * S>;
  Matrix w[4];
  SampleWeights() {
    const auto& a1 = detail::hermite_tables<S>().coefficient_map;
    for (int r = 1; r <= 3; ++r) {
      Matrix basis = Matrix::Zero();  // d^r/du^r u^j at u_k
      for (int k = 0; k < kSamples; ++k) {
        const double u = static_cast<double>(k) / (kSamples - 1);
        for (int j = r; j < 2 * S; ++j) basis(k, j) = detail::kFallingFactorial[j][r] * std::pow(u, j - r);
      }
      w[r] = basis * a1;
    }
  }
};

/// φ(x) = x² for x > 0: a C¹ one-sided penalty on x = ‖d‖²/limit² − 1.
inline double penalty(double x) { return x > 0.0 ? x * x : 0.0; }
inline double penalty_slope(double x) { return x > 0.0 ? 2.0 * x : 0.0; }

template <int S>
class Allocator {
 public:
  using System = detail::MinimumDerivativeSystem<S>;
  static constexpr int kCount = 2 * S;

  Allocator(std::span<const Waypoint> waypoints, const TimeAllocationOptions& options)
      : waypoints_(waypoints), options_(options) {
    system_.set_waypoints(waypoints);
    limit_[1] = options.limits.velocity;
    limit_[2] = options.limits.acceleration;
    limit_[3] = options.limits.jerk.value_or(0.0);
  }

  /// f(x) with x = log T of the free segments; gradient if requested.
  double objective(const double* x, double* gradient) {
    // NLopt's L-BFGS tests maxeval and maxtime once per iteration, after a whole line search (up
    // to ~10 evaluations): enforce both budgets here, answering without evaluating.
    const bool out_of_evaluations = evaluations_ >= options_.max_evaluations;
    if (out_of_evaluations || (options_.max_wall_time > 0.0 && Clock::now() >= deadline_)) {
      stopped_ = out_of_evaluations ? AllocationStatus::evaluation_limit : AllocationStatus::time_limit;
      nlopt_force_stop(opt_);
      return rejected(gradient);
    }
    ++evaluations_;
    fill_times(x);
    try {
      system_.solve(T_);
    } catch (const InvalidInput&) {
      return rejected(gradient);  // a degenerate time vector: steer away
    }
    const int segments = static_cast<int>(T_.size());
    double f = system_.cost() / cost_scale_ + time_weight_ * free_duration() / time_scale_;
    gradient_.assign(segments, 0.0);
    system_.cost_gradient(gradient_);
    for (double& g : gradient_) g = g / cost_scale_ + time_weight_ / time_scale_;
    f += kPenaltyWeight * limit_penalty(gradient != nullptr);
    if (gradient != nullptr)
      for (std::size_t v = 0; v < free_.size(); ++v) gradient[v] = gradient_[free_[v]] * T_[free_[v]];
    if (f < best_value_) {
      best_value_ = f;
      best_times_ = T_;
    }
    return f;
  }

  TimeAllocationResult run() {
    const auto start = Clock::now();
    deadline_ = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options_.max_wall_time));
    TimeAllocationResult result;
    initial_guess();
    if (!enforce_limits(result)) return finish(result, start);  // infeasible even when slowed down
    if (free_.empty()) {
      result.status = AllocationStatus::converged;
      result.message = "all segment times fixed";
      return finish(result, start);
    }
    // J/J₀ + ρ·ΣT/ΣT₀ is normalised at the current point, and a poor first guess would make the
    // trade-off depend on the guess. So re-normalise at each pass's result: with ρ > 2s − 1 every
    // pass speeds the trajectory up until the limits bind; passes stop when one gains < 0.5 %.
    result.status = AllocationStatus::evaluation_limit;  // max_evaluations <= 0: the scaled guess
    result.message = "no evaluations allowed: the initial guess, stretched to the limits";
    std::vector<double> feasible = T_;
    double feasible_scale = result.time_scale;
    for (int pass = 0; pass < 4 && evaluations_ < options_.max_evaluations; ++pass) {
      const double before = free_duration();
      cost_scale_ = std::max(system_.cost(), 1e-300);
      time_scale_ = std::max(before, 1e-300);
      result.time_scale = 1.0;  // only the stretch after the last pass is reported
      optimise(result);
      if (!enforce_limits(result)) {
        // Fixed derivatives or segments can make the maxima non-monotone in the stretch, so the
        // optimiser's times may be beyond repair while the previous ones were feasible: keep those.
        T_ = feasible;
        system_.solve(T_);
        result.status = AllocationStatus::optimizer_failed;
        result.message = "the optimised times could not be stretched to meet the limits; returned "
                         "the last feasible times";
        result.time_scale = feasible_scale;
        break;
      }
      feasible = T_;
      feasible_scale = result.time_scale;
      if (result.status != AllocationStatus::converged || time_weight_ <= 2 * S - 1 ||
          free_duration() > 0.995 * before)
        break;
    }
    return finish(result, start);
  }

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

  /// Two cheap shapes for the relative times, each scaled so the limits just bind; the faster one
  /// wins. T_i ∝ d_i/v + 2√(d_i/a) (rest-to-rest per segment) suits sparse waypoints, T_i ∝ √d_i is
  /// kinder to short segments among long ones. Measured on random circuits, the better of the two is
  /// within ~10–60 % of the optimum, where T_i ∝ d_i alone was up to 25× off.
  void initial_guess() {
    const int segments = static_cast<int>(waypoints_.size()) - 1;
    const double v = limit_[1], a = limit_[2];
    std::vector<double> length(segments);
    double path = 0.0;
    for (int i = 0; i < segments; ++i) {
      length[i] = (waypoints_[i + 1].position - waypoints_[i].position).norm();
      path += length[i];
    }
    // Coincident waypoints still get time: a floor from the mean segment.
    const double floor_length = 1e-2 * std::max(path / segments, 1e-6);
    free_.clear();
    std::vector<double> fixed(segments, 0.0);
    for (int i = 0; i < segments; ++i) {
      fixed[i] = options_.fixed_segment_times.empty() ? 0.0 : options_.fixed_segment_times[i];
      if (!(fixed[i] > 0.0)) free_.push_back(i);
    }
    std::vector<double> best;
    double best_duration = std::numeric_limits<double>::infinity();
    for (int shape = 0; shape < 2; ++shape) {
      T_.resize(segments);
      for (int i = 0; i < segments; ++i) {
        const double d = std::max(length[i], floor_length);
        T_[i] = fixed[i] > 0.0 ? fixed[i] : shape == 0 ? d / v + 2.0 * std::sqrt(d / a) : std::sqrt(d / a);
      }
      scale_to_limits();
      if (free_duration() < best_duration) {
        best_duration = free_duration();
        best = T_;
      }
    }
    T_ = best;
    time_weight_ = options_.time_weight;
  }

  /// Scales the guess as a whole, up or down, so the optimiser starts where the limits just bind.
  void scale_to_limits() {
    for (int iteration = 0; iteration < 3; ++iteration) {
      system_.solve(T_);
      const double needed = limit_time_scale(system_.trajectory(), options_.limits);
      if (!std::isfinite(needed) || needed <= 0.0 || std::abs(needed - 1.0) < 1e-3) break;
      for (int i : free_) T_[i] *= needed;
    }
  }

  /// Σ over samples of φ(‖p^(r)‖²/limit_r² − 1); with `with_gradient`, adds ∂/∂T_i to gradient_:
  /// the explicit part through the sample weights' powers of T, the implicit part −λᵀ ∂R/∂T_i through
  /// the solved derivatives, with λ from one adjoint solve A λ = ∂P/∂x.
  double limit_penalty(bool with_gradient) {
    static const SampleWeights<S> weights;
    using EndValues = typename System::EndValues;
    const int n = system_.waypoint_count();
    const int top_order = limit_[3] > 0.0 ? 3 : 2;
    double total = 0.0;
    if (with_gradient) adjoint_.assign(n, System::Rhs::Zero());
    bool any = false;
    for (int i = 0; i + 1 < n; ++i) {
      const double T = T_[i];
      double power[S];  // T^k
      power[0] = 1.0;
      for (int k = 1; k < S; ++k) power[k] = power[k - 1] * T;
      EndValues scaled = system_.end_values(i);
      for (int l = 0; l < kCount; ++l) scaled.row(l) *= power[l % S];
      EndValues dz = EndValues::Zero();  // ∂P/∂z
      double explicit_slope = 0.0;
      double inverse_T_r = 1.0;  // T^{−r}
      for (int r = 1; r <= top_order; ++r) {
        inverse_T_r /= T;
        const double inverse_limit_squared = 1.0 / (limit_[r] * limit_[r]);
        const Eigen::Matrix<double, kSamples, 3> d = inverse_T_r * weights.w[r].lazyProduct(scaled);
        Eigen::Matrix<double, kSamples, 3> slope;
        bool violated = false;
        for (int k = 0; k < kSamples; ++k) {
          const double x = d.row(k).squaredNorm() * inverse_limit_squared - 1.0;
          if (x > 0.0) {
            violated = true;
            total += penalty(x);
            slope.row(k) = penalty_slope(x) * 2.0 * inverse_limit_squared * d.row(k);
          } else {
            slope.row(k).setZero();
          }
        }
        if (!with_gradient || !violated) continue;
        any = true;
        const EndValues g = inverse_T_r * weights.w[r].transpose().lazyProduct(slope);  // ∂P/∂z̃
        for (int l = 0; l < kCount; ++l) {
          dz.row(l) += g.row(l) * power[l % S];
          explicit_slope += (l % S - r) * g.row(l).dot(scaled.row(l)) / T;
        }
      }
      if (!with_gradient) continue;
      gradient_[i] += kPenaltyWeight * explicit_slope;
      for (int k = 1; k < S; ++k) {
        if (!system_.is_fixed(i, k)) adjoint_[i].row(k - 1) += dz.row(k);
        if (!system_.is_fixed(i + 1, k)) adjoint_[i + 1].row(k - 1) += dz.row(S + k);
      }
    }
    if (!any) return total;
    system_.substitute(adjoint_);
    for (int i = 0; i + 1 < n; ++i) {
      const EndValues g = System::segment_cost_matrix_derivative(T_[i]) * system_.end_values(i);
      double implicit = 0.0;
      for (int k = 1; k < S; ++k)
        implicit += adjoint_[i].row(k - 1).dot(g.row(k)) + adjoint_[i + 1].row(k - 1).dot(g.row(S + k));
      gradient_[i] -= kPenaltyWeight * implicit;
    }
    return total;
  }

  void optimise(TimeAllocationResult& result) {
    const unsigned dimension = static_cast<unsigned>(free_.size());
    nlopt_opt opt = nlopt_create(NLOPT_LD_LBFGS, dimension);
    opt_ = opt;
    stopped_.reset();
    best_value_ = std::numeric_limits<double>::infinity();
    best_times_ = T_;
    std::vector<double> x(dimension), lower(dimension), upper(dimension);
    for (unsigned v = 0; v < dimension; ++v) {
      x[v] = std::log(T_[free_[v]]);
      lower[v] = x[v] - std::log(1e3);  // a thousandfold either way is far beyond any useful move
      upper[v] = x[v] + std::log(1e3);
    }
    nlopt_set_min_objective(
        opt,
        [](unsigned, const double* x, double* g, void* self) {
          return static_cast<Allocator*>(self)->objective(x, g);
        },
        this);
    nlopt_set_lower_bounds(opt, lower.data());
    nlopt_set_upper_bounds(opt, upper.data());
    nlopt_set_ftol_rel(opt, 1e-4);
    nlopt_set_xtol_abs1(opt, 1e-5);
    nlopt_set_maxeval(opt, std::max(1, options_.max_evaluations - evaluations_));
    if (options_.max_wall_time > 0.0)  // the whole call's budget: what earlier passes left
      nlopt_set_maxtime(opt, std::max(1e-9, std::chrono::duration<double>(deadline_ - Clock::now()).count()));
    double value = 0.0;
    const nlopt_result code = nlopt_optimize(opt, x.data(), &value);
    nlopt_destroy(opt);
    opt_ = nullptr;
    switch (code) {
      case NLOPT_MAXEVAL_REACHED: result.status = AllocationStatus::evaluation_limit; break;
      case NLOPT_MAXTIME_REACHED: result.status = AllocationStatus::time_limit; break;
      default: result.status = code > 0 ? AllocationStatus::converged : AllocationStatus::optimizer_failed;
    }
    if (stopped_) result.status = *stopped_;
    result.message = "NLopt L-BFGS returned " + std::string(nlopt_result_to_string(code));
    // The best point evaluated (the start if none was better): after a failure or a forced stop
    // NLopt's x may be a rejected trial point.
    T_ = best_times_;
  }

  /// Stretches the free segments until the exact maxima meet every limit. With rest-to-rest ends the
  /// cost is homogeneous in T and one stretch is exact; fixed nonzero derivatives or fixed segments
  /// make it an iteration. False (with result.status = infeasible) if no stretch helps.
  bool enforce_limits(TimeAllocationResult& result) {
    double total_scale = 1.0;
    for (int iteration = 0; iteration < 60; ++iteration) {
      system_.solve(T_);
      const double needed = limit_time_scale(system_.trajectory(), options_.limits);
      if (needed <= 1.0 + 1e-12) {
        result.time_scale *= total_scale;
        return true;
      }
      if (free_.empty() || !std::isfinite(needed) || total_scale > 1e6) break;
      // Overshoot slightly so the next check lands inside, and grow faster when progress stalls.
      const double step = iteration < 20 ? needed * (1.0 + 1e-12) : std::max(needed, 1.5);
      for (int i : free_) T_[i] *= step;
      total_scale *= step;
    }
    result.status = AllocationStatus::infeasible;
    result.message = free_.empty() ? "the fixed segment times violate the limits"
                                   : "no stretch of the segment times meets the limits (a fixed "
                                     "derivative or fixed segment exceeds them)";
    return false;
  }

  TimeAllocationResult& finish(TimeAllocationResult& result, Clock::time_point start) {
    result.evaluations = evaluations_;
    if (result.ok()) {
      result.trajectory = system_.trajectory();
      result.segment_times = T_;
      result.duration = result.trajectory.duration();
      result.cost = system_.cost();
      result.max_speed = max_norm(result.trajectory, 1).value;
      result.max_acceleration = max_norm(result.trajectory, 2).value;
      result.max_jerk = max_norm(result.trajectory, 3).value;
    }
    result.wall_time = std::chrono::duration<double>(Clock::now() - start).count();
    return result;
  }

  std::span<const Waypoint> waypoints_;
  const TimeAllocationOptions& options_;
  System system_;
  double limit_[4] = {};
  std::vector<double> T_;
  std::vector<int> free_;  ///< indices of the segments the optimiser moves
  std::vector<double> gradient_;
  std::vector<typename System::Rhs> adjoint_;
  double cost_scale_ = 1.0, time_scale_ = 1.0, time_weight_ = 0.0;
  int evaluations_ = 0;
  nlopt_opt opt_ = nullptr;                  ///< the running optimiser, for nlopt_force_stop
  Clock::time_point deadline_;               ///< start + max_wall_time (when > 0)
  std::optional<AllocationStatus> stopped_;  ///< a budget the objective enforced
  double best_value_ = 0.0;                  ///< lowest objective of the running pass
  std::vector<double> best_times_;           ///< and its times
};

void validate(std::span<const Waypoint> waypoints, const TimeAllocationOptions& options) {
  const auto positive = [](double value, const char* name) {
    if (!std::isfinite(value) || value <= 0.0)
      throw InvalidInput(std::string("limits.") + name + " must be finite and > 0, got " +
                         std::to_string(value));
  };
  positive(options.limits.velocity, "velocity");
  positive(options.limits.acceleration, "acceleration");
  if (options.limits.jerk) positive(*options.limits.jerk, "jerk");
  if (!std::isfinite(options.time_weight) || options.time_weight <= 0.0)
    throw InvalidInput("time_weight must be finite and > 0");
  if (options.max_wall_time < 0.0 || !std::isfinite(options.max_wall_time))
    throw InvalidInput("max_wall_time must be finite and >= 0");
  const std::size_t segments = waypoints.size() > 0 ? waypoints.size() - 1 : 0;
  if (!options.fixed_segment_times.empty()) {
    if (options.fixed_segment_times.size() != segments)
      throw InvalidInput("fixed_segment_times: need " + std::to_string(segments) + " values, got " +
                         std::to_string(options.fixed_segment_times.size()));
    for (std::size_t i = 0; i < segments; ++i)
      if (!std::isfinite(options.fixed_segment_times[i]) || options.fixed_segment_times[i] < 0.0)
        throw InvalidInput("fixed_segment_times[" + std::to_string(i) + "] must be finite and >= 0");
  }
  validate_minimum_derivative_input(waypoints, std::vector<double>(segments, 1.0), options.minimize);
}

/// A fixed derivative above its limit can never be met: say so before optimising.
bool fixed_values_within_limits(std::span<const Waypoint> waypoints, const DynamicLimits& limits,
                                std::string& message) {
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const double bound[] = {0.0, limits.velocity, limits.acceleration, limits.jerk.value_or(0.0)};
    static constexpr const char* kNames[] = {"", "velocity", "acceleration", "jerk"};
    for (int k = 1; k <= 3; ++k) {
      const Eigen::Vector3d* d = waypoints[i].fixed_derivative(k);
      if (d != nullptr && bound[k] > 0.0 && d->norm() > bound[k] * (1.0 + 1e-12)) {
        message = "waypoints[" + std::to_string(i) + "]." + kNames[k] + " exceeds its limit";
        return false;
      }
    }
  }
  return true;
}

template <int S>
TimeAllocationResult allocate(std::span<const Waypoint> waypoints, const TimeAllocationOptions& options) {
  // Few conditions (c < s) leave a zero-cost family that the banded system cannot factor; rest-to-rest
  // ends always give enough, and without them the low-degree solution only needs its times stretched.
  if (detail::condition_count<S>(waypoints) >= S) return Allocator<S>(waypoints, options).run();
  const auto start = Clock::now();
  TimeAllocationResult result;
  const int segments = static_cast<int>(waypoints.size()) - 1;
  const double path = (waypoints.back().position - waypoints.front().position).norm();
  std::vector<double> T(segments, std::max(path / options.limits.velocity, 1e-3) / segments);
  std::vector<int> free;
  for (int i = 0; i < segments; ++i) {
    const double fixed = options.fixed_segment_times.empty() ? 0.0 : options.fixed_segment_times[i];
    if (fixed > 0.0) T[i] = fixed;
    else free.push_back(i);
  }
  // A fixed derivative makes the maxima non-homogeneous in T (one stretch by limit_time_scale is
  // not exact), and fixed segments do not stretch: iterate as Allocator::enforce_limits does.
  MinimumDerivativeResult solved;
  double total_scale = 1.0;
  for (int iteration = 0;; ++iteration) {
    solved = solve_minimum_derivative(waypoints, T, options.minimize);
    const double needed = limit_time_scale(solved.trajectory, options.limits);
    if (needed <= 1.0 + 1e-12) break;
    if (free.empty() || !std::isfinite(needed) || total_scale > 1e6 || iteration >= 60) {
      result.status = AllocationStatus::infeasible;
      result.message = free.empty() ? "the fixed segment times violate the limits"
                                    : "no stretch of the segment times meets the limits (a fixed "
                                      "derivative or fixed segment exceeds them)";
      result.wall_time = std::chrono::duration<double>(Clock::now() - start).count();
      return result;
    }
    const double step = iteration < 20 ? needed * (1.0 + 1e-12) : std::max(needed, 1.5);
    for (int i : free) T[i] *= step;
    total_scale *= step;
  }
  result.status = AllocationStatus::converged;
  result.message = "fewer conditions than s: the lowest-degree interpolant, stretched to the limits";
  result.trajectory = solved.trajectory;
  result.segment_times = T;
  result.duration = solved.trajectory.duration();
  result.cost = solved.cost;
  result.max_speed = max_norm(solved.trajectory, 1).value;
  result.max_acceleration = max_norm(solved.trajectory, 2).value;
  result.max_jerk = max_norm(solved.trajectory, 3).value;
  result.time_scale = total_scale;
  result.wall_time = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace

TimeAllocationResult allocate_times(std::span<const Waypoint> waypoints, const TimeAllocationOptions& options) {
  validate(waypoints, options);
  std::vector<Waypoint> prepared(waypoints.begin(), waypoints.end());
  if (options.rest_to_rest) {
    for (Waypoint* end : {&prepared.front(), &prepared.back()}) {
      if (!end->velocity && order_of(options.minimize) > 1) end->velocity = Eigen::Vector3d::Zero();
      if (!end->acceleration && order_of(options.minimize) > 2) end->acceleration = Eigen::Vector3d::Zero();
      if (!end->jerk && order_of(options.minimize) > 3) end->jerk = Eigen::Vector3d::Zero();
    }
  }
  TimeAllocationResult result;
  if (!fixed_values_within_limits(prepared, options.limits, result.message)) return result;
  switch (options.minimize) {
    case Minimize::acceleration: return allocate<2>(prepared, options);
    case Minimize::jerk: return allocate<3>(prepared, options);
    case Minimize::snap: break;
  }
  return allocate<4>(prepared, options);
}

}  // namespace dyntraj
