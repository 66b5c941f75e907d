"""solve / allocate_times / Trajectory: equal to the C++ program's answers, exact analytic cases,
properties of every solution, shapes and dtypes."""
import math
import pickle

import numpy as np
import pytest

import dyntraj
from conftest import waypoints_of

REST = [0, 0, 0]
PROBLEM = {
    "minimize": "snap",
    "waypoints": [
        {"id": 0, "position": [0, 0, 1], "velocity": REST, "acceleration": REST, "jerk": REST},
        {"id": 1, "position": [4, 2, 1]},
        {"id": 2, "position": [8, 0, 2], "velocity": REST},
        {"id": 3, "position": [9, -3, 2.5]},
    ],
    "segment_times": [2.0, 1.5, 1.2],
}


def random_problem(rng, n, minimize):
    order = {"acceleration": 2, "jerk": 3, "snap": 4}[minimize]
    waypoints = []
    for i in range(n):
        w = {"id": i, "position": rng.uniform(-10, 10, 3).tolist()}
        for k, name in enumerate(["velocity", "acceleration", "jerk"], start=1):
            if k < order and rng.random() < 0.3:
                w[name] = rng.uniform(-2, 2, 3).tolist()
        waypoints.append(w)
    return {"minimize": minimize, "waypoints": waypoints,
            "segment_times": rng.uniform(0.3, 3.0, n - 1).tolist()}


def close(a, b, tol=1e-12):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape
    scale = max(1.0, float(np.max(np.abs(b))) if b.size else 1.0)
    assert np.max(np.abs(a - b), initial=0.0) <= tol * scale


@pytest.mark.parametrize("minimize", ["acceleration", "jerk", "snap"])
def test_coefficients_equal_the_cli(cli_solve, minimize):
    rng = np.random.default_rng(7)
    problems = [random_problem(rng, n, minimize) for n in (2, 3, 6, 11)]
    for problem in problems + ([PROBLEM] if minimize == "snap" else []):
        answer = cli_solve(problem)
        traj = dyntraj.solve(waypoints_of(problem), segment_times=problem["segment_times"],
                             minimize=problem["minimize"])
        close(traj.coefficients, answer["coefficients"])
        close(traj.segment_times, answer["segment_times"])
        assert traj.duration == pytest.approx(answer["duration"], rel=1e-12)
        assert traj.max_norm(1)[0] == pytest.approx(answer["max_speed"], rel=1e-12)


def test_allocation_equals_the_cli(cli_solve):
    problem = dict(PROBLEM, limits={"velocity": 5.0, "acceleration": 8.0})
    del problem["segment_times"]
    answer = cli_solve(problem)
    # The program leaves the ends as the input gives them (rest_to_rest off).
    res = dyntraj.allocate_times(waypoints_of(problem), velocity=5.0, acceleration=8.0,
                                 rest_to_rest=False)
    assert res.ok
    close(res.segment_times, answer["segment_times"])
    close(res.trajectory.coefficients, answer["coefficients"])
    assert res.cost == pytest.approx(answer["cost"], rel=1e-12)


def test_samples_equal_the_cli(cli_solve):
    times = np.linspace(0.0, sum(PROBLEM["segment_times"]), 37)
    answer = cli_solve(dict(PROBLEM, samples={"times": times.tolist()}))
    S = dyntraj.solve(waypoints_of(PROBLEM), PROBLEM["segment_times"]).sample(times)
    for name in ["position", "velocity", "acceleration", "jerk", "snap"]:
        expected = np.array([s[name] for s in answer["samples"]])
        close(S[name], expected, 1e-9)  # a breakpoint sample may come from the other segment


def test_two_free_waypoints_give_the_straight_line_at_constant_speed():
    a, b, T = np.array([1.0, -2.0, 0.5]), np.array([4.0, 2.0, 3.5]), 2.5
    for minimize in ["acceleration", "jerk", "snap"]:
        traj = dyntraj.solve([dyntraj.Waypoint(position=a), dyntraj.Waypoint(position=b)], [T],
                             minimize=minimize)
        for t in [0.0, 0.7, 1.9, T]:
            s = traj.evaluate(t)
            np.testing.assert_allclose(s.position, a + (b - a) * t / T, atol=1e-12)
            np.testing.assert_allclose(s.velocity, (b - a) / T, atol=1e-12)
            np.testing.assert_allclose(s.acceleration, 0.0, atol=1e-12)


def test_rest_to_rest_minimum_jerk_is_the_quintic():
    # One segment, rest at both ends: p(t) = a + (b − a)(10u³ − 15u⁴ + 6u⁵), u = t/T.
    a, b, T = np.array([0.0, 0.0, 1.0]), np.array([3.0, -1.0, 2.0]), 2.0
    traj = dyntraj.solve([dyntraj.Waypoint(position=a, velocity=REST, acceleration=REST),
                          dyntraj.Waypoint(position=b, velocity=REST, acceleration=REST)], [T],
                         minimize="jerk")
    for t in np.linspace(0, T, 9):
        u = t / T
        np.testing.assert_allclose(traj.evaluate(t).position,
                                   a + (b - a) * (10 * u**3 - 15 * u**4 + 6 * u**5), atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_every_solution_meets_its_waypoints(seed):
    rng = np.random.default_rng(seed)
    minimize = ["acceleration", "jerk", "snap"][seed % 3]
    problem = random_problem(rng, 2 + seed * 3, minimize)
    wps = waypoints_of(problem)
    traj = dyntraj.solve(wps, problem["segment_times"], minimize=minimize)
    breaks = np.concatenate([[0.0], np.cumsum(problem["segment_times"])])
    assert traj.duration == pytest.approx(breaks[-1], rel=1e-15)
    S = traj.sample(breaks)
    for i, w in enumerate(problem["waypoints"]):
        np.testing.assert_allclose(S["position"][i], w["position"], atol=1e-9)
        for name in ["velocity", "acceleration", "jerk"]:
            if name in w:
                np.testing.assert_allclose(S[name][i], w[name], atol=1e-8)


def test_sample_is_the_evaluate_loop_with_numpy_shapes():
    traj = dyntraj.solve(waypoints_of(PROBLEM), PROBLEM["segment_times"])
    times = np.concatenate([[-1.0], np.linspace(0, traj.duration, 101), [traj.duration + 3]])
    S = traj.sample(times)
    assert set(S) == {"t", "position", "velocity", "acceleration", "jerk", "snap", "yaw", "yaw_rate",
                      "yaw_acceleration"}
    for name in ["position", "velocity", "acceleration", "jerk", "snap"]:
        assert S[name].shape == (len(times), 3) and S[name].dtype == np.float64
        for k, t in enumerate(times):
            np.testing.assert_array_equal(S[name][k], getattr(traj.evaluate(t), name))
    for name in ["yaw", "yaw_rate", "yaw_acceleration"]:  # (N,), 0 without a heading
        assert S[name].shape == (len(times),) and S[name].dtype == np.float64
        np.testing.assert_array_equal(S[name], 0.0)
    assert S["t"].shape == (len(times),) and S["t"].dtype == np.float64
    # Ints, lists and non-contiguous views are converted; an empty list gives empty arrays.
    np.testing.assert_array_equal(traj.sample([0, 1, 2])["position"], traj.sample(np.array([0.0, 1.0, 2.0]))["position"])
    np.testing.assert_array_equal(traj.sample(times[::2])["velocity"], S["velocity"][::2])
    assert traj.sample([])["position"].shape == (0, 3)
    # Unsorted times give the same states as sorted ones (the loop's segment hint only speeds up).
    order = np.random.default_rng(3).permutation(len(times))
    for name in ["position", "velocity", "acceleration", "jerk", "snap"]:
        np.testing.assert_array_equal(traj.sample(times[order])[name], S[name][order])


def test_state_and_waypoint_values():
    s = dyntraj.solve(waypoints_of(PROBLEM), PROBLEM["segment_times"]).evaluate(0.0)
    for name in ["position", "velocity", "acceleration", "jerk", "snap"]:
        v = getattr(s, name)
        assert v.shape == (3,) and v.dtype == np.float64
    np.testing.assert_array_equal(s.position, [0, 0, 1])
    w = dyntraj.Waypoint(position=np.arange(3), velocity=(1, 2, 3), id=7)
    assert w.id == 7 and w.acceleration is None and w.jerk is None
    np.testing.assert_array_equal(w.position, [0, 1, 2])
    np.testing.assert_array_equal(w.velocity, [1, 2, 3])
    w.velocity = None
    assert w.velocity is None
    st = dyntraj.State(position=[1, 2, 3], velocity=[0, 1, 0])
    np.testing.assert_array_equal(st.velocity, [0, 1, 0])
    np.testing.assert_array_equal(st.snap, [0, 0, 0])


def test_trajectory_round_trips_through_pickle_and_its_arrays():
    traj = dyntraj.solve(waypoints_of(PROBLEM), PROBLEM["segment_times"])
    copies = [pickle.loads(pickle.dumps(traj)), dyntraj.Trajectory(traj.segment_times, traj.coefficients)]
    times = np.linspace(-0.5, traj.duration + 0.5, 53)
    for copy in copies:
        for name, values in traj.sample(times).items():
            np.testing.assert_array_equal(copy.sample(times)[name], values)


def test_allocation_respects_the_limits():
    wps = waypoints_of(PROBLEM)
    for v, a in [(2.0, 3.0), (5.0, 8.0), (12.0, 4.0)]:
        res = dyntraj.allocate_times(wps, velocity=v, acceleration=a)
        assert res.ok and res.status in {"converged", "evaluation_limit", "time_limit", "optimizer_failed"}
        assert res.max_speed <= v * (1 + 1e-9) and res.max_acceleration <= a * (1 + 1e-9)
        assert res.trajectory.max_norm(1)[0] == pytest.approx(res.max_speed, rel=1e-12)
        assert res.duration == pytest.approx(float(np.sum(res.segment_times)), rel=1e-12)
        assert res.trajectory is res.trajectory


def test_aggressiveness_shortens_within_the_limits_and_zero_is_the_default():
    rng = np.random.default_rng(7)
    points = np.cumsum(rng.normal(0.0, 2.0, size=(8, 3)), axis=0)
    wps = [dyntraj.Waypoint(position=p) for p in points]
    default = dyntraj.allocate_times(wps, velocity=5.0, acceleration=5.0)
    zero = dyntraj.allocate_times(wps, velocity=5.0, acceleration=5.0, aggressiveness=0.0)
    fast = dyntraj.allocate_times(wps, velocity=5.0, acceleration=5.0, aggressiveness=1.0)
    np.testing.assert_array_equal(zero.segment_times, default.segment_times)
    assert fast.ok and fast.duration < default.duration
    assert fast.trajectory.max_norm(1)[0] <= 5.0 * (1 + 1e-9)
    assert fast.trajectory.max_norm(2)[0] <= 5.0 * (1 + 1e-9)
    for bad in (-0.5, 1.5, float("nan")):
        with pytest.raises(ValueError, match="aggressiveness"):
            dyntraj.allocate_times(wps, velocity=5.0, acceleration=5.0, aggressiveness=bad)


def test_thrust_and_body_rate_limits_hold_on_dense_samples():
    rng = np.random.default_rng(11)
    points = np.cumsum(rng.normal(0.0, 2.0, size=(7, 3)), axis=0)
    wps = [dyntraj.Waypoint(position=p) for p in points]
    free = dyntraj.allocate_times(wps, velocity=5.0, acceleration=8.0, body_rate=1e6)
    thrust_max, thrust_min = 0.9 * free.max_thrust, 0.5 * (free.min_thrust + 9.81)
    body_rate = 0.7 * free.max_body_rate
    res = dyntraj.allocate_times(wps, velocity=5.0, acceleration=8.0, thrust_min=thrust_min,
                                 thrust_max=thrust_max, body_rate=body_rate)
    assert res.ok and res.duration > free.duration
    assert thrust_min * (1 - 1e-9) <= res.min_thrust and res.max_thrust <= thrust_max * (1 + 1e-9)
    assert 0.0 < res.max_body_rate <= body_rate * (1 + 1e-9)
    times = np.linspace(0.0, res.duration, 4001)
    thrust = np.linalg.norm(res.trajectory.sample(times)["acceleration"] + [0.0, 0.0, 9.81], axis=1)
    assert thrust_min * (1 - 1e-9) <= thrust.min() and thrust.max() <= thrust_max * (1 + 1e-9)
    rates = [np.linalg.norm(dyntraj.flat_outputs(res.trajectory.evaluate(t))["body_rate"])
             for t in times[::10]]
    assert max(rates) <= body_rate * (1 + 1e-9)
    for field, bad in [("thrust_max", dict(thrust_max=5.0)), ("thrust_min", dict(thrust_min=-1.0)),
                       ("body_rate", dict(body_rate=0.0)), ("gravity", dict(gravity=math.nan))]:
        with pytest.raises(ValueError, match=field):
            dyntraj.allocate_times(wps, velocity=5.0, acceleration=8.0, **bad)


def test_an_infeasible_allocation_returns_no_trajectory():
    wps = [dyntraj.Waypoint(position=[0, 0, 0], velocity=[9, 0, 0]), dyntraj.Waypoint(position=[5, 0, 0])]
    res = dyntraj.allocate_times(wps, velocity=5.0, acceleration=5.0)
    assert res.status == "infeasible" and not res.ok and res.trajectory is None and res.message


def test_sample_into_the_arrays_of_an_earlier_call():
    traj = dyntraj.solve(waypoints_of(PROBLEM), PROBLEM["segment_times"])
    first = traj.sample(np.linspace(0, 1, 50))
    times = np.linspace(1, traj.duration, 50)
    again = traj.sample(times, out=first)
    fresh = traj.sample(times)
    for name in ["position", "velocity", "acceleration", "jerk", "snap"]:
        assert again[name] is first[name]
        np.testing.assert_array_equal(again[name], fresh[name])


def test_waypoints_and_states_pickle():
    w = dyntraj.Waypoint(position=[1, 2, 3], acceleration=[0, 0, -1], id=4)
    back = pickle.loads(pickle.dumps(w))
    assert back.id == 4 and back.velocity is None and back.jerk is None
    np.testing.assert_array_equal(back.position, w.position)
    np.testing.assert_array_equal(back.acceleration, w.acceleration)
    assert pickle.loads(pickle.dumps(dyntraj.Waypoint(position=[0, 0, 0]))).id is None
    s = dyntraj.State(position=[1, 2, 3], velocity=[4, 5, 6], snap=[7, 8, 9])
    back = pickle.loads(pickle.dumps(s))
    for name in ["position", "velocity", "acceleration", "jerk", "snap"]:
        np.testing.assert_array_equal(getattr(back, name), getattr(s, name))
