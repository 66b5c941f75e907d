#!/usr/bin/env python3
"""What a race and a sweep cost: CPU seconds of `dyntraj race` for every shipped scenario and
strategy (its own limits and delay, plots off), and of each sweep example of docs/cli.md. Prints
the two markdown tables of docs/race.md ("What a race costs") and docs/cli.md ("Examples").

usage: scripts/race_costs.py [PATH/TO/dyntraj]   (default build/release/tools/dyntraj/dyntraj)
CPU time is the children's user + system time (resource.getrusage), so a loaded machine changes it
less than wall time; the wall time is printed beside it.
"""
import json
import os
import platform
import resource
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXE = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "build/release/tools/dyntraj/dyntraj"
STRATEGIES = ["full", "regen-only", "lgm-only", "ideal"]
# The sweep examples of docs/cli.md, as written there (without --out).
SWEEPS = [
    "--sweep --scenario sim/scenarios/slalom.json --gate-speeds 0.3,1 --noises 0,0.1 --speeds 8 --delays 0.5 --strategies full,ideal --seeds 1",
    "--sweep --headings constant,next-gate --speeds 5,10 --delays 0.5 --strategies full --seeds 3 --no-plots",
    "--sweep --modifiers gaussian,bump --gate-speed 0.5 --speeds 10 --delays 0.5 --seeds 2 --no-plots",
]


def cpu_of(args, out):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    p = subprocess.run([str(EXE), "race"] + args + ["--out", str(out)], cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        sys.exit(f"dyntraj race {' '.join(args)} failed: {p.stderr.strip()}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall, p.stdout


def main():
    cpu_name = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")),
                    platform.processor())
    print(f"<!-- {cpu_name}, {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f} at the start -->\n")
    with tempfile.TemporaryDirectory() as tmp:
        print("| scenario | gates × laps | " + " | ".join(f"`{s}` CPU [s]" for s in STRATEGIES) + " |")
        print("|---|---|" + "---|" * len(STRATEGIES))
        for scenario in sorted((ROOT / "sim/scenarios").glob("*.json")):
            doc = json.loads(scenario.read_text())
            gates = len(doc["track"]["gates"])
            laps = doc["track"].get("laps", 3)
            cells = []
            for strategy in STRATEGIES:
                cpu, _, _ = cpu_of(["--scenario", str(scenario.relative_to(ROOT)), "--strategy", strategy,
                                    "--no-plots"], Path(tmp) / f"{scenario.stem}-{strategy}")
                cells.append(f"{cpu:.2f}")
            print(f"| `{scenario.stem}` | {gates} × {laps} | " + " | ".join(cells) + " |")
        print("\n| sweep example | runs | CPU [s] | wall [s] |")
        print("|---|---|---|---|")
        for i, sweep in enumerate(SWEEPS):
            cpu, wall, out = cpu_of(shlex.split(sweep), Path(tmp) / f"sweep{i}")
            runs = json.loads(out)["runs"]
            print(f"| `dyntraj race {sweep}` | {runs} | {cpu:.1f} | {wall:.1f} |")


if __name__ == "__main__":
    main()
