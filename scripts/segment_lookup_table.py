#!/usr/bin/env python3
"""Segment lookup table for docs/benchmarks.md, from one run of bench_segment_lookup.

Usage: segment_lookup_table.py BENCH_SEGMENT_LOOKUP [--repetitions N]

Runs the Google Benchmark with N interleaved repetitions (default 7) and prints, per sampling
pattern and segment count, the minimum CPU time per evaluation of each variant over the
repetitions (the figure least disturbed by other load) and its ratio to the known-segment
evaluation of the same run (PiecewisePolynomial's, or DynamicTrajectory's for its columns).
"""

import argparse
import collections
import json
import os
import subprocess

# (benchmark name, column, the baseline its ratio is to)
VARIANTS = [
    ("KnownSegment", "known segment (baseline)", "KnownSegment"),
    ("Evaluate", "evaluate(t)", "KnownSegment"),
    ("Hint", "evaluate(t, hint)", "KnownSegment"),
    ("BinarySearch", "binary search (before)", "KnownSegment"),
    ("DynamicKnownSegment", "DynamicTrajectory, known segment (baseline)", "DynamicKnownSegment"),
    ("DynamicPreview", "DynamicTrajectory::preview(t)", "DynamicKnownSegment"),
    ("DynamicHint", "DynamicTrajectory::preview(t, hint)", "DynamicKnownSegment"),
]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("executable")
    parser.add_argument("--repetitions", type=int, default=7)
    args = parser.parse_args()
    out = subprocess.run(
        [args.executable, "--benchmark_format=json",
         f"--benchmark_repetitions={args.repetitions}",
         "--benchmark_enable_random_interleaving=true"],
        check=True, capture_output=True, text=True).stdout
    times = collections.defaultdict(list)
    for b in json.loads(out)["benchmarks"]:
        if b.get("run_type") == "iteration":
            times[b["run_name"]].append(b["cpu_time"])
    print(f"Load average at the end of the run: {os.getloadavg()[0]:.1f}\n")
    print("| sampling | segments | " + " | ".join(v[1] for v in VARIANTS) + " |")
    print("|---|---:|" + "---:|" * len(VARIANTS))
    for pattern in ("Random", "Monotone"):
        for segments in (25, 10000):
            def best(name):
                return min(times[f"BM_{name}{pattern}/segments:{segments}"])
            cells = []
            for name, _, baseline in VARIANTS:
                t = best(name)
                cells.append(f"{t:.1f} ns ({t / best(baseline):.2f}×)")
            print(f"| {pattern.lower()} | {segments} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
