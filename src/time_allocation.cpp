// Time allocation: NLopt over log segment times (see time_allocation.hpp for the method).

#include "dyntraj/time_allocation.hpp"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

#include "aggressive_allocation.hpp"
#include "dyntraj/detail/minimum_derivative_system.hpp"
#include "dyntraj/vehicle_limits.hpp"
#include "time_allocation_vehicle.hpp"
#include "time_allocation_yaw.hpp"

namespace dyntraj {

std::string_view to_string(AllocationStatus status) noexcept {
  switch (status) {
    case AllocationStatus::converged:
      return "converged";
    case AllocationStatus::evaluation_limit:
      return "evaluation_limit";
    case AllocationStatus::time_limit:
      return "time_limit";
    case AllocationStatus::optimizer_failed:
      return "optimizer_failed";
    case AllocationStatus::infeasible:
      return "infeasible";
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
        for (int j = r; j < 2 * S; ++j)
          basis(k, j) = detail::kFallingFactorial[j][r] * std::pow(u, j - r);
      }
      w[r] = basis * a1;
    }
  }
};

/// φ(x) = x² for x > 0: a C¹ one-sided penalty on x = ‖d‖²/limit² − 1.
inline double penalty(double x) { return x > 0.0 ? x * x : 0.0; }
inline double penalty_slope(double x) { return x > 0.0 ? 2.0 * x : 0.0; }

/// Exact max ‖p^(k)‖ of the free segments against the limits, as the uniform stretch they need:
/// max over the free segments of max(v/v_max, √(a/a_max), ∛(j/j_max)); `per_segment` (one entry per
/// segment, 0 for fixed ones) gets each free segment's own value when given.
double free_limit_ratio(const PiecewisePolynomial& p, const DynamicLimits& limits,
                        std::span<const char> is_free, std::vector<double>* per_segment) {
  double worst = 0.0;
  for (int i = 0; i < p.segment_count(); ++i) {
    if (per_segment != nullptr) (*per_segment)[i] = 0.0;
    if (!is_free[i]) continue;
    const double t0 = p.segment_start(i), t1 = t0 + p.segment_duration(i);
    double r = std::max(max_norm(p, 1, t0, t1).value / limits.velocity,
                        std::sqrt(max_norm(p, 2, t0, t1).value / limits.acceleration));
    if (limits.jerk) r = std::max(r, std::cbrt(max_norm(p, 3, t0, t1).value / *limits.jerk));
    if (per_segment != nullptr) (*per_segment)[i] = r;
    worst = std::max(worst, r);
  }
  return worst;
}

/// Fills the exact maxima of result.trajectory: over the whole trajectory and over the free
/// segments (the same values when no segment is fixed).
void report_maxima(TimeAllocationResult& result, std::span<const char> is_free) {
  const PiecewisePolynomial& p = result.trajectory;
  result.max_speed = max_norm(p, 1).value;
  result.max_acceleration = max_norm(p, 2).value;
  result.max_jerk = max_norm(p, 3).value;
  if (std::all_of(is_free.begin(), is_free.end(), [](char f) { return f != 0; })) {
    result.free_max_speed = result.max_speed;
    result.free_max_acceleration = result.max_acceleration;
    result.free_max_jerk = result.max_jerk;
    return;
  }
  result.free_max_speed = result.free_max_acceleration = result.free_max_jerk = 0.0;
  for (int i = 0; i < p.segment_count(); ++i) {
    if (!is_free[i]) continue;
    const double t0 = p.segment_start(i), t1 = t0 + p.segment_duration(i);
    result.free_max_speed = std::max(result.free_max_speed, max_norm(p, 1, t0, t1).value);
    result.free_max_acceleration =
        std::max(result.free_max_acceleration, max_norm(p, 2, t0, t1).value);
    result.free_max_jerk = std::max(result.free_max_jerk, max_norm(p, 3, t0, t1).value);
  }
}

template <int S>
class Allocator {
 public:
  using System = detail::MinimumDerivativeSystem<S>;
  using EndValues = typename System::EndValues;
  static constexpr int kCount = 2 * S;

  Allocator(std::span<const Waypoint> waypoints, const TimeAllocationOptions& options)
      : waypoints_(waypoints), options_(options) {
    system_.set_waypoints(waypoints);
    limit_[1] = options.limits.velocity;
    limit_[2] = options.limits.acceleration;
    limit_[3] = options.limits.jerk.value_or(0.0);
    const int segments = static_cast<int>(waypoints.size()) - 1;
    is_free_.assign(segments, 1);
    for (int i = 0; i < segments; ++i)
      if (!options.fixed_segment_times.empty() && options.fixed_segment_times[i] > 0.0)
        is_free_[i] = 0;
    // Scale invariance: with every segment free and every fixed derivative zero, the solution for
    // k·T is the solution for T flown k times slower, so one exact stretch meets the limits.
    homogeneous_ = std::all_of(is_free_.begin(), is_free_.end(), [](char f) { return f != 0; });
    for (const Waypoint& w : waypoints)
      for (int k = 1; k < S; ++k)
        if (const Eigen::Vector3d* d = w.fixed_derivative(k); d != nullptr && !d->isZero(0.0))
          homogeneous_ = false;
    // Without scale invariance a uniform stretch cannot repair the optimiser's result: aim the
    // penalty 3 % inside the limits, so that the exact maxima usually need no repair at all.
    for (int r = 1; r <= 3; ++r) penalty_limit_[r] = limit_[r] * (homogeneous_ ? 1.0 : 0.97);
  }

  /// f(x) with x = log T of the free segments; gradient if requested.
  double objective(const double* x, double* gradient) {
    // NLopt's L-BFGS tests maxeval and maxtime once per iteration, after a whole line search (up
    // to ~10 evaluations): enforce both budgets here, answering without evaluating.
    const bool out_of_evaluations = evaluations_ >= options_.max_evaluations;
    if (out_of_evaluations || (options_.max_wall_time > 0.0 && Clock::now() >= deadline_)) {
      stopped_ =
          out_of_evaluations ? AllocationStatus::evaluation_limit : AllocationStatus::time_limit;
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
    const double f = evaluate(gradient != nullptr);
    if (gradient != nullptr)
      for (std::size_t v = 0; v < free_.size(); ++v)
        gradient[v] = gradient_[free_[v]] * T_[free_[v]];
    if (f < best_value_) {
      best_value_ = f;
      best_times_ = T_;
    }
    return f;
  }

  TimeAllocationResult run() {
    const auto start = Clock::now();
    deadline_ = start + std::chrono::duration_cast<Clock::duration>(
                            std::chrono::duration<double>(options_.max_wall_time));
    TimeAllocationResult result;
    initial_guess();
    // A guess that no stretch repairs (a fixed start state pointing away from the path) is still a
    // starting point: the penalty moves single segments, which a stretch does not.
    // The exact repair waits for the optimiser's result: it is the one that counts, and a stretch
    // cannot fix a guess from a fixed start state pointing away from the path, while the penalty,
    // which moves single segments, usually gets within the limits by itself.
    bool have_feasible = options_.max_evaluations <= 0 && enforce_limits(result);
    const std::vector<double> guess = T_;
    // A warm start repaired to the limits is a candidate of its own: from a moving state the
    // optimiser's budget often ends above the timing it started from (docs/race.md).
    std::optional<WarmCandidate> warm;
    if (!options_.initial_segment_times.empty() && !have_feasible && !free_.empty()) {
      TimeAllocationResult scratch;
      if (enforce_limits(scratch))
        warm = WarmCandidate{T_, scratch.time_scale, system_.cost(), free_duration()};
      // Start the optimiser from the repaired warm start: from a warm start far above the limits
      // (a waypoint moved a second ahead) the penalty's first steps overshoot, and the budget ends
      // in a detour of seconds; from the repaired one only the J/T trade-off is left to optimise.
      if (!warm) T_ = guess;
    }
    if (free_.empty()) {
      result.status = AllocationStatus::converged;
      result.message = "all segment times fixed";
      return finish(result, start, true);
    }
    // J/J₀ + ρ·ΣT/ΣT₀ is normalised at the current point, and a poor first guess would make the
    // trade-off depend on the guess. So re-normalise at each pass's result: with ρ > 2s − 1 every
    // pass speeds the trajectory up until the limits bind; passes stop when one gains < 0.5 %.
    result.status = AllocationStatus::evaluation_limit;  // max_evaluations <= 0: the scaled guess
    result.message = "no evaluations allowed: the initial guess, stretched to the limits";
    std::vector<double> feasible = T_;
    double feasible_scale = result.time_scale;
    for (int pass = 0; pass < 4 && evaluations_ < options_.max_evaluations; ++pass) {
      system_.solve(T_);
      const double before = free_duration();
      cost_scale_ = std::max(system_.cost(), 1e-300);
      time_scale_ = std::max(before, 1e-300);
      result.time_scale = 1.0;  // only the stretch after the last pass is reported
      optimise(result);
      const AllocationStatus pass_status = result.status;
      if (!enforce_limits(result)) {
        if (!have_feasible) continue;  // not yet feasible: let the next pass try from here
        // Fixed derivatives or segments can make the maxima non-monotone in the stretch, so the
        // optimiser's times may be beyond repair while the previous ones were feasible: keep those.
        T_ = feasible;
        system_.solve(T_);
        result.status = AllocationStatus::optimizer_failed;
        result.message =
            "the optimised times could not be stretched to meet the limits; returned "
            "the last feasible times";
        result.time_scale = feasible_scale;
        break;
      }
      have_feasible = true;
      feasible = T_;
      feasible_scale = result.time_scale;
      if (pass_status != AllocationStatus::converged || time_weight_ <= 2 * S - 1 ||
          free_duration() > 0.995 * before)
        break;
    }
    if (!have_feasible && options_.max_evaluations > 0) {
      T_ = guess;
      have_feasible = enforce_limits(result);
      result.status = AllocationStatus::optimizer_failed;
      result.message =
          "the optimised times could not be repaired to meet the limits; returned the "
          "initial guess, repaired";
    }
    if (warm) {
      // Compare J/J_w + ρ·ΣT/ΣT_w (the objective normalised at the repaired warm start; both are
      // exactly feasible, so no penalty): keep whichever is lower.
      system_.solve(T_);
      const double optimised = system_.cost() / std::max(warm->cost, 1e-300) +
                               time_weight_ * free_duration() / std::max(warm->duration, 1e-300);
      if (!have_feasible || optimised > 1.0 + time_weight_) {
        T_ = warm->times;
        system_.solve(T_);
        have_feasible = true;
        result.time_scale = warm->time_scale;
        result.message =
            "the warm start, repaired to the limits, was better than the optimised times";
      }
    }
    if (!have_feasible) {
      result.status = AllocationStatus::infeasible;
      result.message =
          "no segment times found that keep the free segments within the limits (a "
          "fixed derivative leaves no room)";
    }
    return finish(result, start, have_feasible);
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
  /// Scaled end values z̃ of segment i (row of order k times T^k) and the powers T^k used.
  EndValues scaled_end_values(int i, double* power) const {
    power[0] = 1.0;
    for (int k = 1; k < S; ++k) power[k] = power[k - 1] * T_[i];
    EndValues scaled = system_.end_values(i);
    for (int l = 0; l < kCount; ++l) scaled.row(l) *= power[l % S];
    return scaled;
  }

  /// Two cheap shapes for the relative times, each scaled so the limits just bind; the faster one
  /// wins. T_i ∝ d_i/v + 2√(d_i/a) (rest-to-rest per segment) suits sparse waypoints, T_i ∝ √d_i is
  /// kinder to short segments among long ones. Measured on random circuits, the better of the two
  /// is within ~10–60 % of the optimum, where T_i ∝ d_i alone was up to 25× off.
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
    for (int i = 0; i < segments; ++i)
      if (is_free_[i]) free_.push_back(i);
    std::vector<double> best;
    double best_duration = std::numeric_limits<double>::infinity();
    for (int shape = 0; shape < 2; ++shape) {
      T_.resize(segments);
      for (int i = 0; i < segments; ++i) {
        const double d = std::max(length[i], floor_length);
        T_[i] = !is_free_[i] ? options_.fixed_segment_times[i]
                : shape == 0 ? d / v + 2.0 * std::sqrt(d / a)
                             : std::sqrt(d / a);
      }
      scale_to_limits();
      if (free_duration() < best_duration) {
        best_duration = free_duration();
        best = T_;
      }
    }
    T_ = best;
    time_weight_ = options_.time_weight;
    // A warm start replaces the estimate wherever it gives a time: it already sits where the limits
    // bind (the reference it came from was allocated), so it is not scaled.
    if (!options_.initial_segment_times.empty())
      for (int i : free_)
        if (options_.initial_segment_times[i] > 0.0) T_[i] = options_.initial_segment_times[i];
  }

  /// Scales the free segments of the guess, up or down, so the optimiser starts where the limits
  /// just bind: once when the problem is scale invariant, else a few fixed-point steps. The maxima
  /// are the penalty's samples, not exact ones: the guess only has to be close, the exact repair
  /// comes after the optimiser (and costs as much as ten evaluations at six waypoints).
  void scale_to_limits() {
    for (int iteration = 0; iteration < (homogeneous_ ? 1 : 3); ++iteration) {
      system_.solve(T_);
      const double needed = sampled_limit_ratio();
      if (!std::isfinite(needed) || needed <= 0.0 ||
          (!homogeneous_ && std::abs(needed - 1.0) < 1e-3))
        break;
      for (int i : free_) T_[i] *= needed;
    }
  }

  /// max over the free segments' samples of max(‖v‖/v_max, √(‖a‖/a_max), ∛(‖j‖/j_max)).
  double sampled_limit_ratio() const {
    const SampleWeights<S>& weights = sample_weights();
    double worst = 0.0;
    for (int i : free_) {
      double power[S];
      const EndValues scaled = scaled_end_values(i, power);
      double inverse_T_r = 1.0;
      for (int r = 1; r <= (limit_[3] > 0.0 ? 3 : 2); ++r) {
        inverse_T_r /= T_[i];
        const Eigen::Matrix<double, kSamples, 3> d = weights.w[r].lazyProduct(scaled);
        const double peak = std::sqrt(d.rowwise().squaredNorm().maxCoeff()) * inverse_T_r;
        worst = std::max(worst, std::pow(peak / limit_[r], 1.0 / r));
      }
    }
    return worst;
  }
  static const SampleWeights<S>& sample_weights() {
    static const SampleWeights<S> weights;
    return weights;
  }

  /// One evaluation at the solved times: J/J₀ + ρ·ΣT/ΣT₀ + w·Σ φ over the free segments' samples
  /// of ‖p^(r)‖²/limit_r² − 1. With `with_gradient`, gradient_[i] = ∂f/∂T_i: ∂J/∂T_i by the
  /// envelope theorem, the penalty's explicit part through the sample weights' powers of T and its
  /// implicit part −λᵀ ∂R/∂T_i through the solved derivatives, λ from one adjoint solve A λ =
  /// ∂P/∂x. Everything per segment works on the scaled end values z̃ (hermite.hpp): with y = Q z̃,
  /// J_i = T^{1−2s} z̃ᵀy and ∂J_i/∂T = T^{−2s} ((1−2s) z̃ᵀy + 2 z̃ᵀK y), K = diag(k(l)).
  double evaluate(bool with_gradient) {
    const SampleWeights<S>& weights = sample_weights();
    const auto& cost_matrix = detail::hermite_tables<S>().cost;
    const int n = system_.waypoint_count();
    const int top_order = limit_[3] > 0.0 ? 3 : 2;
    double cost = 0.0, total = 0.0;
    if (with_gradient) {
      gradient_.assign(n - 1, 0.0);
      adjoint_.assign(n, System::Rhs::Zero());
      cost_products_.resize(n - 1);
    }
    bool any = false;
    for (int i = 0; i + 1 < n; ++i) {
      const double T = T_[i];
      double power[S];  // T^k
      const EndValues scaled = scaled_end_values(i, power);
      const EndValues y = cost_matrix * scaled;
      if (with_gradient) cost_products_[i] = y;  // the implicit part below needs Q z̃ again
      double energy = 0.0, weighted = 0.0;       // z̃ᵀy, z̃ᵀK y
      for (int l = 0; l < kCount; ++l) {
        const double e = scaled.row(l).dot(y.row(l));
        energy += e;
        weighted += (l % S) * e;
      }
      double inverse_power = 1.0 / T;  // T^{1−2s}
      for (int e = 1; e < 2 * S - 1; ++e) inverse_power /= T;
      cost += inverse_power * energy;
      if (!is_free_[i]) continue;  // limits and slopes only where times move
      if (with_gradient)
        gradient_[i] = inverse_power / T * ((1 - 2 * S) * energy + 2.0 * weighted) / cost_scale_ +
                       time_weight_ / time_scale_;
      EndValues dz = EndValues::Zero();  // ∂P/∂z
      double explicit_slope = 0.0;
      double inverse_T_r = 1.0;  // T^{−r}
      bool segment_violated = false;
      for (int r = 1; r <= top_order; ++r) {
        inverse_T_r /= T;
        const double inverse_limit_squared = 1.0 / (penalty_limit_[r] * penalty_limit_[r]);
        const Eigen::Matrix<double, kSamples, 3> d = inverse_T_r * weights.w[r].lazyProduct(scaled);
        const Eigen::Matrix<double, kSamples, 1> x =
            d.rowwise().squaredNorm() * inverse_limit_squared -
            Eigen::Matrix<double, kSamples, 1>::Ones();
        if (!(x.maxCoeff() > 0.0)) continue;  // the common case: every sample within the limit
        Eigen::Matrix<double, kSamples, 3> slope;
        for (int k = 0; k < kSamples; ++k) {
          if (x[k] > 0.0) {
            total += penalty(x[k]);
            slope.row(k) = penalty_slope(x[k]) * 2.0 * inverse_limit_squared * d.row(k);
          } else {
            slope.row(k).setZero();
          }
        }
        if (!with_gradient) continue;
        segment_violated = any = true;
        const EndValues g = inverse_T_r * weights.w[r].transpose().lazyProduct(slope);  // ∂P/∂z̃
        for (int l = 0; l < kCount; ++l) {
          dz.row(l) += g.row(l) * power[l % S];
          explicit_slope += (l % S - r) * g.row(l).dot(scaled.row(l)) / T;
        }
      }
      if (!segment_violated) continue;
      gradient_[i] += kPenaltyWeight * explicit_slope;
      for (int k = 1; k < S; ++k) {
        if (!system_.is_fixed(i, k)) adjoint_[i].row(k - 1) += dz.row(k);
        if (!system_.is_fixed(i + 1, k)) adjoint_[i + 1].row(k - 1) += dz.row(S + k);
      }
    }
    const double f = std::max(cost, 0.0) / cost_scale_ +
                     time_weight_ * free_duration() / time_scale_ + kPenaltyWeight * total;
    if (!any) return f;
    system_.substitute(adjoint_);
    for (int i : free_) {
      // ∂Q(T)/∂T z, row j: T^{k(j)−2s} ((k(j)+1−2s) (Q z̃)_j + (Q K z̃)_j).
      double power[S];
      EndValues scaled = scaled_end_values(i, power);
      const EndValues& y = cost_products_[i];
      for (int l = 0; l < kCount; ++l) scaled.row(l) *= static_cast<double>(l % S);
      const EndValues yk = cost_matrix * scaled;
      double base = 1.0;  // T^{−2s}
      for (int e = 0; e < 2 * S; ++e) base /= T_[i];
      double implicit = 0.0;
      for (int k = 1; k < S; ++k) {
        const double factor = base * power[k];
        const double order_term = k + 1 - 2 * S;
        implicit +=
            factor * (adjoint_[i].row(k - 1).dot(order_term * y.row(k) + yk.row(k)) +
                      adjoint_[i + 1].row(k - 1).dot(order_term * y.row(S + k) + yk.row(S + k)));
      }
      gradient_[i] -= kPenaltyWeight * implicit;
    }
    return f;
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
      nlopt_set_maxtime(
          opt, std::max(1e-9, std::chrono::duration<double>(deadline_ - Clock::now()).count()));
    double value = 0.0;
    const nlopt_result code = nlopt_optimize(opt, x.data(), &value);
    nlopt_destroy(opt);
    opt_ = nullptr;
    switch (code) {
      case NLOPT_MAXEVAL_REACHED:
        result.status = AllocationStatus::evaluation_limit;
        break;
      case NLOPT_MAXTIME_REACHED:
        result.status = AllocationStatus::time_limit;
        break;
      default:
        result.status = code > 0 ? AllocationStatus::converged : AllocationStatus::optimizer_failed;
    }
    if (stopped_) result.status = *stopped_;
    result.message = "NLopt L-BFGS returned " + std::string(nlopt_result_to_string(code));
    // The best point evaluated (the start if none was better): after a failure or a forced stop
    // NLopt's x may be a rejected trial point.
    T_ = best_times_;
  }

  /// Makes the free segments meet every limit by their exact maxima; leaves system_ solved at T_.
  /// Scale invariant problems need one exact stretch; otherwise see enforce_per_segment.
  bool enforce_limits(TimeAllocationResult& result) {
    if (!homogeneous_) return enforce_per_segment(result);
    system_.solve(T_);
    const double needed = limit_time_scale(system_.trajectory(), options_.limits);
    if (!std::isfinite(needed)) return false;
    if (needed <= 1.0 + 1e-12) return true;
    // Overshoot by 1e-12 so that round-off in the re-solve cannot land above a limit.
    const double step = needed * (1.0 + 1e-12);
    for (int i : free_) T_[i] *= step;
    result.time_scale *= step;
    system_.solve(T_);
    return true;
  }

  /// With fixed nonzero derivatives (a vehicle's start state) or fixed segments the maxima are not
  /// homogeneous in T: a fixed start acceleration keeps ‖a‖ near |a₀| however long the first
  /// segment, and a long segment from a fixed velocity swings wide. So each free segment above a
  /// limit is stretched by its own ratio, and a segment that a stretch made worse is shrunk instead
  /// (its maxima are U-shaped in T_i). Segments within the limits keep their times, so the
  /// rest of the trajectory does not slow down for one bad segment. If that stalls, the free
  /// segments are stretched together as a last resort. False if nothing meets the limits; T_ then
  /// holds the closest times found.
  bool enforce_per_segment(TimeAllocationResult& result) {
    const int segments = static_cast<int>(T_.size());
    std::vector<double> ratio(segments),
        last_ratio(segments, std::numeric_limits<double>::infinity());
    std::vector<int> direction(segments, 1);
    std::vector<char> moved(segments, 0);
    const double start_duration = free_duration();
    std::vector<double> closest = T_;
    double closest_worst = std::numeric_limits<double>::infinity();
    for (int iteration = 0; iteration < 15; ++iteration) {
      const double worst = solved_limit_ratio(&ratio);
      if (!std::isfinite(worst)) break;
      if (worst < closest_worst) {
        closest_worst = worst;
        closest = T_;
      }
      if (worst <= 1.0 + 1e-12) {
        if (iteration == 0 && worst < 0.999) compress(worst);
        result.time_scale *= free_duration() / start_duration;
        return true;
      }
      for (int i : free_) {
        if (!(ratio[i] > 1.0 + 1e-12)) {
          moved[i] = 0;
          continue;
        }
        if (moved[i] && ratio[i] > 0.995 * last_ratio[i]) direction[i] = -direction[i];
        // Just past the ratio when close (exact for homogeneous segments), at most twofold a step.
        const double step = std::min(ratio[i] * (1.0 + 1e-9), 2.0);
        T_[i] = direction[i] > 0 ? T_[i] * step : T_[i] / step;
        moved[i] = 1;
        last_ratio[i] = ratio[i];
        // A segment's maxima also depend on its neighbours' times (through the shared derivatives):
        // the free neighbours within the limits take half the step.
        for (int j : {i - 1, i + 1})
          if (j >= 0 && j < segments && is_free_[j] && !(ratio[j] > 1.0 + 1e-12))
            T_[j] *= std::sqrt(step);
      }
    }
    // The last resort: stretch the free segments of the closest times together. With fixed
    // derivatives a stretch by the worst ratio r removes only part of the excess (measured: 40 %
    // from a swapping state), so the per-segment steps approach the limits from above without
    // reaching them; stretches by r, r², r⁴, … (at most fourfold) get past them.
    if (std::isfinite(closest_worst) && closest_worst > 1.0) {
      const std::vector<double> base = T_ = closest;
      for (double stretch = closest_worst * (1.0 + 1e-9); stretch <= 4.0; stretch *= stretch) {
        for (int i : free_) T_[i] = base[i] * stretch;
        if (solved_limit_ratio(nullptr) <= 1.0 + 1e-12) {
          result.time_scale *= free_duration() / start_duration;
          return true;
        }
      }
    }
    T_ = closest;
    system_.solve(T_);
    return false;
  }

  /// Solves at T_ and returns free_limit_ratio of the result (per segment into `per_segment` if
  /// given); +inf for a degenerate time vector, which callers treat as a failed step.
  double solved_limit_ratio(std::vector<double>* per_segment) {
    try {
      system_.solve(T_);
      return free_limit_ratio(system_.trajectory(), options_.limits, is_free_, per_segment);
    } catch (const InvalidInput&) {
      return std::numeric_limits<double>::infinity();
    }
  }

  /// Times within the limits with room to spare (the penalty aims inside them): one uniform
  /// compression of the free segments by the worst ratio, kept if the exact maxima still hold.
  void compress(double worst) {
    const std::vector<double> kept = T_;
    for (int i : free_) T_[i] *= worst * (1.0 + 1e-9);
    if (solved_limit_ratio(nullptr) <= 1.0 + 1e-12) return;
    T_ = kept;  // keep the times that worked
    system_.solve(T_);
  }

  TimeAllocationResult& finish(TimeAllocationResult& result, Clock::time_point start,
                               bool feasible) {
    result.evaluations = evaluations_;
    if (!feasible) result.status = AllocationStatus::infeasible;
    if (result.ok()) {
      result.trajectory = system_.checked_trajectory();  // refuses what doubles cannot represent
      result.segment_times = T_;
      result.duration = result.trajectory.duration();
      result.cost = system_.cost();
      report_maxima(result, is_free_);
    } else {
      result.trajectory = PiecewisePolynomial();
      result.segment_times.clear();
    }
    result.wall_time = std::chrono::duration<double>(Clock::now() - start).count();
    return result;
  }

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
  if (!(options.aggressiveness >= 0.0 && options.aggressiveness <= 1.0))
    throw InvalidInput("aggressiveness must be in [0, 1], got " +
                       std::to_string(options.aggressiveness));
  const std::size_t segments = waypoints.size() > 0 ? waypoints.size() - 1 : 0;
  if (!options.fixed_segment_times.empty()) {
    if (options.fixed_segment_times.size() != segments)
      throw InvalidInput("fixed_segment_times: need " + std::to_string(segments) + " values, got " +
                         std::to_string(options.fixed_segment_times.size()));
    for (std::size_t i = 0; i < segments; ++i)
      if (!std::isfinite(options.fixed_segment_times[i]) || options.fixed_segment_times[i] < 0.0)
        throw InvalidInput("fixed_segment_times[" + std::to_string(i) +
                           "] must be finite and >= 0");
  }
  if (!options.initial_segment_times.empty()) {
    if (options.initial_segment_times.size() != segments)
      throw InvalidInput("initial_segment_times: need " + std::to_string(segments) +
                         " values, got " + std::to_string(options.initial_segment_times.size()));
    for (std::size_t i = 0; i < segments; ++i)
      if (!std::isfinite(options.initial_segment_times[i]) ||
          options.initial_segment_times[i] < 0.0)
        throw InvalidInput("initial_segment_times[" + std::to_string(i) +
                           "] must be finite and >= 0");
  }
  validate_minimum_derivative_input(waypoints, std::vector<double>(segments, 1.0),
                                    options.minimize);
}

/// A fixed derivative above its limit on a free segment can never be met: say so before optimising.
/// Waypoints between fixed segments only are the caller's (limits apply to free segments).
bool fixed_values_within_limits(std::span<const Waypoint> waypoints,
                                const TimeAllocationOptions& options, std::string& message) {
  const DynamicLimits& limits = options.limits;
  const auto free = [&](std::size_t segment) {
    return options.fixed_segment_times.empty() || !(options.fixed_segment_times[segment] > 0.0);
  };
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    if (!(i > 0 && free(i - 1)) && !(i + 1 < waypoints.size() && free(i))) continue;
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
TimeAllocationResult allocate(std::span<const Waypoint> waypoints,
                              const TimeAllocationOptions& options) {
  // Few conditions (c < s) leave a zero-cost family that the banded system cannot factor;
  // rest-to-rest ends always give enough, and without them the low-degree solution only needs its
  // times stretched.
  if (detail::condition_count<S>(waypoints) >= S) return Allocator<S>(waypoints, options).run();
  const auto start = Clock::now();
  TimeAllocationResult result;
  const int segments = static_cast<int>(waypoints.size()) - 1;
  const double path = (waypoints.back().position - waypoints.front().position).norm();
  std::vector<double> T(segments, std::max(path / options.limits.velocity, 1e-3) / segments);
  std::vector<int> free;
  std::vector<char> is_free(segments, 1);
  for (int i = 0; i < segments; ++i) {
    const double fixed = options.fixed_segment_times.empty() ? 0.0 : options.fixed_segment_times[i];
    if (fixed > 0.0) {
      T[i] = fixed;
      is_free[i] = 0;
    } else {
      free.push_back(i);
    }
  }
  // A fixed derivative makes the maxima non-homogeneous in T (one stretch by limit_time_scale is
  // not exact), and fixed segments do not stretch: iterate. The limits apply to free segments only.
  MinimumDerivativeResult solved;
  double total_scale = 1.0;
  for (int iteration = 0;; ++iteration) {
    solved = solve_minimum_derivative(waypoints, T, options.minimize);
    const double needed = free_limit_ratio(solved.trajectory, options.limits, is_free, nullptr);
    if (needed <= 1.0 + 1e-12) break;
    if (!std::isfinite(needed) || total_scale > 1e6 || iteration >= 60) {
      result.status = AllocationStatus::infeasible;
      result.message =
          "no stretch of the segment times meets the limits (a fixed derivative "
          "exceeds them)";
      result.wall_time = std::chrono::duration<double>(Clock::now() - start).count();
      return result;
    }
    const double step = iteration < 20 ? needed * (1.0 + 1e-12) : std::max(needed, 1.5);
    for (int i : free) T[i] *= step;
    total_scale *= step;
  }
  result.status = AllocationStatus::converged;
  result.message =
      "fewer conditions than s: the lowest-degree interpolant, stretched to the limits";
  result.trajectory = solved.trajectory;
  result.segment_times = T;
  result.duration = solved.trajectory.duration();
  result.cost = solved.cost;
  report_maxima(result, is_free);
  result.time_scale = total_scale;
  result.wall_time = std::chrono::duration<double>(Clock::now() - start).count();
  return result;
}

}  // namespace

TimeAllocationResult allocate_times(std::span<const Waypoint> waypoints,
                                    const TimeAllocationOptions& options) {
  validate(waypoints, options);
  detail::validate_yaw_limits(options.limits);
  detail::validate_vehicle_limits(options.limits, "limits.");
  std::vector<Waypoint> prepared(waypoints.begin(), waypoints.end());
  if (options.rest_to_rest) {
    for (Waypoint* end : {&prepared.front(), &prepared.back()}) {
      if (!end->velocity && order_of(options.minimize) > 1) end->velocity = Eigen::Vector3d::Zero();
      if (!end->acceleration && order_of(options.minimize) > 2)
        end->acceleration = Eigen::Vector3d::Zero();
      if (!end->jerk && order_of(options.minimize) > 3) end->jerk = Eigen::Vector3d::Zero();
    }
  }
  TimeAllocationResult result;
  if (!fixed_values_within_limits(prepared, options, result.message)) return result;
  switch (options.minimize) {
    case Minimize::acceleration:
      result = allocate<2>(prepared, options);
      break;
    case Minimize::jerk:
      result = allocate<3>(prepared, options);
      break;
    case Minimize::snap:
      result = allocate<4>(prepared, options);
      break;
  }
  detail::make_aggressive(result, prepared, options);
  detail::attach_yaw(result, prepared, options);
  detail::attach_vehicle_limits(result, prepared, options);
  return result;
}

}  // namespace dyntraj
