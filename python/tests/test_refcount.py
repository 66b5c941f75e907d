"""Reference counting: 10⁵ calls leak neither references (sys.getrefcount of the arguments, the
count of live objects) nor memory (RSS: Python objects, numpy arrays and C++ allocations alike)."""
import gc
import sys

import numpy as np

import dyntraj

N = 100_000


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096


def growth(work):
    """(live objects, RSS bytes) gained by N more calls after a warm-up."""
    work(N // 10)
    gc.collect()
    objects0, rss0 = len(gc.get_objects()), rss_bytes()
    work(N)
    gc.collect()
    return len(gc.get_objects()) - objects0, rss_bytes() - rss0


# One leaked numpy (3,) array per call would be over 10 MB (≥ 100 bytes each); one leaked State
# 12 MB (120 bytes).
LIMIT = 2_000_000


def test_calls_leak_nothing():
    wps = [dyntraj.Waypoint(position=[0, 0, 0]), dyntraj.Waypoint(position=[1, 2, 3], velocity=[0, 0, 0])]
    times = np.linspace(0, 1, 4)
    traj = dyntraj.solve(wps, [1.5])
    dt = dyntraj.DynamicTrajectory(dyntraj.State(position=[-1, 0, 0]),
                                   limits=dict(velocity=5, acceleration=5), computation_time=0.01)
    dt.set_waypoints(wps)
    refs = [sys.getrefcount(x) for x in (traj, times, wps[0], dt)]

    def work(n):
        for k in range(n):
            s = traj.evaluate(k * 1e-5)
            s.position, s.velocity, s.snap
            traj.sample(times)
            dt.evaluate(k * 1e-5).acceleration
            dyntraj.Waypoint(position=(k, 0, 0), velocity=[0, 0, 0])
            if k % 10 == 0:
                dyntraj.solve(wps, [1.5])
                dt.sample(times)

    objects, rss = growth(work)
    assert objects < 100 and rss < LIMIT, (objects, rss)
    assert [sys.getrefcount(x) for x in (traj, times, wps[0], dt)] == refs


def test_errors_leak_nothing():
    wps = [dyntraj.Waypoint(position=[0, 0, 0])]
    bad = np.array([0.0, np.nan])
    traj = dyntraj.solve(wps * 2, [1.0])
    refs = [sys.getrefcount(x) for x in (wps[0], bad)]

    def work(n):
        for _ in range(n):
            for call in (lambda: dyntraj.solve(wps, []), lambda: traj.sample(bad),
                         lambda: dyntraj.Waypoint(position=[1, 2]), lambda: traj.evaluate(zz=bad),
                         lambda: dyntraj.Waypoint(position=["1", "2", "3"]),
                         lambda: traj.evaluate(bad[1])):
                try:
                    call()
                except (ValueError, TypeError):
                    pass

    objects, rss = growth(work)
    assert objects < 100 and rss < LIMIT, (objects, rss)
    assert [sys.getrefcount(x) for x in (wps[0], bad)] == refs
