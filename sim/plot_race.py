#!/usr/bin/env python3
"""PNG plots of `dyntraj race` outputs (matplotlib; Debian: python3-matplotlib).

    plot_race.py run DIR     track_top_view.png, track_side_view.png, references.png from one
                             race's CSV logs (the flown path coloured by speed)
    plot_race.py sweep DIR   success_vs_delay.png, lap_time_vs_delay.png, top_speed.png from a
                             sweep's results.csv (and *_bump.png for the bump modifier's runs)

The figures are built by top_view_figure, side_view_figure, references_figure (from load_run) and
sweep_figures, which return matplotlib Figures without saving them; plot_run and plot_sweep save.
"""
import csv
import json
import math
import os
import sys

from matplotlib import colormaps
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon
from matplotlib.transforms import blended_transform_factory
from mpl_toolkits.axes_grid1 import make_axes_locatable

STRATEGIES = ["full", "regen-only", "lgm-only", "ideal"]
COLOURS = {"full": "tab:blue", "regen-only": "tab:orange", "lgm-only": "tab:green",
           "ideal": "tab:gray"}
# Each strategy its own marker and line style, so lines lying on top of each other stay visible.
STYLES = {"full": dict(marker="o", linestyle="-", markersize=7, linewidth=2.0),
          "regen-only": dict(marker="s", linestyle="--", markersize=6, linewidth=1.4,
                             markerfacecolor="white"),
          "lgm-only": dict(marker="^", linestyle=":", markersize=6, linewidth=1.6,
                           markerfacecolor="white")}
# The vehicle dashed on top of the (wider) reference, so both show where they coincide.
REFERENCE_STYLE = dict(color="tab:blue", linewidth=1.8, linestyle="-")
VEHICLE_STYLE = dict(color="tab:red", linewidth=1.0, linestyle=(0, (4, 2)))
SWAP_COLOUR, MODIFIER_COLOUR = "tab:green", "tab:orange"
SPEED_MAP = "viridis"
DEFAULT_GATE_SIZE = 1.5  # the scenario files' default opening [m]


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_json(path):
    with open(path) as f:
        return json.load(f)


def column(rows, key):
    return [float(r[key]) for r in rows]


# ----------------------------------------------------------------------------------------------
# One race


def load_run(folder):
    """One race's outputs: summary, details, and the CSV logs as lists of rows."""
    def path(name):
        return os.path.join(folder, name)

    run = {"folder": folder,
           "summary": read_json(path("summary.json")),
           "details": read_json(path("details.json")) if os.path.exists(path("details.json"))
           else {},
           "log": read_csv(path("trajectory.csv")),
           "motion": read_csv(path("gate_motion.csv")),
           "gates": read_csv(path("gates.csv")),
           "sends": read_csv(path("sends.csv")),
           "swaps": [float(r["t"]) for r in read_csv(path("swaps.csv"))]}
    run["by_gate"] = {}
    for r in run["motion"]:
        run["by_gate"].setdefault(int(r["gate"]), []).append(r)
    return run


def run_title(run):
    s = run["summary"]
    return (f"{s['scenario']}: {s['strategy']}, speed limit {s['speed_limit']} m/s, delay "
            f"{s['delay']} s, seed {s['seed']}: {s['gates_passed']}/{s['gates_total']} gates, "
            f"top speed {s['max_speed']:.1f} m/s")


def interpolate(ts, values, t):
    """values (sampled at the increasing times ts) linearly interpolated at t, clamped."""
    if t <= ts[0]:
        return values[0]
    if t >= ts[-1]:
        return values[-1]
    lo, hi = 0, len(ts) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if ts[mid] <= t else (lo, mid)
    w = (t - ts[lo]) / (ts[hi] - ts[lo]) if ts[hi] > ts[lo] else 0.0
    return values[lo] + w * (values[hi] - values[lo])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def unit(a):
    n = math.sqrt(dot(a, a))
    return tuple(x / n for x in a) if n > 0 else a


def gate_axes(normal):
    """The opening's axes as sim/track.cpp defines them: lateral = e3 × normal normalised (e1 ×
    normal for a gate facing straight up or down) and up = normal × lateral (e3 when upright)."""
    horizontal = cross((0.0, 0.0, 1.0), normal)
    lateral = unit(horizontal if math.sqrt(dot(horizontal, horizontal)) > 1e-6
                   else cross((1.0, 0.0, 0.0), normal))
    up = (0.0, 0.0, 1.0) if normal[2] == 0.0 else unit(cross(normal, lateral))
    return lateral, up


def gate_normal(row, velocity):
    """A gate's unit normal from its gate_motion.csv row. Without a normal_z column it is rebuilt
    from the unit length, its sign from the vehicle's velocity at the crossing (a gate is crossed
    forwards, along its normal)."""
    nx, ny = float(row["normal_x"]), float(row["normal_y"])
    if row.get("normal_z") not in (None, ""):
        return (nx, ny, float(row["normal_z"]))
    nz = math.sqrt(max(0.0, 1.0 - nx * nx - ny * ny))
    if nz < 1e-6:
        return (nx, ny, 0.0)
    return (nx, ny, -nz if velocity[2] < 0 else nz)


def gate_size(row):
    for key in ("size", "opening"):
        if row.get(key) not in (None, ""):
            return float(row[key])
    return DEFAULT_GATE_SIZE


def speed_line(xs, ys, speed):
    """The path (xs, ys) as segments coloured by speed."""
    points = list(zip(xs, ys))
    lines = LineCollection([[points[i], points[i + 1]] for i in range(len(points) - 1)],
                           cmap=SPEED_MAP, linewidth=2.2, zorder=2)
    lines.set_array(speed[:-1])
    return lines


def speed_colour_bar(fig, ax, lines):
    """A colour bar exactly as tall as the axes (also an axes of fixed aspect)."""
    cax = make_axes_locatable(ax).append_axes("right", size="2.5%", pad=0.12)
    bar = fig.colorbar(lines, cax=cax)
    bar.set_label("vehicle speed [m/s]")
    return bar


def vehicle_handle():
    """A legend entry for the speed-coloured path, in a colour from its colour map."""
    return Line2D([], [], color=colormaps[SPEED_MAP](0.6), linewidth=2.2,
                  label="vehicle (colour: speed)")


def top_view_figure(run):
    """Top view: the gates (openings at t = 0, where moving gates' centres went), the flown path
    coloured by speed, the reference, and the gates missed or not reached."""
    log, gates, by_gate = run["log"], run["gates"], run["by_gate"]
    # The openings seen from above: a line for an upright gate, a square for a face-up one (the
    # same whichever way a tilted gate faces, so the normal's sign is not needed here).
    openings = {}
    for g, rows in by_gate.items():
        lateral, up = gate_axes(gate_normal(rows[0], (0.0, 0.0, 1.0)))
        half = 0.5 * gate_size(rows[0])
        cx, cy = float(rows[0]["x"]), float(rows[0]["y"])
        openings[g] = [(cx + half * (a * lateral[0] + b * up[0]),
                        cy + half * (a * lateral[1] + b * up[1]))
                       for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    # Axes around everything drawn, not thinner than 0.3 : 1 (a straight track would be a
    # sliver), in a figure of the same proportions so the page is not mostly margin.
    xs_all = column(log, "x") + column(run["motion"], "x") + \
        [c[0] for corners in openings.values() for c in corners]
    ys_all = column(log, "y") + column(run["motion"], "y") + \
        [c[1] for corners in openings.values() for c in corners]
    (x0, x1), (y0, y1) = [(min(v) - 1.0, max(v) + 1.0) for v in (xs_all, ys_all)]
    if y1 - y0 < 0.3 * (x1 - x0):
        mid, half = (y0 + y1) / 2, 0.15 * (x1 - x0)
        y0, y1 = mid - half, mid + half
    if x1 - x0 < 0.3 * (y1 - y0):
        mid, half = (x0 + x1) / 2, 0.15 * (y1 - y0)
        x0, x1 = mid - half, mid + half
    fig = Figure(figsize=(11, min(9.2 * (y1 - y0) / (x1 - x0), 9.0) + 1.5))
    ax = fig.add_subplot()
    any_dynamic = False
    for g, rows in sorted(by_gate.items()):
        if rows[0]["dynamic"] == "1":
            any_dynamic = True
            ax.plot(column(rows, "x"), column(rows, "y"), color="tab:purple", linewidth=6,
                    alpha=0.25, solid_capstyle="butt", zorder=1)
        ax.add_patch(Polygon(openings[g], closed=True, facecolor=(0, 0, 0, 0.12),
                             edgecolor="black", linewidth=2.5, joinstyle="round", zorder=4))
    # Labels, one per place: gates above one another (a split-s) share theirs.
    labels = []
    for g, rows in sorted(by_gate.items()):
        gx, gy = float(rows[0]["x"]), float(rows[0]["y"])
        near = [lab for lab in labels if math.hypot(lab[0] - gx, lab[1] - gy) < 0.5]
        if near:
            near[0][2].append(g)
        else:
            labels.append((gx, gy, [g]))
    for gx, gy, ids in labels:
        ax.annotate(", ".join(f"G{g}" for g in ids), (gx, gy), textcoords="offset points",
                    xytext=(7, 7), fontsize=8, zorder=5)
    x, y, speed = column(log, "x"), column(log, "y"), column(log, "speed")
    lines = speed_line(x, y, speed)
    ax.add_collection(lines)
    # The reference on top of the (wider) flown path, thin and dashed so the path shows through.
    ax.plot(column(log, "ref_x"), column(log, "ref_y"), color="0.15", linewidth=0.8,
            linestyle=(0, (4, 3)), zorder=3)
    ax.plot(x[0], y[0], marker="o", markersize=7, markerfacecolor="white", markeredgecolor="black",
            linestyle="none", zorder=5)
    counts = {"miss": 0, "not reached": 0}
    markers = {"miss": "X", "not reached": "s"}
    for r in gates:
        if r["result"] not in counts:
            continue
        counts[r["result"]] += 1
        g = int(r["gate"])
        rows = by_gate[g]
        t_gate = float(r["time"]) if r["result"] == "miss" and r["time"] else 0.0
        gx = interpolate(column(rows, "t"), column(rows, "x"), t_gate)
        gy = interpolate(column(rows, "t"), column(rows, "y"), t_gate)
        ax.plot(gx, gy, marker=markers[r["result"]], color="red", markersize=10,
                markeredgecolor="darkred", linestyle="none", zorder=6)
        if r["result"] == "miss":
            # Where the opening was when missed (a moving gate has slid from its t = 0 place).
            cx, cy = float(rows[0]["x"]), float(rows[0]["y"])
            ax.add_patch(Polygon([(px - cx + gx, py - cy + gy) for px, py in openings[g]],
                                 closed=True, fill=False, edgecolor="red", linewidth=1.5,
                                 zorder=5))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(run_title(run), fontsize=9)
    ax.grid(alpha=0.2)
    speed_colour_bar(fig, ax, lines)
    handles = [vehicle_handle(),
               Line2D([], [], color="0.15", linewidth=0.8, linestyle=(0, (4, 3)),
                      label="reference"),
               Line2D([], [], marker="o", markerfacecolor="white", markeredgecolor="black",
                      linestyle="none", label="start"),
               Patch(facecolor=(0, 0, 0, 0.12), edgecolor="black", linewidth=2,
                     label="gate opening at t = 0 (seen from above)")]
    if any_dynamic:
        handles.append(Line2D([], [], color="tab:purple", linewidth=6, alpha=0.25,
                              label="moving gate's centre during the race"))
    handles.append(Line2D([], [], marker="X", color="red", markeredgecolor="darkred",
                          markersize=9, linestyle="none",
                          label=f"missed gate ({counts['miss']}; red: its opening when missed)"))
    if counts["not reached"]:
        handles.append(Line2D([], [], marker="s", color="red", markeredgecolor="darkred",
                              markersize=8, linestyle="none",
                              label=f"gate not reached ({counts['not reached']})"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=4,
              fontsize=8, frameon=False, borderaxespad=4.2)
    fig.tight_layout()
    return fig


def along_track(log):
    """Horizontal distance flown at every log sample [m]."""
    x, y = column(log, "x"), column(log, "y")
    along = [0.0]
    for i in range(1, len(x)):
        along.append(along[-1] + math.hypot(x[i] - x[i - 1], y[i] - y[i - 1]))
    return along


def gate_outlines(run):
    """Every gate crossing (passed or missed) as the opening's outline in the side view: its four
    corners projected onto the vertical plane through the crossing point spanned by e3 and the
    horizontal direction the gate is flown through (the horizontal part of its normal; for a gate
    facing (nearly) up or down, the vehicle's horizontal direction of flight), placed at the
    horizontal distance flown there. Returns dicts: gate, result, corners [(along, z)]."""
    log = run["log"]
    t = column(log, "t")
    along = along_track(log)
    series = {k: column(log, k) for k in ("x", "y", "z", "vx", "vy", "vz")}
    outlines = []
    for r in run["gates"]:
        if r["result"] not in ("pass", "miss") or not r["time"]:
            continue
        t_gate = float(r["time"])
        p = tuple(interpolate(t, series[k], t_gate) for k in ("x", "y", "z"))
        v = tuple(interpolate(t, series[k], t_gate) for k in ("vx", "vy", "vz"))
        row = run["by_gate"][int(r["gate"])][0]
        normal = gate_normal(row, v)
        lateral, up = gate_axes(normal)
        if math.hypot(normal[0], normal[1]) > 0.1:
            d = unit((normal[0], normal[1], 0.0))
        elif math.hypot(v[0], v[1]) > 1e-6:
            d = unit((v[0], v[1], 0.0))
        else:
            d = (1.0, 0.0, 0.0)
        if d[0] * v[0] + d[1] * v[1] < 0:
            d = (-d[0], -d[1], 0.0)
        # The crossing point's offsets in the opening give the centre at the crossing.
        lat, vert = float(r["lateral"]), float(r["vertical"])
        centre = tuple(p[i] - lat * lateral[i] - vert * up[i] for i in range(3))
        half = 0.5 * gate_size(row)
        s = interpolate(t, along, t_gate)
        corners = []
        for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            corner = tuple(centre[i] + half * (a * lateral[i] + b * up[i]) for i in range(3))
            offset = tuple(corner[i] - p[i] for i in range(3))
            corners.append((s + dot(offset, d), corner[2]))
        outlines.append({"gate": int(r["gate"]), "result": r["result"], "corners": corners})
    return outlines


def side_view_figure(run):
    """Side view: height over the horizontal distance flown, coloured by speed, with every gate
    crossed drawn as its opening seen from the side (gate_outlines) and labelled."""
    log = run["log"]
    fig = Figure(figsize=(11, 4.5))
    ax = fig.add_subplot()
    along, z, speed = along_track(log), column(log, "z"), column(log, "speed")
    lines = speed_line(along, z, speed)
    ax.add_collection(lines)
    hs, zs = list(along), list(z)
    for o in gate_outlines(run):
        colour = "black" if o["result"] == "pass" else "red"
        ax.add_patch(Polygon(o["corners"], closed=True, facecolor=colour, alpha=0.12,
                             edgecolor="none", zorder=3))
        ax.add_patch(Polygon(o["corners"], closed=True, fill=False, edgecolor=colour,
                             linewidth=2.0, joinstyle="round", zorder=4, gid="gate"))
        top = max(c[1] for c in o["corners"])
        centre = sum(c[0] for c in o["corners"]) / 4
        ax.annotate(f"G{o['gate']}", (centre, top), textcoords="offset points", xytext=(0, 3),
                    ha="center", fontsize=7, color=colour, zorder=5)
        hs += [c[0] for c in o["corners"]]
        zs += [c[1] for c in o["corners"]]
    ax.set_xlim(min(hs) - 0.5, max(hs) + 0.5)
    ax.set_ylim(min(zs) - 0.5, max(zs) + 0.8)
    ax.set_xlabel("horizontal distance flown [m]")
    ax.set_ylabel("z [m]")
    ax.grid(alpha=0.2)
    speed_colour_bar(fig, ax, lines)
    handles = [vehicle_handle(),
               Patch(facecolor=(0, 0, 0, 0.12), edgecolor="black", linewidth=2,
                     label="gate passed (opening seen from the side)"),
               Patch(facecolor=(1, 0, 0, 0.12), edgecolor="red", linewidth=2,
                     label="gate missed")]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=3,
              fontsize=8, frameon=False, borderaxespad=4.2)
    title = run_title(run) + "\nside view, heights stretched ×{:.1f}"
    ax.set_title(title.format(1.0), fontsize=9)  # two lines while laying out
    fig.tight_layout()
    # The axes are not to scale (a lap is much longer than it is high): say by how much, since
    # the slant of a tilted gate's outline depends on it.
    fig.draw_without_rendering()
    box = ax.get_window_extent()
    (h0, h1), (z0, z1) = ax.get_xlim(), ax.get_ylim()
    stretch = ((h1 - h0) / box.width) / ((z1 - z0) / box.height)
    ax.set_title(title.format(stretch), fontsize=9)
    return fig


def norm3(rows, keys):
    return [math.sqrt(sum(float(r[k]) ** 2 for k in keys)) for r in rows]


def vehicle_acceleration(log):
    """The vehicle's acceleration per axis from its logged velocity (central differences)."""
    t = column(log, "t")
    out = {}
    for axis in "xyz":
        v = column(log, "v" + axis)
        a = []
        for i in range(len(v)):
            lo, hi = max(i - 1, 0), min(i + 1, len(v) - 1)
            a.append((v[hi] - v[lo]) / (t[hi] - t[lo]) if t[hi] > t[lo] else 0.0)
        out[axis] = a
    return out


def mark_events(ax, swaps, modifiers):
    """Swaps as full-height lines behind the data, modifiers as a light rug along the bottom."""
    for s in swaps:
        ax.axvline(s, color=SWAP_COLOUR, linewidth=1.0, alpha=0.45, zorder=0)
    if modifiers:
        rug = blended_transform_factory(ax.transData, ax.transAxes)
        ax.vlines(modifiers, 0.0, 0.06, transform=rug, color=MODIFIER_COLOUR, linewidth=0.6,
                  alpha=0.6, zorder=1)


def references_figure(run):
    """The reference against the vehicle over time: a timeline of the swaps and modifiers, speed
    and acceleration magnitudes against their limits, then position, velocity and acceleration
    per axis."""
    log, summary, details = run["log"], run["summary"], run["details"]
    t = column(log, "t")
    swaps = run["swaps"]
    modifiers = [float(r["t"]) for r in run["sends"] if r["outcome"] == "modifier"]
    v_max = summary.get("speed_limit")
    a_max = details.get("acceleration_limit", summary.get("acceleration_limit"))
    accel = vehicle_acceleration(log)
    # Every panel over the whole race and every event (the first swap is at t = 0), with a margin
    # so ticks at either end stay clear of the frame.
    t0, t1 = min([t[0]] + swaps + modifiers), max([t[-1]] + swaps + modifiers)
    span = (t0 - 0.01 * (t1 - t0), t1 + 0.01 * (t1 - t0)) if t1 > t0 else (t0 - 1, t0 + 1)

    fig = Figure(figsize=(13, 15))
    grid = fig.add_gridspec(6, 3, height_ratios=[0.5, 1.3, 1.3, 1, 1, 1])
    events = fig.add_subplot(grid[0, :])
    speed_ax = fig.add_subplot(grid[1, :], sharex=events)
    accel_ax = fig.add_subplot(grid[2, :], sharex=events)

    # The timeline: one row of ticks per kind, counted.
    events.eventplot([modifiers, swaps], lineoffsets=[0, 1], linelengths=0.8,
                     colors=[MODIFIER_COLOUR, SWAP_COLOUR], linewidths=[0.8, 1.6])
    events.set_yticks([0, 1], [f"modifiers ({len(modifiers)})", f"swaps ({len(swaps)})"])
    events.set_ylim(-0.6, 1.6)
    events.set_xlim(*span)
    events.tick_params(labelbottom=False)
    events.grid(axis="x", alpha=0.2)
    fig.suptitle(run_title(run) + "\nswap: a regenerated trajectory goes live; modifier: a "
                 "perceived gate move applied to the live trajectory", fontsize=10)

    magnitudes = (
        (speed_ax, norm3(log, ("ref_vx", "ref_vy", "ref_vz")), column(log, "speed"), v_max,
         "v_max", "m/s", "‖v‖ [m/s]"),
        (accel_ax, norm3(log, ("ref_ax", "ref_ay", "ref_az")),
         [math.sqrt(accel["x"][i] ** 2 + accel["y"][i] ** 2 + accel["z"][i] ** 2)
          for i in range(len(t))], a_max, "a_max", "m/s²", "‖a‖ [m/s²]"))
    for ax, ref, vehicle, limit, name, unit_text, label in magnitudes:
        mark_events(ax, swaps, modifiers)
        ax.plot(t, ref, label="reference", zorder=2, **REFERENCE_STYLE)
        ax.plot(t, vehicle, label="vehicle", zorder=3, **VEHICLE_STYLE)
        top = max(ref + vehicle)
        if limit is not None:
            limit = float(limit)
            top = max(top, limit)
            ax.axhline(limit, color="black", linewidth=1.2, linestyle="-.", zorder=4,
                       label=f"{name} = {limit:g} {unit_text}", gid="limit")
            ax.annotate(f"{name} = {limit:g} {unit_text}", (1.0, limit),
                        xycoords=("axes fraction", "data"), xytext=(-4, 3),
                        textcoords="offset points", ha="right", va="bottom", fontsize=8)
        ax.set_ylim(0, 1.12 * top if top > 0 else 1)
        ax.set_ylabel(label)
        ax.grid(alpha=0.2)
    speed_ax.tick_params(labelbottom=False)
    accel_ax.set_xlabel("t [s]  (vehicle acceleration: differences of its logged velocity)")

    # One legend for every panel, above the timeline.
    handles = [Line2D([], [], label="reference", **REFERENCE_STYLE),
               Line2D([], [], label="vehicle", **VEHICLE_STYLE),
               Line2D([], [], color="black", linewidth=1.2, linestyle="-.",
                      label="limit (v_max, a_max)"),
               Line2D([], [], color=SWAP_COLOUR, linewidth=1.6, alpha=0.7,
                      label=f"swap ({len(swaps)})"),
               Line2D([], [], color=MODIFIER_COLOUR, linewidth=0.8,
                      label=f"modifier ({len(modifiers)}; ticks along the bottom)")]
    events.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 1.02), ncol=5,
                  fontsize=8, frameon=False)

    rows = (("position [m]", "ref_", lambda axis: column(log, axis)),
            ("velocity [m/s]", "ref_v", lambda axis: column(log, "v" + axis)),
            ("acceleration [m/s²]", "ref_a", lambda axis: accel[axis]))
    for i, (label, ref_prefix, vehicle_values) in enumerate(rows):
        for j, axis in enumerate("xyz"):
            a = fig.add_subplot(grid[3 + i, j])
            mark_events(a, swaps, modifiers)
            a.plot(t, column(log, ref_prefix + axis), zorder=2, **REFERENCE_STYLE)
            a.plot(t, vehicle_values(axis), zorder=3, **VEHICLE_STYLE)
            a.set_xlim(*span)
            a.grid(alpha=0.2)
            if j == 0:
                a.set_ylabel(label)
            if i == 0:
                a.set_title(axis, fontsize=9)
            if i == 2:
                a.set_xlabel("t [s]")
            else:
                a.tick_params(labelbottom=False)
    fig.tight_layout()
    return fig


def plot_run(folder):
    run = load_run(folder)
    for name, build, dpi in (("track_top_view.png", top_view_figure, 120),
                             ("track_side_view.png", side_view_figure, 120),
                             ("references.png", references_figure, 110)):
        build(run).savefig(os.path.join(folder, name), dpi=dpi)


# ----------------------------------------------------------------------------------------------
# A sweep


def sweep_figures(folder):
    """[(file name, Figure)]: one set of plots per modifier kind; the Gaussian's keep their old
    names, the others get the kind as a suffix (success_vs_delay_bump.png)."""
    all_rows = read_csv(os.path.join(folder, "results.csv"))
    kinds = sorted({r.get("modifier", "gaussian") for r in all_rows})
    figures = []
    for kind in kinds:
        rows = [r for r in all_rows if r.get("modifier", "gaussian") == kind]
        figures += sweep_kind_figures(rows, kind, "" if kind == "gaussian" else "_" + kind)
    return figures


def sweep_kind_figures(rows, kind, suffix):
    speeds = sorted({float(r["speed_limit"]) for r in rows})
    delays = sorted({float(r["delay"]) for r in rows if r["strategy"] != "ideal"}) or [0.0]
    seeds = sorted({r["seed"] for r in rows})
    # Strategies drawn side by side around each delay, a few percent of the delay axis apart.
    shown = [s for s in STRATEGIES if s != "ideal" and any(r["strategy"] == s for r in rows)]
    span = (delays[-1] - delays[0]) or 1.0
    shift = {s: (k - (len(shown) - 1) / 2) * 0.025 * span for k, s in enumerate(shown)}
    figures = []
    for key, name, label in (("success", "success_vs_delay.png", "success (gates passed / total)"),
                             ("mean_lap_time", "lap_time_vs_delay.png", "mean lap time [s]"),
                             ("max_speed", "top_speed.png", "top speed [m/s]")):
        if rows and key not in rows[0]:
            continue
        # A mean lap time of 0 is a run that did not finish its laps: left out.
        valid = (lambda r: float(r[key]) > 0) if key == "mean_lap_time" else (lambda r: True)
        fig = Figure(figsize=(4.2 * len(speeds) + 0.6, 4.4))
        # Success shares its 0–1 axis; lap times and speeds scale with each speed limit.
        axes = fig.subplots(1, len(speeds), sharey=key == "success", squeeze=False)[0]
        for a, v in zip(axes, speeds):
            here = [r for r in rows if float(r["speed_limit"]) == v and valid(r)]
            ideal = [float(r[key]) for r in here if r["strategy"] == "ideal"]
            if ideal:
                lo, hi = min(ideal), max(ideal)
                a.axhspan(lo, hi, color=COLOURS["ideal"], alpha=0.15, linewidth=0, zorder=0,
                          gid="spread")
                a.axhline(sum(ideal) / len(ideal), color=COLOURS["ideal"], linestyle="-.",
                          linewidth=1.4, zorder=1, label="ideal (no delay; band: min–max)")
            for s in shown:
                xs, means, below, above = [], [], [], []
                for d in delays:
                    values = [float(r[key]) for r in here
                              if r["strategy"] == s and float(r["delay"]) == d]
                    if not values:
                        continue
                    m = sum(values) / len(values)
                    xs.append(d + shift[s])
                    means.append(m)
                    below.append(m - min(values))
                    above.append(max(values) - m)
                if xs:
                    a.errorbar(xs, means, yerr=[below, above], color=COLOURS[s], capsize=3,
                               elinewidth=1.0, label=s, zorder=3 if s == "full" else 2,
                               **STYLES[s])
            a.set_title(f"speed limit {v:g} m/s", fontsize=10)
            a.set_xlabel("added delay [s]")
            a.set_xticks(delays)
            a.grid(alpha=0.3)
        if key == "success":
            axes[0].set_ylim(-0.05, 1.08)
        axes[0].set_ylabel(label + "\nmean, bars: min–max over seeds")
        axes[-1].legend(fontsize=8, loc="best")
        n = len(seeds)
        fig.suptitle(f"{label.split(' [')[0]} against the added delay, {kind} modifier: "
                     f"{n} seed{'s' if n != 1 else ''} per point (mean, bars min–max)"
                     + (", unfinished runs left out" if key == "mean_lap_time" else ""),
                     fontsize=10)
        fig.tight_layout()
        figures.append((name.replace(".png", suffix + ".png"), fig))
    return figures


def plot_sweep(folder):
    for name, fig in sweep_figures(folder):
        fig.savefig(os.path.join(folder, name), dpi=110)


def main(argv):
    if len(argv) != 3 or argv[1] not in ("run", "sweep"):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    (plot_run if argv[1] == "run" else plot_sweep)(argv[2])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
