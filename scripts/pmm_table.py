#!/usr/bin/env python3
"""dyntraj against the time-optimal point-mass planner (ctu-mrs/pmm_uav_planner) for docs/benchmarks.md.

usage: scripts/pmm_table.py PEER_DIR [--build DIR] [--repetitions N] [--peer-commit SHA]
                            [--json FILE] [--print] [--scenarios]

Configures DIR (default build/pmm) with -DDYNTRAJ_PMM_SOURCE=PEER_DIR, builds
benchmarks/peers/pmm_courses and runs it. Without --scenarios it replaces the table between

    <!-- table pmm: scripts/pmm_table.py PEER_DIR -->
    ...
    <!-- end table pmm -->

in docs/benchmarks.md with the program's output, preceded by one line naming the command, the
peer's commit and the machine (--print: to stdout instead; --json: every course's figures too).
With --scenarios it prints the peer's and dyntraj's durations through the gate centres of every
sim/scenarios/*.json, per lap, and changes nothing.
The peer's commit is `git -C PEER_DIR rev-parse`, or --peer-commit for a copy without .git.
"""

import argparse
import os
import pathlib
import re
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "benchmarks.md"
NAME = "pmm"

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


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("peer", type=pathlib.Path, help="pmm_uav_planner checkout (its src/ and include/)")
    parser.add_argument("--build", type=pathlib.Path, default=ROOT / "build" / "pmm")
    parser.add_argument("--repetitions", type=int, default=5)
    parser.add_argument("--peer-commit", default="")
    parser.add_argument("--json", type=pathlib.Path, help="also write every course's figures here")
    parser.add_argument("--print", action="store_true", help="print the table, leave the page alone")
    parser.add_argument("--scenarios", action="store_true", help="lap durations of sim/scenarios/*.json")
    args = parser.parse_args()
    peer = args.peer.resolve()
    if not (peer / "src" / "pmm_mg_trajectory3d.cpp").exists():
        sys.exit(f"pmm_table: {peer} is not a pmm_uav_planner checkout (no src/pmm_mg_trajectory3d.cpp)")
    build_dir = args.build.resolve()
    exe = build(peer, build_dir)
    commit = peer_commit(peer, args.peer_commit)
    where = machine(build_dir)

    if args.scenarios:
        command = [exe, "--repetitions", str(args.repetitions)]
        for scenario in sorted((ROOT / "sim" / "scenarios").glob("*.json")):
            command += ["--scenario", scenario]
        out = subprocess.run([str(c) for c in command], check=True, capture_output=True, text=True,
                             cwd=ROOT).stdout
        print(f"_Command: `scripts/pmm_table.py PEER_DIR --scenarios` (pmm_uav_planner at {commit}). "
              f"Machine: {where}._\n")
        print(out.strip())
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
    text = PAGE.read_text()
    pattern = re.compile(rf"(<!-- table {NAME}: [^\n]*-->\n)(.*?)(<!-- end table {NAME} -->)", re.S)
    if not pattern.search(text):
        sys.exit(f"pmm_table: no '<!-- table {NAME}: ... -->' ... '<!-- end table {NAME} -->' in {PAGE}")
    PAGE.write_text(pattern.sub(lambda m: m.group(1) + block + "\n" + m.group(3), text, count=1))
    print(f"pmm_table: rewrote the {NAME} table of {PAGE.relative_to(ROOT)}", file=sys.stderr)


if __name__ == "__main__":
    main()
