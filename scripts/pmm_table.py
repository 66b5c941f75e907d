#!/usr/bin/env python3
"""dyntraj against the time-optimal point-mass planner (ctu-mrs/pmm_uav_planner) for docs/benchmarks.md.

usage: scripts/pmm_table.py PEER_DIR [--build DIR] [--repetitions N] [--peer-commit SHA]
                            [--json FILE] [--print] [--scenarios [--dyntraj EXE]]

Configures DIR (default build/pmm) with -DDYNTRAJ_PMM_SOURCE=PEER_DIR, builds
benchmarks/peers/pmm_courses and runs it. Without --scenarios it replaces the table between

    <!-- table pmm: scripts/pmm_table.py PEER_DIR -->
    ...
    <!-- end table pmm -->

in docs/benchmarks.md with the program's output, preceded by one line naming the command, the
peer's commit and the machine (--print: to stdout instead; --json: every course's figures too).
With --scenarios it replaces docs/race.md's laps table instead: per sim/scenarios/*.json, the
peer's lap through the gate centres at the vehicle's full thrust and at the race planner's, beside
the laps `dyntraj race --strategy ideal` flies with the gates static (EXE: the dyntraj program,
default build/release/tools/dyntraj/dyntraj).
The peer's commit is `git -C PEER_DIR rev-parse`, or --peer-commit for a copy without .git.
"""

import argparse
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "benchmarks.md"
NAME = "pmm"
RACE_PAGE = ROOT / "docs" / "race.md"
THRUST_HEADROOM = 0.2  # sim/race.hpp kThrustHeadroom: the race plans with (1 - it) x the thrust

sys.path.insert(0, str(ROOT / "scripts"))
from docs_tables import machine  # noqa: E402  (the machine line every table carries)




def peer_commit(peer: pathlib.Path, given: str) -> str:
    if given:
        return given[:7]
    p = subprocess.run(["git", "-C", str(peer), "rev-parse", "--short", "HEAD"], capture_output=True,
                       text=True)
    return p.stdout.strip() if p.returncode == 0 else "unknown commit"


def build(peer: pathlib.Path, directory: pathlib.Path) -> pathlib.Path:
    configure = ["cmake", "-S", ROOT, "-B", directory, "-DCMAKE_BUILD_TYPE=Release",
                 f"-DDYNTRAJ_PMM_SOURCE={peer}"]
    if not (directory / "CMakeCache.txt").exists():  # a fresh tree: only what the program needs
        configure += ["-DDYNTRAJ_BUILD_TESTS=OFF", "-DDYNTRAJ_BUILD_EXAMPLES=OFF", "-DDYNTRAJ_PYTHON=OFF",
                      "-DDYNTRAJ_BUILD_SIM=OFF", "-DDYNTRAJ_BUILD_TOOLS=OFF"]
    for command in (configure, ["cmake", "--build", directory, "--target", "pmm_courses", "-j",
                                str(max(1, (os.cpu_count() or 2) // 2))]):
        print("pmm_table: running", " ".join(str(c) for c in command), file=sys.stderr)
        subprocess.run([str(c) for c in command], check=True, stdout=subprocess.DEVNULL)
    return directory / "benchmarks" / "pmm_courses"



def rewrite(page: pathlib.Path, name: str, block: str) -> None:
    """Replaces the block between <!-- table NAME: ... --> and <!-- end table NAME --> of page."""
    text = page.read_text()
    pattern = re.compile(rf"(<!-- table {name}: [^\n]*-->\n)(.*?)(<!-- end table {name} -->)", re.S)
    if not pattern.search(text):
        sys.exit(f"pmm_table: no '<!-- table {name}: ... -->' ... '<!-- end table {name} -->' in {page}")
    page.write_text(pattern.sub(lambda m: m.group(1) + block + "\n" + m.group(3), text, count=1))
    print(f"pmm_table: rewrote the {name} table of {page.relative_to(ROOT)}", file=sys.stderr)


def peer_laps(exe, scenario, fraction, repetitions):
    """The peer's per-lap times [s] through the scenario's gate centres at fraction × its thrust."""
    out = subprocess.run([str(exe), "--repetitions", str(repetitions), "--scenario", str(scenario),
                          "--thrust-fraction", str(fraction)],
                         check=True, capture_output=True, text=True, cwd=ROOT).stdout
    for line in out.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 6 and cells[3].startswith("peer"):
            return [float(x) for x in cells[5].split(",")]
    sys.exit(f"pmm_table: no peer row for {scenario}:\n{out}")


def ideal_laps(dyntraj, scenario):
    """Lap times [s] and gates passed of the race's ideal strategy, gates static, no noise."""
    with tempfile.TemporaryDirectory() as folder:
        subprocess.run([str(dyntraj), "race", "--scenario", str(scenario), "--strategy", "ideal",
                        "--gate-speed", "0", "--perception-noise", "0", "--no-plots", "--out", folder],
                       check=True, capture_output=True, text=True, cwd=ROOT)
        summary = json.loads((pathlib.Path(folder) / "summary.json").read_text())
    return summary["lap_times"], summary["gates_passed"], summary["gates_total"]


def lap_table(exe, args, commit, where) -> str:
    rows = ["| scenario | gates × laps | peer, full thrust [s/lap] | peer, planner's thrust [s/lap] "
            "| ideal [s/lap] | ideal / peer (planner's thrust) | gates passed |",
            "|---|---|---:|---:|---:|---:|---:|"]
    for scenario in sorted((ROOT / "sim" / "scenarios").glob("*.json")):
        track = json.loads(scenario.read_text())["track"]
        full = peer_laps(exe, scenario, 1.0, args.repetitions)
        planned = peer_laps(exe, scenario, 1.0 - THRUST_HEADROOM, args.repetitions)
        laps, passed, total = ideal_laps(args.dyntraj, scenario)
        mean = lambda x: sum(x) / len(x)
        rows.append(f"| `{scenario.stem}` | {len(track['gates'])} × {track.get('laps', 3)} "
                    f"| {mean(full):.2f} | {mean(planned):.2f} | {mean(laps):.2f} "
                    f"| {mean(laps) / mean(planned):.2f} | {passed}/{total} |")
    return (f"_Command: `scripts/pmm_table.py PEER_DIR --scenarios` (pmm_uav_planner at {commit}). "
            f"Machine: {where}._\n\n" + "\n".join(rows))

def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("peer", type=pathlib.Path, help="pmm_uav_planner checkout (its src/ and include/)")
    parser.add_argument("--build", type=pathlib.Path, default=ROOT / "build" / "pmm")
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--peer-commit", default="")
    parser.add_argument("--json", type=pathlib.Path, help="also write every course's figures here")
    parser.add_argument("--print", action="store_true", help="print the table, leave the page alone")
    parser.add_argument("--scenarios", action="store_true",
                        help="lap times of sim/scenarios/*.json: the peer beside the race's ideal "
                             "(rewrites docs/race.md's laps table)")
    parser.add_argument("--dyntraj", type=pathlib.Path,
                        default=ROOT / "build" / "release" / "tools" / "dyntraj" / "dyntraj",
                        help="the dyntraj program that flies the races (--scenarios)")
    args = parser.parse_args()
    peer = args.peer.resolve()
    if not (peer / "src" / "pmm_mg_trajectory3d.cpp").exists():
        sys.exit(f"pmm_table: {peer} is not a pmm_uav_planner checkout (no src/pmm_mg_trajectory3d.cpp)")
    build_dir = args.build.resolve()
    exe = build(peer, build_dir)
    commit = peer_commit(peer, args.peer_commit)
    where = machine(build_dir)

    if args.scenarios:
        block = lap_table(exe, args, commit, where)
        if args.print:
            print(block)
            return
        rewrite(RACE_PAGE, "laps", block)
        return

    command = [exe, "--repetitions", str(args.repetitions)]
    if args.json:
        command += ["--output", args.json.resolve()]
    out = subprocess.run([str(c) for c in command], check=True, capture_output=True, text=True,
                         cwd=ROOT).stdout
    invocation = "scripts/pmm_table.py PEER_DIR" + (
        f" --repetitions {args.repetitions}" if args.repetitions != 5 else "")
    block = (f"_Command: `{invocation}` (pmm_uav_planner at {commit}). Machine: {where}._\n\n"
             + out.strip())
    if args.print:
        print(block)
        return
    rewrite(PAGE, NAME, block)


if __name__ == "__main__":
    main()
