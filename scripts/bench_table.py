#!/usr/bin/env python3
"""Run Google Benchmark executables and print one Markdown table of the results.

Usage: bench_table.py [--repetitions N] [--filter REGEX] [--real-time] EXECUTABLE...

Each executable runs with --benchmark_format=json --benchmark_repetitions=N (default 5). Google
Benchmark makes each repetition the mean over many iterations; the table gives, per benchmark, the
minimum, the mean and the maximum of those N per-repetition means:

- min  is the figure least disturbed by other load (the development machine is shared by several
       concurrent builds), so the "per item" column is derived from it: the best estimate of what
       the code itself costs;
- mean is what a run typically saw;
- max  is the most disturbed repetition. It is not the worst case of a single call (Google
       Benchmark does not record that); a real-time claim needs a latency histogram.

Times are CPU time of the benchmark thread by default (less sensitive to being descheduled on a
busy machine than wall time); --real-time switches to wall-clock time. "per item" is one over
items_per_second, where each benchmark says what an item is (a waypoint, an evaluation, a segment)
in its label.

A line above the table names the machine: CPU model and logical CPU count from /proc/cpuinfo, the
compiler from the CMakeCache.txt of the build tree the executables come from, and the load average
at the start of the run.
"""

import argparse
import json
import os
import pathlib
import re
import statistics
import subprocess
import sys


def cpu_description():
    model, logical = "unknown CPU", 0
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                key, _, value = line.partition(":")
                key = key.strip()
                if key == "model name" and model == "unknown CPU":
                    model = value.strip()
                elif key == "processor":
                    logical += 1
    except OSError:
        pass
    logical = logical or os.cpu_count() or 0
    return f"{model}, {logical} logical CPUs"


def compiler_description(executable):
    """First line of `<CMAKE_CXX_COMPILER> --version` for the build tree holding `executable`."""
    for directory in pathlib.Path(executable).resolve().parents:
        cache = directory / "CMakeCache.txt"
        if not cache.is_file():
            continue
        match = re.search(r"^CMAKE_CXX_COMPILER:\w+=(.+)$", cache.read_text(errors="replace"), re.M)
        build_type = re.search(r"^CMAKE_BUILD_TYPE:\w+=(.*)$", cache.read_text(errors="replace"), re.M)
        if not match:
            break
        try:
            version = subprocess.run([match.group(1), "--version"], capture_output=True, text=True,
                                     check=False).stdout.splitlines()[0]
        except (OSError, IndexError):
            version = match.group(1)
        kind = build_type.group(1) if build_type and build_type.group(1) else "default"
        return f"{version} ({kind} build)"
    return "unknown compiler"


def format_time(nanoseconds):
    if nanoseconds < 1e3:
        return f"{nanoseconds:.1f} ns"
    if nanoseconds < 1e6:
        return f"{nanoseconds / 1e3:.2f} µs"
    if nanoseconds < 1e9:
        return f"{nanoseconds / 1e6:.2f} ms"
    return f"{nanoseconds / 1e9:.2f} s"


UNIT_TO_NS = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}


def run(executable, repetitions, pattern, real_time):
    command = [executable, "--benchmark_format=json", f"--benchmark_repetitions={repetitions}"]
    if pattern:
        command.append(f"--benchmark_filter={pattern}")
    completed = subprocess.run(command, capture_output=True, text=True, check=False)
    if completed.returncode != 0:
        sys.exit(f"{executable} failed with status {completed.returncode}:\n{completed.stderr}")
    report = json.loads(completed.stdout or "{}")  # empty when --filter matches nothing here
    field = "real_time" if real_time else "cpu_time"
    rows = {}  # name → {"times": [...], "per_item": [...], "label": str}, in first-seen order
    for entry in report.get("benchmarks", []):
        if entry.get("run_type", "iteration") != "iteration" or entry.get("error_occurred"):
            continue
        name = entry.get("run_name", entry["name"])
        row = rows.setdefault(name, {"times": [], "per_item": [], "label": entry.get("label", "")})
        row["times"].append(entry[field] * UNIT_TO_NS[entry.get("time_unit", "ns")])
        if entry.get("items_per_second"):
            row["per_item"].append(1e9 / entry["items_per_second"])
    return report.get("context", {}), rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("executables", nargs="+")
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--filter", default="", help="passed as --benchmark_filter")
    parser.add_argument("--real-time", action="store_true", help="wall-clock instead of CPU time")
    args = parser.parse_args()

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = [
        f"Machine: {cpu_description()}; compiler: {compiler_description(args.executables[0])}; "
        f"load average {load:.2f} at start; {args.repetitions} repetitions, "
        f"{'wall-clock' if args.real_time else 'CPU'} time.",
        "",
        "| benchmark | min | mean | max | per item (min) | item |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for executable in args.executables:
        _, rows = run(executable, args.repetitions, args.filter, args.real_time)
        for name, row in rows.items():
            times = row["times"]
            per_item = format_time(min(row["per_item"])) if row["per_item"] else ""
            item = row["label"].removeprefix("item = ")
            lines.append(f"| {name} | {format_time(min(times))} | {format_time(statistics.fmean(times))} | "
                         f"{format_time(max(times))} | {per_item} | {item} |")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
