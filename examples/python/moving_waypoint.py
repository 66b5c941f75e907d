#!/usr/bin/env python3
"""Replays a waypoint that keeps moving while the trajectory is flown (simulated clock, 100 Hz)
and plots position, speed and acceleration against the limits. usage: moving_waypoint.py [OUT.png]"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import dyntraj

out = sys.argv[1] if len(sys.argv) > 1 else "moving_waypoint.png"
limits = dict(velocity=5.0, acceleration=5.0)
dt = dyntraj.DynamicTrajectory(start=dyntraj.State(position=[0, 0, 1]), limits=limits,
                               clock="simulated", computation_time=0.05, modifier="bump")
dt.set_waypoints([dyntraj.Waypoint(position=p) for p in ([5, 0, 1], [10, 4, 1], [15, 0, 2], [20, 0, 2])])

rate, times, states, outcomes = 100.0, [], [], {}
for k in range(int(12 * rate)):
    t = k / rate
    if k % 10 == 0 and t < 4.0:  # 10 Hz: waypoint 2 slides sideways at 0.5 m/s
        r = dt.modify_waypoint(2, [15, 0.5 * t, 2])
        outcomes[r.outcome] = outcomes.get(r.outcome, 0) + 1
    states.append(dt.evaluate(t))
    dt.set_time(t)
    times.append(t)

position = np.array([s.position for s in states])
speed = np.linalg.norm([s.velocity for s in states], axis=1)
accel = np.linalg.norm([s.acceleration for s in states], axis=1)
print(f"moves: {outcomes}; stats: {dt.stats()}")
print(f"peak speed {speed.max():.3f} m/s, peak acceleration {accel.max():.3f} m/s²")

fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
for axis, name in enumerate("xyz"):
    axes[0].plot(times, position[:, axis], label=name)
axes[0].set(ylabel="position [m]", title="a waypoint moving while it is flown")
axes[0].legend()
for ax, values, limit, label in [(axes[1], speed, limits["velocity"], "speed [m/s]"),
                                 (axes[2], accel, limits["acceleration"], "acceleration [m/s²]")]:
    ax.plot(times, values)
    ax.axhline(limit, color="r", ls="--", label="limit")
    ax.set(ylabel=label)
    ax.legend()
for t in dt.swap_times():
    axes[1].axvline(t, color="0.8", lw=0.8)
axes[2].set(xlabel="t [s]")
fig.tight_layout()
fig.savefig(out, dpi=90)
print(f"wrote {out}")
