"""The heading ψ from Python: Waypoint and State fields, solve / allocate_times / DynamicTrajectory
with a yaw (met modulo 2π, the short way), yaw limits, flat_outputs, pickling, and the errors."""
import json
import math
import pickle

import numpy as np
import pytest

import dyntraj

W = dyntraj.Waypoint
REST = [0, 0, 0]
# 170° then −170°: the short way is +20°, not −340°.
YAWS = [math.radians(170.0), math.radians(-170.0), math.radians(100.0)]
TIMES = [2.0, 1.5, 1.8]


def course(**first):
    return [W(position=[0, 0, 1], velocity=REST, yaw=YAWS[0], **first),
            W(position=[4, 2, 1], yaw=YAWS[1]),
            W(position=[8, 0, 2]),  # free heading
            W(position=[9, -3, 2.5], velocity=REST, yaw=YAWS[2])]


def wrapped(x):
    """x reduced to [−π, π]."""
    return math.remainder(x, 2 * math.pi)


def test_fields_default_to_free_and_read_back():
    w = W(position=[0, 0, 0])
    assert (w.yaw, w.yaw_rate, w.yaw_acceleration) == (None, None, None)
    w = W(position=[0, 0, 0], yaw=1, yaw_rate=0.5, yaw_acceleration=-0.25)
    assert (w.yaw, w.yaw_rate, w.yaw_acceleration) == (1.0, 0.5, -0.25)
    w.yaw_rate = None
    assert w.yaw_rate is None and "yaw=1" in repr(w)
    s = dyntraj.State(yaw=2.0, yaw_rate=-1.0, yaw_acceleration=3.0)
    assert (s.yaw, s.yaw_rate, s.yaw_acceleration) == (2.0, -1.0, 3.0)
    assert dyntraj.State().yaw == 0.0


def test_each_yaw_is_met_at_its_waypoint_time_the_short_way():
    traj = dyntraj.solve(course(), TIMES)
    assert traj.has_yaw and traj.yaw_coefficients.shape == (3, 6)  # minimum jerk: degree 5
    at = np.concatenate([[0.0], np.cumsum(TIMES)])
    psi = [traj.evaluate(t).yaw for t in at]
    for k in (0, 1, 3):
        target = YAWS[min(k, 2)]
        assert abs(wrapped(psi[k] - target)) <= 1e-9, (k, psi[k], target)
    assert psi[1] - psi[0] == pytest.approx(math.radians(20.0), abs=1e-9)  # 170° → −170°: +20°
    assert psi[3] - psi[1] == pytest.approx(math.radians(-90.0), abs=1e-9)  # −170° → 100°: −90°
    S = traj.sample(np.linspace(0, traj.duration, 400))
    assert np.max(np.abs(np.diff(S["yaw"]))) < 0.05  # continuous: no jump of 2π anywhere


def test_the_heading_equals_the_cli(cli_solve):
    problem = {"waypoints": [{"position": w.position.tolist(), **({"velocity": REST} if w.velocity is not None else {}),
                              **({"yaw": w.yaw} if w.yaw is not None else {})} for w in course()],
               "segment_times": TIMES, "yaw_minimize": "snap"}
    answer = cli_solve(problem)
    traj = dyntraj.solve(course(), TIMES, yaw_minimize="snap")
    np.testing.assert_allclose(traj.yaw_coefficients, answer["yaw_coefficients"], rtol=0, atol=1e-9)


def test_allocation_meets_the_yaw_limits():
    free = dyntraj.allocate_times(course(), velocity=5, acceleration=8)
    assert free.ok and free.max_yaw_rate > 0
    limit = free.max_yaw_rate / 2
    r = dyntraj.allocate_times(course(), velocity=5, acceleration=8, yaw_rate=limit, yaw_acceleration=4.0)
    assert r.ok and r.max_yaw_rate <= limit * (1 + 1e-9) and r.max_yaw_acceleration <= 4.0 * (1 + 1e-9)
    assert r.duration > free.duration  # the limit binds
    at = np.concatenate([[0.0], np.cumsum(r.segment_times)])
    for k in (0, 1, 3):
        assert abs(wrapped(r.trajectory.evaluate(at[k]).yaw - YAWS[min(k, 2)])) <= 1e-9


def test_a_dynamic_trajectory_flies_the_heading_within_its_limits():
    dt = dyntraj.DynamicTrajectory(start=dyntraj.State(position=[0, 0, 1], yaw=YAWS[0]),
                                   limits=dict(velocity=5, acceleration=5, yaw_rate=1.0),
                                   computation_time=0.05)
    dt.set_waypoints(course()[1:])
    times = dict(dt.waypoint_times())
    for w, target in zip(dt.waypoints(), [YAWS[1], None, YAWS[2]]):
        assert w.yaw == target
        if target is not None:
            assert abs(wrapped(dt.preview(times[w.id]).yaw - target)) <= 1e-9
    S = dt.sample(np.linspace(0, max(times.values()), 2000))
    assert np.max(np.abs(S["yaw_rate"])) <= 1.0 + 1e-6
    assert S["yaw"][0] == YAWS[0]


def test_a_moved_yaw_is_met_by_a_regeneration_and_by_a_heading_modifier():
    dt = dyntraj.DynamicTrajectory(start=dyntraj.State(position=[0, 0, 1]),
                                   limits=dict(velocity=5, acceleration=5), computation_time=0.05)
    dt.set_waypoints(course()[1:])
    first, last = dt.waypoints()[0], dt.waypoints()[-1]
    r = dt.modify_waypoint(last.id, last.position, yaw=1.0)  # far ahead: a regeneration
    assert r.outcome == "regenerate"
    dt.set_time(0.5)
    assert abs(wrapped(dt.preview(dict(dt.waypoint_times())[last.id]).yaw - 1.0)) <= 1e-9
    t_w = dict(dt.waypoint_times())[first.id]
    dt.set_time(t_w - 0.1)  # inside the security zone (5 × 0.05 s)
    r = dt.modify_waypoint(first.id, first.position, yaw=-2.0)
    assert r.outcome == "modifier", r
    assert abs(wrapped(dt.preview(t_w).yaw + 2.0)) <= 1e-9
    with pytest.raises(TypeError, match="^yaw: expected a number"):
        dt.modify_waypoint(first.id, first.position, yaw="north")


def test_flat_outputs_of_hover():
    f = dyntraj.flat_outputs(dyntraj.State(position=[1, 2, 3]))
    np.testing.assert_array_equal(f["attitude"], [1, 0, 0, 0])  # identity (w, x, y, z)
    assert f["collective_thrust"] == pytest.approx(9.81, abs=1e-12)
    np.testing.assert_array_equal(f["body_rate"], [0, 0, 0])
    np.testing.assert_array_equal(f["body_angular_acceleration"], [0, 0, 0])
    assert f["regime"] == "regular" and f["collective_thrust_rate"] == 0.0
    # Hovering while turning: a rotation about z by ψ, body rate (0, 0, ψ̇).
    f = dyntraj.flat_outputs(dyntraj.State(yaw=1.0, yaw_rate=0.5), vehicle=dict(gravity=9.0))
    np.testing.assert_allclose(f["attitude"], [math.cos(0.5), 0, 0, math.sin(0.5)], atol=1e-12)
    assert f["collective_thrust"] == pytest.approx(9.0, abs=1e-12)
    np.testing.assert_allclose(f["body_rate"], [0, 0, 0.5], atol=1e-12)


def test_pickles_keep_the_heading():
    traj = dyntraj.solve(course(), TIMES)
    again = pickle.loads(pickle.dumps(traj))
    np.testing.assert_array_equal(again.yaw_coefficients, traj.yaw_coefficients)
    assert again.evaluate(2.5).yaw == traj.evaluate(2.5).yaw
    w = pickle.loads(pickle.dumps(W(position=[0, 0, 0], yaw=1.0, yaw_rate=2.0)))
    assert (w.yaw, w.yaw_rate, w.yaw_acceleration) == (1.0, 2.0, None)
    s = pickle.loads(pickle.dumps(traj.evaluate(2.5)))
    assert (s.yaw, s.yaw_rate) == (traj.evaluate(2.5).yaw, traj.evaluate(2.5).yaw_rate)


def raises(field, call, *args, **kwargs):
    with pytest.raises(dyntraj.InvalidInput) as info:
        call(*args, **kwargs)
    assert field in str(info.value), str(info.value)


@pytest.mark.parametrize("name", ["yaw", "yaw_rate", "yaw_acceleration"])
def test_a_non_finite_heading_is_refused_naming_the_field(name):
    bad = course()
    bad[1] = W(position=[4, 2, 1], **{"yaw": 0.0, name: math.nan})
    field = f"waypoints[1].{name} is not finite"
    raises(field, dyntraj.solve, bad, TIMES)
    raises(field, dyntraj.allocate_times, bad, velocity=5, acceleration=8)
    dt = dyntraj.DynamicTrajectory(limits=dict(velocity=5, acceleration=5), computation_time=0.05)
    raises(field, dt.set_waypoints, bad)
    dt.set_waypoints(course())
    raises(f"waypoints[0].{name} is not finite", dt.append_waypoints, [bad[1]])
    raises(f"state.{name} is not finite", dyntraj.flat_outputs, dyntraj.State(**{name: math.inf}))
    with pytest.raises(TypeError, match=f"^{name}: expected a number"):
        W(position=[0, 0, 0], **{name: "north"})


def test_bad_limits_and_options_name_the_field():
    raises("waypoints[0].yaw_rate is given without a yaw", dyntraj.solve,
           [W(position=[0, 0, 0], yaw_rate=1.0), W(position=[1, 0, 0])], [1.0])
    raises("yaw_minimize", dyntraj.solve, course(), TIMES, yaw_minimize="crackle")
    raises("limits.yaw_rate", dyntraj.allocate_times, course(), velocity=5, acceleration=8, yaw_rate=0.0)
    for key in ("yaw_rate", "yaw_acceleration"):
        raises(f"limits.{key}", dyntraj.DynamicTrajectory,
               limits={"velocity": 5, "acceleration": 5, key: -1.0})
    raises("gravity must be finite and > 0", dyntraj.flat_outputs, dyntraj.State(), vehicle=dict(gravity=0.0))
    raises("vehicle: unknown key", dyntraj.flat_outputs, dyntraj.State(), vehicle=dict(mass=1.0))
