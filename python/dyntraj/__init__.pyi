"""Type stubs of the dyntraj package (python/dyntraj/__init__.py)."""
from typing import Any, Optional, Sequence

from ._dyntraj import (AllocationResult as AllocationResult, DynamicTrajectory as DynamicTrajectory,
                       InvalidInput as InvalidInput, ModificationResult as ModificationResult,
                       State as State, Trajectory as Trajectory, Waypoint as Waypoint,
                       __version__ as __version__, allocate_times as allocate_times,
                       flat_outputs as flat_outputs, solve as solve)

SWEEP_SPEEDS: tuple[float, ...]
SWEEP_DELAYS: tuple[float, ...]
SWEEP_STRATEGIES: tuple[str, ...]

def race_config(scenario: Optional[str] = None, **options: Any) -> dict[str, Any]: ...
def race(scenario: Optional[str] = None, **options: Any) -> dict[str, Any]: ...
def sweep(speeds: Sequence[float] = ..., delays: Sequence[float] = ..., strategies: Sequence[str] = ...,
          modifiers: Sequence[str] = ..., seeds: int = 5, first_seed: int = 1,
          executor: Optional[Any] = None,  # a concurrent.futures.Executor or a dask Client
          threads: int = 0, scenario: Optional[str] = None,
          **options: Any) -> list[dict[str, Any]]: ...
