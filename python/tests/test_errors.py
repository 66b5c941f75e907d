"""Every error path: ValueError (dyntraj.InvalidInput) naming the field, with the C++ library's
message where the C++ library checks; the object unchanged; the interpreter alive."""
import math

import numpy as np
import pytest

import dyntraj

W = dyntraj.Waypoint
GOOD = [W(position=[0, 0, 1], velocity=[0, 0, 0]), W(position=[4, 2, 1]), W(position=[8, 0, 2], velocity=[0, 0, 0])]
LIMITS = dict(velocity=5, acceleration=5)


def raises(field, call, *args, **kwargs):
    with pytest.raises(ValueError) as info:
        call(*args, **kwargs)
    assert isinstance(info.value, dyntraj.InvalidInput)
    assert field in str(info.value), str(info.value)
    return str(info.value)


def test_invalid_input_is_a_value_error():
    assert issubclass(dyntraj.InvalidInput, ValueError)


BAD_VECTORS = [[1, 2], [1, 2, 3, 4], [[1, 2, 3]], "abc", {"x": 1}, ["a", "b", "c"], np.zeros((3, 1)),
               object(), 3.0]


@pytest.mark.parametrize("value", BAD_VECTORS)
def test_vectors_need_three_numbers(value):
    raises("position", W, position=value)
    raises("velocity", W, position=[0, 0, 0], velocity=value)
    raises("snap", dyntraj.State, snap=value)
    raises("position", W, position=None)


def test_none_inside_a_vector_is_nan_and_named_by_the_solver():
    wps = [W(position=[0, 0, 0]), W(position=[1, None, 3])]
    assert raises("", dyntraj.solve, wps, [1.0]) == "waypoints[1].position is not finite"


def test_waypoint_id_must_be_an_integer():
    raises("id", W, position=[0, 0, 0], id=1.5)
    raises("id", W, position=[0, 0, 0], id="one")


# The C++ checks' messages, word for word (validate_minimum_derivative_input).
@pytest.mark.parametrize("waypoints, times, message", [
    ([], [], "waypoints: need at least 2, got 0"),
    (GOOD[:1], [], "waypoints: need at least 2, got 1"),
    (GOOD, [1.0], "segment_times: need 2 (one per segment), got 1"),
    (GOOD, [1.0, -1.0], "segment_times[1] must be finite and > 0, got -1.000000"),
    (GOOD, [1.0, math.nan], "segment_times[1] must be finite and > 0, got nan"),
    ([W(position=[0, 0, 0]), W(position=[1, math.nan, 0])], [1.0], "waypoints[1].position is not finite"),
    ([W(position=[0, 0, 0], velocity=[math.inf, 0, 0]), W(position=[1, 0, 0])], [1.0],
     "waypoints[0].velocity is not finite"),
])
def test_solve_raises_the_cpp_message(waypoints, times, message):
    assert raises("", dyntraj.solve, waypoints, segment_times=times) == message


def test_solve_argument_types():
    raises("waypoints", dyntraj.solve, "abc", [1.0])
    raises("waypoints", dyntraj.solve, 5, [1.0])
    raises("waypoints[1]", dyntraj.solve, [GOOD[0], [1, 2, 3]], [1.0])
    raises("segment_times", dyntraj.solve, GOOD, [[1.0, 2.0]])
    raises("segment_times", dyntraj.solve, GOOD, ["a", "b"])
    raises("minimize", dyntraj.solve, GOOD, [1.0, 1.0], minimize="crackle")
    raises("minimize", dyntraj.solve, GOOD, [1.0, 1.0], minimize=4)
    jerk_fixed = [W(position=[0, 0, 0], jerk=[0, 0, 0]), W(position=[1, 0, 0])]
    raises("waypoints[0].jerk is fixed", dyntraj.solve, jerk_fixed, [1.0], minimize="jerk")


def test_allocate_times_errors():
    raises("velocity", dyntraj.allocate_times, GOOD, velocity="fast", acceleration=5)
    raises("velocity", dyntraj.allocate_times, GOOD, velocity=True, acceleration=5)
    raises("limits", dyntraj.allocate_times, GOOD, velocity=-1, acceleration=5)
    raises("limits", dyntraj.allocate_times, GOOD, velocity=math.nan, acceleration=5)
    raises("waypoints", dyntraj.allocate_times, GOOD[:1], velocity=5, acceleration=5)
    raises("fixed_segment_times", dyntraj.allocate_times, GOOD, velocity=5, acceleration=5,
           fixed_segment_times=[1.0])
    raises("rest_to_rest", dyntraj.allocate_times, GOOD, velocity=5, acceleration=5, rest_to_rest=1)
    raises("max_evaluations", dyntraj.allocate_times, GOOD, velocity=5, acceleration=5, max_evaluations=-1)
    with pytest.raises(TypeError):  # keywords only: the limits are never positional
        dyntraj.allocate_times(GOOD, 5, 5)


def test_sample_times_errors():
    traj = dyntraj.solve(GOOD, [1.0, 1.0])
    raises("times", traj.sample, np.zeros((2, 2)))
    raises("times[1] is not finite", traj.sample, [0.0, math.nan])
    raises("times[0] is not finite", traj.sample, [math.inf])
    raises("times", traj.sample, ["x"])
    raises("times", traj.sample, None)
    raises("t", traj.evaluate, "now")
    raises("order", traj.max_norm, 9)
    raises("coefficients", dyntraj.Trajectory, [1.0], np.zeros((2, 3, 4)))
    raises("segment_durations[0]", dyntraj.Trajectory, [-1.0], np.zeros((1, 3, 4)))


def test_dynamic_trajectory_options_errors():
    D = dyntraj.DynamicTrajectory
    raises("limits: required", D)
    raises("limits", D, limits=5)
    raises("limits: unknown key", D, limits=dict(velocity=5, acceleration=5, snap=1))
    raises("limits: velocity and acceleration", D, limits=dict(velocity=5))
    raises("clock", D, limits=LIMITS, clock="sundial")
    raises("unknown option \"colour\"", D, limits=LIMITS, colour="red")
    raises("policy", D, limits=LIMITS, policy="yolo")
    raises("modifier", D, limits=LIMITS, modifier="square")
    raises("start", D, start=[0, 0, 0], limits=LIMITS)
    raises("limits", D, limits=dict(velocity=-5, acceleration=5))  # the C++ constructor's check


def test_dynamic_trajectory_writers_leave_it_unchanged():
    dt = dyntraj.DynamicTrajectory(limits=LIMITS, computation_time=0.01)
    dt.set_waypoints(GOOD)
    before = [(w.id, w.position.tolist()) for w in dt.waypoints()]
    sample_before = dt.sample(np.linspace(0, 5, 11))
    raises("waypoints", dt.set_waypoints, [])
    raises("id", dt.set_waypoints, [W(position=[0, 0, 0], id=3), W(position=[1, 0, 0], id=3)])
    raises("waypoints[0]", dt.append_waypoints, [W(position=[9, 9, math.nan])])
    raises("position", dt.modify_waypoint, 1, [1, 2])
    raises("id", dt.modify_waypoint, "one", [1, 2, 3])
    raises("t", dt.set_time, None)
    assert [(w.id, w.position.tolist()) for w in dt.waypoints()] == before
    for name, values in dt.sample(np.linspace(0, 5, 11)).items():
        np.testing.assert_array_equal(values, sample_before[name])
    # Rejections the C++ API reports as outcomes, not exceptions.
    r = dt.modify_waypoint(42, [1, 2, 3])
    assert r.outcome == "rejected" and not r.accepted and "42" in r.reason
    r = dt.modify_waypoint(1, [math.nan, 0, 0])
    assert r.outcome == "rejected" and r.reason


def test_race_errors():
    raises("unknown option \"colour\"", dyntraj.race, colour="red")
    raises("strategy", dyntraj.race, strategy="fastest")
    raises("modifier", dyntraj.race, modifier="square")
    raises("laps", dyntraj.race, laps=0)
    raises("speed_limit", dyntraj.race, speed=-1.0)
    raises("seed", dyntraj.race, seed=-1)
    raises("speeds", dyntraj.sweep, speeds="fast")
    raises("strategies[1]", dyntraj.sweep, strategies=["full", 3])
    raises("speed_limit", dyntraj.sweep, speeds=[10.0, -1.0])
    with pytest.raises(ValueError, match="scenario: cannot read"):
        dyntraj.race(scenario="no/such/scenario.json")


def test_sample_out_errors():
    traj = dyntraj.solve(GOOD, [1.0, 1.0])
    S = traj.sample(np.linspace(0, 2, 5))
    raises("out", traj.sample, [0.0], out=S)  # 1 time, arrays of 5
    raises("out", traj.sample, S["t"], out=[1, 2])
    raises('out["snap"]: missing', traj.sample, S["t"], out={k: v for k, v in S.items() if k != "snap"})
    raises('out["jerk"]', traj.sample, S["t"], out=dict(S, jerk=S["jerk"].astype(np.float32)))
    raises('out["jerk"]', traj.sample, S["t"], out=dict(S, jerk=np.asfortranarray(S["jerk"][:, ::-1])))
    S["velocity"].setflags(write=False)
    raises('out["velocity"]: is read-only', traj.sample, S["t"], out=S)
