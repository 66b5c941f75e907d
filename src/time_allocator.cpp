// The time allocator: the initial guess, the optimiser passes and the final choice of times.

#include "time_allocator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace dyntraj::detail {

double reference_cost(std::span<const Waypoint> waypoints, std::span<const double> T, int power) {
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < waypoints.size() && i < T.size(); ++i) {
    const double length = (waypoints[i + 1].position - waypoints[i].position).norm();
    sum += length * length / std::pow(T[i], power);
  }
  return std::max(sum, 1e-300);
}

template <int S>
Allocator<S>::Allocator(std::span<const Waypoint> waypoints, const TimeAllocationOptions& options)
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

template <int S>
double Allocator<S>::objective(const double* x, double* gradient) {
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
    for (std::size_t v = 0; v < free_.size(); ++v) gradient[v] = gradient_[free_[v]] * T_[free_[v]];
  if (f < best_value_) {
    best_value_ = f;
    best_times_ = T_;
  }
  return f;
}

template <int S>
TimeAllocationResult Allocator<S>::run() {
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
    cost_scale_ = std::max(system_.cost(), kZeroCost * reference_cost());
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
    const double optimised = system_.cost() / std::max(warm->cost, kZeroCost * reference_cost()) +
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

template <int S>
void Allocator<S>::initial_guess() {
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

template <int S>
void Allocator<S>::optimise(TimeAllocationResult& result) {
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
  result.message = "NLopt L-BFGS returned " + std::string(nlopt_result_to_string(code));
  if (stopped_) {  // a budget the objective enforced: NLopt only saw a forced stop
    result.status = *stopped_;
    result.message = *stopped_ == AllocationStatus::evaluation_limit
                         ? "stopped at max_evaluations (" +
                               std::to_string(options_.max_evaluations) +
                               " objective evaluations); the best times found"
                         : "stopped at max_wall_time; the best times found";
  }
  // The best point evaluated (the start if none was better): after a failure or a forced stop
  // NLopt's x may be a rejected trial point.
  T_ = best_times_;
}

template <int S>
TimeAllocationResult& Allocator<S>::finish(TimeAllocationResult& result, Clock::time_point start,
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

// The members defined in the other time_allocator_*.cpp files are instantiated there.
template class Allocator<2>;
template class Allocator<3>;
template class Allocator<4>;

}  // namespace dyntraj::detail
