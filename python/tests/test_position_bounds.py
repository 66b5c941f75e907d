"""Position bounds from Python: allocate_times(position_min=, position_max=) and the dynamic
trajectory's limits dict, checked against the C++ contract (exact extent, named errors)."""
import math

import numpy as np
import pytest

import dyntraj

# A dive: from 1 m at 4 m/s down towards a point 1 m up, 6 m away; unbounded it dips under 0.5 m.
DIVE = [dyntraj.Waypoint(id=0, position=[0, 0, 1], velocity=[2, 0, -4]),
        dyntraj.Waypoint(id=1, position=[6, 0, 1])]


def dive(**bounds):
    return dyntraj.allocate_times(DIVE, velocity=6.0, acceleration=25.0, minimize="jerk",
                                  rest_to_rest=False, **bounds)


def test_the_floor_is_kept_and_the_extent_reported():
    free = dive()
    assert free.min_position[2] < 0.45
    bounded = dive(position_min=[None, None, 0.5])
    assert bounded.ok
    assert bounded.min_position.shape == (3,)
    assert bounded.min_position[2] >= 0.5 - 1e-9
    assert bounded.min_position[2] <= 0.5 + 1e-4  # it touches the floor, no more
    samples = bounded.trajectory.sample(np.linspace(0, bounded.duration, 2001))
    assert samples["position"][:, 2].min() >= bounded.min_position[2] - 1e-12
    assert np.all(bounded.max_position >= samples["position"].max(axis=0) - 1e-12)


def test_bad_corners_are_named():
    with pytest.raises(TypeError, match="position_min"):
        dive(position_min=[0.0, 1.0])
    with pytest.raises(TypeError, match=r"position_max\[1\]"):
        dive(position_max=[None, "high", None])
    with pytest.raises(dyntraj.InvalidInput, match=r"position_min\[2\]"):
        dive(position_min=[None, None, math.nan])
    with pytest.raises(dyntraj.InvalidInput, match=r"position_max\[2\]"):
        dive(position_min=[None, None, 2.0], position_max=[None, None, 1.0])


def test_a_waypoint_outside_the_box_is_infeasible():
    r = dive(position_min=[None, None, 1.5])
    assert not r.ok
    assert "waypoints[0]" in r.message and "position_min[2]" in r.message


def test_the_dynamic_trajectory_keeps_and_checks_its_box():
    limits = dict(velocity=5.0, acceleration=8.0, position_min=[None, None, 0.3])
    traj = dyntraj.DynamicTrajectory(start=dyntraj.State(position=[0, 0, 1]), limits=limits,
                                     clock="simulated")
    traj.set_waypoints([dyntraj.Waypoint(id=1, position=[5, 0, 1]),
                        dyntraj.Waypoint(id=2, position=[10, 3, 0.5])])
    t = np.linspace(0, 8, 801)
    assert traj.sample(t)["position"][:, 2].min() >= 0.3 - 1e-9
    r = traj.modify_waypoint(2, [10, 3, 0.1])
    assert not r.accepted and "position_min[2]" in r.reason
    with pytest.raises(dyntraj.InvalidInput, match="position_max"):
        dyntraj.DynamicTrajectory(start=dyntraj.State(position=[0, 0, 1]),
                                  limits=dict(limits, position_max=[None, None, 0.2]),
                                  clock="simulated")
