"""The GIL is released around the long C++ calls: another Python thread keeps running while one
thread is inside sample, allocate_times, a regeneration or a race."""
import threading
import time

import numpy as np

import dyntraj

EDGE = 0.25  # fraction of the call's duration left out at each end: thread start-up, the switch
# interval and, on a loaded machine, the wait between the call's return and its exit stamp


def progress_during(call, min_duration=0.15):
    """Runs `call` on a thread (growing its size until it lasts min_duration) and counts the main
    thread's loop iterations that fall strictly inside the middle of the call. Holding the GIL,
    the count is 0."""
    for size in [1, 4, 16, 64, 256]:
        window = {}

        def worker():
            window["enter"] = time.perf_counter()
            call(size)
            window["exit"] = time.perf_counter()

        stamps = []
        th = threading.Thread(target=worker)
        th.start()
        while th.is_alive():
            stamps.append(time.perf_counter())
        th.join()
        if window["exit"] - window["enter"] >= min_duration:
            edge = EDGE * (window["exit"] - window["enter"])
            lo, hi = window["enter"] + edge, window["exit"] - edge
            return sum(lo < s < hi for s in stamps)
    raise AssertionError("the call never lasted long enough to measure")


def test_two_threads_progress_during_sample():
    traj = dyntraj.solve([dyntraj.Waypoint(position=[0, 0, 0]), dyntraj.Waypoint(position=[1, 2, 3]),
                          dyntraj.Waypoint(position=[4, 0, 1])], [1.0, 2.0])
    times = np.linspace(0, traj.duration, 200_000)
    assert progress_during(lambda k: [traj.sample(times) for _ in range(k)]) > 100


def test_two_threads_progress_during_allocation():
    rng = np.random.default_rng(1)
    points = np.cumsum(rng.uniform(-3, 3, (256 * 100, 3)), axis=0)
    wps = [dyntraj.Waypoint(position=p) for p in points]
    # The size grows the problem (the optimiser may converge before any evaluation budget).
    assert progress_during(lambda k: dyntraj.allocate_times(
        wps[:100 * k], velocity=5, acceleration=5, max_evaluations=400)) > 100


def test_two_threads_progress_during_a_regeneration():
    rng = np.random.default_rng(2)
    points = np.cumsum(rng.uniform(-3, 3, (256 * 50, 3)), axis=0)

    def regenerate(k):
        dt = dyntraj.DynamicTrajectory(limits=dict(velocity=5, acceleration=5), computation_time=0.01)
        dt.set_waypoints([dyntraj.Waypoint(position=p) for p in points[:50 * k]])

    assert progress_during(regenerate) > 100


def test_two_threads_progress_during_a_race():
    assert progress_during(lambda k: dyntraj.sweep(speeds=[10.0], delays=[0.5], strategies=["full"],
                                                   seeds=k, laps=1, threads=1)) > 100


def test_the_probe_sees_a_call_that_holds_the_gil():
    # sum over a range runs in C without ever releasing the GIL: no main-thread progress inside.
    assert progress_during(lambda k: sum(range(k * 2_000_000))) == 0
