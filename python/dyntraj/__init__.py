"""dyntraj: quadrotor trajectories that change while they are flown.

A thin layer over the C++ library: minimum-derivative solves (``solve``), time allocation under
limits (``allocate_times``), a heading ψ where waypoints give a yaw, the flat outputs
(``flat_outputs``: attitude, thrust, body rates), the ``DynamicTrajectory`` whose waypoints move
while it is flown, and the race simulator (``race``, ``sweep``). Units are SI throughout: m, s,
m/s, m/s², m/s³, m/s⁴. Vectors come back as float64 numpy arrays of shape (3,), samples as (N, 3).

Errors follow Python's convention and name the parameter: an unknown keyword or a value of the
wrong type (a str where numbers go, a float where an int goes) raises ``TypeError``; a value of
the right type that is invalid (out of range, non-finite where a finite one is needed, the wrong
shape) raises ``InvalidInput``, a ``ValueError`` carrying the C++ library's message where the C++
library checks. See docs/python.md.
"""

import inspect
import os
from typing import Any, Iterable, Optional, Sequence, Union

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

# The keywords of race() and race_config() besides scenario, as the module reads them.
_RACE_OPTIONS = tuple(_dyntraj._race_options())
# The race keywords a sweep's grid sets, each with the sweep parameter that sets it.
_GRID_SET = {"speed": "speeds", "delay": "delays", "strategy": "strategies",
             "modifier": "modifiers", "seed": "first_seed"}
# The race keywords a sweep takes either once (the keyword) or as a grid (the parameter).
_GRID_OR_ONE = {"heading": "headings", "gate_speed": "gate_speeds", "perception_noise": "noises"}

_Path = Union[str, os.PathLike[str]]  # a scenario file


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _check_options(function: str, options: dict, accepted: Sequence[str]) -> None:
    """TypeError, in Python's words, for a keyword not in ``accepted``."""
    for key in options:
        if key not in accepted:
            raise TypeError(f"{function}() got an unexpected keyword argument {key!r} "
                            f"(accepted: {', '.join(accepted)})")


def _sequence(parameter: str, value: Any) -> list:
    """``value`` as a list: any iterable but a str or bytes (which would split into characters);
    TypeError naming the parameter otherwise. The items are checked by the module."""
    if isinstance(value, (str, bytes)):
        raise TypeError(f"{parameter}: expected a sequence, got the string {_describe(value)}")
    try:
        return list(value)
    except TypeError:
        raise TypeError(f"{parameter}: expected a sequence, got {_describe(value)}") from None


def _with_scenario(scenario: Optional[_Path], options: dict) -> dict:
    """``options`` with the scenario file's JSON text under "scenario" (read here, so the config
    dicts a sweep ships to other processes or machines carry the track themselves)."""
    if scenario is None:
        return options
    try:
        path = os.fspath(scenario)
    except TypeError:
        raise TypeError(f"scenario: expected a path (str or os.PathLike), got "
                        f"{_describe(scenario)}") from None
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise InvalidInput(f"scenario: cannot read {scenario}: {e.strerror}") from None
    return {"scenario": text, **options}


def race_config(scenario: Optional[_Path] = None, **options: Any) -> dict[str, Any]:
    """The complete, checked configuration of one race for the keywords of :func:`race`: a dict
    that :func:`race` and :func:`sweep` workers accept. Raises TypeError for an unknown keyword or
    a wrong type, InvalidInput (ValueError) for a bad value."""
    _check_options("race_config", options, ("scenario",) + _RACE_OPTIONS)
    return _dyntraj._race_config(**_with_scenario(scenario, options))


def race(scenario: Optional[_Path] = None, **options: Any) -> dict[str, Any]:
    """Flies one simulated race through moving gates and returns its summary row (a dict): the
    keys of the program's summary.json in its order, then modifier, gate_speed, perception_noise,
    laps and diagnostics (docs/python.md).

    Keywords mirror ``dyntraj race`` (docs/cli.md): ``speed`` [m/s], ``acceleration`` [m/s²],
    ``delay`` [s], ``strategy`` ('full' | 'regen-only' | 'lgm-only' | 'ideal'), ``modifier``
    ('gaussian' | 'bump'), ``seed``, ``laps``, ``gate_speed`` [m/s], ``threshold`` [m],
    ``perception_noise`` [m], ``hold_time`` [s], ``heading`` ('constant' | 'velocity' |
    'next-gate'), ``computation_time`` [s], ``measured_computation``; also ``minimize``,
    ``aggressiveness``, ``perception_rate`` [Hz], ``state_noise_position`` [m],
    ``state_noise_velocity`` [m/s]; the perception model: ``map_error`` [m], ``range`` [m] (None:
    unlimited), ``field_of_view`` [°], ``min_detection_distance`` [m], ``dropout``, ``estimator``
    ('latest' | 'mean' | 'kalman'). ``scenario``: a scenario file (e.g.
    ``sim/scenarios/split-s.json``, keys in docs/cli.md); the keywords override it.
    Deterministic for the same keywords unless ``measured_computation=True``. The GIL is released
    while the race runs.
    """
    _check_options("race", options, ("scenario",) + _RACE_OPTIONS)
    return _dyntraj._run_race(_dyntraj._race_config(**_with_scenario(scenario, options)))


def _run_one(config: dict[str, Any]) -> dict[str, Any]:
    """One row for one configuration dict: what an executor's workers run (module level, so it
    pickles by name)."""
    return _dyntraj._run_race(config)


def sweep(speeds: Iterable[float] = SWEEP_SPEEDS, delays: Iterable[float] = SWEEP_DELAYS,
          strategies: Iterable[str] = SWEEP_STRATEGIES, modifiers: Iterable[str] = ("bump",),
          seeds: int = 5, first_seed: int = 1, executor: Optional[Any] = None, threads: int = 0,
          scenario: Optional[_Path] = None, *, headings: Optional[Iterable[str]] = None,
          gate_speeds: Optional[Iterable[float]] = None, noises: Optional[Iterable[float]] = None,
          **options: Any) -> list[dict[str, Any]]:
    """Runs the race for every heading × modifier × gate speed × noise × speed [m/s] × delay [s]
    × strategy × seed, in the order of ``dyntraj race --sweep``: ``ideal`` once per speed and
    seed, with delay 0. ``headings``, ``gate_speeds`` [m/s] and ``noises`` [m] default to the one
    value of the ``heading``, ``gate_speed`` and ``perception_noise`` keywords (or the scenario's);
    seeds run from ``first_seed`` on. Other keywords are :func:`race`'s and apply to every run; the
    ones the grid sets (``speed``, ``delay``, ``strategy``, ``modifier``, ``seed``) raise
    TypeError.

    ``executor``: None runs the races on ``threads`` C++ threads in this process (0: one per
    core); otherwise any ``concurrent.futures.Executor`` (e.g. a ``ProcessPoolExecutor``) or a
    ``dask.distributed.Client``: each race is one ``executor.submit(...)``. The rows are the same
    either way (same seeds, same rows), in the same order. Returns a list of dicts, one per race,
    each :func:`race`'s row.
    """
    for key, grid in _GRID_SET.items():
        if key in options:
            raise TypeError(f"sweep() got an unexpected keyword argument {key!r} "
                            f"(the grid's {grid} sets it)")
    own = [name for name in inspect.signature(sweep).parameters if name != "options"]
    _check_options("sweep", options, own + [key for key in _RACE_OPTIONS if key not in _GRID_SET])
    grids = {"headings": headings, "gate_speeds": gate_speeds, "noises": noises}
    for key, grid in _GRID_OR_ONE.items():
        if key in options and grids[grid] is not None:
            raise TypeError(f"sweep() got both {key}= and {grid}= (one value, or a list)")
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError("executor: expected a concurrent.futures.Executor or a "
                        f"dask.distributed.Client (anything with submit), got {_describe(executor)}")
    grids = {name: None if value is None else _sequence(name, value) for name, value in grids.items()}
    configs = _dyntraj._sweep_configs(
        _with_scenario(scenario, dict(options)), _sequence("speeds", speeds),
        _sequence("delays", delays), _sequence("strategies", strategies),
        _sequence("modifiers", modifiers), grids["headings"], grids["gate_speeds"],
        grids["noises"], seeds, first_seed)
    if executor is None:
        return _dyntraj._run_races(configs, threads)
    futures = [executor.submit(_run_one, config) for config in configs]
    return [future.result() for future in futures]
