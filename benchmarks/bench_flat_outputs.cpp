// Cost of the flat map next to the evaluation it follows in a control loop: PiecewisePolynomial::
// evaluate(t) on a degree-7 base, flat_outputs(state) on the states it returns (with a heading
// added, no drag and with drag), and the two in sequence, in the same run. 4096 times 7 ms apart
// (wrapping) on a seeded 25-segment circuit, precomputed. Items: evaluations.

#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "dyntraj/flat_outputs.hpp"
#include "dyntraj/time_allocation.hpp"
#include "support/random_circuit.hpp"

namespace {

constexpr std::size_t kSamples = 1 << 12;  // a power of two: the index wraps with a mask

struct Setup {
  Setup() {
    dyntraj::TimeAllocationOptions o;
    o.limits.velocity = 8.0;
    o.limits.acceleration = 12.0;
    o.max_evaluations = 0;  // the guess: the benchmark needs a base, not the optimum
    base = dyntraj::allocate_times(dyntraj::bench::random_circuit(26), o).trajectory;
    for (std::size_t k = 0; k < kSamples; ++k) {
      const double t = std::fmod(1e-3 * static_cast<double>(k) * 7.0, base.duration());
      times.push_back(t);
      dyntraj::State s = base.evaluate(t);
      s.yaw = 0.5 * std::sin(t);
      s.yaw_rate = 0.5 * std::cos(t);
      s.yaw_acceleration = -s.yaw;
      states.push_back(s);
    }
  }
  dyntraj::PiecewisePolynomial base;
  std::vector<double> times;
  std::vector<dyntraj::State> states;
};

const Setup& setup() {
  static const Setup s;
  return s;
}

dyntraj::VehicleModel model(bool drag) {
  dyntraj::VehicleModel m;
  if (drag) m.rotor_drag = {0.4, 0.4, 0.1};
  return m;
}

void BM_Evaluate(benchmark::State& state) {
  const Setup& s = setup();
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.base.evaluate(s.times[k]));
    k = (k + 1) & (kSamples - 1);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Evaluate);

void BM_FlatOutputs(benchmark::State& state) {
  const Setup& s = setup();
  const dyntraj::VehicleModel m = model(state.range(0) != 0);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(dyntraj::flat_outputs(s.states[k], m));
    k = (k + 1) & (kSamples - 1);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FlatOutputs)->ArgName("drag")->Arg(0)->Arg(1);

void BM_EvaluateThenFlatOutputs(benchmark::State& state) {
  const Setup& s = setup();
  const dyntraj::VehicleModel m = model(false);
  std::size_t k = 0;
  for (auto _ : state) {
    dyntraj::State r = s.base.evaluate(s.times[k]);
    r.yaw = s.states[k].yaw;
    benchmark::DoNotOptimize(dyntraj::flat_outputs(r, m));
    k = (k + 1) & (kSamples - 1);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EvaluateThenFlatOutputs);

}  // namespace
