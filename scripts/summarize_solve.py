#!/usr/bin/env python3
"""Prints a short human summary of a `dyntraj solve` answer.

usage: dyntraj solve examples/data/gates.json | scripts/summarize_solve.py [FILE|-]

Reads the JSON answer from FILE, or standard input for - or no argument. Exit status 2 with one
line on stderr when the input is not a solve answer.
"""
import json
import math
import sys

MINIMIZED = {4: "acceleration", 6: "jerk", 8: "snap"}  # coefficients per axis (2s) -> name


def fail(message):
    print(f"summarize_solve: {message}", file=sys.stderr)
    sys.exit(2)


def load(argv):
    if len(argv) > 2:
        fail("usage: summarize_solve.py [FILE|-]")
    source = argv[1] if len(argv) == 2 else "-"
    try:
        if source == "-":
            return json.load(sys.stdin)
        with open(source, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        fail(f"cannot read a solve answer from {source}: {e}".replace("\n", " "))


def summarize(answer):
    if not isinstance(answer, dict) or answer.get("status") != "ok":
        fail("input is not a successful solve answer (status is not \"ok\")")
    try:
        times = answer["segment_times"]
        coefficients = answer["coefficients"]
        per_axis = len(coefficients[0][0]) if coefficients else 0
        minimized = MINIMIZED.get(per_axis, f"degree {per_axis - 1}")
        shortest, longest = min(times), max(times)
        samples = answer.get("samples", [])
        lines = [
            f"waypoints        {len(times) + 1} ({len(times)} segments, minimum {minimized})",
            f"duration         {answer['duration']:.3f} s (segments {shortest:.3f} to {longest:.3f} s)",
            f"cost             {answer['cost']:.6g}",
            f"max speed        {answer['max_speed']:.3f} m/s",
            f"max acceleration {answer['max_acceleration']:.3f} m/s^2",
            f"solve time       {answer['solve_time_us']:.1f} us",
        ]
        if samples:
            first, last = samples[0]["position"], samples[-1]["position"]
            path = sum(math.dist(a["position"], b["position"]) for a, b in zip(samples, samples[1:]))
            lines.append(f"samples          {len(samples)} from t = {samples[0]['t']:.3f} to {samples[-1]['t']:.3f} s")
            lines.append(f"sampled path     {path:.3f} m, from {fmt(first)} to {fmt(last)}")
        else:
            lines.append("samples          none requested")
    except (KeyError, IndexError, TypeError, ValueError) as e:
        fail(f"input is not a solve answer: missing or malformed {e}")
    print("\n".join(lines))


def fmt(v):
    return "(" + ", ".join(f"{x:.2f}" for x in v) + ")"


if __name__ == "__main__":
    summarize(load(sys.argv))
