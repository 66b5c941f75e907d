#!/usr/bin/env python3
"""Plots the CSV files of examples/02_moving_waypoint.cpp (headless, matplotlib Agg).

Usage: scripts/plot_flight.py [FOLDER]   (default: the current directory)

Writes into FOLDER and prints the paths of:
  references.png  position, velocity and acceleration per axis (3x3) of the flown reference against
                  the flight without the changes; waypoints at their times, a vertical line at each
                  modification and swap, a shaded band over each Gaussian modifier's mu +- 3.5 sigma
  top_view.png    both paths seen from above (x-y) with the waypoints
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend is chosen first)
import numpy as np  # noqa: E402

AXES = "xyz"
ROWS = [("p", "position [m]"), ("v", "velocity [m/s]"), ("a", "acceleration [m/s²]")]
BAND_SIGMAS = 3.5  # the paper's σ = |t_mod − µ|/3.5: the band starts at the modification
OUTCOME_COLORS = {"regenerate": "tab:green", "modifier": "tab:orange", "rejected": "tab:gray"}


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_samples(path):
    """A {column: numpy array} of a numeric CSV file."""
    rows = read_rows(path)
    return {key: np.array([float(r[key]) for r in rows]) for key in rows[0]} if rows else {}


def mark_events(ax, events, modifiers):
    for m in modifiers:
        mu, sigma = float(m["mu"]), float(m["sigma"])
        ax.axvspan(mu - BAND_SIGMAS * sigma, mu + BAND_SIGMAS * sigma, color="tab:orange", alpha=0.15, lw=0)
    for e in events:
        color = OUTCOME_COLORS.get(e["outcome"], "black")
        ax.axvline(float(e["t"]), color=color, lw=0.9, ls="-")
        if e["swap_time"]:
            ax.axvline(float(e["swap_time"]), color="tab:green", lw=0.9, ls=":")


def plot_references(folder, flown, base, waypoints, events, modifiers):
    fig, grid = plt.subplots(3, 3, figsize=(13, 8), sharex=True)
    for row, (prefix, label) in enumerate(ROWS):
        for col, axis in enumerate(AXES):
            ax = grid[row][col]
            key = prefix + axis
            ax.plot(base["t"], base[key], color="0.6", ls="--", lw=1.2, label="without the changes")
            ax.plot(flown["t"], flown[key], color="tab:blue", lw=1.4, label="flown reference")
            if prefix == "p":
                ax.plot([float(w["time"]) for w in waypoints], [float(w[axis]) for w in waypoints], "o",
                        color="tab:red", ms=4, label="waypoints (final)")
            mark_events(ax, events, modifiers)
            ax.grid(alpha=0.3)
        grid[row][0].set_ylabel(label)
    for col, axis in enumerate(AXES):
        grid[0][col].set_title(axis)
        grid[2][col].set_xlabel("t [s]")
    handles, labels = grid[0][0].get_legend_handles_labels()
    handles += [plt.Line2D([], [], color="tab:green"), plt.Line2D([], [], color="tab:green", ls=":"),
                plt.Line2D([], [], color="tab:orange"),
                matplotlib.patches.Patch(color="tab:orange", alpha=0.15)]
    labels += ["moved: regeneration", "swap to the new trajectory", "moved: Gaussian modifier",
               f"modifier µ ± {BAND_SIGMAS}σ"]
    fig.legend(handles, labels, loc="lower center", ncol=4, frameon=False)
    fig.suptitle("A waypoint moved outside and one inside the security zone")
    fig.tight_layout(rect=(0, 0.06, 1, 0.97))
    path = os.path.join(folder, "references.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_top_view(folder, flown, base, waypoints, events):
    fig, ax = plt.subplots(figsize=(9, 6))
    ax.plot(base["px"], base["py"], color="0.6", ls="--", lw=1.2, label="without the changes")
    ax.plot(flown["px"], flown["py"], color="tab:blue", lw=1.4, label="flown reference")
    ax.plot([float(w["x"]) for w in waypoints], [float(w["y"]) for w in waypoints], "o", color="tab:red",
            label="waypoints (final)")
    for w in waypoints:
        ax.annotate(w["id"], (float(w["x"]), float(w["y"])), textcoords="offset points", xytext=(5, 5))
    # Where the vehicle was when each waypoint was moved.
    for e in events:
        i = int(np.argmin(np.abs(flown["t"] - float(e["t"]))))
        color = OUTCOME_COLORS.get(e["outcome"], "black")
        ax.plot(flown["px"][i], flown["py"][i], "x", color=color, ms=9, mew=2,
                label=f"waypoint {e['waypoint']} moved ({e['outcome']})")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")
    ax.set_title("Top view")
    fig.tight_layout()
    path = os.path.join(folder, "top_view.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main():
    folder = sys.argv[1] if len(sys.argv) > 1 else "."
    flown = read_samples(os.path.join(folder, "reference.csv"))
    base = read_samples(os.path.join(folder, "base_only.csv"))
    waypoints = read_rows(os.path.join(folder, "waypoints.csv"))
    events = read_rows(os.path.join(folder, "events.csv"))
    modifiers = read_rows(os.path.join(folder, "modifiers.csv"))
    if not flown or not base:
        sys.exit(f"plot_flight: no samples in {folder}/reference.csv or base_only.csv")
    for path in (plot_references(folder, flown, base, waypoints, events, modifiers),
                 plot_top_view(folder, flown, base, waypoints, events)):
        print(path)


if __name__ == "__main__":
    main()
