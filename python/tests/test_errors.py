"""Every error path, in Python's convention: TypeError for an unknown keyword or a value of the wrong
type, ValueError (dyntraj.InvalidInput) for a bad value, each naming the parameter or field, with
the C++ library's message where the C++ library checks; the object unchanged; the interpreter
alive."""
import math

import numpy as np
import pytest

import dyntraj

W = dyntraj.Waypoint
GOOD = [W(position=[0, 0, 1], velocity=[0, 0, 0]), W(position=[4, 2, 1]), W(position=[8, 0, 2], velocity=[0, 0, 0])]
LIMITS = dict(velocity=5, acceleration=5)


def raises(field, call, *args, **kwargs):
    """A bad value: InvalidInput whose message contains `field`."""
    with pytest.raises(ValueError) as info:
        call(*args, **kwargs)
    assert isinstance(info.value, dyntraj.InvalidInput)
    assert field in str(info.value), str(info.value)
    return str(info.value)


def type_error(field, call, *args, **kwargs):
    """A wrong type: TypeError (not a ValueError) whose message starts with `field`."""
    with pytest.raises(TypeError) as info:
        call(*args, **kwargs)
    assert not isinstance(info.value, ValueError)
    assert str(info.value).startswith(field), str(info.value)
    return str(info.value)


def test_invalid_input_is_a_value_error():
    assert issubclass(dyntraj.InvalidInput, ValueError)


BAD_VECTOR_SHAPES = [[1, 2], [1, 2, 3, 4], [[1, 2, 3]], np.zeros((3, 1)), [[1, 2], [3]]]
# Strings (numpy would read "1" as 1), bools, objects, scalars: not a vector of numbers.
BAD_VECTOR_TYPES = ["abc", "123", b"123", {"x": 1}, ["a", "b", "c"], ["1", "2", "3"], [1, "2", 3],
                    np.array(["1", "2", "3"]), [True, False, True], [object(), 1, 2], {1, 2, 3},
                    object(), 3.0, np.float64(3.0), [1j, 2, 3]]


@pytest.mark.parametrize("value", BAD_VECTOR_SHAPES)
def test_vectors_need_three_numbers(value):
    raises("position", W, position=value)
    raises("velocity", W, position=[0, 0, 0], velocity=value)
    raises("snap", dyntraj.State, snap=value)


@pytest.mark.parametrize("value", BAD_VECTOR_TYPES)
def test_vectors_of_anything_but_numbers_raise_type_error(value):
    type_error("position", W, position=value)
    type_error("velocity", W, position=[0, 0, 0], velocity=value)
    type_error("snap", dyntraj.State, snap=value)
    w = W(position=[0, 0, 0])
    with pytest.raises(TypeError, match="^jerk"):
        w.jerk = value
    assert w.jerk is None
    dt = dyntraj.DynamicTrajectory(limits=LIMITS, computation_time=0.01)
    dt.set_waypoints(GOOD)
    type_error("position", dt.modify_waypoint, 1, value)
    type_error("vehicle.rotor_drag", dyntraj.flat_outputs, dyntraj.State(),
               vehicle=dict(rotor_drag=value))


def test_string_vectors_name_the_item():
    assert type_error("position", W, position=["1", "2", "3"]) == "position[0]: expected a number, got '1'"
    assert type_error("velocity", W, position=[0, 0, 0], velocity=[0, 0, "0"]).startswith("velocity[2]:")
    type_error("position", W, position=None)


@pytest.mark.parametrize("value", ["5", True, None, [5.0], np.array([5.0]), object(), 5j])
def test_numbers_of_the_wrong_type_raise_type_error(value):
    traj = dyntraj.solve(GOOD, [1.0, 1.0])
    type_error("velocity", dyntraj.allocate_times, GOOD, velocity=value, acceleration=5)
    type_error("time_weight", dyntraj.allocate_times, GOOD, velocity=5, acceleration=5, time_weight=value)
    type_error("t", traj.evaluate, value)
    type_error("limits.velocity", dyntraj.DynamicTrajectory, limits=dict(velocity=value, acceleration=5))
    type_error("speed", dyntraj.race, speed=value)
    if value is not None:  # None: a free heading
        type_error("yaw", W, position=[0, 0, 0], yaw=value)


def test_numpy_numbers_and_bools_are_taken():
    w = W(position=np.array([1, 2, 3], dtype=np.int32), yaw=np.float32(0.5), id=np.int64(4))
    assert w.position.tolist() == [1.0, 2.0, 3.0] and w.yaw == 0.5 and w.id == 4
    res = dyntraj.allocate_times(GOOD, velocity=np.float64(5), acceleration=5, rest_to_rest=np.bool_(True),
                                 max_evaluations=np.int64(5))
    assert res.ok
    assert dyntraj.solve(GOOD, np.array([1, 1])).evaluate(np.array(0.5)).position.shape == (3,)


def test_none_inside_a_vector_is_nan_and_named_by_the_solver():
    wps = [W(position=[0, 0, 0]), W(position=[1, None, 3])]
    assert raises("", dyntraj.solve, wps, [1.0]) == "waypoints[1].position[1] must be within [-1e+06, 1e+06], got nan"


def test_waypoint_id_must_be_an_integer():
    type_error("id", W, position=[0, 0, 0], id=1.5)
    type_error("id", W, position=[0, 0, 0], id="one")
    type_error("id", W, position=[0, 0, 0], id=True)
    raises("id", W, position=[0, 0, 0], id=2**70)


# The C++ checks' messages, word for word (validate_minimum_derivative_input).
@pytest.mark.parametrize("waypoints, times, message", [
    ([], [], "waypoints: need at least 2, got 0"),
    (GOOD[:1], [], "waypoints: need at least 2, got 1"),
    (GOOD, [1.0], "segment_times: need 2 (one per segment), got 1"),
    (GOOD, [1.0, -1.0], "segment_times[1] must be > 0 and <= 1e+06, got -1"),
    (GOOD, [1.0, math.nan], "segment_times[1] must be > 0 and <= 1e+06, got nan"),
    ([W(position=[0, 0, 0]), W(position=[1, math.nan, 0])], [1.0],
     "waypoints[1].position[1] must be within [-1e+06, 1e+06], got nan"),
    ([W(position=[0, 0, 0], velocity=[math.inf, 0, 0]), W(position=[1, 0, 0])], [1.0],
     "waypoints[0].velocity[0] must be within [-1e+06, 1e+06], got inf"),
])
def test_solve_raises_the_cpp_message(waypoints, times, message):
    assert raises("", dyntraj.solve, waypoints, segment_times=times) == message


def test_solve_argument_types():
    type_error("waypoints", dyntraj.solve, "abc", [1.0])
    type_error("waypoints", dyntraj.solve, 5, [1.0])
    type_error("waypoints[1]", dyntraj.solve, [GOOD[0], [1, 2, 3]], [1.0])
    raises("segment_times", dyntraj.solve, GOOD, [[1.0, 2.0]])
    type_error("segment_times", dyntraj.solve, GOOD, ["a", "b"])
    type_error("segment_times", dyntraj.solve, GOOD, "12")
    type_error("segment_times", dyntraj.solve, GOOD, 2.0)
    raises("minimize", dyntraj.solve, GOOD, [1.0, 1.0], minimize="crackle")
    type_error("minimize", dyntraj.solve, GOOD, [1.0, 1.0], minimize=4)
    jerk_fixed = [W(position=[0, 0, 0], jerk=[0, 0, 0]), W(position=[1, 0, 0])]
    raises("waypoints[0].jerk is fixed", dyntraj.solve, jerk_fixed, [1.0], minimize="jerk")


def test_allocate_times_errors():
    type_error("velocity", dyntraj.allocate_times, GOOD, velocity="fast", acceleration=5)
    type_error("velocity", dyntraj.allocate_times, GOOD, velocity=True, acceleration=5)
    raises("limits", dyntraj.allocate_times, GOOD, velocity=-1, acceleration=5)
    raises("limits", dyntraj.allocate_times, GOOD, velocity=math.nan, acceleration=5)
    raises("waypoints", dyntraj.allocate_times, GOOD[:1], velocity=5, acceleration=5)
    raises("fixed_segment_times", dyntraj.allocate_times, GOOD, velocity=5, acceleration=5,
           fixed_segment_times=[1.0])
    type_error("rest_to_rest", dyntraj.allocate_times, GOOD, velocity=5, acceleration=5, rest_to_rest=1)
    raises("max_evaluations", dyntraj.allocate_times, GOOD, velocity=5, acceleration=5, max_evaluations=-1)
    type_error("max_evaluations", dyntraj.allocate_times, GOOD, velocity=5, acceleration=5, max_evaluations=4.0)
    type_error("initial_segment_times", dyntraj.allocate_times, GOOD, velocity=5, acceleration=5,
               initial_segment_times=["1", "1"])
    with pytest.raises(TypeError):  # keywords only: the limits are never positional
        dyntraj.allocate_times(GOOD, 5, 5)


def test_sample_times_errors():
    traj = dyntraj.solve(GOOD, [1.0, 1.0])
    raises("times", traj.sample, np.zeros((2, 2)))
    raises("times[1] is not finite", traj.sample, [0.0, math.nan])
    raises("times[0] is not finite", traj.sample, [math.inf])
    type_error("times", traj.sample, ["x"])
    type_error("times", traj.sample, None)
    type_error("times", traj.sample, 1.0)
    type_error("t", traj.evaluate, "now")
    raises("order", traj.max_norm, 9)
    raises("coefficients", dyntraj.Trajectory, [1.0], np.zeros((2, 3, 4)))
    raises("segment_durations[0]", dyntraj.Trajectory, [-1.0], np.zeros((1, 3, 4)))


def test_dynamic_trajectory_options_errors():
    D = dyntraj.DynamicTrajectory
    type_error("DynamicTrajectory() missing 1 required keyword-only argument: 'limits'", D)
    type_error("limits", D, limits=5)
    raises("limits: unknown key", D, limits=dict(velocity=5, acceleration=5, snap=1))
    raises("limits: velocity and acceleration", D, limits=dict(velocity=5))
    raises("clock", D, limits=LIMITS, clock="sundial")
    type_error("DynamicTrajectory() got an unexpected keyword argument 'colour'", D, limits=LIMITS,
               colour="red")
    raises("policy", D, limits=LIMITS, policy="yolo")
    raises("modifier", D, limits=LIMITS, modifier="square")
    type_error("start", D, start=[0, 0, 0], limits=LIMITS)
    type_error("clock", D, limits=LIMITS, clock=1)
    type_error("warm_start", D, limits=LIMITS, warm_start="yes")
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
    type_error("id", dt.modify_waypoint, "one", [1, 2, 3])
    type_error("t", dt.set_time, None)
    raises("t must be finite, got nan", dt.set_time, math.nan)
    raises("t must be finite, got inf", dt.set_time, math.inf)
    type_error("waypoints", dt.append_waypoints, W(position=[9, 9, 9]))
    assert [(w.id, w.position.tolist()) for w in dt.waypoints()] == before
    for name, values in dt.sample(np.linspace(0, 5, 11)).items():
        np.testing.assert_array_equal(values, sample_before[name])
    # Rejections the C++ API reports as outcomes, not exceptions.
    r = dt.modify_waypoint(42, [1, 2, 3])
    assert r.outcome == "rejected" and not r.accepted and "42" in r.reason
    r = dt.modify_waypoint(1, [math.nan, 0, 0])
    assert r.outcome == "rejected" and r.reason


def test_race_errors():
    type_error("race() got an unexpected keyword argument 'colour'", dyntraj.race, colour="red")
    raises("strategy", dyntraj.race, strategy="fastest")
    raises("modifier", dyntraj.race, modifier="square")
    raises("laps", dyntraj.race, laps=0)
    raises("speed_limit", dyntraj.race, speed=-1.0)
    raises("seed", dyntraj.race, seed=-1)
    raises("heading", dyntraj.race, heading="sideways")
    type_error("speeds", dyntraj.sweep, speeds="fast")
    type_error("strategies[1]", dyntraj.sweep, strategies=["full", 3])
    assert raises("speeds[1]", dyntraj.sweep, speeds=[10.0, -1.0]) == \
        "speeds[1]: speed_limit must be a finite number > 0"
    raises("gate_speeds[0]", dyntraj.sweep, gate_speeds=[11.0])
    raises("noises[1]", dyntraj.sweep, noises=[0.0, -0.1])
    raises("headings[0]", dyntraj.sweep, headings=["sideways"])
    type_error("executor", dyntraj.sweep, executor="dask")
    type_error("scenario", dyntraj.race, scenario=5)
    type_error("config", dyntraj._dyntraj._run_race, [1, 2])
    with pytest.raises(ValueError, match="scenario: cannot read"):
        dyntraj.race(scenario="no/such/scenario.json")


def test_sample_out_errors():
    traj = dyntraj.solve(GOOD, [1.0, 1.0])
    S = traj.sample(np.linspace(0, 2, 5))
    raises("out", traj.sample, [0.0], out=S)  # 1 time, arrays of 5
    type_error("out", traj.sample, S["t"], out=[1, 2])
    type_error('out["snap"]', traj.sample, S["t"], out=dict(S, snap=S["snap"].tolist()))
    raises('out["snap"]: missing', traj.sample, S["t"], out={k: v for k, v in S.items() if k != "snap"})
    raises('out["jerk"]', traj.sample, S["t"], out=dict(S, jerk=S["jerk"].astype(np.float32)))
    raises('out["jerk"]', traj.sample, S["t"], out=dict(S, jerk=np.asfortranarray(S["jerk"][:, ::-1])))
    S["velocity"].setflags(write=False)
    raises('out["velocity"]: is read-only', traj.sample, S["t"], out=S)


NON_FINITE = [math.nan, math.inf, -math.inf, np.float64(math.nan), np.array(math.inf)]


@pytest.mark.parametrize("t", NON_FINITE)
def test_non_finite_times_raise_naming_the_argument(t):
    traj = dyntraj.solve(GOOD, [1.0, 1.0])
    dt = dyntraj.DynamicTrajectory(limits=LIMITS, computation_time=0.01)
    dt.set_waypoints(GOOD)
    dt.set_time(0.5)
    for call in (traj.evaluate, dt.evaluate, dt.preview, dt.set_time):
        assert raises("t", call, t).startswith("t must be finite, got ")
    assert dt.now == 0.5  # unchanged by the refused calls


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_sample_times_name_the_index(bad):
    traj = dyntraj.solve(GOOD, [1.0, 1.0])
    dt = dyntraj.DynamicTrajectory(limits=LIMITS, computation_time=0.01)
    dt.set_waypoints(GOOD)
    times = np.linspace(0.0, 2.0, 7)
    times[4] = bad
    for sample in (traj.sample, dt.sample):
        assert raises("times[4]", sample, times) == "times[4] is not finite"
        assert raises("times[0]", sample, [bad, 1.0]) == "times[0] is not finite"
    assert raises("times[4]", dyntraj._dyntraj._sample_loop_seconds, traj, times) == "times[4] is not finite"


@pytest.mark.parametrize("name, value", [("speeds", "10"), ("delays", "0"), ("strategies", "full"),
                                         ("modifiers", "bump"), ("headings", "velocity"),
                                         ("gate_speeds", "0.5"), ("noises", "0"), ("speeds", 10),
                                         ("strategies", None)])
def test_sweep_lists_refuse_a_string_or_a_scalar(name, value):
    # A str is iterable: "10" would run the speeds 1 and 0.
    message = type_error(name, dyntraj.sweep, **{name: value}, seeds=1, laps=1)
    assert message.startswith(f"{name}: expected a sequence"), message


def test_sweep_refuses_the_keywords_its_grid_sets():
    for key, grid in [("speed", "speeds"), ("delay", "delays"), ("strategy", "strategies"),
                      ("modifier", "modifiers"), ("seed", "first_seed")]:
        assert type_error("sweep()", dyntraj.sweep, **{key: dyntraj.race_config()[key]}) == \
            f"sweep() got an unexpected keyword argument '{key}' (the grid's {grid} sets it)"
    for key, grid in [("heading", "headings"), ("gate_speed", "gate_speeds"), ("perception_noise", "noises")]:
        type_error(f"sweep() got both {key}= and {grid}=", dyntraj.sweep,
                   **{key: dyntraj.race_config()[key], grid: [dyntraj.race_config()[key]]})


def test_every_other_time_or_duration_refuses_non_finite_values():
    dt = dyntraj.DynamicTrajectory(limits=LIMITS, computation_time=0.01)
    dt.set_waypoints(GOOD)
    D = dyntraj.DynamicTrajectory
    for field, call in [
            ("state.position[0]", lambda: dyntraj.flat_outputs(dyntraj.State(position=[math.nan, 0, 0]))),
            ("simulated_computation_time", lambda: D(limits=LIMITS, computation_time=math.inf)),
            ("added_delay", lambda: D(limits=LIMITS, added_delay=math.nan)),
            ("regeneration_hold", lambda: D(limits=LIMITS, regeneration_hold=math.nan)),
            ("seconds", lambda: dt.set_computation_time(3, math.nan)),
            ("max_wall_time", lambda: dyntraj.allocate_times(GOOD, velocity=5, acceleration=5,
                                                             max_wall_time=math.nan)),
            ("initial_segment_times[0]", lambda: dyntraj.allocate_times(
                GOOD, velocity=5, acceleration=5, initial_segment_times=[math.nan, 1.0])),
            ("segment_durations[0]", lambda: dyntraj.Trajectory([math.inf], np.zeros((1, 3, 4)))),
            ("delay", lambda: dyntraj.race(delay=math.nan)),
            ("nominal_computation_time", lambda: dyntraj.race(computation_time=math.inf)),
            ("delays[0]", lambda: dyntraj.sweep(delays=[math.nan]))]:
        raises(field, call)
    assert dt.modify_waypoint(1, [4, 2, 1], yaw=math.nan).outcome == "rejected"  # an outcome
