#!/usr/bin/env python3
"""Tests of `dyntraj solve` and `dyntraj replay` through the real binary: the command-line contract in docs/cli.md,
kept inside the repository so a clean clone can run them (ctest -L cli).

usage: test_cli.py PATH/TO/dyntraj REPO_ROOT
"""
import copy
import json
import math
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

EXE = None
ROOT = None

BASE = {
    "minimize": "snap",
    "waypoints": [
        {"id": 0, "position": [0, 0, 1], "velocity": [0, 0, 0], "acceleration": [0, 0, 0], "jerk": [0, 0, 0]},
        {"id": 1, "position": [4, 2, 1]},
        {"id": 2, "position": [8, 0, 2], "velocity": [0, 0, 0]},
    ],
    "segment_times": [2.0, 1.5],
    "samples": {"per_segment": 11},
}
LIMITS = {"velocity": 5.0, "acceleration": 8.0}
KEYS = ["status", "allocation_status", "allocation_message", "evaluations", "segment_times", "duration", "cost", "max_speed", "max_acceleration",
        "max_yaw_rate", "max_yaw_acceleration", "min_thrust", "max_thrust", "max_body_rate",
        "min_position", "max_position", "coefficients", "yaw_coefficients", "samples",
        "solve_time_us"]
SAMPLE_KEYS = ["t", "segment", "position", "velocity", "acceleration", "jerk", "snap"]
SAMPLE_YAW_KEYS = ["yaw", "yaw_rate", "yaw_acceleration"]
REPLAY_KEYS = ["status", "samples", "events", "waypoint_times", "log", "min_position", "max_position"]
REPLAY_SAMPLE_KEYS = ["t", "position", "velocity", "acceleration", "jerk"] + SAMPLE_YAW_KEYS
# 170° then −170°: the short way is +20°, not −340°.
YAW_1, YAW_2 = math.radians(170.0), math.radians(-170.0)
REPLAY = {
    "parameters": {"limits": {"velocity": 5.0, "acceleration": 5.0}},
    "computation_time": 0.05,
    "start": {"position": [0, 0, 1]},
    "events": [
        {"t": 0.0, "set_waypoints": [{"id": 1, "position": [5, 0, 1], "yaw": YAW_1},
                                     {"id": 2, "position": [10, 3, 1], "yaw": YAW_2, "yaw_rate": 0.0}]},
        {"t": 1.0, "append": {"id": 3, "position": [15, 0, 1], "yaw": 0.0}},
    ],
    "sample": {"dt": 0.5, "until": 4.0},
}


def changed(base, changes):
    """A copy of `base` with top-level keys replaced; a value of None removes the key."""
    p = copy.deepcopy(base)
    for key, value in changes.items():
        if value is None:
            p.pop(key, None)
        else:
            p[key] = value
    return p


def problem(**changes):
    """BASE with top-level keys replaced (changed)."""
    return changed(BASE, changes)


def run(args, stdin=b""):
    p = subprocess.run([EXE] + args, input=stdin, capture_output=True, timeout=120)
    return p.returncode, p.stdout.decode(), p.stderr.decode()


def run_text(text):
    return run(["solve", "-"], text.encode())


def solve(payload, args=("solve", "-")):
    return run(list(args), json.dumps(payload).encode())


class BadInput(unittest.TestCase):
    """Every bad input: exit status 2, nothing on stdout, one stderr line naming the field."""

    def expect_error(self, result, *fields):
        code, out, err = result
        self.assertEqual(code, 2, f"exit {code}, stderr {err!r}")
        self.assertEqual(out, "", "nothing may be printed on stdout on failure")
        lines = err.splitlines()
        self.assertEqual(len(lines), 1, f"stderr must be exactly one line, got {err!r}")
        for field in fields:
            self.assertIn(field, lines[0])

    def test_vehicle_limits_against_gravity_name_the_field(self):
        limits = {"velocity": 5, "acceleration": 8}
        self.expect_error(solve(problem(segment_times=None, limits={**limits, "thrust_min": 10.0})),
                          "limits.thrust_min")
        self.expect_error(solve(problem(segment_times=None, limits={**limits, "thrust_max": 9.0})),
                          "limits.thrust_max")
        self.expect_error(solve(problem(limits={**limits, "body_rate": -1.0})), "limits.body_rate")

    def test_one_waypoint(self):
        self.expect_error(solve(problem(waypoints=[{"position": [0, 0, 0]}], segment_times=[])), "waypoints")

    def test_negative_time(self):
        self.expect_error(solve(problem(segment_times=[2.0, -1.0])), "segment_times[1]")

    def test_zero_time(self):
        self.expect_error(solve(problem(segment_times=[0.0, 1.5])), "segment_times[0]")

    def test_wrong_count_of_times(self):
        self.expect_error(solve(problem(segment_times=[2.0])), "segment_times")
        self.expect_error(solve(problem(segment_times=[2.0, 1.0, 1.0])), "segment_times")

    def test_two_component_position(self):
        p = problem(waypoints=[{"position": [0, 0]}, {"position": [1, 1, 1]}], segment_times=[1.0])
        self.expect_error(solve(p), "waypoints[0].position", "3 numbers")

    def test_position_not_an_array(self):
        p = problem(waypoints=[{"position": 1}, {"position": [1, 1, 1]}], segment_times=[1.0])
        self.expect_error(solve(p), "waypoints[0].position")

    def test_missing_position(self):
        p = problem(waypoints=[{"position": [0, 0, 0]}, {"id": 4}], segment_times=[1.0])
        self.expect_error(solve(p), "waypoints[1].position")

    def test_string_in_place_of_number(self):
        self.expect_error(solve(problem(segment_times=["two", 1.5])), "segment_times[0]", "number")
        p = problem()
        p["waypoints"][1]["position"][2] = "1"
        self.expect_error(solve(p), "waypoints[1].position[2]")
        p = problem(segment_times=None, limits=dict(LIMITS, velocity="fast"))
        self.expect_error(solve(p), "limits.velocity")

    def test_wrong_container_type(self):
        self.expect_error(solve(problem(waypoints={"position": [0, 0, 0]})), "waypoints")
        self.expect_error(solve(problem(segment_times=2.0)), "segment_times")
        self.expect_error(solve([1, 2, 3]), "input")

    def test_unknown_key(self):
        self.expect_error(solve(problem(segmenttimes=[1, 1])), "segmenttimes")
        p = problem()
        p["waypoints"][1]["velocty"] = [0, 0, 0]
        self.expect_error(solve(p), "waypoints[1].velocty")
        self.expect_error(solve(problem(samples={"step": 0.1})), "samples.step")
        self.expect_error(solve(problem(limits={"velocity": 1, "acceleration": 1, "snap": 1})), "limits.snap")

    def test_duplicate_key(self):
        text = ('{"waypoints": [{"position": [0, 0, 0]}, {"position": [1, 1, 1], "position": [2, 2, 2]}],'
                ' "segment_times": [1]}')
        self.expect_error(run_text(text), "waypoints[1].position")

    def test_snap_fixed_while_minimising_snap(self):
        p = problem(waypoints=[{"position": [0, 0, 0], "snap": [0, 0, 0]}, {"position": [1, 1, 1]}],
                    segment_times=[1.0])
        self.expect_error(solve(p), "waypoints[0].snap")

    def test_jerk_fixed_while_minimising_jerk(self):
        p = problem(minimize="jerk", waypoints=[{"position": [0, 0, 0], "jerk": [0, 0, 0]},
                                                {"position": [1, 1, 1]}], segment_times=[1.0])
        self.expect_error(solve(p), "waypoints[0].jerk")

    def test_acceleration_fixed_while_minimising_acceleration(self):
        p = problem(minimize="acceleration", waypoints=[{"position": [0, 0, 0], "acceleration": [0, 0, 0]},
                                                        {"position": [1, 1, 1]}], segment_times=[1.0])
        self.expect_error(solve(p), "waypoints[0].acceleration")

    def test_neither_times_nor_limits(self):
        self.expect_error(solve(problem(segment_times=None, limits=None)), "segment_times", "limits")

    def test_start_speed_above_the_limit_is_infeasible(self):
        p = problem(segment_times=None, limits=LIMITS)
        p["waypoints"][0]["velocity"] = [9, 0, 0]
        self.expect_error(solve(p), "limits", "waypoints[0].velocity")

    def test_bad_limits(self):
        self.expect_error(solve(problem(limits={"velocity": -1, "acceleration": 8})), "limits.velocity")
        self.expect_error(solve(problem(limits={"velocity": 5, "acceleration": 0})), "limits.acceleration")
        self.expect_error(solve(problem(limits={"velocity": 5})), "limits.acceleration")
        self.expect_error(solve(problem(limits={"velocity": 5, "acceleration": 8, "jerk": 0})), "limits.jerk")

    def test_bad_minimize(self):
        self.expect_error(solve(problem(minimize="crackle")), "minimize")
        self.expect_error(solve(problem(minimize=4)), "minimize")

    def test_bad_id(self):
        p = problem()
        p["waypoints"][1]["id"] = 1.5
        self.expect_error(solve(p), "waypoints[1].id")
        p["waypoints"][1]["id"] = "one"
        self.expect_error(solve(p), "waypoints[1].id")

    def test_malformed_json(self):
        self.expect_error(run_text("{not json"), "JSON")
        self.expect_error(run_text(""), "JSON")
        self.expect_error(run_text('{"waypoints": [1, 2,'), "JSON")

    def test_non_finite_numbers(self):
        for token in ("NaN", "Infinity", "-Infinity", "1e400"):
            text = json.dumps(problem()).replace('"segment_times": [2.0', '"segment_times": [' + token)
            self.expect_error(run_text(text), "input")

    def test_bad_samples(self):
        self.expect_error(solve(problem(samples={"per_segment": 1})), "samples.per_segment")
        self.expect_error(solve(problem(samples={"per_segment": 2.5})), "samples.per_segment")
        self.expect_error(solve(problem(samples={"dt": 0})), "samples.dt")
        self.expect_error(solve(problem(samples={"dt": -0.1})), "samples.dt")
        self.expect_error(solve(problem(samples={"times": [0.1, 9.0]})), "samples.times[1]")
        self.expect_error(solve(problem(samples={"times": [-0.5]})), "samples.times[0]")
        self.expect_error(solve(problem(samples={"times": [0.1, "x"]})), "samples.times[1]")
        self.expect_error(solve(problem(samples={})), "samples")
        self.expect_error(solve(problem(samples={"dt": 0.1, "per_segment": 3})), "samples")

    def test_absurd_sample_counts(self):
        self.expect_error(solve(problem(samples={"per_segment": 10**9})), "samples.per_segment")
        self.expect_error(solve(problem(samples={"per_segment": 6_000_000})), "samples.per_segment")
        self.expect_error(solve(problem(samples={"dt": 1e-12})), "samples.dt")

    def test_numbers_outside_the_input_domain(self):
        # Found by tests/fuzz/fuzz_solve: these gave "max_speed": null (a NaN) or nonsense such as
        # 1e300 s segment times; now each is refused naming the field (docs/reliability.md).
        two = [{"position": [0, 0, 0]}, {"position": [1e300, 0, 0]}]
        self.expect_error(solve(problem(waypoints=two, segment_times=[1.0])), "waypoints[1].position[0]")
        two = [{"position": [0, 0, 0], "velocity": [1e300, 0, 0]}, {"position": [1, 0, 0]}]
        self.expect_error(solve(problem(waypoints=two, segment_times=[1.0])), "waypoints[0].velocity[0]")
        p = problem()
        p["waypoints"][0]["jerk"] = [0, -2e6, 0]
        self.expect_error(solve(p), "waypoints[0].jerk[1]")
        for times in ([1e-300, 1.5], [2.0, 1e300], [1e-4, 1.5]):
            self.expect_error(solve(problem(segment_times=times)), "segment_times[")
        for limits in ({"velocity": 1e-300, "acceleration": 8}, {"velocity": 5, "acceleration": 1e300},
                       {"velocity": 5, "acceleration": 8, "jerk": 1e7}):
            self.expect_error(solve(problem(segment_times=None, limits=limits)), "limits.")

    def test_deeply_nested_input(self):
        self.expect_error(run_text("[" * 100000 + "]" * 100000), "input")

    def test_command_line(self):
        self.expect_error(run([]), "command")
        self.expect_error(run(["splve"]), "splve")
        self.expect_error(run(["solve", "a.json", "b.json"]), "usage")
        self.expect_error(run(["solve", "--verbose"]), "--verbose")
        self.expect_error(run(["solve", "/nonexistent/problem.json"]), "/nonexistent/problem.json")


class GoodInput(unittest.TestCase):
    def answer(self, payload):
        code, out, err = solve(payload)
        self.assertEqual(code, 0, err)
        self.assertEqual(err, "")
        self.assertEqual(len(out.splitlines()), 1, "one JSON object on one line")
        return json.loads(out)

    def test_keys_in_contract_order(self):
        r = self.answer(problem())
        self.assertEqual(list(r), KEYS)
        self.assertEqual(r["status"], "ok")
        self.assertEqual(r["segment_times"], [2.0, 1.5])
        self.assertEqual(r["duration"], 3.5)
        self.assertEqual(r["yaw_coefficients"], [])  # no waypoint gives a yaw
        for s in r["samples"]:
            self.assertEqual(list(s), SAMPLE_KEYS + SAMPLE_YAW_KEYS)
            for k in SAMPLE_KEYS[2:]:
                self.assertEqual(len(s[k]), 3)
                self.assertTrue(all(math.isfinite(x) for x in s[k]))
            self.assertEqual([s[k] for k in SAMPLE_YAW_KEYS], [0, 0, 0])

    def test_yaw_is_met_modulo_two_pi_and_turns_the_short_way(self):
        p = problem(segment_times=None, limits={"velocity": 5.0, "acceleration": 8.0,
                                                "yaw_rate": 1.0, "yaw_acceleration": 2.0})
        p["waypoints"][0]["yaw"] = 3.0
        p["waypoints"][2]["yaw"] = -3.0  # 3.0 → −3.0 turns +0.28 rad, not −6.0
        r = self.answer(p)
        starts = [s for s in r["samples"] if s["t"] in (0.0, r["duration"])]
        ends = {s["t"]: s["yaw"] for s in starts}
        self.assertAlmostEqual(ends[0.0], 3.0, delta=1e-9)
        turn = ends[r["duration"]] - 3.0
        self.assertAlmostEqual(math.remainder(ends[r["duration"]] + 3.0, 2 * math.pi), 0.0,
                               delta=1e-9)
        self.assertAlmostEqual(turn, 2 * math.pi - 6.0, delta=1e-9)
        self.assertLessEqual(r["max_yaw_rate"], 1.0 + 1e-9)
        self.assertLessEqual(r["max_yaw_acceleration"], 2.0 + 1e-9)
        self.assertGreater(r["max_yaw_rate"], 0.0)
        for s in r["samples"]:
            self.assertLessEqual(abs(s["yaw_rate"]), r["max_yaw_rate"] + 1e-9)

    def test_vehicle_limits_bound_thrust_and_body_rate(self):
        p = problem(segment_times=None, limits={"velocity": 10.0, "acceleration": 20.0,
                                                "thrust_min": 6.0, "thrust_max": 12.0,
                                                "body_rate": 1.0})
        for w in (p["waypoints"][0], p["waypoints"][-1]):
            w["velocity"] = [0, 0, 0]
            w["acceleration"] = [0, 0, 0]
        r = self.answer(p)
        self.assertLessEqual(r["max_thrust"], 12.0 * (1 + 1e-12))
        self.assertGreaterEqual(r["min_thrust"], 6.0 * (1 - 1e-12))
        self.assertLessEqual(r["max_body_rate"], 1.0 * (1 + 1e-12))
        self.assertLessEqual(r["min_thrust"], 9.81)

    def test_per_segment_samples(self):
        r = self.answer(problem(samples={"per_segment": 11}))
        s = r["samples"]
        self.assertEqual(len(s), 22)
        self.assertEqual([x["segment"] for x in s], [0] * 11 + [1] * 11)
        for k, x in enumerate(s[:11]):
            self.assertAlmostEqual(x["t"], 0.2 * k, delta=1e-12)
        self.assertEqual(s[10]["t"], 2.0)  # both ends of each segment included
        self.assertEqual(s[11]["t"], 2.0)
        self.assertEqual(s[-1]["t"], 3.5)
        for a, b in zip(s[10]["position"], s[11]["position"]):
            self.assertAlmostEqual(a, b, delta=1e-9)

    def test_dt_samples(self):
        s = self.answer(problem(samples={"dt": 0.5}))["samples"]
        self.assertEqual([x["t"] for x in s], [0.5 * k for k in range(8)])
        s = self.answer(problem(samples={"dt": 0.3}))["samples"]  # 0 .. 3.3, then the end 3.5
        self.assertEqual(len(s), 13)
        self.assertEqual(s[-1]["t"], 3.5)
        self.assertAlmostEqual(s[-2]["t"], 3.3, delta=1e-12)
        s = self.answer(problem(samples={"dt": 0.1}))["samples"]  # 35·0.1 within the 1e-9 slack
        self.assertEqual(len(s), 36)
        s = self.answer(problem(samples={"dt": 10.0}))["samples"]
        self.assertEqual([x["t"] for x in s], [0.0, 3.5])
        self.assertEqual([x["segment"] for x in s], [0, 1])

    def test_listed_samples(self):
        s = self.answer(problem(samples={"times": [0.1, 3.4, 2.0, 0.0, 3.5]}))["samples"]
        self.assertEqual([x["t"] for x in s], [0.1, 3.4, 2.0, 0.0, 3.5])
        self.assertEqual([x["segment"] for x in s], [0, 1, 1, 0, 1])
        self.assertEqual(self.answer(problem(samples={"times": []}))["samples"], [])

    def test_no_samples(self):
        self.assertEqual(self.answer(problem(samples=None))["samples"], [])

    def test_samples_meet_the_waypoints(self):
        s = self.answer(problem())["samples"]
        for got, want in ((s[0]["position"], [0, 0, 1]), (s[11]["position"], [4, 2, 1]),
                          (s[-1]["position"], [8, 0, 2]), (s[0]["velocity"], [0, 0, 0]),
                          (s[-1]["velocity"], [0, 0, 0]), (s[0]["acceleration"], [0, 0, 0])):
            for a, b in zip(got, want):
                self.assertAlmostEqual(a, b, delta=1e-9)

    def test_coefficients_shape_for_each_minimize(self):
        for minimize, fixed, count in (("acceleration", ["velocity"], 4),
                                       ("jerk", ["velocity", "acceleration"], 6),
                                       ("snap", ["velocity", "acceleration", "jerk"], 8)):
            first = {"position": [0, 0, 1], **{k: [0, 0, 0] for k in fixed}}
            p = problem(minimize=minimize, waypoints=[first, {"position": [4, 2, 1]}, {"position": [8, 0, 2]},
                                                      {"position": [9, 3, 2]}], segment_times=[2.0, 1.5, 1.0])
            r = self.answer(p)
            c = r["coefficients"]
            self.assertEqual(len(c), 3, minimize)
            for seg in c:
                self.assertEqual(len(seg), 3, minimize)
                self.assertTrue(all(len(axis) == count for axis in seg), minimize)
            self.assertEqual(c[0][0][0], 0.0)  # ascending powers: c0 is the start position
            self.assertEqual(c[0][2][0], 1.0)
            self.assertAlmostEqual(r["samples"][0]["position"][2], 1.0, delta=1e-9)

    def test_default_minimize_is_snap(self):
        r = self.answer(problem(minimize=None))
        self.assertEqual(len(r["coefficients"][0][0]), 8)

    def test_ids_optional(self):
        p = problem()
        for w in p["waypoints"]:
            w.pop("id")
        a, b = self.answer(p), self.answer(problem())
        a.pop("solve_time_us"), b.pop("solve_time_us")
        self.assertEqual(a, b)
        self.assertEqual(a["allocation_status"], "fixed")

    def test_maxima_bound_the_samples(self):
        r = self.answer(problem(samples={"per_segment": 51}))
        speed = max(math.hypot(*s["velocity"]) for s in r["samples"])
        acceleration = max(math.hypot(*s["acceleration"]) for s in r["samples"])
        self.assertGreaterEqual(r["max_speed"], speed - 1e-9)
        self.assertGreaterEqual(r["max_acceleration"], acceleration - 1e-9)
        self.assertGreaterEqual(r["solve_time_us"], 0.0)

    def test_deterministic_apart_from_solve_time(self):
        def strip(out):
            r = json.loads(out)
            r.pop("solve_time_us")
            return json.dumps(r)
        payload = json.dumps(problem(samples={"dt": 0.05})).encode()
        outs = [run(["solve", "-"], payload)[1] for _ in range(3)]
        self.assertEqual(len({strip(o) for o in outs}), 1)

    def test_file_stdin_and_dash_agree(self):
        payload = json.dumps(problem())
        with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
            f.write(payload)
        try:
            outs = [run(["solve", f.name])[1], run(["solve", "-"], payload.encode())[1],
                    run(["solve"], payload.encode())[1]]
        finally:
            Path(f.name).unlink()
        stripped = set()
        for out in outs:
            r = json.loads(out)
            r.pop("solve_time_us")
            stripped.add(json.dumps(r))
        self.assertEqual(len(stripped), 1)

    def test_edges_of_the_input_domain_give_finite_answers(self):
        def finite(x):
            if isinstance(x, dict):  # max_body_rate is null where thrust points down: no bound
                return all(finite(v) or (k == "max_body_rate" and v is None) for k, v in x.items())
            if isinstance(x, list):
                return all(finite(v) for v in x)
            return x is not None and (not isinstance(x, float) or math.isfinite(x))
        far = [{"position": [-1e6, 1e6, -1e6], "velocity": [1e6, 0, 0], "acceleration": [0, 0, -1e6]},
               {"position": [1e6, -1e6, 1e6]}, {"position": [0, 0, 0], "jerk": [1e6, 1e6, 1e6]}]
        # Finite answers, or (where doubles cannot carry the solution: 1e6 m/s fixed at the start of a
        # 1e6 s segment) exit 2 naming why; never a finite but wrong trajectory.
        refused = 0
        for times in ([1e-3, 1e-3], [1e6, 1e6], [1e-3, 1e6]):
            code, out, err = solve(problem(waypoints=far, segment_times=times, samples={"per_segment": 5}))
            if code == 2:
                self.assertIn("too disparate", err, times)
                self.assertEqual(out, "")
                refused += 1
                continue
            self.assertEqual(code, 0, err)
            self.assertTrue(finite(json.loads(out)), times)
        self.assertLess(refused, 3)
        for limits in ({"velocity": 1e-3, "acceleration": 1e-3}, {"velocity": 1e6, "acceleration": 1e6}):
            p = problem(segment_times=None, limits=limits, samples={"per_segment": 3})
            self.assertTrue(finite(self.answer(p)), limits)

    def test_round_trip_precision(self):
        times = [0.1 + 0.2, 1.0 / 3.0]
        r = self.answer(problem(segment_times=times))
        self.assertEqual(r["segment_times"], times)  # printed so they parse back bit for bit


class Example(unittest.TestCase):
    def test_gates_example_and_summary(self):
        gates = ROOT / "examples" / "data" / "gates.json"
        code, out, err = run(["solve", str(gates)])
        self.assertEqual(code, 0, err)
        r = json.loads(out)
        self.assertEqual(r["status"], "ok")
        self.assertEqual(len(r["segment_times"]), len(json.loads(gates.read_text())["waypoints"]) - 1)
        s = subprocess.run([sys.executable, str(ROOT / "scripts" / "summarize_solve.py")], input=out.encode(),
                           capture_output=True, timeout=60)
        self.assertEqual(s.returncode, 0, s.stderr.decode())
        text = s.stdout.decode()
        for word in ("waypoints", "duration", "cost", "max speed", "max acceleration", "solve time"):
            self.assertIn(word, text)


class Allocation(unittest.TestCase):
    """Without segment_times the times come from the limits, which the result respects exactly."""

    def test_limits_respected_and_waypoints_met(self):
        code, out, err = solve(problem(segment_times=None, limits=LIMITS, samples={"dt": 0.01}))
        self.assertEqual(code, 0, err)
        r = json.loads(out)
        self.assertEqual(len(r["segment_times"]), 2)
        self.assertTrue(all(t > 0 for t in r["segment_times"]))
        self.assertLessEqual(r["max_speed"], 5.0 * (1 + 1e-9))
        self.assertLessEqual(r["max_acceleration"], 8.0 * (1 + 1e-9))
        # Either limit binds: the allocation is not needlessly slow.
        self.assertGreater(max(r["max_speed"] / 5.0, r["max_acceleration"] / 8.0), 0.999)
        for s in r["samples"]:  # sampled speeds never exceed the exact maximum reported
            self.assertLessEqual(sum(v * v for v in s["velocity"]) ** 0.5, r["max_speed"] * (1 + 1e-9))
        self.assertAlmostEqual(r["duration"], sum(r["segment_times"]), places=9)

    def test_aggressiveness_shortens_within_the_limits(self):
        walk = [{"id": i, "position": p} for i, p in enumerate(
            [[0, 0, 1], [3, 1, 1], [5, 4, 2], [2, 6, 2], [-1, 4, 1], [0, 1, 2]])]
        walk[0]["velocity"] = walk[-1]["velocity"] = [0, 0, 0]
        base = problem(segment_times=None, limits=LIMITS, waypoints=walk, samples={"per_segment": 41})
        results = {}
        for a in (None, 0, 0.5, 1):
            code, out, err = solve(changed(base, {"aggressiveness": a}))
            self.assertEqual(code, 0, err)
            results[a] = r = json.loads(out)
            self.assertLessEqual(r["max_speed"], 5.0 * (1 + 1e-9))
            self.assertLessEqual(r["max_acceleration"], 8.0 * (1 + 1e-9))
            for s in r["samples"]:
                self.assertLessEqual(math.dist(s["velocity"], [0, 0, 0]), 5.0 * (1 + 1e-9))
                self.assertLessEqual(math.dist(s["acceleration"], [0, 0, 0]), 8.0 * (1 + 1e-9))
        self.assertEqual(results[None]["coefficients"], results[0]["coefficients"])
        self.assertLess(results[1]["duration"], results[0]["duration"])
        self.assertLessEqual(results[0.5]["duration"], results[0]["duration"])

    def test_status_is_the_allocations_verdict(self):
        r = json.loads(solve(problem(segment_times=None, limits=LIMITS))[1])
        self.assertIn(r["allocation_status"], ("converged", "evaluation_limit"))
        self.assertTrue(r["allocation_message"])
        self.assertGreater(r["evaluations"], 0)
        self.assertEqual(r["status"], "ok")

    def test_two_waypoints_with_free_end_accelerations_fly_at_the_limits(self):
        # docs/cli.md's first allocated example: every cubic has zero snap, so the cost term gives
        # the optimiser nothing; the rest-to-rest cubic at a = 2 needs sqrt(6 * 5 / 2) = 3.87 s.
        for minimize, longest in (("snap", 3.88), ("jerk", 3.93), ("acceleration", 3.93)):
            p = {"minimize": minimize,
                 "waypoints": [{"position": [0, 0, 1], "velocity": [0, 0, 0]},
                               {"position": [5, 0, 1], "velocity": [0, 0, 0]}],
                 "limits": {"velocity": 3, "acceleration": 2}}
            code, out, err = solve(p)
            self.assertEqual(code, 0, err)
            r = json.loads(out)
            self.assertLess(r["duration"], longest, f"{minimize}: {r['duration']} s ({r['allocation_message']})")
            self.assertGreater(max(r["max_speed"] / 3, r["max_acceleration"] / 2), 0.999)
            self.assertEqual(r["status"], "ok")
            self.assertNotEqual(r["allocation_status"], "optimizer_failed")

    def test_segment_times_with_limits_is_refused(self):
        code, out, err = solve(problem(limits=LIMITS))
        self.assertEqual((code, out), (2, ""))
        self.assertIn("limits", err)
        self.assertIn("segment_times", err)

    def test_coincident_waypoints_are_refused_naming_both(self):
        p = problem(segment_times=None, limits={"velocity": 1, "acceleration": 1})
        p["waypoints"].insert(2, {"id": 5, "position": [4, 2, 1]})
        code, out, err = solve(p)
        self.assertEqual((code, out), (2, ""), err)
        self.assertIn("waypoints[1] (id 1) and waypoints[2] (id 5)", err)

    def test_bad_aggressiveness_names_the_field(self):
        allocated = problem(segment_times=None, limits=LIMITS)
        payloads = [changed(allocated, {"aggressiveness": bad}) for bad in (-0.1, 1.5, "fast")]
        payloads.append(problem(aggressiveness=1.0))  # with segment_times: nothing to allocate
        for payload in payloads:
            bad = payload["aggressiveness"]
            code, out, err = solve(payload)
            self.assertEqual(code, 2, f"{bad!r}: exit {code}, stderr {err!r}")
            self.assertEqual(out, "")
            self.assertIn("aggressiveness", err)


def replay_problem(**changes):
    """REPLAY with top-level keys replaced (changed)."""
    return changed(REPLAY, changes)


def replay(payload):
    """The parsed answer of `dyntraj replay -` for a valid input."""
    code, out, err = run(["replay", "-"], json.dumps(payload).encode())
    if code != 0:
        raise AssertionError(f"replay exit {code}: {err}")
    return json.loads(out)


def sample_at(payload, t, steps=64):
    """The replay's sample at time t: sampled with dt = t / steps until t, the last sample."""
    s = replay(dict(payload, sample={"dt": t / steps, "until": t}))["samples"][-1]
    if abs(s["t"] - t) > 1e-12:
        raise AssertionError(f"last sample at {s['t']}, not {t}")
    return s


class ReplayHeading(unittest.TestCase):
    """`dyntraj replay` with yaw: waypoint, start and limit keys in, ψ, ψ̇, ψ̈ in every sample."""

    def expect_error(self, payload, *fields):
        code, out, err = run(["replay", "-"], json.dumps(payload).encode())
        self.assertEqual(code, 2, f"exit {code}, stderr {err!r}")
        self.assertEqual(out, "")
        self.assertEqual(len(err.splitlines()), 1, err)
        for field in fields:
            self.assertIn(field, err)

    def test_sample_keys_and_no_heading_without_yaw(self):
        p = replay_problem()
        for e in p["events"]:
            for w in e.get("set_waypoints", []) + [e.get("append", {})]:
                w.pop("yaw", None), w.pop("yaw_rate", None)
        r = replay(p)
        self.assertEqual(list(r), REPLAY_KEYS)
        self.assertEqual(len(r["samples"]), 9)
        for s in r["samples"]:
            self.assertEqual(list(s), REPLAY_SAMPLE_KEYS)
            self.assertEqual([s[k] for k in SAMPLE_YAW_KEYS], [0, 0, 0])

    def test_each_yaw_is_met_at_its_waypoint_and_turns_the_short_way(self):
        times = replay(replay_problem(sample={"dt": 0.5, "until": 12.0}))["waypoint_times"]
        self.assertTrue(all(times[k] is not None for k in "123"), times)
        reached = {}
        for key, target in (("1", YAW_1), ("2", YAW_2), ("3", 0.0)):
            s = sample_at(replay_problem(), times[key])
            self.assertAlmostEqual(math.remainder(s["yaw"] - target, 2 * math.pi), 0.0, delta=1e-9, msg=key)
            reached[key] = s
        self.assertAlmostEqual(reached["2"]["yaw_rate"], 0.0, delta=1e-9)  # the given rate
        self.assertAlmostEqual(reached["1"]["yaw"], YAW_1, delta=1e-9)  # 0 → 170°: +170°
        self.assertAlmostEqual(reached["2"]["yaw"] - reached["1"]["yaw"], math.radians(20.0), delta=1e-9)
        self.assertAlmostEqual(reached["3"]["yaw"] - reached["2"]["yaw"], math.radians(170.0), delta=1e-9)

    def test_start_heading_is_held_and_flown_from(self):
        p = replay_problem(start={"position": [0, 0, 1], "yaw": -1.0, "yaw_rate": 0.0,
                                  "yaw_acceleration": 0.0})
        p["events"][0]["t"] = 0.5  # the start state is held until the first trajectory
        r = replay(dict(p, sample={"dt": 0.25, "until": 1.0}))
        self.assertEqual([s["yaw"] for s in r["samples"][:3]], [-1.0, -1.0, -1.0])
        self.assertAlmostEqual(r["samples"][3]["yaw"], -1.0, delta=0.1)  # continuous from the start

    def test_yaw_limits_bound_the_samples(self):
        fast = replay_problem(sample={"dt": 0.01, "until": 12.0})
        free = max(abs(s["yaw_rate"]) for s in replay(fast)["samples"])
        limit = free / 2  # binds: the free plan turns twice as fast
        fast["parameters"]["limits"].update(yaw_rate=limit, yaw_acceleration=5.0)
        r = replay(fast)
        self.assertLessEqual(max(abs(s["yaw_rate"]) for s in r["samples"]), limit * (1 + 1e-6))
        self.assertLessEqual(max(abs(s["yaw_acceleration"]) for s in r["samples"]), 5.0 * (1 + 1e-6))
        self.assertGreater(max(abs(s["yaw_rate"]) for s in r["samples"]), 0.9 * limit)

    def test_deterministic(self):
        p = replay_problem(sample={"dt": 0.05, "until": 8.0})
        a = run(["replay", "-"], json.dumps(p).encode())
        self.assertEqual(a, run(["replay", "-"], json.dumps(p).encode()))

    def test_bad_heading_values_name_the_key(self):
        def with_first(**w):
            p = replay_problem()
            p["events"][0]["set_waypoints"][0].update(w)
            return p
        first = "events[0].set_waypoints[0]"
        self.expect_error(with_first(yaw="north"), first + ".yaw", "number")
        self.expect_error(with_first(yaw=1e7), first + ".yaw", "within")
        self.expect_error(with_first(yaw=None), first + ".yaw", "number")
        p = with_first(yaw_rate=1.0)
        del p["events"][0]["set_waypoints"][0]["yaw"]
        self.expect_error(p, first + ".yaw_rate", "needs a yaw")
        self.expect_error(with_first(yaw_acceleration=1.0), "yaw_acceleration", "unknown key")
        p = replay_problem()
        p["events"][1]["append"]["yaw"] = [1.0]
        self.expect_error(p, "events[1].append.yaw", "number")
        p = replay_problem(start={"position": [0, 0, 1], "yaw_rate": True})
        self.expect_error(p, "start.yaw_rate", "number")
        for key, value in (("yaw_rate", 0.0), ("yaw_acceleration", -1.0), ("yaw_rate", "fast")):
            p = replay_problem()
            p["parameters"]["limits"][key] = value
            self.expect_error(p, "parameters.limits." + key)

    def test_a_move_with_a_yaw_is_met_and_one_without_keeps_it(self):
        # Waypoint 3 (yaw 0) turned to 1.0 rad early (a regeneration) and back to 0.5 rad late
        # (inside the security zone: a heading modifier): met exactly either way.
        times = replay(replay_problem(sample={"dt": 0.5, "until": 12.0}))["waypoint_times"]
        for t_move, y, yaw in ((1.5, 1, 1.0), (times["3"] - 0.15, 0, 0.5)):
            p = replay_problem(sample={"dt": 0.5, "until": 12.0})
            p["events"].append({"t": t_move, "modify": {"id": 3, "position": [15, y, 1], "yaw": yaw}})
            r = replay(p)
            self.assertIsNotNone(r["waypoint_times"]["3"], r)
            s = sample_at(p, r["waypoint_times"]["3"])
            self.assertAlmostEqual(math.remainder(s["yaw"] - yaw, 2 * math.pi), 0.0, delta=1e-9,
                                   msg=t_move)
        p = replay_problem(sample={"dt": 0.5, "until": 12.0})
        p["events"].append({"t": 1.5, "modify": {"id": 3, "position": [15, 1, 1]}})
        r = replay(p)
        s = sample_at(p, r["waypoint_times"]["3"])
        self.assertAlmostEqual(math.remainder(s["yaw"], 2 * math.pi), 0.0, delta=1e-9)
        for key, value, message in (("yaw", "east", "number"), ("yaw", 1e7, "within"),
                                    ("yaw_rate", 1.0, "unknown key")):
            p = replay_problem()
            p["events"].append({"t": 1.5, "modify": {"id": 3, "position": [15, 1, 1], key: value}})
            self.expect_error(p, f"events[2].modify.{key}", message)

if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    EXE, ROOT = sys.argv[1], Path(sys.argv[2])
    unittest.main(argv=[sys.argv[0]] + sys.argv[3:])
