"""dyntraj: quadrotor trajectories that change while they are flown.

A thin layer over the C++ library: minimum-derivative solves (``solve``), time allocation under
limits (``allocate_times``), a heading ψ where waypoints give a yaw, the flat outputs
(``flat_outputs``: attitude, thrust, body rates), the ``DynamicTrajectory`` whose waypoints move while it is flown, and
the race simulator (``race``, ``sweep``). Units are SI throughout: m, s, m/s, m/s², m/s³, m/s⁴.
Vectors come back as float64 numpy arrays of shape (3,), samples as (N, 3). Invalid input raises
``InvalidInput`` (a ``ValueError``) with the C++ library's message, which names the field.
See docs/python.md.
"""

import os

from ._dyntraj import (  # noqa: F401  (re-exported)
    AllocationResult,
    DynamicTrajectory,
    InvalidInput,
    ModificationResult,
    State,
    Trajectory,
    Waypoint,
    __version__,
    allocate_times,
    flat_outputs,
    solve,
)
from . import _dyntraj

__all__ = [
    "AllocationResult",
    "DynamicTrajectory",
    "InvalidInput",
    "ModificationResult",
    "State",
    "Trajectory",
    "Waypoint",
    "__version__",
    "allocate_times",
    "flat_outputs",
    "race",
    "race_config",
    "solve",
    "sweep",
]

#: The grid of ``dyntraj race --sweep`` (sim/sweep.hpp).
SWEEP_SPEEDS = (5.0, 10.0, 15.0, 20.0)
SWEEP_DELAYS = (0.0, 0.5, 1.0)
SWEEP_STRATEGIES = ("full", "regen-only", "lgm-only", "ideal")


def _with_scenario(scenario, options):
    """``options`` with the scenario file's JSON text under "scenario" (read here, so the config
    dicts a sweep ships to other processes or machines carry the track themselves)."""
    if scenario is None:
        return options
    try:
        with open(os.fspath(scenario), encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise InvalidInput(f"scenario: cannot read {scenario}: {e.strerror}") from None
    return {"scenario": text, **options}


def race_config(scenario=None, **options):
    """The complete, checked configuration of one race for the keywords of :func:`race`: a dict
    that :func:`race` and :func:`sweep` workers accept. Raises InvalidInput (ValueError)."""
    return _dyntraj._race_config(**_with_scenario(scenario, options))


def race(scenario=None, **options):
    """Flies one simulated race through moving gates and returns its summary row (a dict).

    Keywords mirror ``dyntraj race`` (docs/cli.md): ``speed`` [m/s], ``acceleration`` [m/s²],
    ``delay`` [s], ``strategy`` ('full' | 'regen-only' | 'lgm-only' | 'ideal'), ``modifier``
    ('gaussian' | 'bump'), ``seed``, ``laps``, ``gate_speed`` [m/s], ``threshold`` [m],
    ``perception_noise`` [m], ``hold_time`` [s], ``computation_time`` [s],
    ``measured_computation``; also ``minimize``, ``perception_rate`` [Hz],
    ``state_noise_position`` [m], ``state_noise_velocity`` [m/s]. ``scenario``: a scenario file
    (e.g. ``sim/scenarios/split-s.json``, keys in docs/cli.md); the keywords override it.
    Deterministic for the same keywords unless
    ``measured_computation=True``. The GIL is released while the race runs.
    """
    return _dyntraj._run_race(_dyntraj._race_config(**_with_scenario(scenario, options)))


def _run_one(config):
    """One row for one configuration dict: what an executor's workers run (module level, so it
    pickles by name)."""
    return _dyntraj._run_race(config)


def sweep(speeds=SWEEP_SPEEDS, delays=SWEEP_DELAYS, strategies=SWEEP_STRATEGIES,
          modifiers=("bump",), seeds=5, first_seed=1, executor=None, threads=0,
          scenario=None, **options):
    """Runs the race for every speed [m/s] × delay [s] × strategy × seed (× modifier), in the
    order of ``dyntraj race --sweep``: modifier, speed, delay, strategy, seed (``ideal`` once per
    speed and seed, with delay 0). Other keywords are :func:`race`'s and apply to every run.

    ``executor``: None runs the races on ``threads`` C++ threads in this process (0: one per
    core); otherwise any ``concurrent.futures.Executor`` (e.g. a ``ProcessPoolExecutor``) or a
    ``dask.distributed.Client``: each race is one ``executor.submit(...)``. The rows are the same
    either way (same seeds, same rows), in the same order. Returns a list of dicts (summary keys
    first), ready for ``pandas.DataFrame(rows)``.
    """
    configs = _dyntraj._sweep_configs(_with_scenario(scenario, dict(options)), list(speeds), list(delays), list(strategies),
                                      list(modifiers), seeds, first_seed)
    if executor is None:
        return _dyntraj._run_races(configs, threads)
    futures = [executor.submit(_run_one, config) for config in configs]
    return [future.result() for future in futures]
