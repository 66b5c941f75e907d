#!/usr/bin/env python3
"""Cost per sample of Trajectory.sample (numpy in, dict of new (N, 3) arrays out) against the plain
C++ loop `out[i] = trajectory.evaluate(t[i])` on the same trajectory and times, in one run: into a
new std::vector<State> per call (the same work: sample returns new arrays) and into one reused
vector, against which sample(times, out=earlier) (filling the arrays of an earlier call) is timed.
Target (docs/python.md): within 2x of the C++ loop doing the same work. Prints a Markdown table;
exits 1 when a ratio is above --max-ratio (default 2).
usage: bench_sample.py [--repeats R] [--max-ratio X]"""
import argparse
import sys
import time

import numpy as np

import dyntraj


def best_of(repeats, call):
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - start)
    return best


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--max-ratio", type=float, default=2.0)
    args = parser.parse_args()
    rng = np.random.default_rng(3)
    points = np.cumsum(rng.uniform(-3, 3, (26, 3)), axis=0)
    traj = dyntraj.allocate_times([dyntraj.Waypoint(position=p) for p in points], velocity=10,
                                  acceleration=15).trajectory
    print(f"trajectory: {traj.segment_count} segments, {traj.duration:.2f} s, "
          f"dyntraj {dyntraj.__version__}")
    print("| samples | C++, new output | sample(times) | ratio | C++, reused output "
          "| sample(times, out=) | ratio |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    worst = 0.0
    for n in [100, 10_000, 100_000, 1_000_000]:
        times = np.linspace(0.0, traj.duration, n)
        traj.sample(times)  # warm-up: page in the output arrays once
        cpp = dyntraj._dyntraj._sample_loop_seconds(traj, times, args.repeats) / n * 1e9
        reused = dyntraj._dyntraj._sample_loop_seconds(traj, times, args.repeats, False) / n * 1e9
        py = best_of(args.repeats, lambda: traj.sample(times)) / n * 1e9
        out = traj.sample(times)
        into = best_of(args.repeats, lambda: traj.sample(times, out=out)) / n * 1e9
        worst = max(worst, py / cpp, into / reused)
        print(f"| {n} | {cpp:.1f} | {py:.1f} | {py / cpp:.2f} | {reused:.1f} | {into:.1f} "
              f"| {into / reused:.2f} |")
    print(f"ns per sample; worst ratio {worst:.2f} (target <= {args.max_ratio})")
    return 0 if worst <= args.max_ratio else 1


if __name__ == "__main__":
    sys.exit(main())
