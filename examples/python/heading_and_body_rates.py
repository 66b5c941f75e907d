#!/usr/bin/env python3
"""Plans a 4-D trajectory (position and heading ψ) through five waypoints, one heading turn across
±180° (170° → −170°, the short way: +20°), under speed, acceleration and yaw-rate limits, and plots
ψ, ψ̇ and the body rates Ω of the flat outputs; also writes the samples as CSV beside the PNG
(t, position, yaw, yaw_rate, body rates). usage: heading_and_body_rates.py [OUT.png]

From the repository root, once configured (`cmake --preset release`), in one command:
    cmake --build --preset release --target dyntraj_python && PYTHONPATH=build/release/python /usr/bin/python3 examples/python/heading_and_body_rates.py /tmp/heading.png
"""
import math
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import dyntraj

out = Path(sys.argv[1] if len(sys.argv) > 1 else "heading_and_body_rates.png")
rest = [0, 0, 0]
deg = math.radians
wps = [dyntraj.Waypoint(position=[0, 0, 1], velocity=rest, acceleration=rest, yaw=deg(90)),
       dyntraj.Waypoint(position=[4, 3, 1.5], yaw=deg(170)),
       dyntraj.Waypoint(position=[8, 2, 2], yaw=deg(-170)),  # across ±180°: +20°, not −340°
       dyntraj.Waypoint(position=[9, -3, 1.5]),  # heading free here
       dyntraj.Waypoint(position=[3, -4, 1], velocity=rest, acceleration=rest, yaw=deg(-45))]
v_max, a_max, yaw_rate_max = 4.0, 6.0, 0.6
res = dyntraj.allocate_times(wps, velocity=v_max, acceleration=a_max, yaw_rate=yaw_rate_max,
                             max_evaluations=200)
traj = res.trajectory
print(f"status {res.status}, duration {res.duration:.3f} s, segment times {np.round(res.segment_times, 3)}")
print(f"exact max yaw rate {res.max_yaw_rate:.3f} rad/s (limit {yaw_rate_max}), "
      f"max yaw acceleration {res.max_yaw_acceleration:.3f} rad/s²")

# Each given yaw is met at its waypoint's time, modulo 2π.
at = np.concatenate([[0.0], np.cumsum(res.segment_times)])
for t, w in zip(at, wps):
    if w.yaw is not None:
        assert abs(math.remainder(traj.evaluate(t).yaw - w.yaw, 2 * math.pi)) <= 1e-9

times = np.linspace(0, traj.duration, 1500)
S = traj.sample(times)
body_rate = np.array([dyntraj.flat_outputs(traj.evaluate(t))["body_rate"] for t in times])
assert np.max(np.abs(S["yaw_rate"])) <= yaw_rate_max * (1 + 1e-9)

csv = out.with_suffix(".csv")
columns = np.column_stack([S["t"], S["position"], S["yaw"], S["yaw_rate"], body_rate])
np.savetxt(csv, columns, delimiter=",", fmt="%.9g",
           header="t,x,y,z,yaw,yaw_rate,body_rate_x,body_rate_y,body_rate_z", comments="")

fig, (path, heading, rates) = plt.subplots(1, 3, figsize=(15, 4.5))
p = S["position"]
path.plot(p[:, 0], p[:, 1], label="trajectory")
step = len(times) // 25  # arrows along the heading
path.quiver(p[::step, 0], p[::step, 1], np.cos(S["yaw"][::step]), np.sin(S["yaw"][::step]),
            width=0.004, scale=25, color="tab:gray", label="heading ψ")
path.plot([w.position[0] for w in wps], [w.position[1] for w in wps], "o", label="waypoints")
path.set(xlabel="x [m]", ylabel="y [m]", title="path and heading", aspect="equal")
path.legend(fontsize=8)
heading.plot(S["t"], np.degrees(S["yaw"]), label="ψ (unwrapped)")
given = [k for k, w in enumerate(wps) if w.yaw is not None]
heading.plot(at[given], [math.degrees(traj.evaluate(at[k]).yaw) for k in given], "o",
             label="waypoint yaw (met mod 360°)")
heading.set(xlabel="t [s]", ylabel="ψ [°]", title="heading: 170° → −170° turns +20°")
heading.legend(fontsize=8)
rates.plot(S["t"], S["yaw_rate"], "k--", label="dψ/dt")
for k, name in enumerate("xyz"):
    rates.plot(S["t"], body_rate[:, k], label=f"Ω_{name}")
rates.axhline(yaw_rate_max, color="r", ls=":", lw=1, label="dψ/dt limit")
rates.axhline(-yaw_rate_max, color="r", ls=":", lw=1)
rates.set(xlabel="t [s]", ylabel="[rad/s]", title="yaw rate and body rates (flat outputs)")
rates.legend(fontsize=8)
fig.tight_layout()
fig.savefig(out, dpi=90)
print(f"wrote {out} and {csv}")
