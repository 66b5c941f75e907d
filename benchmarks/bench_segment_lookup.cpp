// Segment lookup: PiecewisePolynomial::evaluate(t) against an evaluation on a known segment
// (evaluate_segment(i, τ), i and τ precomputed), and DynamicTrajectory::preview(t) against its own
// known-segment twin (preview(t, hint) with each query's exact hint precomputed), in the same run.
// Random times (a planner's queries) and monotone 1 kHz sampling (a control loop), at 25 and 10 000
// segments. Hint is evaluate(t, hint) with one hint carried across the loop (a control loop's own).
// BinarySearch is the lookup before the bucket table (std::upper_bound over the breakpoints), for
// reference.
//
// Every variant reads its inputs from the same kind of precomputed array, so the difference
// between a variant and its Known* twin is the lookup.
// Items: evaluations.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <memory>
#include <random>
#include <span>
#include <vector>

#include "dyntraj/dynamic_trajectory.hpp"
#include "dyntraj/time_allocation.hpp"
#include "support/random_circuit.hpp"

namespace {

using dyntraj::PiecewisePolynomial;

constexpr std::size_t kSamples = 1 << 14;  // a power of two: the index wraps with a mask

/// A base trajectory through a seeded circuit of n + 1 waypoints (the guess of allocate_times,
/// so 10 000 segments build in well under a second), and the same base inside a
/// DynamicTrajectory (its generator hands out exactly this trajectory).
struct Setup {
  explicit Setup(int segments) {
    auto waypoints = dyntraj::bench::random_circuit(segments + 2);
    waypoints.erase(waypoints.begin());  // the start state is the vehicle's
    dyntraj::DynamicTrajectoryOptions o;
    o.limits.velocity = 5.0;
    o.limits.acceleration = 5.0;
    o.mode = dyntraj::RegenerationMode::simulated_clock;
    o.generator = [this](std::span<const dyntraj::Waypoint> w,
                         const dyntraj::TimeAllocationOptions& options) {
      dyntraj::TimeAllocationOptions guess = options;
      guess.max_evaluations = 0;
      dyntraj::TimeAllocationResult r = dyntraj::allocate_times(w, guess);
      base = r.trajectory;
      return r;
    };
    dyntraj::State start;
    start.position = dyntraj::bench::random_circuit(segments + 2).front().position;
    dynamic = std::make_unique<dyntraj::DynamicTrajectory>(start, o);
    dynamic->set_waypoints(waypoints);
  }
  PiecewisePolynomial base;
  std::unique_ptr<dyntraj::DynamicTrajectory> dynamic;
};

const Setup& setup(int segments) {
  static const Setup small(25);
  static const Setup large(10000);
  return segments == 25 ? small : large;
}

struct Queries {
  std::vector<double> t;
  std::vector<int> segment;
  std::vector<double> tau;
  std::vector<PiecewisePolynomial::SegmentHint> exact;  ///< DynamicTrajectory's segment of t
};

std::vector<double> breakpoints(const PiecewisePolynomial& p) {
  std::vector<double> b(p.segment_count() + 1, 0.0);
  for (int i = 0; i < p.segment_count(); ++i) b[i + 1] = p.segment_start(i) + p.segment_duration(i);
  return b;
}

/// The segment holding t by binary search (the lookup before the bucket table).
int binary_search(const std::vector<double>& b, double t) {
  return static_cast<int>(std::upper_bound(b.begin() + 1, b.end() - 1, t) - (b.begin() + 1));
}

/// Random times over the whole base, or monotone times 1 ms apart from a random start; segments
/// and local times by binary search.
Queries queries(const Setup& s, bool monotone) {
  const PiecewisePolynomial& p = s.base;
  const std::vector<double> b = breakpoints(p);
  Queries q;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> when(0.0, p.duration());
  double t = std::min(when(rng), p.duration() - kSamples * 1e-3);
  for (std::size_t k = 0; k < kSamples; ++k) {
    t = monotone ? t + 1e-3 : when(rng);
    const int i = binary_search(b, t);
    q.t.push_back(t);
    q.segment.push_back(i);
    q.tau.push_back(t - b[i]);
    PiecewisePolynomial::SegmentHint exact;  // preview sets it to the live base's segment of t
    (void)s.dynamic->preview(t, exact);
    q.exact.push_back(exact);
  }
  return q;
}

enum class Variant { known, lookup, hint, binary_search, dynamic_known, dynamic, dynamic_hint };

/// One loop per variant (a template, so no variant's code shares the loop of another).
template <Variant variant>
void run(benchmark::State& state, bool monotone) {
  const int segments = static_cast<int>(state.range(0));
  const Setup& s = setup(segments);
  const PiecewisePolynomial& p = s.base;
  const Queries q = queries(s, monotone);
  const std::vector<double> b = breakpoints(p);
  PiecewisePolynomial::SegmentHint hint;
  std::size_t k = 0;
  for (auto _ : state) {
    dyntraj::State r;
    if constexpr (variant == Variant::known) {
      r = p.evaluate_segment(q.segment[k], q.tau[k]);
    } else if constexpr (variant == Variant::lookup) {
      r = p.evaluate(q.t[k]);
    } else if constexpr (variant == Variant::hint) {
      r = p.evaluate(q.t[k], hint);
    } else if constexpr (variant == Variant::binary_search) {
      const int i = binary_search(b, q.t[k]);
      r = p.evaluate_segment(i, q.t[k] - b[i]);
    } else if constexpr (variant == Variant::dynamic_known) {
      PiecewisePolynomial::SegmentHint exact = q.exact[k];
      r = s.dynamic->preview(q.t[k], exact);
    } else if constexpr (variant == Variant::dynamic) {
      r = s.dynamic->preview(q.t[k]);
    } else {
      r = s.dynamic->preview(q.t[k], hint);
    }
    benchmark::DoNotOptimize(r);
    k = (k + 1) & (kSamples - 1);
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel("item = evaluation");
}

void BM_KnownSegmentRandom(benchmark::State& s) { run<Variant::known>(s, false); }
void BM_EvaluateRandom(benchmark::State& s) { run<Variant::lookup>(s, false); }
void BM_HintRandom(benchmark::State& s) { run<Variant::hint>(s, false); }
void BM_BinarySearchRandom(benchmark::State& s) { run<Variant::binary_search>(s, false); }
void BM_DynamicKnownSegmentRandom(benchmark::State& s) { run<Variant::dynamic_known>(s, false); }
void BM_DynamicPreviewRandom(benchmark::State& s) { run<Variant::dynamic>(s, false); }
void BM_DynamicHintRandom(benchmark::State& s) { run<Variant::dynamic_hint>(s, false); }
void BM_KnownSegmentMonotone(benchmark::State& s) { run<Variant::known>(s, true); }
void BM_EvaluateMonotone(benchmark::State& s) { run<Variant::lookup>(s, true); }
void BM_HintMonotone(benchmark::State& s) { run<Variant::hint>(s, true); }
void BM_BinarySearchMonotone(benchmark::State& s) { run<Variant::binary_search>(s, true); }
void BM_DynamicKnownSegmentMonotone(benchmark::State& s) { run<Variant::dynamic_known>(s, true); }
void BM_DynamicPreviewMonotone(benchmark::State& s) { run<Variant::dynamic>(s, true); }
void BM_DynamicHintMonotone(benchmark::State& s) { run<Variant::dynamic_hint>(s, true); }

#define DYNTRAJ_LOOKUP_BENCHMARK(name) \
  BENCHMARK(name)->ArgName("segments")->Arg(25)->Arg(10000)->Unit(benchmark::kNanosecond)
DYNTRAJ_LOOKUP_BENCHMARK(BM_KnownSegmentRandom);
DYNTRAJ_LOOKUP_BENCHMARK(BM_EvaluateRandom);
DYNTRAJ_LOOKUP_BENCHMARK(BM_HintRandom);
DYNTRAJ_LOOKUP_BENCHMARK(BM_BinarySearchRandom);
DYNTRAJ_LOOKUP_BENCHMARK(BM_DynamicKnownSegmentRandom);
DYNTRAJ_LOOKUP_BENCHMARK(BM_DynamicPreviewRandom);
DYNTRAJ_LOOKUP_BENCHMARK(BM_DynamicHintRandom);
DYNTRAJ_LOOKUP_BENCHMARK(BM_KnownSegmentMonotone);
DYNTRAJ_LOOKUP_BENCHMARK(BM_EvaluateMonotone);
DYNTRAJ_LOOKUP_BENCHMARK(BM_HintMonotone);
DYNTRAJ_LOOKUP_BENCHMARK(BM_BinarySearchMonotone);
DYNTRAJ_LOOKUP_BENCHMARK(BM_DynamicKnownSegmentMonotone);
DYNTRAJ_LOOKUP_BENCHMARK(BM_DynamicPreviewMonotone);
DYNTRAJ_LOOKUP_BENCHMARK(BM_DynamicHintMonotone);

}  // namespace
