// dyntraj's allocate_times against an independent re-implementation of the time-only nonlinear
// optimisation of ETH's mav_trajectory_generation (PolynomialOptimizationNonLinear with
// optimize_time_only, written from its documented method, not from its code), on the seeded
// circuits of support/random_circuit.hpp with v_max = a_max = 5, minimum snap, rest to rest. Prints
// Markdown.
//
// The re-implemented method:
//   - initial times T_i = 2 d_i / v · (1 + c · v / a · exp(−2 d_i / v)), c = 6.5 (their
//     estimateSegmentTimesNfabian with its default constant);
//   - objective J(T) + w_t · (ΣT)² + Σ_{v, a} min(1e12, exp(w_s · (max − limit) / limit)): their
//     default kSquared time cost with time_penalty w_t = 500 and soft constraints of weight
//     w_s = 100 on the exact maxima of ‖v‖ and ‖a‖;
//   - NLopt LN_BOBYQA (derivative free) over T within [0.1 s, 2 T_init], initial step 0.1 T,
//     run twice: "README" with f_rel = 0.05, x_rel = 0.1 and at most 1000 evaluations (the
//     parameters of their README example; their struct's defaults, x_rel off and 3000, stopped at
//     the same points here), and "converged" with f_rel = 1e-8, x_rel off and at most 20 000, to
//     show where their objective itself leads. f_rel = 0.05 stops BOBYQA once its first model of
//     about 2n points is built: from 26 waypoints on, at the initial guess.
// Deviations: J comes from dyntraj's solver (degree 2s − 1 = 7 with rest at the ends up to jerk),
// where theirs uses degree-9 polynomials (N = 10) that also fix snap = 0 at the ends: the inner
// minimum-snap solution differs near the ends only. Their maxima come from a polynomial root
// finder, ours from feasibility.hpp; both are exact. Not run against their code (no ROS build
// here).
//   mav_comparison [seeds = 5]

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <vector>

#include "dyntraj/feasibility.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/time_allocation.hpp"
#include "support/random_circuit.hpp"

namespace {

constexpr double kLimit = 5.0;  // v_max [m/s] and a_max [m/s²]

struct Outcome {
  double duration = 0.0, speed_ratio = 0.0, acceleration_ratio = 0.0, wall_time = 0.0;
  int evaluations = 0;
  std::vector<double> times;
};

/// The re-implemented mav_trajectory_generation time-only objective.
class SquaredTimeObjective {
 public:
  explicit SquaredTimeObjective(std::vector<dyntraj::Waypoint> waypoints)
      : waypoints_(std::move(waypoints)) {
    for (dyntraj::Waypoint* end : {&waypoints_.front(), &waypoints_.back()}) {
      end->velocity = end->acceleration = end->jerk = Eigen::Vector3d::Zero();
    }
  }
  double operator()(const double* times, unsigned count) {
    ++evaluations_;
    const std::vector<double> T(times, times + count);
    const dyntraj::MinimumDerivativeResult solved =
        dyntraj::solve_minimum_derivative(waypoints_, T, dyntraj::Minimize::snap);
    double total = 0.0;
    for (double t : T) total += t;
    double soft = 0.0;
    for (int order : {1, 2}) {
      const double violation =
          (dyntraj::max_norm(solved.trajectory, order).value - kLimit) / kLimit;
      soft += std::min(1e12, std::exp(kSoftWeight * violation));
    }
    return solved.cost + kTimePenalty * total * total + soft;
  }
  [[nodiscard]] const std::vector<dyntraj::Waypoint>& waypoints() const { return waypoints_; }
  [[nodiscard]] int evaluations() const { return evaluations_; }

  static constexpr double kTimePenalty = 500.0;
  static constexpr double kSoftWeight = 100.0;

 private:
  std::vector<dyntraj::Waypoint> waypoints_;
  int evaluations_ = 0;
};

Outcome run_mav_method(const std::vector<dyntraj::Waypoint>& waypoints, double f_rel, double x_rel,
                       int max_evaluations) {
  const auto start = std::chrono::steady_clock::now();
  SquaredTimeObjective objective(waypoints);
  const unsigned segments = static_cast<unsigned>(waypoints.size() - 1);
  std::vector<double> T(segments), lower(segments, 0.1), upper(segments), step(segments);
  for (unsigned i = 0; i < segments; ++i) {
    const double d = (waypoints[i + 1].position - waypoints[i].position).norm();
    T[i] = 2.0 * d / kLimit * (1.0 + 6.5 * kLimit / kLimit * std::exp(-2.0 * d / kLimit));
    T[i] = std::max(T[i], 0.1);
    upper[i] = 2.0 * T[i];
    step[i] = 0.1 * T[i];
  }
  nlopt_opt opt = nlopt_create(NLOPT_LN_BOBYQA, segments);
  nlopt_set_min_objective(
      opt,
      [](unsigned n, const double* x, double*, void* self) {
        return (*static_cast<SquaredTimeObjective*>(self))(x, n);
      },
      &objective);
  nlopt_set_lower_bounds(opt, lower.data());
  nlopt_set_upper_bounds(opt, upper.data());
  nlopt_set_initial_step(opt, step.data());
  nlopt_set_ftol_rel(opt, f_rel);
  nlopt_set_xtol_rel(opt, x_rel);  // ≤ 0: off
  nlopt_set_maxeval(opt, max_evaluations);
  double value = 0.0;
  nlopt_optimize(opt, T.data(), &value);
  nlopt_destroy(opt);
  const dyntraj::MinimumDerivativeResult solved =
      dyntraj::solve_minimum_derivative(objective.waypoints(), T, dyntraj::Minimize::snap);
  Outcome outcome;
  outcome.wall_time =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  outcome.duration = solved.trajectory.duration();
  outcome.speed_ratio = dyntraj::max_norm(solved.trajectory, 1).value / kLimit;
  outcome.acceleration_ratio = dyntraj::max_norm(solved.trajectory, 2).value / kLimit;
  outcome.evaluations = objective.evaluations();
  outcome.times = T;
  return outcome;
}

Outcome run_dyntraj(const std::vector<dyntraj::Waypoint>& waypoints, int evaluations) {
  dyntraj::TimeAllocationOptions options;
  options.limits = {kLimit, kLimit, std::nullopt};
  if (evaluations > 0) options.max_evaluations = evaluations;
  const dyntraj::TimeAllocationResult r = dyntraj::allocate_times(waypoints, options);
  if (!r.ok()) {
    std::fprintf(stderr, "allocate_times: %s\n", r.message.c_str());
    std::exit(1);
  }
  return {r.duration,  r.max_speed / kLimit, r.max_acceleration / kLimit,
          r.wall_time, r.evaluations,        r.segment_times};
}

}  // namespace

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  std::printf(
      "Seeded circuits (support/random_circuit.hpp), v_max = a_max = 5, minimum snap. Durations in "
      "s, maxima "
      "relative "
      "to the limits, wall time in ms (one run, machine shared).\n\n");
  std::printf(
      "| waypoints | seed | mav README: duration | v/v_max | a/a_max | evaluations | mav "
      "converged: "
      "duration | v/v_max | a/a_max | evaluations | ms | dyntraj default: duration | v/v_max | "
      "a/a_max | "
      "ms | dyntraj 1000 evaluations: duration |\n");
  std::printf(
      "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int n : {6, 14, 26, 100}) {
    double ratio_readme = 0.0, ratio_converged = 0.0, ratio_stretched = 0.0, worst_violation = 0.0;
    for (int k = 0; k < seeds; ++k) {
      const unsigned seed = 2024u + static_cast<unsigned>(k);
      const std::vector<dyntraj::Waypoint> waypoints = dyntraj::bench::random_circuit(n, seed);
      const Outcome readme = run_mav_method(waypoints, 0.05, 0.1, 1000);
      const Outcome converged_mav = run_mav_method(waypoints, 1e-8, -1.0, 20000);
      // What a user of the reference does to meet the limits: one uniform stretch of its times
      // (exact for rest-to-rest ends), by the exact maxima.
      const double stretch =
          std::max({1.0, converged_mav.speed_ratio, std::sqrt(converged_mav.acceleration_ratio)});
      const Outcome ours = run_dyntraj(waypoints, 0);
      const Outcome converged = run_dyntraj(waypoints, 1000);
      std::printf(
          "| %d | %u | %.2f | %.3f | %.3f | %d | %.2f | %.3f | %.3f | %d | %.1f | %.2f | %.3f | "
          "%.3f | %.2f | %.2f |\n",
          n, seed, readme.duration, readme.speed_ratio, readme.acceleration_ratio,
          readme.evaluations, converged_mav.duration, converged_mav.speed_ratio,
          converged_mav.acceleration_ratio, converged_mav.evaluations,
          1e3 * converged_mav.wall_time, ours.duration, ours.speed_ratio, ours.acceleration_ratio,
          1e3 * ours.wall_time, converged.duration);
      ratio_readme += ours.duration / readme.duration;
      ratio_converged += ours.duration / converged_mav.duration;
      ratio_stretched += ours.duration / (converged_mav.duration * stretch);
      worst_violation = std::max({worst_violation, readme.speed_ratio, readme.acceleration_ratio,
                                  converged_mav.speed_ratio, converged_mav.acceleration_ratio});
    }
    std::fprintf(
        stderr,
        "n = %d: mean dyntraj / mav duration: %.3f (README), %.3f (converged), %.3f (converged "
        "stretched to the limits); mav's worst max/limit %.3f\n",
        n, ratio_readme / seeds, ratio_converged / seeds, ratio_stretched / seeds, worst_violation);
  }
  return 0;
}
