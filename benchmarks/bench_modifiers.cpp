// Local Gaussian Modifiers on a 26-waypoint minimum-snap trajectory (1 s segments, t ∈ [0, 25] s),
// the setting of the paper's "generate + evaluate the sum of N LGMs" table
// (laptop: 52.9 / 223 / 1544 / 12451 ns for N = 1 / 8 / 64 / 512).
//
// Modifiers (prepared outside every timed loop): modifier j moves waypoint 1 + j mod 24 by up to
// ±0.5 m per axis, decided 0.1 .. 1.0 s before the waypoint is reached (σ = lead/3.5, so windows
// of ±0.24 .. ±2.4 s); they are listed in arrival order (ascending t_mod), the order a flight stack
// adds them. The evaluation time is t = 12.3 s, between waypoints 12 and 13; the counter
// "candidates" is the number of windows containing t, i.e. modifiers actually summed.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <random>
#include <vector>

#include "dyntraj/bump_limits.hpp"
#include "dyntraj/bump_modifier.hpp"
#include "dyntraj/gaussian_modifier.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/modifier_set.hpp"
#include "dyntraj/piecewise_polynomial.hpp"

namespace {

using dyntraj::BumpModifier;
using dyntraj::GaussianModifier;
using dyntraj::Waypoint;

constexpr int kWaypoints = 26;
constexpr double kEvaluationTime = 12.3;  // [s]

dyntraj::PiecewisePolynomial snap_trajectory() {
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> step(-2.0, 2.0);
  std::vector<Waypoint> waypoints(kWaypoints);
  for (int i = 0; i < kWaypoints; ++i) {
    waypoints[i].id = i;
    if (i > 0)
      waypoints[i].position =
          waypoints[i - 1].position + Eigen::Vector3d(step(rng), step(rng), step(rng));
  }
  for (Waypoint* w : {&waypoints.front(), &waypoints.back()}) {
    w->velocity = Eigen::Vector3d::Zero();
    w->acceleration = Eigen::Vector3d::Zero();
    w->jerk = Eigen::Vector3d::Zero();
  }
  const std::vector<double> times(kWaypoints - 1, 1.0);
  return dyntraj::solve_minimum_derivative(waypoints, times, dyntraj::Minimize::snap).trajectory;
}

/// n modifiers of the kind (GaussianModifier or BumpModifier) spread over the interior waypoint
/// times (t_w = 1 .. 24 s), in arrival order. Both kinds get the same moves (waypoint, lead,
/// amplitude from the same seed); a bump is symmetric, switched on at t_mod, window
/// (t_mod, t_w + lead): ±lead where the Gaussian's truncated window is ±8.5σ = ±2.43·lead.
template <class Modifier>
std::vector<Modifier> prepared(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> move(-0.5, 0.5);
  std::uniform_real_distribution<double> lead(0.1, 1.0);
  struct Modification {
    double t_mod;
    Modifier modifier;
  };
  std::vector<Modification> list;
  for (int j = 0; j < n; ++j) {
    const double t_w = 1.0 + j % (kWaypoints - 2);
    const double t_mod = t_w - lead(rng);
    const Eigen::Vector3d amplitude(move(rng), move(rng), move(rng));
    list.push_back(
        {t_mod, Modifier::from_modification(Eigen::Vector3d::Zero(), amplitude, t_w, t_mod)});
  }
  std::stable_sort(list.begin(), list.end(),
                   [](const Modification& a, const Modification& b) { return a.t_mod < b.t_mod; });
  std::vector<Modifier> modifiers;
  for (const Modification& m : list) modifiers.push_back(m.modifier);
  return modifiers;
}

/// The number of windows containing t, i.e. modifiers actually summed.
template <class Modifier>
int candidates(const std::vector<Modifier>& modifiers, double t) {
  return static_cast<int>(std::count_if(modifiers.begin(), modifiers.end(), [t](const Modifier& m) {
    return m.window_start() <= t && t <= m.window_end();
  }));
}

template <class Modifier>
dyntraj::BasicModifierSet<Modifier> set_of(const std::vector<Modifier>& modifiers) {
  dyntraj::BasicModifierSet<Modifier> set;
  set.reserve(modifiers.size());
  for (const Modifier& m : modifiers) set.add(m);
  return set;
}

/// Timed per iteration: clear the set (capacity kept), add the N prepared modifiers one by one
/// (validation + sorted insertion), then evaluate F(t) = P(t) + Σ M(t) with all derivatives up to
/// snap at one t. Not timed: solving the base trajectory, computing A, µ, σ, and the set's storage
/// reservation (reserve(N) once before the loop; the paper's "generate" is creating the modifiers,
/// not growing a container).
template <class Modifier>
void BM_CreateAndEvaluate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const dyntraj::PiecewisePolynomial base = snap_trajectory();
  const std::vector<Modifier> modifiers = prepared<Modifier>(n);
  dyntraj::BasicModifierSet<Modifier> set;
  set.reserve(modifiers.size());
  // Read through a volatile every iteration: DoNotOptimize(t) alone let GCC 12 hoist the sum out
  // of the loop in the sum-only benchmarks (7 ns for 55 Gaussians).
  volatile double evaluation_time = kEvaluationTime;
  for (auto _ : state) {
    const double t = evaluation_time;
    set.clear();
    for (const Modifier& m : modifiers) set.add(m);
    dyntraj::State reference = base.evaluate(t);
    const dyntraj::State sum = set.evaluate(t);
    for (int k = 0; k < 5; ++k) reference.derivative(k) += sum.derivative(k);
    benchmark::DoNotOptimize(reference);
    benchmark::ClobberMemory();
  }
  state.counters["candidates"] = candidates(modifiers, kEvaluationTime);
}

/// The floor under any validated create: per iteration, clear a reserved vector and append the N
/// prepared Gaussians, each after the set's own division-free validity test
/// (detail::modifier_plainly_valid), with no sort key, no window bookkeeping and no evaluation.
/// BM_CreateAndEvaluateModifiers cannot be faster than this plus an evaluation.
void BM_ValidatedCopyFloor(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<GaussianModifier> modifiers = prepared<GaussianModifier>(n);
  std::vector<GaussianModifier> copy;
  copy.reserve(modifiers.size());
  for (auto _ : state) {
    copy.clear();
    bool valid = true;
    for (const GaussianModifier& m : modifiers) {
      valid &= dyntraj::detail::modifier_plainly_valid(m);
      copy.push_back(m);
    }
    benchmark::DoNotOptimize(valid);
    benchmark::DoNotOptimize(copy.data());
    benchmark::ClobberMemory();
  }
}

/// Timed per iteration: F(t) = P(t) + Σ M(t) up to snap at one t; the set is built before the loop.
template <class Modifier>
void BM_Evaluate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const dyntraj::PiecewisePolynomial base = snap_trajectory();
  const std::vector<Modifier> modifiers = prepared<Modifier>(n);
  const dyntraj::BasicModifierSet<Modifier> set = set_of(modifiers);
  volatile double evaluation_time = kEvaluationTime;  // see BM_CreateAndEvaluate
  for (auto _ : state) {
    const double t = evaluation_time;
    dyntraj::State reference = base.evaluate(t);
    const dyntraj::State sum = set.evaluate(t);
    for (int k = 0; k < 5; ++k) reference.derivative(k) += sum.derivative(k);
    benchmark::DoNotOptimize(reference);
  }
  state.counters["candidates"] = candidates(modifiers, kEvaluationTime);
}

/// Timed per iteration: Σ M(t) alone (no base trajectory).
template <class Modifier>
void BM_EvaluateSumOnly(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<Modifier> modifiers = prepared<Modifier>(n);
  const dyntraj::BasicModifierSet<Modifier> set = set_of(modifiers);
  volatile double evaluation_time = kEvaluationTime;  // see BM_CreateAndEvaluate
  for (auto _ : state) {
    const double t = evaluation_time;
    const dyntraj::State sum = set.evaluate(t);
    benchmark::DoNotOptimize(sum);
  }
  state.counters["candidates"] = candidates(modifiers, kEvaluationTime);
}

/// Reference point: the paper's O(N) evaluation, summing every Gaussian untruncated.
void BM_EvaluateAllModifiersBruteForce(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const dyntraj::PiecewisePolynomial base = snap_trajectory();
  const std::vector<GaussianModifier> modifiers = prepared<GaussianModifier>(n);
  volatile double evaluation_time = kEvaluationTime;  // see BM_CreateAndEvaluate
  for (auto _ : state) {
    const double t = evaluation_time;
    dyntraj::State reference = base.evaluate(t);
    for (const GaussianModifier& m : modifiers) {
      const dyntraj::State s = m.evaluate(t);
      for (int k = 0; k < 5; ++k) reference.derivative(k) += s.derivative(k);
    }
    benchmark::DoNotOptimize(reference);
  }
}

// The paper's sizes for every benchmark above, under the names the README quotes.
void sizes(benchmark::internal::Benchmark* b) {
  b->Arg(1)->Arg(8)->Arg(64)->Arg(512)->Unit(benchmark::kNanosecond);
}
BENCHMARK(BM_CreateAndEvaluate<GaussianModifier>)
    ->Name("BM_CreateAndEvaluateModifiers")
    ->Apply(sizes);
BENCHMARK(BM_ValidatedCopyFloor)->Apply(sizes);
BENCHMARK(BM_Evaluate<GaussianModifier>)->Name("BM_EvaluateModifiers")->Apply(sizes);
BENCHMARK(BM_EvaluateSumOnly<GaussianModifier>)->Name("BM_EvaluateModifierSumOnly")->Apply(sizes);
BENCHMARK(BM_EvaluateAllModifiersBruteForce)->Apply(sizes);
BENCHMARK(BM_CreateAndEvaluate<BumpModifier>)
    ->Name("BM_CreateAndEvaluateBumpModifiers")
    ->Apply(sizes);
BENCHMARK(BM_Evaluate<BumpModifier>)->Name("BM_EvaluateBumpModifiers")->Apply(sizes);
BENCHMARK(BM_EvaluateSumOnly<BumpModifier>)->Name("BM_EvaluateBumpModifierSumOnly")->Apply(sizes);

/// Setup-time cost of one limit-aware move (bump_limits.hpp) on the 26-waypoint trajectory:
/// waypoint 13 (t_w = 13 s) moved by (0.3, −0.2, 0.1)·range(0)/10 m, decided 0.6 s before, limits
/// 1.2× the base trajectory's own exact peaks; plan (joint amplitudes) + exact peaks + whatever
/// policy step is needed. The counters say which outcome and how many exact peak computations.
void BM_LimitAwareBump(benchmark::State& state) {
  const dyntraj::PiecewisePolynomial base = snap_trajectory();
  std::vector<double> times(kWaypoints);
  for (int i = 0; i < kWaypoints; ++i) times[i] = i;
  std::vector<Eigen::Vector3d> corrections(kWaypoints, Eigen::Vector3d::Zero());
  corrections[13] = Eigen::Vector3d(0.3, -0.2, 0.1) * (static_cast<double>(state.range(0)) / 10.0);
  dyntraj::BumpLimitOptions options;
  options.limits = {.velocity = 1.2 * dyntraj::max_norm(base, 1).value,
                    .acceleration = 1.2 * dyntraj::max_norm(base, 2).value};
  dyntraj::LimitedBumps result;
  for (auto _ : state) {
    result = dyntraj::limit_aware_bumps(base, {}, times, corrections, 12.4, 0.0, options);
    benchmark::DoNotOptimize(result);
  }
  state.counters["outcome"] = static_cast<double>(result.outcome);
  state.counters["evaluations"] = result.evaluations;
  state.counters["bumps"] = static_cast<double>(result.bumps.size());
}
BENCHMARK(BM_LimitAwareBump)->Arg(1)->Arg(10)->Arg(30)->Unit(benchmark::kMicrosecond);

}  // namespace
