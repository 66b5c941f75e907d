#!/usr/bin/env python3
"""PNG plots of `dyntraj race` outputs (matplotlib; Debian: python3-matplotlib).

    plot_race.py run DIR     track_top_view.png, track_side_view.png, references.png from one
                             race's CSV logs (the flown path coloured by speed)
    plot_race.py sweep DIR   success_vs_delay.png, lap_time_vs_delay.png, top_speed.png from a
                             sweep's results.csv (and *_bump.png for the bump modifier's runs)
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

STRATEGIES = ["full", "regen-only", "lgm-only", "ideal"]
COLOURS = {"full": "tab:blue", "regen-only": "tab:orange", "lgm-only": "tab:green",
           "ideal": "tab:gray"}


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def column(rows, key):
    return [float(r[key]) for r in rows]


def plot_run(folder):
    summary = json.load(open(os.path.join(folder, "summary.json")))
    log = read_csv(os.path.join(folder, "trajectory.csv"))
    motion = read_csv(os.path.join(folder, "gate_motion.csv"))
    gates = read_csv(os.path.join(folder, "gates.csv"))
    sends = read_csv(os.path.join(folder, "sends.csv"))
    swaps = [float(r["t"]) for r in read_csv(os.path.join(folder, "swaps.csv"))]
    title = (f"{summary['strategy']}, speed limit {summary['speed_limit']} m/s, delay "
             f"{summary['delay']} s, seed {summary['seed']}: {summary['gates_passed']}/"
             f"{summary['gates_total']} gates, top speed {summary['max_speed']:.1f} m/s")

    # Top view: gates (their sliding range and the opening at the start), flown path by speed.
    fig, ax = plt.subplots(figsize=(11, 6.5))
    by_gate = {}
    for r in motion:
        by_gate.setdefault(int(r["gate"]), []).append(r)
    for g, rows in sorted(by_gate.items()):
        xs, ys = column(rows, "x"), column(rows, "y")
        nx, ny = float(rows[0]["normal_x"]), float(rows[0]["normal_y"])
        lx, ly = -ny, nx  # lateral = e3 × normal
        dynamic = rows[0]["dynamic"] == "1"
        if dynamic:
            ax.plot(xs, ys, color="tab:purple", linewidth=5, alpha=0.25, solid_capstyle="butt")
        half = 0.75
        ax.plot([xs[0] - half * lx, xs[0] + half * lx], [ys[0] - half * ly, ys[0] + half * ly],
                color="black", linewidth=2.5)
        ax.annotate(f"G{g}{' (moving)' if dynamic else ''}", (xs[0], ys[0]),
                    textcoords="offset points", xytext=(8, 8), fontsize=8)
    x, y = column(log, "x"), column(log, "y")
    speed = column(log, "speed")
    ax.plot(column(log, "ref_x"), column(log, "ref_y"), color="0.6", linewidth=0.8,
            linestyle="--", label="reference")
    points = list(zip(x, y))
    segments = [[points[i], points[i + 1]] for i in range(len(points) - 1)]
    lines = LineCollection(segments, cmap="viridis", linewidth=1.6)
    lines.set_array(speed[:-1])
    ax.add_collection(lines)
    fig.colorbar(lines, ax=ax, label="speed [m/s]")
    for outcome, marker, colour in (("miss", "x", "red"), ("not reached", "s", "red")):
        for r in gates:
            if r["result"] != outcome:
                continue
            gate_rows = by_gate[int(r["gate"])]
            ax.plot(float(gate_rows[0]["x"]), float(gate_rows[0]["y"]), marker=marker,
                    color=colour, markersize=9)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "track_top_view.png"), dpi=120)
    plt.close(fig)

    # Side view: height over the horizontal distance flown, gates as their vertical opening.
    fig, ax = plt.subplots(figsize=(11, 4))
    z = column(log, "z")
    along = [0.0]
    for i in range(1, len(x)):
        along.append(along[-1] + ((x[i] - x[i - 1]) ** 2 + (y[i] - y[i - 1]) ** 2) ** 0.5)
    points = list(zip(along, z))
    lines = LineCollection([[points[i], points[i + 1]] for i in range(len(points) - 1)],
                           cmap="viridis", linewidth=1.6)
    lines.set_array(speed[:-1])
    ax.add_collection(lines)
    fig.colorbar(lines, ax=ax, label="speed [m/s]")
    for r in gates:
        if r["time"] in ("", "0") and r["result"] == "not reached":
            continue
        t_gate = float(r["time"])
        k = min(range(len(log)), key=lambda i: abs(float(log[i]["t"]) - t_gate))
        colour = "black" if r["result"] == "pass" else "red"
        ax.plot([along[k], along[k]], [z[k] - float(r["vertical"]) - 0.75,
                                       z[k] - float(r["vertical"]) + 0.75], color=colour,
                linewidth=2.5)
    ax.set_xlim(0, along[-1] if along[-1] > 0 else 1)
    ax.set_ylim(min(z) - 1, max(z) + 1)
    ax.set_xlabel("horizontal distance flown [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(title + " (gates: black passed, red missed)", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "track_side_view.png"), dpi=120)
    plt.close(fig)

    # Per-axis references with modifier and swap moments.
    t = column(log, "t")
    modifiers = [float(r["t"]) for r in sends if r["outcome"] == "modifier"]
    fig, axes = plt.subplots(3, 3, figsize=(13, 8), sharex=True)
    rows = (("position [m]", "ref_", "", ""), ("velocity [m/s]", "ref_v", "v", ""),
            ("acceleration [m/s²]", "ref_a", None, ""))
    for i, (label, ref_prefix, vehicle_prefix, _) in enumerate(rows):
        for j, axis in enumerate("xyz"):
            a = axes[i][j]
            a.plot(t, column(log, ref_prefix + axis), color="tab:blue", linewidth=1,
                   label="reference")
            if vehicle_prefix is not None:
                a.plot(t, column(log, vehicle_prefix + axis), color="tab:red", linewidth=0.7,
                       alpha=0.7, label="vehicle")
            for m in modifiers:
                a.axvline(m, color="tab:orange", linewidth=0.5, alpha=0.5)
            for s in swaps:
                a.axvline(s, color="tab:green", linewidth=0.3, alpha=0.3)
            if j == 0:
                a.set_ylabel(label)
            if i == 0:
                a.set_title(axis)
            if i == 2:
                a.set_xlabel("t [s]")
    axes[0][0].plot([], [], color="tab:orange", label=f"modifier ({len(modifiers)})")
    axes[0][0].plot([], [], color="tab:green", label=f"swap ({len(swaps)})")
    axes[0][0].legend(fontsize=7, loc="best")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "references.png"), dpi=110)
    plt.close(fig)


def plot_sweep(folder):
    # One set of plots per modifier kind; the Gaussian's keep their old names.
    all_rows = read_csv(os.path.join(folder, "results.csv"))
    kinds = sorted({r.get("modifier", "gaussian") for r in all_rows})
    for kind in kinds:
        rows = [r for r in all_rows if r.get("modifier", "gaussian") == kind]
        plot_sweep_kind(folder, rows, "" if kind == "gaussian" else "_" + kind)


def plot_sweep_kind(folder, rows, suffix):
    speeds = sorted({float(r["speed_limit"]) for r in rows})
    delays = sorted({float(r["delay"]) for r in rows if r["strategy"] != "ideal"}) or [0.0]

    def mean(values):
        return sum(values) / len(values) if values else float("nan")

    for key, name, label in (("success", "success_vs_delay.png", "success (gates passed / total)"),
                             ("mean_lap_time", "lap_time_vs_delay.png", "mean lap time [s]"),
                             ("max_speed", "top_speed.png", "top speed [m/s]")):
        if rows and key not in rows[0]:
            continue
        fig, axes = plt.subplots(1, len(speeds), figsize=(4 * len(speeds), 3.8), sharey=True,
                                 squeeze=False)
        for a, v in zip(axes[0], speeds):
            for s in STRATEGIES:
                if s == "ideal":
                    values = [float(r[key]) for r in rows
                              if r["strategy"] == s and float(r["speed_limit"]) == v and
                              float(r[key]) > 0]
                    if values:
                        a.axhline(mean(values), color=COLOURS[s], linestyle="--", label=s)
                    continue
                ys = [mean([float(r[key]) for r in rows if r["strategy"] == s and
                            float(r["speed_limit"]) == v and float(r["delay"]) == d and
                            (key != "mean_lap_time" or float(r[key]) > 0)])
                      for d in delays]
                if any(y == y for y in ys):
                    a.plot(delays, ys, marker="o", color=COLOURS[s], label=s)
            a.set_title(f"speed limit {v:g} m/s")
            a.set_xlabel("added delay [s]")
            a.grid(alpha=0.3)
        axes[0][0].set_ylabel(label)
        axes[0][-1].legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(folder, name.replace(".png", suffix + ".png")), dpi=110)
        plt.close(fig)


def main(argv):
    if len(argv) != 3 or argv[1] not in ("run", "sweep"):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    (plot_run if argv[1] == "run" else plot_sweep)(argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
