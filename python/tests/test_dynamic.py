"""DynamicTrajectory through Python: the simulated clock, moves before and inside the security
zone, sampling without advancing the clock, and the steady clock's worker from Python threads."""
import threading

import numpy as np
import pytest

import dyntraj

W = dyntraj.Waypoint
LIMITS = dict(velocity=5, acceleration=5)


def course():
    return [W(position=[4, 0, 1]), W(position=[8, 3, 1]), W(position=[12, 0, 2]), W(position=[16, 2, 2])]


def flying(**options):
    dt = dyntraj.DynamicTrajectory(start=dyntraj.State(position=[0, 0, 1]), limits=LIMITS,
                                   clock="simulated", computation_time=0.05, **options)
    first = dt.set_waypoints(course())
    assert first.outcome == "regenerate" and dt.has_trajectory
    return dt


def reach_time(dt, wid):
    return dict(dt.waypoint_times())[wid]


def test_first_trajectory_starts_at_rest_and_meets_the_waypoints():
    dt = flying()
    s = dt.preview(0.0)
    np.testing.assert_allclose(s.position, [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(s.velocity, 0, atol=1e-12)
    for (wid, t), w in zip(dt.waypoint_times(), course()):
        np.testing.assert_allclose(dt.preview(t).position, w.position, atol=1e-9)
    assert [w.id for w in dt.waypoints()] == [0, 1, 2, 3]


def test_sample_is_preview_and_does_not_advance_the_clock():
    dt = flying()
    times = np.linspace(0, 10, 41)
    S = dt.sample(times)
    assert dt.now == 0.0
    for k, t in enumerate(times):
        np.testing.assert_array_equal(S["acceleration"][k], dt.preview(t).acceleration)
    shuffled = np.random.default_rng(3).permutation(times)
    unsorted = dt.sample(shuffled)  # same states: the loop's segment hint only speeds it up
    for k, t in enumerate(shuffled):
        np.testing.assert_array_equal(unsorted["position"][k], dt.preview(t).position)
    dt.evaluate(1.25)
    assert dt.now == 1.25
    dt.set_time(1.5)
    assert dt.now == 1.5


def test_a_far_move_regenerates_and_the_new_reference_passes_the_target():
    dt = flying()
    dt.set_time(0.5)
    target = np.array([12, 1.5, 2])
    swaps = dt.stats()["swaps"]
    r = dt.modify_waypoint(2, target)
    assert r.outcome == "regenerate" and r.accepted and r.regeneration > 0 and r.request_id > 0
    dt.set_time(0.5 + 0.2)  # past the charged computation: the new plan is live
    t_w = reach_time(dt, 2)
    np.testing.assert_allclose(dt.preview(t_w).position, target, atol=1e-6)
    assert dt.stats()["swaps"] > swaps


def test_events_report_every_request_and_end_each_exactly_once():
    dt = flying()
    dt.set_time(0.5)
    far = dt.modify_waypoint(2, [12, 1.5, 2])
    dt.set_time(0.7)
    events = dt.events()
    kinds = [e["kind"] for e in events]
    assert "request_accepted" in kinds and "regeneration_started" in kinds and "swap" in kinds
    terminal = [e for e in events if e["kind"] in {"request_flown", "request_superseded", "change_dropped"}]
    assert sorted(e["request"] for e in terminal) == sorted(
        e["request"] for e in events if e["kind"] == "request_accepted")
    assert any(e["kind"] == "request_flown" and e["request"] == far.request_id for e in terminal)
    assert dt.events() == []  # drained
    dt.set_time(30.0)
    passed = [e for e in dt.events() if e["kind"] == "waypoint_passed"]
    assert {e["waypoint"] for e in passed} == set(range(len(course())))
    assert all(e["miss"] < 1e-6 for e in passed)


def test_a_late_move_becomes_a_modifier_that_still_hits_the_target():
    dt = flying(modifier="bump")
    t_w = reach_time(dt, 0)
    dt.set_time(t_w - 0.8 * dt.security_time())
    target = np.array([4, 0.3, 1])
    r = dt.modify_waypoint(0, target)
    assert r.outcome == "modifier" and r.limit_action in {"within_limits", "widened", "reshaped", "scaled"}
    miss = np.linalg.norm(dt.preview(reach_time(dt, 0)).position - target)
    assert miss <= r.residual_miss + 1e-6
    # a move scaled to the limits has its rest retried: more modifiers, never fewer
    assert dt.stats()["modifiers_added"] >= 1
    if r.limit_action != "scaled":
        assert dt.stats()["modifiers_added"] == 1


def test_append_and_remove():
    dt = flying()
    r = dt.append_waypoints([W(position=[20, 0, 2])])
    assert r.outcome == "regenerate"
    assert [w.id for w in dt.waypoints()][-1] == 4  # the next unused id
    assert dt.remove_waypoint(1).outcome == "regenerate"
    dt.set_time(0.5)
    assert 1 not in [w.id for w in dt.waypoints()]


def test_the_clock_passes_waypoints():
    dt = flying()
    t0 = reach_time(dt, 0)
    dt.set_time(t0 + 0.1)
    assert [wid for wid, _ in dt.passed_waypoints()] == [0]
    assert dt.waypoint_times()[0][0] == 1


def test_steady_clock_evaluated_from_python_threads_while_waypoints_move():
    dt = dyntraj.DynamicTrajectory(start=dyntraj.State(position=[0, 0, 1]), limits=LIMITS, clock="steady")
    dt.set_waypoints(course())
    stop = threading.Event()
    bad = []
    counts = [0, 0, 0]

    def control_loop(k):
        t = 0.0
        while not stop.is_set():
            s = dt.evaluate(t)
            if not (np.all(np.isfinite(s.position)) and np.all(np.isfinite(s.acceleration))):
                bad.append(t)
            counts[k] += 1
            t = min(t + 1e-4, 2.0)

    threads = [threading.Thread(target=control_loop, args=(k,)) for k in range(3)]
    for th in threads:
        th.start()
    try:
        for step in range(20):
            dt.modify_waypoint(3, [16, 2 + 0.05 * step, 2])
            dt.wait_idle()
    finally:
        stop.set()
        for th in threads:
            th.join(timeout=10)
    assert not bad and min(counts) > 0
    assert dt.stats()["regenerations"] >= 2


def test_a_replay_equals_the_cli(cli):
    """The `dyntraj replay` loop (docs/cli.md) written with the Python API gives the same samples
    and outcomes: events due at or before each sample time first, then set_time and evaluate."""
    import json
    waypoints = [{"id": i, "position": w.position.tolist()} for i, w in enumerate(course())]
    waypoints[0]["yaw"], waypoints[2]["yaw"] = 3.0, -3.0  # the heading too, across ±π
    events = [{"t": 0.0, "set_waypoints": waypoints},
              {"t": 0.55, "modify": {"id": 2, "position": [12, 1.0, 2]}},
              {"t": 3.62, "modify": {"id": 1, "position": [8, 3.01, 1]}},  # inside T_security
              {"t": 4.0, "append": [{"id": 9, "position": [20, 0, 2]}]},
              {"t": 4.5, "remove": {"id": 3}}]
    problem = {"parameters": {"limits": LIMITS, "policy": "full"}, "computation_time": 0.05,
               "start": {"position": [0, 0, 1]}, "events": events, "sample": {"dt": 0.05, "until": 8.0}}
    code, out, err = cli(["replay", "-"], json.dumps(problem))
    assert code == 0, err
    expected = json.loads(out)

    dt = dyntraj.DynamicTrajectory(start=dyntraj.State(position=[0, 0, 1]), limits=LIMITS,
                                   computation_time=0.05, policy="full")
    outcomes, pending = [], list(events)

    def run(e):
        dt.set_time(e["t"])
        if "set_waypoints" in e:
            r = dt.set_waypoints([W(**w) for w in e["set_waypoints"]])
        elif "append" in e:
            r = dt.append_waypoints([W(**w) for w in e["append"]])
        elif "modify" in e:
            r = dt.modify_waypoint(e["modify"]["id"], e["modify"]["position"])
        else:
            r = dt.remove_waypoint(e["remove"]["id"])
        outcomes.append(r.outcome)

    for k, sample in enumerate(expected["samples"]):
        t = k * 0.05
        while pending and pending[0]["t"] <= t:
            run(pending.pop(0))
        dt.set_time(t)
        s = dt.evaluate(t)
        assert sample["t"] == t
        for name in ["position", "velocity", "acceleration", "jerk", "yaw", "yaw_rate", "yaw_acceleration"]:
            np.testing.assert_allclose(getattr(s, name), sample[name], rtol=0, atol=1e-12)
    assert any(sample["yaw_rate"] != 0 for sample in expected["samples"])
    assert outcomes == [e["outcome"] for e in expected["events"]], outcomes
    assert outcomes[1] == "regenerate" and "modifier" in outcomes[2:], outcomes  # both paths


def test_vehicle_limits_are_taken_and_bad_ones_name_the_field():
    limits = dict(velocity=5, acceleration=5, thrust_min=2.0, thrust_max=15.0, body_rate=6.0)
    dt = dyntraj.DynamicTrajectory(limits=limits, computation_time=0.05)
    dt.set_waypoints([dyntraj.Waypoint([5, 0, 1]), dyntraj.Waypoint([10, 3, 1])])
    assert dt.has_trajectory
    for key, value in (("thrust_max", 9.0), ("thrust_min", 10.0), ("body_rate", -1.0)):
        with pytest.raises(dyntraj.InvalidInput, match=key):
            dyntraj.DynamicTrajectory(limits=dict(limits, **{key: value}), computation_time=0.05)


def test_aggressiveness_flies_the_course_sooner_and_a_bad_value_names_the_field():
    slow, fast = flying(), flying(aggressiveness=1.0)
    assert fast.waypoint_times()[-1][1] < slow.waypoint_times()[-1][1]
    fast.set_time(0.5)
    r = fast.modify_waypoint(2, [12, 1.5, 2])
    assert r.outcome == "regenerate"
    fast.set_time(0.7)
    np.testing.assert_allclose(fast.preview(reach_time(fast, 2)).position, [12, 1.5, 2], atol=1e-9)
    for bad in (-0.5, 2.0):
        with pytest.raises(dyntraj.InvalidInput, match="aggressiveness"):
            flying(aggressiveness=bad)
