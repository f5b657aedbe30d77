"""Sweeps: one engine for every many-simulation job.

Parameter studies, phase diagrams, uncertainty bands and fits all run many independent
simulations. They share this engine:

- :mod:`.design` — the points: full grids (linear or log axes), lists, Latin hypercube
  and Sobol samples (:func:`grid`, :func:`from_list`, :func:`latin_hypercube`,
  :func:`sobol`, :func:`design_from_config`);
- :mod:`.executors` — where points run: :class:`SerialExecutor`, local processes
  (:class:`ProcessExecutor`, default) or a Dask cluster (:class:`DaskExecutor`), in
  chunks of points (:class:`ChunkPolicy`);
- :mod:`.store` — the Zarr results store that xarray opens as one Dataset indexed by
  ``point`` (:class:`ResultsStore`, :func:`open_results`);
- :mod:`.engine` — :func:`run_sweep` (resumable, fault-tolerant, into a store),
  :func:`evaluate` (point dicts, in memory), :func:`map_points` and :class:`Mapper`
  (``pool.map`` drop-ins for features that keep their own bookkeeping, e.g. fits);
- :mod:`.layers` — :func:`unstack` (a grid store on its axes), :func:`classify` and
  :func:`growth_diagram` (growing / steady / shrinking / vanished per point);
- :mod:`.tasks` — :class:`SimulationTask` (a base run configuration + point overrides
  -> :func:`spheroid.simulate`, with a batch entry for chunks of points);
- :mod:`.cluster` — the ``[scheduler]`` table: SLURM / PBS clusters through
  dask-jobqueue, started, scaled and torn down around a command.

Examples
--------
>>> from spheroid.sweeps import grid, run_sweep, SimulationTask   # doctest: +SKIP
>>> task = SimulationTask.from_config("gel-0.7.toml", names=("k", "c_H"))
>>> summary = run_sweep(task, grid({"k": [1.5, 2.5], "c_H": [0.1, 0.32]}), "out.zarr")
"""

from __future__ import annotations

from .design import DESIGNS, Design, design_from_config, from_list, grid, latin_hypercube, sobol
from .engine import Mapper, PointError, SweepSummary, evaluate, map_points, run_sweep, sweep_status
from .executors import (
    DASK_INSTALL_HINT,
    EXECUTORS,
    ChunkPolicy,
    DaskExecutor,
    Executor,
    ProcessExecutor,
    SerialExecutor,
    default_workers,
    make_executor,
)
from .layers import OUTCOMES, classify, growth_diagram, unstack
from .store import OK_STATUSES, PENDING, ResultsStore, open_results
from .tasks import SWEEPABLE, SimulationTask, StandInTask, null_task

__all__ = [
    "DESIGNS", "Design", "grid", "from_list", "latin_hypercube", "sobol",
    "design_from_config",
    "run_sweep", "evaluate", "map_points", "Mapper", "PointError", "SweepSummary",
    "sweep_status",
    "EXECUTORS", "Executor", "SerialExecutor", "ProcessExecutor", "DaskExecutor",
    "make_executor", "DASK_INSTALL_HINT", "ChunkPolicy", "default_workers",
    "ResultsStore", "open_results", "PENDING", "OK_STATUSES",
    "SimulationTask", "null_task", "StandInTask", "SWEEPABLE",
    "unstack", "classify", "growth_diagram", "OUTCOMES",
]
