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
using dyntraj::BumpModifierSet;
using dyntraj::GaussianModifier;
using dyntraj::ModifierSet;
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
      waypoints[i].position = waypoints[i - 1].position + Eigen::Vector3d(step(rng), step(rng), step(rng));
  }
  for (Waypoint* w : {&waypoints.front(), &waypoints.back()}) {
    w->velocity = Eigen::Vector3d::Zero();
    w->acceleration = Eigen::Vector3d::Zero();
    w->jerk = Eigen::Vector3d::Zero();
  }
  const std::vector<double> times(kWaypoints - 1, 1.0);
  return dyntraj::solve_minimum_derivative(waypoints, times, dyntraj::Minimize::snap).trajectory;
}

/// n modifiers spread over the interior waypoint times (t_w = 1 .. 24 s), in arrival order.
std::vector<GaussianModifier> prepared_modifiers(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> move(-0.5, 0.5);
  std::uniform_real_distribution<double> lead(0.1, 1.0);
  struct Modification {
    double t_mod;
    GaussianModifier modifier;
  };
  std::vector<Modification> list;
  for (int j = 0; j < n; ++j) {
    const double t_w = 1.0 + j % (kWaypoints - 2);
    const double t_mod = t_w - lead(rng);
    const Eigen::Vector3d amplitude(move(rng), move(rng), move(rng));
    list.push_back({t_mod, GaussianModifier::from_modification(Eigen::Vector3d::Zero(), amplitude, t_w, t_mod)});
  }
  std::stable_sort(list.begin(), list.end(),
                   [](const Modification& a, const Modification& b) { return a.t_mod < b.t_mod; });
  std::vector<GaussianModifier> modifiers;
  for (const Modification& m : list) modifiers.push_back(m.modifier);
  return modifiers;
}

int candidates(const std::vector<GaussianModifier>& modifiers, double t) {
  return static_cast<int>(std::count_if(modifiers.begin(), modifiers.end(), [t](const GaussianModifier& m) {
    return m.window_start() <= t && t <= m.window_end();
  }));
}

/// Timed per iteration: clear the set (capacity kept), add the N prepared modifiers one by one
/// (validation + sorted insertion), then evaluate F(t) = P(t) + Σ LGM(t) with all derivatives up to
/// snap at one t. Not timed: solving the base trajectory, computing A, µ, σ, and the set's storage
/// reservation (reserve(N) once before the loop; the paper's "generate" is creating the modifiers,
/// not growing a container).
void BM_CreateAndEvaluateModifiers(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const dyntraj::PiecewisePolynomial base = snap_trajectory();
  const std::vector<GaussianModifier> modifiers = prepared_modifiers(n);
  ModifierSet set;
  set.reserve(modifiers.size());
  // Read through a volatile every iteration: DoNotOptimize(t) alone let GCC 12 hoist the sum out
  // of the loop in the sum-only benchmarks (7 ns for 55 Gaussians).
  volatile double evaluation_time = kEvaluationTime;
  for (auto _ : state) {
    const double t = evaluation_time;
    set.clear();
    for (const GaussianModifier& m : modifiers) set.add(m);
    dyntraj::State reference = base.evaluate(t);
    const dyntraj::State sum = set.evaluate(t);
    for (int k = 0; k < 5; ++k) reference.derivative(k) += sum.derivative(k);
    benchmark::DoNotOptimize(reference);
    benchmark::ClobberMemory();
  }
  state.counters["candidates"] = candidates(modifiers, kEvaluationTime);
}
BENCHMARK(BM_CreateAndEvaluateModifiers)->Arg(1)->Arg(8)->Arg(64)->Arg(512)->Unit(benchmark::kNanosecond);

/// The floor under any validated create: per iteration, clear a reserved vector and append the N
/// prepared modifiers, each after the set's own division-free validity test
/// (detail::modifier_plainly_valid), with no sort key, no window bookkeeping and no evaluation.
/// BM_CreateAndEvaluateModifiers cannot be faster than this plus an evaluation.
void BM_ValidatedCopyFloor(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<GaussianModifier> modifiers = prepared_modifiers(n);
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
BENCHMARK(BM_ValidatedCopyFloor)->Arg(1)->Arg(8)->Arg(64)->Arg(512)->Unit(benchmark::kNanosecond);

/// Timed per iteration: F(t) = P(t) + Σ LGM(t) up to snap at one t; the set is built before the loop.
void BM_EvaluateModifiers(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const dyntraj::PiecewisePolynomial base = snap_trajectory();
  const std::vector<GaussianModifier> modifiers = prepared_modifiers(n);
  ModifierSet set;
  set.reserve(modifiers.size());
  for (const GaussianModifier& m : modifiers) set.add(m);
  // Read through a volatile every iteration: DoNotOptimize(t) alone let GCC 12 hoist the sum out
  // of the loop in the sum-only benchmarks (7 ns for 55 Gaussians).
  volatile double evaluation_time = kEvaluationTime;
  for (auto _ : state) {
    const double t = evaluation_time;
    dyntraj::State reference = base.evaluate(t);
    const dyntraj::State sum = set.evaluate(t);
    for (int k = 0; k < 5; ++k) reference.derivative(k) += sum.derivative(k);
    benchmark::DoNotOptimize(reference);
  }
  state.counters["candidates"] = candidates(modifiers, kEvaluationTime);
}
BENCHMARK(BM_EvaluateModifiers)->Arg(1)->Arg(8)->Arg(64)->Arg(512)->Unit(benchmark::kNanosecond);

/// Timed per iteration: Σ LGM(t) alone (no base trajectory), the part the paper's table times.
void BM_EvaluateModifierSumOnly(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<GaussianModifier> modifiers = prepared_modifiers(n);
  ModifierSet set;
  set.reserve(modifiers.size());
  for (const GaussianModifier& m : modifiers) set.add(m);
  // Read through a volatile every iteration: DoNotOptimize(t) alone let GCC 12 hoist the sum out
  // of the loop in the sum-only benchmarks (7 ns for 55 Gaussians).
  volatile double evaluation_time = kEvaluationTime;
  for (auto _ : state) {
    const double t = evaluation_time;
    const dyntraj::State sum = set.evaluate(t);
    benchmark::DoNotOptimize(sum);
  }
  state.counters["candidates"] = candidates(modifiers, kEvaluationTime);
}
BENCHMARK(BM_EvaluateModifierSumOnly)->Arg(1)->Arg(8)->Arg(64)->Arg(512)->Unit(benchmark::kNanosecond);

/// Reference point: the paper's O(N) evaluation, summing every modifier untruncated.
void BM_EvaluateAllModifiersBruteForce(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const dyntraj::PiecewisePolynomial base = snap_trajectory();
  const std::vector<GaussianModifier> modifiers = prepared_modifiers(n);
  // Read through a volatile every iteration: DoNotOptimize(t) alone let GCC 12 hoist the sum out
  // of the loop in the sum-only benchmarks (7 ns for 55 Gaussians).
  volatile double evaluation_time = kEvaluationTime;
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
BENCHMARK(BM_EvaluateAllModifiersBruteForce)->Arg(1)->Arg(8)->Arg(64)->Arg(512)->Unit(benchmark::kNanosecond);


// ---------------------------------------------------------------------------------------------
// The same harness for compact bump modifiers (bump_modifier.hpp): the same moves (waypoint, lead,
// amplitude from the same seed), each a symmetric bump switched on at t_mod, window
// (t_mod, t_w + lead) — ±lead where the Gaussian's truncated window is ±8.5σ = ±2.43·lead.

/// n bumps for the same modifications as prepared_modifiers(n), in arrival order.
std::vector<BumpModifier> prepared_bumps(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> move(-0.5, 0.5);
  std::uniform_real_distribution<double> lead(0.1, 1.0);
  struct Modification {
    double t_mod;
    BumpModifier modifier;
  };
  std::vector<Modification> list;
  for (int j = 0; j < n; ++j) {
    const double t_w = 1.0 + j % (kWaypoints - 2);
    const double t_mod = t_w - lead(rng);
    const Eigen::Vector3d amplitude(move(rng), move(rng), move(rng));
    list.push_back({t_mod, BumpModifier::from_modification(Eigen::Vector3d::Zero(), amplitude, t_w, t_mod)});
  }
  std::stable_sort(list.begin(), list.end(),
                   [](const Modification& a, const Modification& b) { return a.t_mod < b.t_mod; });
  std::vector<BumpModifier> modifiers;
  for (const Modification& m : list) modifiers.push_back(m.modifier);
  return modifiers;
}

int bump_candidates(const std::vector<BumpModifier>& modifiers, double t) {
  return static_cast<int>(std::count_if(modifiers.begin(), modifiers.end(), [t](const BumpModifier& m) {
    return m.window_start() < t && t < m.window_end();
  }));
}

/// As BM_CreateAndEvaluateModifiers, with bumps.
void BM_CreateAndEvaluateBumpModifiers(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const dyntraj::PiecewisePolynomial base = snap_trajectory();
  const std::vector<BumpModifier> modifiers = prepared_bumps(n);
  BumpModifierSet set;
  set.reserve(modifiers.size());
  // Read through a volatile every iteration: DoNotOptimize(t) alone let GCC 12 hoist the sum out
  // of the loop in the sum-only benchmarks (7 ns for 55 Gaussians).
  volatile double evaluation_time = kEvaluationTime;
  for (auto _ : state) {
    const double t = evaluation_time;
    set.clear();
    for (const BumpModifier& m : modifiers) set.add(m);
    dyntraj::State reference = base.evaluate(t);
    const dyntraj::State sum = set.evaluate(t);
    for (int k = 0; k < 5; ++k) reference.derivative(k) += sum.derivative(k);
    benchmark::DoNotOptimize(reference);
    benchmark::ClobberMemory();
  }
  state.counters["candidates"] = bump_candidates(modifiers, kEvaluationTime);
}
BENCHMARK(BM_CreateAndEvaluateBumpModifiers)->Arg(1)->Arg(8)->Arg(64)->Arg(512)->Unit(benchmark::kNanosecond);

/// As BM_EvaluateModifiers, with bumps.
void BM_EvaluateBumpModifiers(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const dyntraj::PiecewisePolynomial base = snap_trajectory();
  const std::vector<BumpModifier> modifiers = prepared_bumps(n);
  BumpModifierSet set;
  set.reserve(modifiers.size());
  for (const BumpModifier& m : modifiers) set.add(m);
  // Read through a volatile every iteration: DoNotOptimize(t) alone let GCC 12 hoist the sum out
  // of the loop in the sum-only benchmarks (7 ns for 55 Gaussians).
  volatile double evaluation_time = kEvaluationTime;
  for (auto _ : state) {
    const double t = evaluation_time;
    dyntraj::State reference = base.evaluate(t);
    const dyntraj::State sum = set.evaluate(t);
    for (int k = 0; k < 5; ++k) reference.derivative(k) += sum.derivative(k);
    benchmark::DoNotOptimize(reference);
  }
  state.counters["candidates"] = bump_candidates(modifiers, kEvaluationTime);
}
BENCHMARK(BM_EvaluateBumpModifiers)->Arg(1)->Arg(8)->Arg(64)->Arg(512)->Unit(benchmark::kNanosecond);

/// As BM_EvaluateModifierSumOnly, with bumps.
void BM_EvaluateBumpModifierSumOnly(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const std::vector<BumpModifier> modifiers = prepared_bumps(n);
  BumpModifierSet set;
  set.reserve(modifiers.size());
  for (const BumpModifier& m : modifiers) set.add(m);
  // Read through a volatile every iteration: DoNotOptimize(t) alone let GCC 12 hoist the sum out
  // of the loop in the sum-only benchmarks (7 ns for 55 Gaussians).
  volatile double evaluation_time = kEvaluationTime;
  for (auto _ : state) {
    const double t = evaluation_time;
    const dyntraj::State sum = set.evaluate(t);
    benchmark::DoNotOptimize(sum);
  }
  state.counters["candidates"] = bump_candidates(modifiers, kEvaluationTime);
}
BENCHMARK(BM_EvaluateBumpModifierSumOnly)->Arg(1)->Arg(8)->Arg(64)->Arg(512)->Unit(benchmark::kNanosecond);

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
