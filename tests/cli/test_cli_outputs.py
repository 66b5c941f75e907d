#!/usr/bin/env python3
"""Every output of every `dyntraj` command is strict JSON (no NaN, no Infinity, no bare inf), and
every `race` option is range-checked with an error that names the flag (docs/cli.md).

usage: test_cli_outputs.py PATH/TO/dyntraj REPO_ROOT
"""
import json
import math
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

EXE = None
ROOT = None


def refuse_constant(name):
    raise ValueError(f"non-finite number {name} in the output")


def strict_json(text):
    """json.loads that refuses NaN and ±Infinity, and finds every number finite."""
    value = json.loads(text, parse_constant=refuse_constant)

    def walk(v, path):
        if isinstance(v, float) and not math.isfinite(v):
            raise ValueError(f"{path} is not finite")
        if isinstance(v, dict):
            for k, x in v.items():
                walk(x, f"{path}.{k}")
        elif isinstance(v, list):
            for i, x in enumerate(v):
                walk(x, f"{path}[{i}]")
    walk(value, "output")
    return value


def run(args, stdin=b""):
    p = subprocess.run([EXE] + list(args), input=stdin, capture_output=True, timeout=300)
    return p.returncode, p.stdout.decode(), p.stderr.decode()


class StrictOutputs(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.dir = Path(self.tmp.name)

    def tearDown(self):
        self.tmp.cleanup()

    def expect_json_files(self, folder):
        files = sorted(folder.rglob("*.json"))
        self.assertTrue(files, f"no JSON written under {folder}")
        for f in files:
            with self.subTest(file=str(f.relative_to(self.dir))):
                strict_json(f.read_text())

    def test_solve_outputs(self):
        for name in ("gates.json",):
            code, out, err = run(["solve", str(ROOT / "examples" / "data" / name)])
            self.assertEqual(code, 0, err)
            strict_json(out)
        # Edges of the input domain, fixed and allocated times, every objective.
        for minimize in ("acceleration", "jerk", "snap"):
            for payload in (
                {"minimize": minimize, "waypoints": [{"position": [-1e6, 1e6, 0]}, {"position": [1e6, -1e6, 0]}],
                 "segment_times": [1e6], "samples": {"per_segment": 3}},
                {"minimize": minimize, "waypoints": [{"position": [0, 0, 0], "velocity": [0, 0, 0]},
                                                     {"position": [1e6, 0, 0], "velocity": [0, 0, 0]}],
                 "limits": {"velocity": 1e6, "acceleration": 1e-3}, "samples": {"per_segment": 3}},
                {"minimize": minimize, "waypoints": [{"position": [0, 0, 0]}, {"position": [1e-6, 0, 0]}],
                 "segment_times": [1e-3], "samples": {"dt": 1e-4}},
            ):
                code, out, err = run(["solve", "-"], json.dumps(payload).encode())
                self.assertEqual(code, 0, err)
                strict_json(out)

    def test_replay_output(self):
        code, out, err = run(["replay", str(ROOT / "examples" / "data" / "replay.json")])
        self.assertEqual(code, 0, err)
        strict_json(out)

    def test_race_outputs_at_the_edges_of_every_option(self):
        # The largest and smallest value of each range-checked option, one race each (stadium, 1 lap).
        # regen-only where the race would otherwise add thousands of modifiers (a minute of CPU).
        for extra in (["--speed", "100", "--acceleration", "200"],
                      ["--speed", "0.1", "--acceleration", "0.1", "--strategy", "regen-only"],
                      ["--delay", "100", "--computation-time", "100"],
                      ["--gate-speed", "10", "--perception-noise", "10", "--strategy", "regen-only"]):
            out_dir = self.dir / "race" / "_".join(e.strip("-") for e in extra)
            code, out, err = run(["race", "--laps", "1", "--no-plots", "--out", str(out_dir)] + extra)
            self.assertEqual(code, 0, err)
            summary = strict_json(out)
            self.assertIn("speed_limit", summary)
            self.expect_json_files(out_dir)

    def test_sweep_output(self):
        out_dir = self.dir / "sweep"
        code, out, err = run(["race", "--sweep", "--speeds", "5", "--delays", "0", "--strategies", "full",
                              "--seeds", "1", "--laps", "1", "--no-plots", "--out", str(out_dir / 'with "quotes"')])
        self.assertEqual(code, 0, err)
        answer = strict_json(out)
        self.assertEqual(answer["runs"], 1)
        self.assertTrue(Path(answer["results_csv"]).is_file())
        self.expect_json_files(out_dir)


class RaceOptionRanges(unittest.TestCase):
    """Each numeric option out of its range: exit 2, one stderr line naming the flag and the range."""

    RANGES = {
        "--speed": (0.1, 100), "--acceleration": (0.1, 200), "--delay": (0, 100),
        "--computation-time": (1e-6, 100), "--gate-speed": (0, 10), "--threshold": (0, 10),
        "--perception-noise": (0, 10), "--hold-time": (0, 10), "--aggressiveness": (0, 1),
    }

    def expect_flag_error(self, args, flag):
        code, out, err = run(["race", "--no-plots", "--out", "/nonexistent/never-written"] + args)
        self.assertEqual(code, 2, f"{args}: exit {code}")
        self.assertEqual(out, "")
        lines = err.splitlines()
        self.assertEqual(len(lines), 1, err)
        self.assertIn(flag, lines[0])
        return lines[0]

    def test_every_numeric_option_names_its_flag(self):
        for flag, (low, high) in self.RANGES.items():
            for bad in (high * 10 + 1, low - 1, "1e308", "nan", "inf"):
                with self.subTest(flag=flag, value=bad):
                    message = self.expect_flag_error([flag, str(bad)], flag)
                    self.assertNotIn("_", message.split(":")[1] if ":" in message else "",
                                     "the message names the flag, not an internal field")

    def test_list_options_name_their_flag(self):
        for flag, bad in (("--speeds", "5,1e308"), ("--delays", "0,-1"), ("--gate-speeds", "11"),
                          ("--noises", "0,20")):
            with self.subTest(flag=flag):
                self.expect_flag_error(["--sweep", flag, bad], flag)


class Scenarios(unittest.TestCase):
    def test_a_two_gate_track_needs_no_normals(self):
        scenario = {"name": "two", "track": {"start": {"position": [0, 0, 1.2]}, "laps": 1,
                                             "gates": [{"position": [10, 0, 2.0]}, {"position": [20, 5, 3.0]}]}}
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "two.json"
            path.write_text(json.dumps(scenario))
            code, out, err = run(["race", "--scenario", str(path), "--strategy", "ideal", "--no-plots",
                                  "--out", str(Path(tmp) / "out")])
            self.assertEqual(code, 0, err)
            summary = strict_json(out)
            self.assertEqual(summary["gates_total"], 2)
            gates = (Path(tmp) / "out" / "gates.csv").read_text()
            self.assertIn("pass", gates)

    def test_one_place_for_every_gate_is_refused(self):
        scenario = {"track": {"start": {"position": [1, 1, 1]}, "gates": [{"position": [1, 1, 1]}]}}
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "one.json"
            path.write_text(json.dumps(scenario))
            code, out, err = run(["race", "--scenario", str(path), "--no-plots", "--out", str(Path(tmp) / "o")])
            self.assertEqual(code, 2)
            self.assertIn("track.gates[0]", err)


class ReplayIds(unittest.TestCase):
    def test_repeated_ids_in_one_list_are_refused(self):
        payload = {"parameters": {"limits": {"velocity": 5, "acceleration": 5}}, "computation_time": 0.1,
                   "start": {"position": [0, 0, 1]},
                   "events": [{"t": 0, "set_waypoints": [{"id": 1, "position": [5, 0, 1]},
                                                        {"id": 1, "position": [9, 0, 1]}]}],
                   "sample": {"dt": 0.5, "until": 1}}
        code, out, err = run(["replay", "-"], json.dumps(payload).encode())
        self.assertEqual((code, out), (2, ""))
        self.assertIn("events[0].set_waypoints[1].id", err)
        self.assertIn("events[0].set_waypoints[0]", err)


class PositionBox(unittest.TestCase):
    DIVE = [{"position": [0, 0, 1], "velocity": [2, 0, -4]}, {"position": [6, 0, 1]}]

    def solve(self, limits):
        payload = {"minimize": "jerk", "waypoints": self.DIVE,
                   "limits": dict({"velocity": 6, "acceleration": 25}, **limits),
                   "samples": {"per_segment": 3}}
        return run(["solve", "-"], json.dumps(payload).encode())

    def test_solve_keeps_the_floor_and_reports_the_extent(self):
        code, out, err = self.solve({})
        self.assertEqual(code, 0, err)
        self.assertLess(json.loads(out)["min_position"][2], 0.45)  # the dive goes under 0.5 m
        code, out, err = self.solve({"position_min": [None, None, 0.5], "position_max": [None, 1, None]})
        self.assertEqual(code, 0, err)
        answer = strict_json(out)
        self.assertGreaterEqual(answer["min_position"][2], 0.5 - 1e-9)
        self.assertLessEqual(answer["max_position"][1], 1 + 1e-9)
        self.assertEqual(len(answer["max_position"]), 3)

    def test_bad_boxes_name_the_field(self):
        for limits, field in (({"position_min": [0, 1]}, "limits.position_min"),
                              ({"position_max": [None, "x", None]}, "limits.position_max[1]"),
                              ({"position_min": [None, None, 2], "position_max": [None, None, 1]},
                               "position_max[2]"),
                              ({"position_min": [None, None, 1.5]}, "waypoints[0]")):
            with self.subTest(limits=limits):
                code, out, err = self.solve(limits)
                self.assertEqual((code, out), (2, ""), err)
                self.assertIn(field, err)

    def test_replay_keeps_the_floor_and_refuses_a_move_below_it(self):
        payload = {"parameters": {"limits": {"velocity": 5, "acceleration": 8,
                                             "position_min": [None, None, 0.3]}},
                   "computation_time": 0.05, "start": {"position": [0, 0, 1]},
                   "events": [{"t": 0, "set_waypoints": [{"id": 1, "position": [5, 0, 0.4]},
                                                        {"id": 2, "position": [10, 3, 1]}]},
                              {"t": 0.5, "modify": {"id": 2, "position": [10, 3, 0.1]}}],
                   "sample": {"dt": 0.01, "until": 6}}
        code, out, err = run(["replay", "-"], json.dumps(payload).encode())
        self.assertEqual(code, 0, err)
        answer = json.loads(out)
        self.assertGreaterEqual(answer["min_position"][2], 0.3 - 1e-9)
        self.assertGreaterEqual(min(s["position"][2] for s in answer["samples"]), 0.3 - 1e-9)
        self.assertEqual(answer["events"][1]["outcome"], "rejected")
        self.assertIn("position_min[2]", answer["events"][1]["reason"])


if __name__ == "__main__":
    EXE = sys.argv[1]
    ROOT = Path(sys.argv[2])
    unittest.main(argv=sys.argv[:1], verbosity=1)
