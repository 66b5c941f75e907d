#!/usr/bin/env python3
"""Regenerates the result tables of docs/*.md from the programs that measure them.

usage: scripts/docs_tables.py [--build DIR] [--only TABLE ...] PAGE [PAGE ...]     PAGE: readme | race | benchmarks |
                                                                      accuracy | reliability | all

Every generated table in docs/PAGE.md (README.md for `readme`) sits between two markers,

    <!-- table NAME: scripts/docs_tables.py PAGE -->
    ...
    <!-- end table NAME -->

and this script replaces what is between them with the program's fresh output, preceded by one
line naming the command and the machine (CPU, core count, compiler, load average). Nothing else in
the page changes. The programs come from the Release build tree (default build/release; build it
with scripts/test.sh or `cmake --build --preset release`).
"""

import argparse
import csv
import json
import os
import pathlib
import re
import statistics
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parent.parent


def machine(build: pathlib.Path) -> str:
    cpu = "unknown CPU"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    compiler = "unknown compiler"
    cache = build / "CMakeCache.txt"
    if cache.exists():
        for line in cache.read_text().splitlines():
            if line.startswith("CMAKE_CXX_COMPILER:"):
                path = line.split("=", 1)[1]
                try:
                    compiler = subprocess.run([path, "--version"], capture_output=True,
                                              text=True).stdout.splitlines()[0]
                except (OSError, IndexError):
                    compiler = path
    load = os.getloadavg()[0]
    return f"{cpu}, {os.cpu_count()} cores, {compiler}, load average {load:.1f} at the start"


def run(command, **kwargs) -> str:
    print("docs_tables: running", " ".join(str(c) for c in command), file=sys.stderr)
    return subprocess.run([str(c) for c in command], check=True, capture_output=True, text=True,
                          **kwargs).stdout


def race_sweep(build, gate_speed):
    with tempfile.TemporaryDirectory() as out:
        run([build / "tools/dyntraj/dyntraj", "race", "--sweep", "--modifiers", "gaussian,bump",
             "--gate-speed", gate_speed, "--threads", "2", "--no-plots", "--out", out])
        text = pathlib.Path(out, "results.md").read_text()
    # One level below the page's own "## Gates at …" heading.
    return re.sub(r"^## ", "### ", text, flags=re.M).strip()


def scenario_sweep(build, scenario):
    """A difficulty sweep on one shipped scenario at its own speed limit: the table of where `full`
    holds, then the whole results.md folded."""
    path = ROOT / "sim" / "scenarios" / f"{scenario}.json"
    speed = json.loads(path.read_text()).get("limits", {}).get("velocity", 10)
    with tempfile.TemporaryDirectory() as out:
        run([build / "tools/dyntraj/dyntraj", "race", "--sweep", "--scenario", path, "--speeds",
             speed, "--gate-speeds", "0.3,1", "--noises", "0,0.1", "--seeds", "3", "--threads", "2",
             "--no-plots", "--out", out])
        text = pathlib.Path(out, "results.md").read_text()
    holds = text[text.index("## Where full holds"):].split("\n", 2)[2].strip()
    rest = re.sub(r"^## ", "#### ", text[:text.index("## Where full holds")], flags=re.M).strip()
    return f"{holds}\n\n<details><summary>All tables</summary>\n\n{rest}\n\n</details>"


OBJECTIVE_SWEEP = ["--sweep", "--strategies", "full,lgm-only,ideal", "--seeds", "5", "--threads", "2",
                   "--no-plots"]


def objective_sweep(build):
    """Minimum jerk against minimum snap on the stadium and split-s: success and mean lap time per
    strategy and speed limit, over the delays and seeds of one sweep each."""
    rows = ["| scenario | strategy | v_max | success, jerk | success, snap | mean lap, jerk [s] | "
            "mean lap, snap [s] | snap / jerk |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    for scenario in ["stadium", "split-s"]:
        path = ROOT / "sim" / "scenarios" / f"{scenario}.json"
        cells = {}
        for minimize in ["jerk", "snap"]:
            with tempfile.TemporaryDirectory() as out:
                run([build / "tools/dyntraj/dyntraj", "race", "--scenario", path, "--minimize",
                     minimize, *OBJECTIVE_SWEEP, "--out", out])
                with open(pathlib.Path(out, "results.csv"), newline="") as f:
                    for r in csv.DictReader(f):
                        cell = cells.setdefault((r["strategy"], float(r["speed_limit"])), {})
                        cell.setdefault(minimize, []).append(r)
        for (strategy, speed), cell in sorted(cells.items()):
            success = {m: sum(float(r["success"]) for r in cell[m]) / len(cell[m]) for m in cell}
            lap = {m: statistics.mean([float(r["mean_lap_time"]) for r in cell[m]
                                       if float(r["mean_lap_time"]) > 0] or [float("nan")])
                   for m in cell}
            rows.append(f"| {scenario} | {strategy} | {speed:g} | {100 * success['jerk']:.1f} % | "
                        f"{100 * success['snap']:.1f} % | {lap['jerk']:.2f} | {lap['snap']:.2f} | "
                        f"{lap['snap'] / lap['jerk']:.3f} |")
    return "\n".join(rows)


SCENARIOS = ["climb-and-dive", "split-s", "slalom", "figure-eight"]
HEADING_SWEEP = ["--headings", "constant,velocity,next-gate", "--speeds", "5,10", "--delays", "0.5",
                 "--strategies", "full", "--seeds", "5", "--threads", "2", "--no-plots"]


def heading_sweep(build):
    """The camera-angle table of a heading sweep on the stadium and on climb-and-dive."""
    parts, legend = [], ""
    for scenario in ["stadium", "climb-and-dive"]:
        path = ROOT / "sim" / "scenarios" / f"{scenario}.json"
        with tempfile.TemporaryDirectory() as out:
            run([build / "tools/dyntraj/dyntraj", "race", "--sweep", "--scenario", path,
                 *HEADING_SWEEP, "--out", out])
            text = pathlib.Path(out, "results.md").read_text()
        legend, table = text[text.index("## Heading"):].split("\n", 2)[2].strip().split("\n\n", 1)
        parts.append(f"**{scenario}**\n\n{table}")
    return "\n\n".join([legend, *parts])


def race_tables(build):
    tables = {
        f"race-{name}": (f"dyntraj race --sweep --scenario sim/scenarios/{name}.json --speeds V "
                         "--gate-speeds 0.3,1 --noises 0,0.1 --seeds 3 (V: the file's limit)",
                         lambda name=name: scenario_sweep(build, name))
        for name in SCENARIOS}
    return {**tables,
        "race-heading": ("dyntraj race --sweep --scenario sim/scenarios/S.json "
                         + " ".join(HEADING_SWEEP) + " (S: stadium, climb-and-dive)",
                         lambda: heading_sweep(build)),
        "race-objective": ("dyntraj race --scenario sim/scenarios/S.json --minimize M "
                           + " ".join(OBJECTIVE_SWEEP) + " (S: stadium, split-s; M: jerk, snap)",
                           lambda: objective_sweep(build)),
        "race-gates-0.1": (f"dyntraj race --sweep --modifiers gaussian,bump --gate-speed 0.1",
                           lambda: race_sweep(build, "0.1")),
        "race-gates-0.5": (f"dyntraj race --sweep --modifiers gaussian,bump --gate-speed 0.5",
                           lambda: race_sweep(build, "0.5")),
    }


def after_table(text):
    """From the first Markdown table line on (programs print a heading of their own first)."""
    lines = text.splitlines()
    first = next((i for i, line in enumerate(lines) if line.startswith("|")), 0)
    return "\n".join(lines[first:]).strip()


# The 3-D rows and their 4-D (heading) counterparts, measured in one run.
HEADING_ROWS = ("BM_SolveMinimumSnap(WithYaw)?/(26|1000)$|BM_EvaluateState(WithYaw)?$|"
                "BM_EvaluateIdle(WithHeading)?(/|$)")


def benchmark_tables(build):
    def bench():
        programs = sorted((build / "benchmarks").glob("bench_*"))
        programs = [p for p in programs if p.is_file() and os.access(p, os.X_OK)]
        return run([sys.executable, ROOT / "scripts/bench_table.py", "--repetitions", "3",
                    *programs]).strip()
    return {
        "google-benchmarks": ("scripts/bench_table.py --repetitions 3 build/release/benchmarks/bench_*",
                              bench),
        "allocation-quality": ("build/release/benchmarks/allocation_quality 5",
                               lambda: after_table(run([build / "benchmarks/allocation_quality",
                                                        "5"]))),
        "segment-lookup": ("scripts/segment_lookup_table.py build/release/benchmarks/"
                           "bench_segment_lookup --repetitions 5",
                           lambda: after_table(run([sys.executable,
                                                    ROOT / "scripts/segment_lookup_table.py",
                                                    build / "benchmarks/bench_segment_lookup",
                                                    "--repetitions", "5"]))),
        "heading-cost": (f"scripts/bench_table.py --repetitions 5 --filter '{HEADING_ROWS}' "
                         "build/release/benchmarks/bench_solver "
                         "build/release/benchmarks/bench_dynamic_trajectory",
                         lambda: run([sys.executable, ROOT / "scripts/bench_table.py",
                                      "--repetitions", "5", "--filter", HEADING_ROWS,
                                      build / "benchmarks/bench_solver",
                                      build / "benchmarks/bench_dynamic_trajectory"]).strip()),
        "aggressiveness-curve": ("build/release/benchmarks/aggressiveness_curve 5",
                                 lambda: after_table(run([build / "benchmarks/aggressiveness_curve",
                                                          "5"]))),
        "replan-quality": ("build/release/benchmarks/replan_quality 10 3",
                           lambda: after_table(run([build / "benchmarks/replan_quality", "10",
                                                    "3"]))),
        "rho-curve": ("build/release/benchmarks/rho_curve 14",
                      lambda: run([build / "benchmarks/rho_curve", "14"]).strip()),
        "mav-comparison": ("build/release/benchmarks/mav_comparison",
                           lambda: run([build / "benchmarks/mav_comparison"]).strip()),
    }


def accuracy_tables(build):
    return {
        "robustness-sweep": ("build/release/benchmarks/robustness_sweep",
                             lambda: run([build / "benchmarks/robustness_sweep"]).strip()),
    }


def reliability_tables(build):
    def soak():
        text = run([build / "benchmarks/soak", "--minutes", "10"])
        return text.strip()
    return {"soak": ("build/release/benchmarks/soak --minutes 10", soak)}


def readme_tables(build):
    headline = ("BM_SolveMinimumSnapReusedSolver/26$|BM_EvaluateState$|BM_GenerateTrajectory/26$|"
                "BM_CreateAndEvaluateModifiers/64$|BM_EvaluateIdle|BM_ModifyInsideSecurityZone")

    def bench():
        programs = sorted(p for p in (build / "benchmarks").glob("bench_*")
                          if p.is_file() and os.access(p, os.X_OK))
        return run([sys.executable, ROOT / "scripts/bench_table.py", "--repetitions", "3",
                    "--filter", headline, *programs]).strip()
    return {"headline": (f"scripts/bench_table.py --repetitions 3 --filter '{headline}' "
                         "build/release/benchmarks/bench_*", bench)}


PAGES = {"readme": readme_tables, "race": race_tables, "benchmarks": benchmark_tables, "accuracy": accuracy_tables,
         "reliability": reliability_tables}


def regenerate(page: str, build: pathlib.Path, only=()) -> None:
    path = ROOT / "README.md" if page == "readme" else ROOT / "docs" / f"{page}.md"
    text = path.read_text()
    for name, (command, make) in PAGES[page](build).items():
        if only and name not in only:
            continue
        begin = f"<!-- table {name}: scripts/docs_tables.py {page} -->"
        end = f"<!-- end table {name} -->"
        if begin not in text or end not in text:
            print(f"docs_tables: {path}: no markers for table {name}", file=sys.stderr)
            continue
        header = machine(build)
        body = make()
        block = f"{begin}\n_Command: `{command}`. Machine: {header}._\n\n{body}\n{end}"
        text = re.sub(re.escape(begin) + r".*?" + re.escape(end), lambda _: block, text,
                      flags=re.S)
        path.write_text(text)  # after every table: a later failure keeps the earlier ones
        print(f"docs_tables: {path.relative_to(ROOT)}: table {name} regenerated", file=sys.stderr)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", type=pathlib.Path, default=ROOT / "build/release")
    parser.add_argument("--only", nargs="*", default=[], metavar="TABLE",
                        help="regenerate just these tables (their marker names)")
    parser.add_argument("pages", nargs="+", choices=[*PAGES, "all"])
    args = parser.parse_args()
    pages = list(PAGES) if "all" in args.pages else args.pages
    for page in pages:
        regenerate(page, args.build.resolve(), args.only)
    return 0


if __name__ == "__main__":
    sys.exit(main())
