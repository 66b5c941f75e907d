#!/usr/bin/env python3
"""Plans a minimum-snap trajectory through five waypoints under speed and acceleration limits and
plots the path and its speed. usage: plan_and_plot.py [OUT.png]"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import dyntraj

out = sys.argv[1] if len(sys.argv) > 1 else "plan_and_plot.png"
rest = [0, 0, 0]
wps = [dyntraj.Waypoint(position=[0, 0, 1], velocity=rest, acceleration=rest),
       dyntraj.Waypoint(position=[4, 2, 1.5]),
       dyntraj.Waypoint(position=[8, 0, 2]),
       dyntraj.Waypoint(position=[6, -4, 1.5]),
       dyntraj.Waypoint(position=[0, -2, 1], velocity=rest, acceleration=rest)]
v_max, a_max = 4.0, 6.0
res = dyntraj.allocate_times(wps, velocity=v_max, acceleration=a_max)
traj = res.trajectory
print(f"status {res.status}, duration {res.duration:.3f} s, segment times {np.round(res.segment_times, 3)}")
print(f"exact max speed {res.max_speed:.3f} m/s (limit {v_max}), "
      f"max acceleration {res.max_acceleration:.3f} m/s² (limit {a_max})")

S = traj.sample(np.linspace(0, traj.duration, 2000))
speed = np.linalg.norm(S["velocity"], axis=1)
assert speed.max() <= v_max * (1 + 1e-9)

fig, (top, side) = plt.subplots(1, 2, figsize=(11, 4.5))
top.plot(S["position"][:, 0], S["position"][:, 1], label="trajectory")
top.plot([w.position[0] for w in wps], [w.position[1] for w in wps], "o", label="waypoints")
top.set(xlabel="x [m]", ylabel="y [m]", title="minimum snap, allocated times", aspect="equal")
top.legend()
side.plot(S["t"], speed, label="‖v‖")
side.axhline(v_max, color="r", ls="--", label="v_max")
side.set(xlabel="t [s]", ylabel="speed [m/s]", title="speed against the limit")
side.legend()
fig.tight_layout()
fig.savefig(out, dpi=90)
print(f"wrote {out}")
