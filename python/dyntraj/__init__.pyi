"""Type stubs of the dyntraj package (python/dyntraj/__init__.py)."""
import os
from typing import Any, Iterable, Optional, Union

from ._dyntraj import (AllocationResult as AllocationResult, DynamicTrajectory as DynamicTrajectory,
                       InvalidInput as InvalidInput, ModificationResult as ModificationResult,
                       State as State, Trajectory as Trajectory, Waypoint as Waypoint,
                       __version__ as __version__, allocate_times as allocate_times,
                       flat_outputs as flat_outputs, solve as solve)

SWEEP_SPEEDS: tuple[float, ...]
SWEEP_DELAYS: tuple[float, ...]
SWEEP_STRATEGIES: tuple[str, ...]

def race_config(scenario: Optional[Union[str, os.PathLike[str]]] = None,
                **options: Any) -> dict[str, Any]: ...
def race(scenario: Optional[Union[str, os.PathLike[str]]] = None,
         **options: Any) -> dict[str, Any]: ...
def sweep(speeds: Iterable[float] = (5.0, 10.0, 15.0, 20.0), delays: Iterable[float] = (0.0, 0.5, 1.0),
          strategies: Iterable[str] = ("full", "regen-only", "lgm-only", "ideal"),
          modifiers: Iterable[str] = ("bump",), seeds: int = 5,
          first_seed: int = 1,
          executor: Optional[Any] = None,  # a concurrent.futures.Executor or a dask Client
          threads: int = 0, scenario: Optional[Union[str, os.PathLike[str]]] = None, *,
          headings: Optional[Iterable[str]] = None, gate_speeds: Optional[Iterable[float]] = None,
          noises: Optional[Iterable[float]] = None, **options: Any) -> list[dict[str, Any]]: ...
