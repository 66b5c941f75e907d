#!/usr/bin/env python3
"""The command-line program and its documentation agree: every key the `solve` and `replay` parsers
accept, and every `race` option, appears in docs/cli.md; `--help` of the program and of each
subcommand prints usage on stdout, exits 0 and names docs/cli.md.

The accepted keys are asked of the program itself, not copied here: an unknown key placed in each
object of a valid input makes the parser refuse it with the list of keys it allows there.

usage: test_cli_docs.py PATH/TO/dyntraj REPO_ROOT
"""
import copy
import json
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

EXE = None
ROOT = None
PROBE = "zz_not_a_key"

SOLVE = {
    "minimize": "snap",
    "waypoints": [{"id": 0, "position": [0, 0, 1], "velocity": [0, 0, 0]},
                  {"id": 1, "position": [4, 2, 1]}],
    "limits": {"velocity": 5.0, "acceleration": 8.0},
    "samples": {"per_segment": 3},
}
REPLAY = {
    "parameters": {"minimize": "snap", "limits": {"velocity": 5, "acceleration": 5}},
    "computation_time": 0.2,
    "start": {"position": [0, 0, 1]},
    "events": [
        {"t": 0.0, "set_waypoints": [{"id": 1, "position": [5, 0, 1]}, {"id": 2, "position": [9, 3, 1]}]},
        {"t": 0.5, "modify": {"id": 2, "position": [9, 3.5, 1]}},
        {"t": 0.6, "remove": {"id": 2}},
    ],
    "sample": {"dt": 0.5, "until": 1.0},
}
SCENARIO = {
    "name": "probe",
    "track": {"start": {"position": [0, 0, 1]}, "finish": {"position": [0, 0, 1]}, "laps": 1,
              "gates": [{"position": [5, 0, 1], "size": 1.5,
                         "motion": {"axis": [0, 1, 0], "amplitude": 1, "speed": 0.2}}]},
    "vehicle": {"mass": 1}, "limits": {"velocity": 5}, "perception": {"rate": 30},
    "computation": {"delay": 0.1}, "heading": {"policy": "constant", "yaw": 0},
}
# Every object of the inputs above, as a path of keys and indices.
SOLVE_OBJECTS = [(), ("waypoints", 0), ("limits",), ("samples",)]
REPLAY_OBJECTS = [(), ("parameters",), ("parameters", "limits"), ("start",), ("events", 0),
                  ("events", 0, "set_waypoints", 0), ("events", 1, "modify"), ("events", 2, "remove"),
                  ("sample",)]
SCENARIO_OBJECTS = [(), ("track",), ("track", "start"), ("track", "finish"), ("track", "gates", 0),
                    ("track", "gates", 0, "motion"), ("vehicle",), ("limits",), ("perception",),
                    ("computation",), ("heading",)]


def run(args, stdin=b""):
    p = subprocess.run([EXE] + list(args), input=stdin, capture_output=True, timeout=120)
    return p.returncode, p.stdout.decode(), p.stderr.decode()


def allowed_keys(command, document, path):
    """The keys the parser allows in the object at `path`, from its refusal of a probe key."""
    probe = copy.deepcopy(document)
    target = probe
    for step in path:
        target = target[step]
    target[PROBE] = 1
    if command == "race":  # a scenario file, loaded before anything runs
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            json.dump(probe, f)
        code, out, err = run(["race", "--scenario", f.name, "--no-plots", "--out", f.name + ".out"])
        Path(f.name).unlink()
    else:
        code, out, err = run([command, "-"], json.dumps(probe).encode())
    if code != 2:
        raise AssertionError(f"{command}: a probe key at {path} was not refused (exit {code})")
    match = re.search(r"\(allowed: ([^)]*)\)", err)
    if not match or PROBE not in err:
        raise AssertionError(f"{command}: refusal of the probe key at {path} lists no keys: {err!r}")
    return [key.strip() for key in match.group(1).split(",")]


def docs_text():
    return (ROOT / "docs" / "cli.md").read_text()


def section(text, heading):
    start = text.index(heading)
    end = text.find("\n## ", start + len(heading))
    return text[start:end if end >= 0 else len(text)]


class DocumentedKeys(unittest.TestCase):
    def check(self, command, document, paths):
        doc = section(docs_text(), f"## `dyntraj {command}`")
        seen = set()
        for path in paths:
            for key in allowed_keys(command, document, path):
                seen.add(key)
                self.assertTrue(f"`{key}" in doc.replace(".", "`"),
                                f"{command}: key {key!r} (allowed at {path}) is not in docs/cli.md")
        return seen

    def test_every_solve_key_is_documented(self):
        seen = self.check("solve", SOLVE, SOLVE_OBJECTS)
        # The probe reached every level: the keys of each object are among what was seen.
        self.assertTrue({"waypoints", "per_segment", "jerk", "velocity"} <= seen, seen)

    def test_every_replay_key_is_documented(self):
        seen = self.check("replay", REPLAY, REPLAY_OBJECTS)
        self.assertTrue({"parameters", "n_smooth", "set_waypoints", "until", "remove"} <= seen, seen)

    def test_every_scenario_key_is_documented(self):
        seen = self.check("race", SCENARIO, SCENARIO_OBJECTS)
        self.assertTrue({"gates", "amplitude", "thrust_to_weight", "latency", "delay"} <= seen, seen)

    def test_every_race_option_is_documented(self):
        code, out, err = run(["race", "--help"])
        self.assertEqual(code, 0, err)
        options = set(re.findall(r"--[a-z][a-z-]*", out))
        self.assertGreater(len(options), 10, out)
        doc = section(docs_text(), "## `dyntraj race`")
        for option in options:
            self.assertTrue(re.search(r"`" + re.escape(option) + r"[ `,]", doc),
                            f"race option {option} is not in docs/cli.md")

    def test_an_undocumented_option_is_refused(self):
        code, out, err = run(["race", "--" + PROBE.replace("_", "-")])
        self.assertEqual(code, 2)
        self.assertEqual(out, "")
        self.assertEqual(len(err.strip().splitlines()), 1, err)


class ShippedExamples(unittest.TestCase):
    """The example inputs the README and docs/cli.md run are valid and answer ok."""

    def test_example_inputs_run(self):
        for command, name in (("solve", "gates.json"), ("replay", "replay.json")):
            code, out, err = run([command, str(ROOT / "examples" / "data" / name)])
            self.assertEqual(code, 0, f"{command} {name}: {err}")
            self.assertEqual(json.loads(out)["status"], "ok")


class ScenarioCommandLine(unittest.TestCase):
    """Every command-line option overrides the scenario file, in whatever order they are given."""

    def test_options_override_the_file(self):
        scenario = str(ROOT / "sim" / "scenarios" / "split-s.json")
        with tempfile.TemporaryDirectory() as out:
            for args in (["--scenario", scenario, "--speed", "6", "--laps", "1"],
                         ["--speed", "6", "--laps=1", "--scenario=" + scenario]):
                code, text, err = run(["race", *args, "--no-plots", "--out", out])
                self.assertEqual(code, 0, err)
                summary = json.loads(text.strip().splitlines()[-1])
                self.assertEqual(summary["scenario"], "split-s")
                self.assertEqual(summary["speed_limit"], 6)
                self.assertLessEqual(len(summary["lap_times"]), 1)
                self.assertEqual(summary["gates_total"], 5)  # one lap of five gates
                self.assertEqual(summary["delay"], 0.5)      # from the file

    def test_the_heading_option_overrides_the_file_and_reports_the_camera(self):
        with tempfile.TemporaryDirectory() as out:
            scenario = Path(out) / "heading.json"
            scenario.write_text(json.dumps({
                "track": {"start": {"position": [0, 0, 2]}, "laps": 1,
                          "gates": [{"position": [8, 0, 2], "normal": [1, 0, 0]},
                                    {"position": [8, 10, 2], "normal": [-1, 0, 0]}]},
                "limits": {"velocity": 4}, "heading": {"policy": "velocity"}}))
            angles = {}
            for args in ([], ["--heading", "next-gate"], ["--heading=constant"]):
                code, text, err = run(["race", "--scenario", str(scenario), *args, "--no-plots",
                                       "--out", out])
                self.assertEqual(code, 0, err)
                summary = json.loads(text.strip().splitlines()[-1])
                angles[summary["heading"]] = summary["worst_camera_angle_deg"]
                self.assertGreaterEqual(summary["mean_camera_angle_deg"], 0)
            self.assertEqual(set(angles), {"velocity", "next-gate", "constant"})
            self.assertGreater(angles["constant"], 90)  # the way back is flown facing away
            self.assertLess(angles["next-gate"], angles["constant"] / 2)

    def test_the_minimize_option_sets_the_planner_objective(self):
        with tempfile.TemporaryDirectory() as out:
            reported = {}
            for args in ([], ["--minimize", "snap"], ["--minimize=acceleration"]):
                code, text, err = run(["race", "--laps", "1", *args, "--no-plots", "--out", out])
                self.assertEqual(code, 0, err)
                summary = json.loads(text.strip().splitlines()[-1])
                reported[tuple(args)] = (summary["minimize"], summary["time_elapsed"])
            self.assertEqual([m for m, _ in reported.values()], ["jerk", "snap", "acceleration"])
            # Another objective is another reference: the flights differ.
            self.assertEqual(len({t for _, t in reported.values()}), 3, reported)
            code, text, err = run(["race", "--minimize", "crackle", "--no-plots", "--out", out])
            self.assertEqual((code, text), (2, ""))
            self.assertEqual(len(err.strip().splitlines()), 1, err)
            self.assertIn("--minimize", err)
            self.assertIn("crackle", err)

    def test_the_aggressiveness_option_sets_the_planner_and_is_reported(self):
        with tempfile.TemporaryDirectory() as out:
            reported = {}
            for a in ("0", "1"):
                code, text, err = run(["race", "--laps", "1", "--minimize", "snap",
                                       "--aggressiveness", a, "--no-plots", "--out", out])
                self.assertEqual(code, 0, err)
                summary = json.loads(text.strip().splitlines()[-1])
                reported[a] = (summary["aggressiveness"], summary["time_elapsed"])
            self.assertEqual([r[0] for r in reported.values()], [0, 1])
            # As fast as the limits allow: the lap is shorter than at the default trade-off.
            self.assertLess(reported["1"][1], reported["0"][1], reported)
            for bad in ("1.5", "-0.1", "fast"):
                code, text, err = run(["race", "--aggressiveness", bad, "--no-plots", "--out", out])
                self.assertEqual((code, text), (2, ""), bad)
                self.assertEqual(len(err.strip().splitlines()), 1, err)
                self.assertIn("aggressiveness", err)

    def test_a_bad_heading_is_one_line_naming_the_option_or_key(self):
        out_dir = tempfile.mkdtemp()
        self.addCleanup(shutil.rmtree, out_dir, True)
        code, out, err = run(["race", "--heading", "sideways", "--no-plots", "--out", out_dir])
        self.assertEqual((code, out), (2, ""))
        self.assertEqual(len(err.strip().splitlines()), 1, err)
        self.assertIn("--heading", err)
        self.assertIn("sideways", err)
        code, out, err = run(["race", "--sweep", "--headings", "constant,up", "--no-plots", "--out",
                              out_dir])
        self.assertEqual(code, 2)
        self.assertIn("--headings", err)
        with tempfile.NamedTemporaryFile("w", suffix=".json") as f:
            json.dump({"track": {"gates": [{"position": [5, 0, 2]}]}, "heading": {"policy": "up"}}, f)
            f.flush()
            code, out, err = run(["race", "--scenario", f.name, "--no-plots", "--out", out_dir])
        self.assertEqual(code, 2)
        self.assertEqual(len(err.strip().splitlines()), 1, err)
        self.assertIn("heading.policy", err)

    def test_a_bad_scenario_is_one_line_naming_the_file_and_key(self):
        with tempfile.NamedTemporaryFile("w", suffix=".json") as f:
            json.dump({"track": {"gates": [{"position": [1, 2]}]}}, f)
            f.flush()
            code, out, err = run(["race", "--scenario", f.name, "--no-plots"])
        self.assertEqual(code, 2)
        self.assertEqual(out, "")
        self.assertEqual(len(err.strip().splitlines()), 1, err)
        self.assertIn(f.name, err)
        self.assertIn("track.gates[0].position", err)


class Help(unittest.TestCase):
    def test_help_goes_to_stdout_exits_0_and_names_the_docs(self):
        for args in (["--help"], ["-h"], ["solve", "--help"], ["replay", "--help"], ["race", "--help"],
                     ["race", "-h"]):
            code, out, err = run(args)
            self.assertEqual(code, 0, f"{args}: {err}")
            self.assertIn("usage", out, args)
            self.assertIn("docs/cli.md", out, args)
            self.assertEqual(err, "", args)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    EXE, ROOT = sys.argv[1], Path(sys.argv[2])
    unittest.main(argv=[sys.argv[0]] + sys.argv[3:])
