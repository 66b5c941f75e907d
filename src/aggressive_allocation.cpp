// The aggressiveness stage of time allocation: segment times and waypoint derivatives optimised
// together (aggressive_allocation.hpp; method and measurements: docs/time-allocation.md).

#include "aggressive_allocation.hpp"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "aggressive_vehicle.hpp"
#include "dyntraj/detail/minimum_derivative_system.hpp"
#include "dyntraj/yaw.hpp"
#include "hermite_samples.hpp"
#include "time_allocation_vehicle.hpp"
#include "time_allocation_yaw.hpp"
#include "time_allocator.hpp"

namespace dyntraj::detail {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kPoints = 12;             ///< samples per segment, both ends included
constexpr int kPower = 96;              ///< p of the smooth maximum (Σ q^p)^{1/p} of the ratios q
constexpr int kEvaluationBudget = 100;  ///< objective evaluations of the first level
constexpr int kLevelBudget = 50;        ///< objective evaluations of each later level
/// Aggressiveness levels run before α, each started from the one before (monotone in α).
constexpr double kLevels[] = {0.25, 0.5, 0.75};
constexpr int kMemory = 5;  ///< L-BFGS vector storage

template <int S>
using UnitRows = HermiteSampleRows<S, kPoints>;

template <int S>
class Aggressive {
 public:
  static constexpr int kCount = 2 * S;
  using EndValues = Eigen::Matrix<double, kCount, 3>;
  using Derivatives = Eigen::Matrix<double, S - 1, 3>;  ///< orders 1..s−1 (rows) at a waypoint
  using Samples = Eigen::Matrix<double, kPoints, 3>;    ///< one derivative at the samples

  Aggressive(std::span<const Waypoint> waypoints, const TimeAllocationOptions& options,
             const TimeAllocationResult& start)
      : waypoints_(waypoints),
        options_(options),
        T_(start.segment_times),
        vehicle_(options.limits, kPower),
        heading_(options.limits.body_rate && gives_yaw(waypoints)) {
    const int n = static_cast<int>(waypoints.size());
    for (int i = 0; i + 1 < n; ++i)
      if (options.fixed_segment_times.empty() || !(options.fixed_segment_times[i] > 0.0))
        free_.push_back(i);
    homogeneous_ = static_cast<int>(free_.size()) == n - 1 && !vehicle_.active();
    const PiecewisePolynomial& p = start.trajectory;
    D_.assign(n, Derivatives::Zero());
    for (int w = 0; w < n; ++w) {
      const int i = std::min(w, n - 2);
      const double tau = w < n - 1 ? 0.0 : T_[i];
      for (int k = 1; k < S; ++k)
        for (int axis = 0; axis < 3; ++axis)
          D_[w](k - 1, axis) = horner(p.coefficients(i, axis), kCount, tau, k);
    }
    const DynamicLimits& limits = options.limits;
    for (int k = 1; k < S; ++k)
      scale_[k] = limits.velocity * std::pow(limits.acceleration / limits.velocity, k - 1);
    for (int w = 0; w < n; ++w)
      for (int k = 1; k < S; ++k) {
        if (const Eigen::Vector3d* fixed = waypoints[w].fixed_derivative(k); fixed != nullptr) {
          D_[w].row(k - 1) = fixed->transpose();
          if (!fixed->isZero(0.0)) homogeneous_ = false;
        } else {
          entries_.push_back({w, k});
        }
      }
    limit_[1] = limits.velocity;
    limit_[2] = limits.acceleration;
    limit_[3] = limits.jerk.value_or(0.0);
    top_order_ = limits.jerk ? 3 : 2;
    orders_ = vehicle_.active() ? std::max(top_order_, vehicle_.order()) : top_order_;
    for (int i : free_) duration0_ += T_[i];
    inverse_cost0_ =
        1.0 / std::max(start.cost, kZeroCost * reference_cost(waypoints, T_, 2 * S - 1));
  }

  /// Optimises at each level of kLevels below α and then at α, each level from the one before it
  /// (its result stretched onto the limits), makes the limits exact after every level, and
  /// replaces `result` by the shortest of them when that is shorter than `baseline` [s].
  bool run(TimeAllocationResult& result, double wall_time_left, double baseline) {
    const auto start = Clock::now();
    const double alpha = options_.aggressiveness;
    Candidate best, candidate;
    best.duration = baseline;
    for (int level = 0;; ++level) {
      const bool last = level >= static_cast<int>(std::size(kLevels)) || !(kLevels[level] < alpha);
      double left = 0.0;
      if (wall_time_left > 0.0) {
        left = wall_time_left - std::chrono::duration<double>(Clock::now() - start).count();
        if (!(left > 0.0)) break;
      }
      optimise(last ? alpha : kLevels[level], level == 0 ? kEvaluationBudget : kLevelBudget, left);
      const bool exact = stretch_exactly(candidate);  // T_, D_ from the level's best_T_, best_D_
      if (exact && candidate.duration < best.duration) best = candidate;
      if (last) break;
      T_ = exact ? candidate.T : best_T_;
      D_ = exact ? candidate.D : best_D_;
    }
    result.evaluations += evaluations_;
    if (!(best.duration < baseline)) return false;
    commit(result, best);
    return true;
  }

  /// L-BFGS at aggressiveness `alpha` from T_, D_ for `budget` evaluations (and `seconds` > 0);
  /// leaves T_, D_ at the best point evaluated.
  void optimise(double alpha, int budget, double seconds) {
    cost_weight_ = (1.0 - alpha) / (alpha * options_.time_weight) * inverse_cost0_;
    best_value_ = std::numeric_limits<double>::infinity();
    budget_end_ = evaluations_ + budget;
    const std::size_t segments = free_.size();
    const int dimension = static_cast<int>(segments + 3 * entries_.size());
    std::vector<double> x(dimension), lower(dimension), upper(dimension);
    for (std::size_t v = 0; v < segments; ++v) {
      x[v] = std::log(T_[free_[v]]);
      lower[v] = x[v] - std::log(1e3);
      upper[v] = x[v] + std::log(1e3);
    }
    for (std::size_t e = 0; e < entries_.size(); ++e)
      for (int axis = 0; axis < 3; ++axis) {
        const std::size_t v = segments + 3 * e + axis;
        x[v] = D_[entries_[e].waypoint](entries_[e].order - 1, axis) / scale_[entries_[e].order];
        lower[v] = -1e3;
        upper[v] = 1e3;
      }
    nlopt_opt opt = nlopt_create(NLOPT_LD_LBFGS, static_cast<unsigned>(dimension));
    opt_ = opt;
    nlopt_set_min_objective(
        opt,
        [](unsigned, const double* x, double* g, void* self) {
          return static_cast<Aggressive*>(self)->objective(x, g);
        },
        this);
    nlopt_set_lower_bounds(opt, lower.data());
    nlopt_set_upper_bounds(opt, upper.data());
    nlopt_set_ftol_rel(opt, 1e-7);
    nlopt_set_vector_storage(opt, kMemory);
    nlopt_set_maxeval(opt, budget);
    if (seconds > 0.0) nlopt_set_maxtime(opt, seconds);
    best_T_ = T_;
    best_D_ = D_;
    double value = 0.0;
    nlopt_optimize(opt, x.data(), &value);
    nlopt_destroy(opt);
    T_ = best_T_;
    D_ = best_D_;
  }

  /// f(x) = ΣT/ΣT₀ · M + (1 − α)/(α ρ) · J/J₀ · M^{1−2s} (α = the level's; ΣT over the free
  /// segments): duration and cost after the uniform stretch by M, a smooth maximum of the limit
  /// ratios at the samples (scale invariant); with a fixed nonzero derivative or a fixed segment no
  /// stretch keeps the path (nor under thrust or body-rate limits), and M also counts 1 (M ≥ 1: ΣT
  /// is minimised within the limits);
  /// x = (log T of the free segments, free derivatives in units of v·(a/v)^(k−1)).
  double objective(const double* x, double* gradient) {
    const std::size_t segments = free_.size(), dimension = segments + 3 * entries_.size();
    if (evaluations_ >= budget_end_) {
      nlopt_force_stop(opt_);
      if (gradient != nullptr) std::fill(gradient, gradient + dimension, 0.0);
      return std::numeric_limits<double>::max();
    }
    ++evaluations_;
    for (std::size_t v = 0; v < segments; ++v) T_[free_[v]] = std::exp(x[v]);
    for (std::size_t e = 0; e < entries_.size(); ++e)
      for (int axis = 0; axis < 3; ++axis)
        D_[entries_[e].waypoint](entries_[e].order - 1, axis) =
            scale_[entries_[e].order] * x[segments + 3 * e + axis];
    const bool with_gradient = gradient != nullptr;
    if (with_gradient)
      for (int q = 0; q < 2; ++q) {
        gradient_T_[q].assign(T_.size(), 0.0);
        gradient_D_[q].assign(D_.size(), Derivatives::Zero());
      }
    double sum[2] = {0.0, 0.0};  // Σ q^p, J
    double duration = 0.0;
    for (std::size_t i = 0; i < T_.size(); ++i) segment(static_cast<int>(i), with_gradient, sum);
    for (int i : free_) duration += T_[i];
    const double total = std::max(sum[0] + (homogeneous_ ? 0.0 : 1.0), 1e-300);
    const double M = std::pow(total, 1.0 / kPower);
    const double A = duration / duration0_, B = sum[1];  // B already carries the weight
    const double stretched_cost = std::pow(M, 1 - 2 * S);
    const double f = A * M + B * stretched_cost;
    if (with_gradient) {
      // ∂f = M ∂A + (A + (1−2s) B M^{−2s}) ∂M + M^{1−2s} ∂B, ∂M = M/(p S) ∂S.
      const double dM = (A + (1 - 2 * S) * B * stretched_cost / M) * M / (kPower * total);
      for (std::size_t v = 0; v < segments; ++v) {
        const int i = free_[v];
        gradient[v] =
            T_[i] * (M / duration0_ + dM * gradient_T_[0][i] + stretched_cost * gradient_T_[1][i]);
      }
      for (std::size_t e = 0; e < entries_.size(); ++e)
        for (int axis = 0; axis < 3; ++axis) {
          const int w = entries_[e].waypoint, row = entries_[e].order - 1;
          gradient[segments + 3 * e + axis] =
              scale_[entries_[e].order] *
              (dM * gradient_D_[0][w](row, axis) + stretched_cost * gradient_D_[1][w](row, axis));
        }
    }
    if (f < best_value_) {
      best_value_ = f;
      best_T_ = T_;
      best_D_ = D_;
    }
    return f;
  }

 private:
  struct Entry {
    int waypoint, order;
  };

  /// Scaled end values z̃ of segment i (row of order k times T^k); power[k] = T^k.
  EndValues scaled_end_values(int i, double* power) const {
    power[0] = 1.0;
    for (int k = 1; k < S; ++k) power[k] = power[k - 1] * T_[i];
    EndValues z;
    z.row(0).setZero();
    z.row(S) = (waypoints_[i + 1].position - waypoints_[i].position).transpose();
    for (int k = 1; k < S; ++k) {
      z.row(k) = power[k] * D_[i].row(k - 1);
      z.row(S + k) = power[k] * D_[i + 1].row(k - 1);
    }
    return z;
  }

  /// Adds segment i's Σ q^p (q: ‖p^(r)‖/limit_r to the power 1/r and the vehicle ratios at the
  /// samples) to sum[0] and its weighted J to sum[1]; their slopes to gradient_T_[0, 1],
  /// gradient_D_[0, 1] when asked.
  void segment(int i, bool with_gradient, double* sum) {
    const double T = T_[i];
    double power[S];
    const EndValues z = scaled_end_values(i, power);
    EndValues slope_z[2] = {EndValues::Zero(), EndValues::Zero()};  // ∂/∂z̃
    double slope_T[2] = {0.0, 0.0};  // ∂/∂T beyond z̃'s own powers of T
    if (cost_weight_ > 0.0) {
      const EndValues y = hermite_tables<S>().cost * z;
      const double c = cost_weight_ * std::pow(T, 1 - 2 * S);
      const double energy = c * z.cwiseProduct(y).sum();
      sum[1] += energy;
      slope_z[1] = 2.0 * c * y;
      slope_T[1] = (1 - 2 * S) * energy / T;
    }
    const UnitRows<S>& rows = UnitRows<S>::get();
    Samples d[4], slope[4];  // p^(r) at the samples, ∂(Σ q^p)/∂ of them
    double inverse_T[4] = {1.0};
    for (int r = 1; r <= orders_; ++r) {
      inverse_T[r] = inverse_T[r - 1] / T;
      d[r] = inverse_T[r] * rows.at[r].lazyProduct(z);
      slope[r].setZero();
    }
    for (int r = 1; r <= top_order_; ++r) {
      const double inverse_limit_squared = 1.0 / (limit_[r] * limit_[r]);
      const int exponent = kPower / (2 * r);  // q^p = x^exponent, x = ‖d‖²/limit²
      for (int k = 0; k < kPoints; ++k) {
        const double x = d[r].row(k).squaredNorm() * inverse_limit_squared;
        const double lower = integer_power(x, exponent - 1);
        sum[0] += lower * x;
        slope[r].row(k) = (2.0 * exponent * lower * inverse_limit_squared) * d[r].row(k);
      }
    }
    if (vehicle_.active())
      sum[0] += vehicle_.power_sum(d[2], orders_ >= 3 ? &d[3] : nullptr,
                                   with_gradient ? &slope[2] : nullptr,
                                   with_gradient && orders_ >= 3 ? &slope[3] : nullptr);
    if (!with_gradient) return;
    for (int r = 1; r <= orders_; ++r) {
      const EndValues g = inverse_T[r] * rows.at[r].transpose().lazyProduct(slope[r]);
      slope_z[0] += g;
      slope_T[0] -= r * g.cwiseProduct(z).sum() / T;
    }
    for (int q = 0; q < 2; ++q) {
      for (int l = 0; l < kCount; ++l) slope_T[q] += (l % S) * slope_z[q].row(l).dot(z.row(l)) / T;
      gradient_T_[q][i] += slope_T[q];
      for (int k = 1; k < S; ++k) {
        gradient_D_[q][i].row(k - 1) += power[k] * slope_z[q].row(k);
        gradient_D_[q][i + 1].row(k - 1) += power[k] * slope_z[q].row(S + k);
      }
    }
  }

  /// The Hermite trajectory of T_, D_: coefficients a = A z̃ in u = τ/T, c_j = a_j / T^j.
  [[nodiscard]] PiecewisePolynomial trajectory() const {
    const auto& map = hermite_tables<S>().coefficient_map;
    std::vector<double> coefficients(T_.size() * 3 * kCount);
    for (std::size_t i = 0; i < T_.size(); ++i) {
      double power[S];
      const EndValues a = map * scaled_end_values(static_cast<int>(i), power);
      for (int axis = 0; axis < 3; ++axis) {
        double* c = coefficients.data() + (i * 3 + axis) * kCount;
        double inverse = 1.0;
        c[0] = waypoints_[i].position[axis];
        for (int j = 1; j < kCount; ++j) c[j] = a(j, axis) * (inverse /= T_[i]);
      }
    }
    return PiecewisePolynomial(T_, kCount, std::move(coefficients));
  }

  /// J of T_, D_: Σ T^{1−2s} z̃ᵀ Q z̃.
  [[nodiscard]] double cost() const {
    double J = 0.0;
    for (std::size_t i = 0; i < T_.size(); ++i) {
      double power[S];
      const EndValues z = scaled_end_values(static_cast<int>(i), power);
      J += std::max(0.0, z.cwiseProduct(hermite_tables<S>().cost * z).sum()) /
           std::pow(T_[i], 2 * S - 1);
    }
    return J;
  }

  /// A result of one level, stretched onto the exact limits.
  struct Candidate {
    PiecewisePolynomial trajectory;
    std::vector<double> T;
    std::vector<Derivatives> D;
    double stretch = 1.0, duration = 0.0, maxima[4] = {};
  };

  /// Onto the exact limits from T_, D_: a uniform stretch (the same path, exactly scaled: v ∝ 1/k,
  /// a ∝ 1/k²) when the problem is homogeneous, otherwise the smallest stretch found by search
  /// (free segments and free derivatives scaled, fixed ones kept); false unless the outcome is
  /// within the limits on the free segments (the vehicle limits with the heading attach_yaw will
  /// plan) and meets docs/accuracy.md's tolerance.
  bool stretch_exactly(Candidate& c) {
    PiecewisePolynomial p = trajectory();
    double stretch = 1.0;
    if (homogeneous_) {
      for (int r = 1; r <= 3; ++r) maxima_[r] = max_norm(p, r).value;  // before the stretch
      const double ratio = limit_ratio(maxima_);
      if (!std::isfinite(ratio) || !(ratio > 0.0)) return false;
      // Past the ratio by 1e-12 so that round-off in the scaled coefficients cannot land above a
      // limit (as the allocator's own final stretch).
      stretch = ratio * (1.0 + 1e-12);
      set_stretch(T_, D_, stretch);
      p = scale_time(p, stretch);
      for (int r = 1; r <= 3; ++r) maxima_[r] /= std::pow(stretch, r);
    } else {
      if (!search_stretch(p, stretch)) return false;
    }
    std::vector<Eigen::Vector3d> positions(waypoints_.size());
    for (std::size_t w = 0; w < waypoints_.size(); ++w) positions[w] = waypoints_[w].position;
    if (!accuracy_problem<S>(p, positions).empty()) return false;
    c.duration = p.duration();
    c.trajectory = std::move(p);
    c.T = T_;
    c.D = D_;
    c.stretch = stretch;
    std::copy(std::begin(maxima_), std::end(maxima_), std::begin(c.maxima));
    return true;
  }

  /// Replaces `result` by candidate `c`.
  void commit(TimeAllocationResult& result, Candidate& c) {
    T_ = c.T;
    D_ = c.D;
    result.trajectory = std::move(c.trajectory);
    result.segment_times = T_;
    result.duration = result.trajectory.duration();
    result.cost = cost();
    result.time_scale = c.stretch;
    result.message += "; aggressiveness " + std::to_string(options_.aggressiveness) +
                      ": times and waypoint derivatives optimised (" +
                      std::to_string(evaluations_) + " evaluations)";
    result.max_speed = max_norm(result.trajectory, 1).value;
    result.max_acceleration = max_norm(result.trajectory, 2).value;
    result.max_jerk = max_norm(result.trajectory, 3).value;
    result.free_max_speed = c.maxima[1];
    result.free_max_acceleration = c.maxima[2];
    result.free_max_jerk = c.maxima[3];
  }

  /// max(v/v_max, √(a/a_max), ∛(j/j_max)) of maxima by order.
  [[nodiscard]] double limit_ratio(const double* maxima) const {
    return detail::limit_ratio(options_.limits, maxima[1], maxima[2], maxima[3]);
  }

  /// Free segment times × k and free derivatives of order r ÷ k^r, from the optimised base values.
  void set_stretch(std::vector<double>& T, std::vector<Derivatives>& D, double k) const {
    for (int i : free_) T[i] *= k;
    for (const Entry& e : entries_) D[e.waypoint].row(e.order - 1) /= std::pow(k, e.order);
  }

  /// The limit ratio (as limit_ratio, with the vehicle ratios) over the free segments of the base
  /// stretched by k, from the exact maxima and exact_vehicle_stretch (fills maxima_, sets `p`) or,
  /// cheaper, from the samples; leaves T_, D_ there.
  double stretched_ratio(const std::vector<double>& T, const std::vector<Derivatives>& D, double k,
                         PiecewisePolynomial* p) {
    T_ = T;
    D_ = D;
    set_stretch(T_, D_, k);
    double maxima[4] = {0.0};
    double vehicle = 0.0;  // the vehicle ratios, as a stretch
    if (p != nullptr) {
      *p = trajectory();
      for (int i : free_) {
        const double t0 = p->segment_start(i), t1 = t0 + p->segment_duration(i);
        for (int r = 1; r <= 3; ++r) maxima[r] = std::max(maxima[r], max_norm(*p, r, t0, t1).value);
      }
      std::copy(std::begin(maxima), std::end(maxima), std::begin(maxima_));
      if (vehicle_.active()) {
        const PiecewisePolynomial planned = heading_ ? plan_yaw(*p, waypoints_, yaw_) : *p;
        for (int i : free_) {
          const double t0 = p->segment_start(i), t1 = t0 + p->segment_duration(i);
          vehicle = std::max(vehicle, exact_vehicle_stretch(planned, options_.limits, t0, t1));
        }
      }
    } else {
      const UnitRows<S>& rows = UnitRows<S>::get();
      for (int i : free_) {
        double power[S];
        const EndValues z = scaled_end_values(i, power);
        Samples d[4];
        double inverse_T_r = 1.0;
        for (int r = 1; r <= orders_; ++r) {
          inverse_T_r /= T_[i];
          d[r] = inverse_T_r * rows.at[r].lazyProduct(z);
          if (r <= top_order_) maxima[r] = std::max(maxima[r], d[r].rowwise().norm().maxCoeff());
        }
        if (vehicle_.active())
          vehicle = std::max(vehicle, vehicle_.ratio(d[2], orders_ >= 3 ? &d[3] : nullptr));
      }
    }
    const double ratio = std::max(limit_ratio(maxima), vehicle);
    return std::isfinite(ratio) ? ratio : std::numeric_limits<double>::infinity();
  }

  /// search_stretch (aggressive_vehicle.hpp) from the base T_, D_; leaves T_, D_ and `p` at the
  /// result.
  bool search_stretch(PiecewisePolynomial& p, double& stretch) {
    const std::vector<double> T = T_;
    const std::vector<Derivatives> D = D_;
    return detail::search_stretch(
        [&](double k, bool exact) { return stretched_ratio(T, D, k, exact ? &p : nullptr); },
        stretch);
  }

  std::span<const Waypoint> waypoints_;
  const TimeAllocationOptions& options_;
  std::vector<double> T_;
  std::vector<Derivatives> D_;  ///< per waypoint
  std::vector<Entry> entries_;  ///< free derivatives (3 variables each)
  std::vector<int> free_;       ///< segments whose time is a variable
  bool homogeneous_ = true;     ///< every segment free, every fixed derivative zero
  double maxima_[4] = {};       ///< exact maxima by order over the free segments (finish)
  double scale_[S] = {};        ///< unit of the derivative of order k
  double limit_[4] = {};        ///< v_max, a_max, j_max (0: none) by order
  int top_order_ = 2;
  int orders_ = 2;  ///< highest derivative order the sampled ratios read
  VehicleSampleRatios vehicle_;
  bool heading_ = false;  ///< body rate checked with the heading planned through the waypoints
  YawPlanningOptions yaw_{options_.yaw_minimize, options_.rest_to_rest};
  double duration0_ = 0.0;             ///< ΣT₀ [s]
  double cost_weight_ = 0.0;           ///< (1 − α)/(α ρ J₀) of the level being optimised
  double inverse_cost0_ = 0.0;         ///< 1/J₀
  std::vector<double> gradient_T_[2];  ///< of Σ q^p and of the weighted J
  std::vector<Derivatives> gradient_D_[2];
  int evaluations_ = 0;
  int budget_end_ = 0;  ///< evaluations_ at which the level stops
  nlopt_opt opt_ = nullptr;
  double best_value_ = std::numeric_limits<double>::infinity();
  std::vector<double> best_T_;
  std::vector<Derivatives> best_D_;
};

template <int S>
void run(TimeAllocationResult& result, std::span<const Waypoint> waypoints,
         const TimeAllocationOptions& options, double wall_time_left) {
  if (result.trajectory.coefficient_count() != 2 * S) return;
  const DynamicLimits& limits = options.limits;
  if (!limits.thrust_min && !limits.thrust_max && !limits.body_rate) {
    Aggressive<S>(waypoints, options, result).run(result, wall_time_left, result.duration);
    return;
  }
  // α = 0's answer under the vehicle limits (heading, then their stretch): the stage starts there
  // and replaces it only by a shorter one; otherwise it is the result (the later stages keep it).
  TimeAllocationResult baseline = result;
  attach_yaw(baseline, waypoints, options);
  attach_vehicle_limits(baseline, waypoints, options);
  if (!baseline.ok()) return;
  if (!Aggressive<S>(waypoints, options, baseline).run(result, wall_time_left, baseline.duration)) {
    baseline.evaluations = result.evaluations;
    result = std::move(baseline);
  }
}

}  // namespace

void make_aggressive(TimeAllocationResult& result, std::span<const Waypoint> waypoints,
                     const TimeAllocationOptions& options) {
  const DynamicLimits& limits = options.limits;
  if (!(options.aggressiveness > 0.0) || options.max_evaluations <= 0 || !result.ok() ||
      result.segment_times.empty() || limits.yaw_rate || limits.yaw_acceleration)
    return;
  if (!options.fixed_segment_times.empty() &&
      std::all_of(options.fixed_segment_times.begin(), options.fixed_segment_times.end(),
                  [](double t) { return t > 0.0; }))
    return;  // nothing to optimise
  double left = 0.0;
  if (options.max_wall_time > 0.0) {
    left = options.max_wall_time - result.wall_time;
    if (!(left > 0.0)) return;
  }
  const auto start = Clock::now();
  switch (options.minimize) {
    case Minimize::acceleration:
      run<2>(result, waypoints, options, left);
      break;
    case Minimize::jerk:
      run<3>(result, waypoints, options, left);
      break;
    case Minimize::snap:
      run<4>(result, waypoints, options, left);
      break;
  }
  result.wall_time += std::chrono::duration<double>(Clock::now() - start).count();
}

}  // namespace dyntraj::detail
