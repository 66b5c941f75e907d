#!/usr/bin/env python3
"""The perception sweep of docs/race.md: does `full` beat both `regen-only` and `lgm-only` once
the racer starts from a wrong map and sees gates only through its camera?

usage: scripts/race_perception.py [--build DIR] [--scenarios A,B] [--seeds N] [--laps N]
                                  [--map-errors M,M] [--delays D,D] [--speed-factors F,F]
                                  [--threads N] [--out DIR] [--plots DIR]

For every scenario (default stadium, split-s, figure-eight) and camera (`all`: every gate seen
from anywhere; `camera`: the field of view, range and minimum distance below, heading next-gate
so that it looks where it flies) one `dyntraj race --sweep` runs the strategies over map errors,
delays, speed limits (the scenario's limit times each factor) and seeds, with a Kalman estimator
per gate. It writes OUT/race-perception.csv (every run), OUT/race-perception.md (every cell), one
PNG per scenario into PLOTS (success and lap time against the map error), and prints the
summary table docs/race.md carries: per cell the mean success and lap time / ideal of each
strategy, **bold** where `full` passes at least 95 % while both others pass fewer, or flies laps
at least 5 % faster than `lgm-only` at equal success.
"""

import argparse
import csv
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
STRATEGIES = ["full", "regen-only", "lgm-only", "ideal"]
# The camera of the `camera` rows: a racing drone's forward camera.
CAMERA = {"field_of_view": 90.0, "range": 15.0, "min_distance": 1.0}
NOISE = 0.1  # [m] σ of each observation
DROPOUT = 0.1


def sweep(build, scenario, camera, args):
    path = ROOT / "sim" / "scenarios" / f"{scenario}.json"
    limit = json.loads(path.read_text()).get("limits", {}).get("velocity", 10)
    speeds = ",".join(f"{limit * float(f):g}" for f in args.speed_factors.split(","))
    command = [build / "tools/dyntraj/dyntraj", "race", "--sweep", "--scenario", path,
               "--speeds", speeds, "--delays", args.delays, "--map-errors", args.map_errors,
               "--perception-noise", NOISE, "--dropout", DROPOUT, "--estimator", "kalman",
               "--seeds", args.seeds, "--laps", args.laps, "--threads", args.threads,
               "--no-plots"]
    if camera == "camera":
        command += ["--field-of-view", CAMERA["field_of_view"], "--range", CAMERA["range"],
                    "--min-detection-distance", CAMERA["min_distance"], "--heading", "next-gate"]
    with tempfile.TemporaryDirectory() as out:
        print("race_perception:", " ".join(str(c) for c in command), file=sys.stderr)
        subprocess.run([str(c) for c in command + ["--out", out]], check=True,
                       stdout=subprocess.DEVNULL)
        with open(pathlib.Path(out, "results.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
    for r in rows:
        r["camera"] = camera
    return rows


def cells(rows):
    """(scenario, camera, map error, speed, delay) → strategy → rows; `ideal` (run with no delay)
    joins every delay of its speed."""
    out = {}
    for r in rows:
        delays = sorted({x["delay"] for x in rows if x["strategy"] != "ideal"}) \
            if r["strategy"] == "ideal" else [r["delay"]]
        for d in delays:
            key = (r["scenario"], r["camera"], float(r["map_error"]), float(r["speed_limit"]),
                   float(d))
            out.setdefault(key, {}).setdefault(r["strategy"], []).append(r)
    return out


def summary(runs):
    success = statistics.mean(float(r["success"]) for r in runs)
    ratios = [float(r["lap_time_vs_ideal"]) for r in runs if float(r["lap_time_vs_ideal"]) > 0]
    crashes = sum(int(r["crashed"]) for r in runs)
    over = max(max(float(r["speed_overshoot"]), float(r["acceleration_overshoot"])) for r in runs)
    return {"success": success, "lap": statistics.mean(ratios) if ratios else float("nan"),
            "crashes": crashes, "over": over}


def discriminates(s):
    """`full` ≥ 95 % with both others below it, or ≥ 5 % faster laps than lgm-only at equal
    success."""
    if not all(k in s for k in ("full", "regen-only", "lgm-only")):
        return False
    full, regen, lgm = s["full"], s["regen-only"], s["lgm-only"]
    holds = full["success"] >= 0.95 and regen["success"] < full["success"] and \
        lgm["success"] < full["success"]
    faster = full["success"] >= lgm["success"] and full["lap"] <= 0.95 * lgm["lap"]
    return holds or faster


def cell_text(x):
    lap = "–" if x["lap"] != x["lap"] else f"{x['lap']:.3f}"
    crash = f", {x['crashes']} crashed" if x["crashes"] else ""
    return f"{100 * x['success']:.1f} % / {lap}{crash}"


def table(cell_map, only_discriminating=False):
    lines = ["| scenario | camera | map error | speed limit | delay | full | regen-only | "
             "lgm-only | ideal |", "|---|---|---|---|---|---|---|---|---|"]
    for key in sorted(cell_map):
        s = {k: summary(v) for k, v in cell_map[key].items()}
        bold = discriminates(s)
        if only_discriminating and not bold:
            continue
        scenario, camera, map_error, speed, delay = key
        texts = [cell_text(s[k]) if k in s else "–" for k in STRATEGIES]
        if bold:
            texts[0] = f"**{texts[0]}**"
        lines.append(f"| {scenario} | {camera} | {map_error:g} m | {speed:g} m/s | {delay:g} s | "
                     + " | ".join(texts) + " |")
    return "\n".join(lines)


def plot(cell_map, scenario, path):
    from matplotlib.figure import Figure
    figure = Figure(figsize=(10, 4), layout="constrained")
    success_axes, lap_axes = figure.subplots(1, 2)
    styles = {"full": "o-", "regen-only": "s--", "lgm-only": "^-.", "ideal": "x:"}
    colours = {"full": "tab:blue", "regen-only": "tab:orange", "lgm-only": "tab:green",
               "ideal": "tab:gray"}
    for camera in ("all", "camera"):
        for strategy in STRATEGIES:
            points = {}
            for key, by in cell_map.items():
                if key[0] != scenario or key[1] != camera or strategy not in by:
                    continue
                points.setdefault(key[2], []).extend(by[strategy])
            if not points:
                continue
            errors = sorted(points)
            s = [summary(points[e]) for e in errors]
            label = f"{strategy} ({camera})"
            alpha = 1.0 if camera == "camera" else 0.4  # faint: every gate seen
            style = dict(color=colours[strategy], alpha=alpha, label=label)
            success_axes.plot(errors, [100 * x["success"] for x in s], styles[strategy], **style)
            lap_axes.plot(errors, [x["lap"] for x in s], styles[strategy], **style)
    success_axes.set(xlabel="map error σ [m]", ylabel="gates passed [%]",
                     title=f"{scenario}: success (mean over delays, speeds, seeds)")
    lap_axes.set(xlabel="map error σ [m]", ylabel="lap time / ideal",
                 title=f"{scenario}: lap time against ideal")
    lap_axes.legend(fontsize=7, ncol=2)
    figure.savefig(path, dpi=90)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build", default=str(ROOT / "build" / "release"))
    parser.add_argument("--scenarios", default="stadium,split-s,figure-eight")
    parser.add_argument("--seeds", default="2")
    parser.add_argument("--laps", default="2")
    parser.add_argument("--map-errors", default="0,0.5,1.5")
    parser.add_argument("--delays", default="0,0.5,1")
    parser.add_argument("--speed-factors", default="0.7,1")
    parser.add_argument("--threads", default=str(os.cpu_count() or 1))
    parser.add_argument("--out", default=str(ROOT / "docs" / "results"))
    parser.add_argument("--plots", default=str(ROOT / "docs" / "images"))
    args = parser.parse_args()
    build = pathlib.Path(args.build)
    rows = []
    for scenario in args.scenarios.split(","):
        for camera in ("all", "camera"):
            rows += sweep(build, scenario, camera, args)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "race-perception.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        writer.writeheader()
        writer.writerows(rows)
    cell_map = cells(rows)
    (out / "race-perception.md").write_text(
        "# Perception sweep: every cell\n\n"
        "Generated by `scripts/race_perception.py` (docs/race.md, \"Perception\"). Each cell: mean "
        "success / mean lap time against `ideal` over the seeds; `camera`: field of view "
        f"{CAMERA['field_of_view']:g}°, range {CAMERA['range']:g} m, nothing closer than "
        f"{CAMERA['min_distance']:g} m; every run: noise {NOISE:g} m, dropout {DROPOUT:g}, "
        "Kalman estimator.\n\n" + table(cell_map) + "\n")
    plots = pathlib.Path(args.plots)
    plots.mkdir(parents=True, exist_ok=True)
    for scenario in args.scenarios.split(","):
        plot(cell_map, scenario, plots / f"race-perception-{scenario}.png")
    print(table(cell_map, only_discriminating=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
