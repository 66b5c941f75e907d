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

#include "dyntraj/gaussian_modifier.hpp"
#include "dyntraj/minimum_derivative.hpp"
#include "dyntraj/modifier_set.hpp"
#include "dyntraj/piecewise_polynomial.hpp"

namespace {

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
  double t = kEvaluationTime;
  for (auto _ : state) {
    benchmark::DoNotOptimize(t);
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

/// Timed per iteration: F(t) = P(t) + Σ LGM(t) up to snap at one t; the set is built before the loop.
void BM_EvaluateModifiers(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const dyntraj::PiecewisePolynomial base = snap_trajectory();
  const std::vector<GaussianModifier> modifiers = prepared_modifiers(n);
  ModifierSet set;
  set.reserve(modifiers.size());
  for (const GaussianModifier& m : modifiers) set.add(m);
  double t = kEvaluationTime;
  for (auto _ : state) {
    benchmark::DoNotOptimize(t);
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
  double t = kEvaluationTime;
  for (auto _ : state) {
    benchmark::DoNotOptimize(t);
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
  double t = kEvaluationTime;
  for (auto _ : state) {
    benchmark::DoNotOptimize(t);
    dyntraj::State reference = base.evaluate(t);
    for (const GaussianModifier& m : modifiers) {
      const dyntraj::State s = m.evaluate(t);
      for (int k = 0; k < 5; ++k) reference.derivative(k) += s.derivative(k);
    }
    benchmark::DoNotOptimize(reference);
  }
}
BENCHMARK(BM_EvaluateAllModifiersBruteForce)->Arg(1)->Arg(8)->Arg(64)->Arg(512)->Unit(benchmark::kNanosecond);

}  // namespace
