#!/usr/bin/env python3
"""A small race sweep (two strategies, three delays, two seeds, one lap) and its success rate
against the planner's delay. usage: race_sweep.py [OUT.png]"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import dyntraj

out = sys.argv[1] if len(sys.argv) > 1 else "race_sweep.png"
delays = [0.0, 0.5, 1.0]
strategies = ["full", "regen-only"]
# executor=None: C++ threads in this process; any concurrent.futures.Executor or a
# dask.distributed.Client spreads the same runs over processes or machines (docs/python.md).
rows = dyntraj.sweep(speeds=[15.0], delays=delays, strategies=strategies, seeds=2, laps=1,
                     gate_speed=0.5)
fig, ax = plt.subplots(figsize=(6, 4))
for strategy in strategies:
    mean = [sum(r["success"] for r in rows if r["strategy"] == strategy and r["delay"] == d)
            / sum(1 for r in rows if r["strategy"] == strategy and r["delay"] == d) for d in delays]
    print(strategy, [round(m, 3) for m in mean])
    ax.plot(delays, mean, "o-", label=strategy)
ax.set(xlabel="added planner delay [s]", ylabel="gates passed (fraction)", ylim=(0, 1.05),
       title="race at 15 m/s, gates sliding at 0.5 m/s")
ax.legend()
fig.tight_layout()
fig.savefig(out, dpi=90)
print(f"wrote {out}")
