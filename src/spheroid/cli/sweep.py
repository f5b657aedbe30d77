"""``spheroid sweep``: run a sweep of simulations from a TOML configuration.

``spheroid sweep CONFIG --out STORE [--scheduler ADDR|KIND] [--workers N] [--chunk N]``
where CONFIG is a ``spheroid run`` configuration plus a ``[sweep]`` table (and optionally
a ``[scheduler]`` table, :mod:`spheroid.sweeps.cluster`)::

    [sweep]
    design = "grid"                     # "grid" | "list" | "lhs" | "sobol"
    samples = 256                       # lhs / sobol only
    seed = 0                            # lhs / sobol only (default 0)
    retries = 2                         # restarts of a point whose worker died
    chunk = 50                          # simulations per task (default automatic)
    [sweep.parameters]
    k = [1.5, 2.5, 3.5]                 # grid / list: values; grid also {min, max, num, scale}
    c_H = [0.1, 0.32, 0.82]             # lhs / sobol: {min = 0.1, max = 1.0, scale = "log"}

Running the same command again resumes into the same store. ``spheroid sweep --status
STORE`` reports a store's progress and failures. No physics here: the command builds a
:class:`~spheroid.sweeps.SimulationTask` and a design and calls
:func:`~spheroid.sweeps.run_sweep`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..core.errors import ConfigError
from ._scheduler import add_scheduler_arguments, scheduler_session

__all__ = ["add_parser", "cmd_sweep"]


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Register the ``sweep`` subcommand."""
    p = subparsers.add_parser(
        "sweep", help="run many simulations (grid, list, Latin hypercube or Sobol design) "
        "into a resumable Zarr store, locally or on a Dask cluster",
        description="Run a sweep: CONFIG is a 'spheroid run' TOML plus a [sweep] table. "
        "Re-running the same command resumes: finished points are not recomputed.")
    p.add_argument("config", nargs="?", default=None, help="run configuration + [sweep] "
                   "table (TOML)")
    p.add_argument("--out", default=None, help="results store (a Zarr directory), e.g. "
                   "sweep.zarr; open it with xarray.open_zarr")
    p.add_argument("--overwrite", action="store_true",
                   help="delete the earlier results in --out and start over (default: "
                   "resume the same sweep; a store of another sweep is refused)")
    p.add_argument("--status", metavar="STORE", default=None,
                   help="report the progress and failures of a store and exit")
    p.add_argument("--executor", choices=("serial", "process", "dask"), default=None,
                   help="where simulations run (default: process, or dask with "
                   "--scheduler)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes (default: all cores); for dask without "
                   "--scheduler, the size of the local cluster")
    p.add_argument("--retries", type=int, default=None,
                   help="restarts of a point whose worker died (default: [sweep] retries "
                   "or 2)")
    p.add_argument("--retry-failed", action="store_true",
                   help="also rerun points recorded as failed")
    p.add_argument("--profiles", default="",
                   help="comma-separated fields stored on (time, xi) per point, e.g. "
                   "sigma_rr,c")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_scheduler_arguments(p)
    p.set_defaults(func=cmd_sweep)
    return p


def cmd_sweep(args: argparse.Namespace) -> int:
    """Entry point of ``spheroid sweep``; returns the exit code."""
    from .. import sweeps
    from ..io.config import load_config
    from ._output import prepare_output, write_marker

    if args.status is not None:
        if args.config is not None:
            raise ConfigError("give either CONFIG (to run) or --status STORE (to report), "
                              "not both")
        print(sweeps.sweep_status(args.status))
        return 0
    if args.config is None or args.out is None:
        raise ConfigError("usage: spheroid sweep CONFIG --out STORE (or spheroid sweep "
                          "--status STORE)")
    for name in ("workers", "retries"):
        value = getattr(args, name)
        if value is not None and value < (1 if name == "workers" else 0):
            raise ConfigError(f"--{name} must be >= {1 if name == 'workers' else 0}, got "
                              f"{value}")
    path = Path(args.config)
    cfg = load_config(path, extra_sections=("sweep", "scheduler"))
    table = cfg.extra.get("sweep")
    if table is None:
        raise ConfigError(f"{path}: no [sweep] table; add e.g.\n[sweep]\ndesign = \"grid\"\n"
                          "[sweep.parameters]\nk = [1.5, 2.5, 3.5]")
    if not isinstance(table, dict):
        raise ConfigError(f"{path}: [sweep] must be a table, got {table!r}")
    try:
        design = sweeps.design_from_config(table)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    retries = args.retries if args.retries is not None else table.get("retries", 2)
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ConfigError(f"{path}: [sweep] retries must be an integer >= 0, got {retries!r}")
    t_grid_end = None
    for col, name in enumerate(design.names):  # t_end swept: the grid runs to its largest
        if name in ("t_end", "time.t_end"):
            t_grid_end = float(design.values[:, col].max())
    profiles = tuple(p.strip() for p in args.profiles.split(",") if p.strip())
    task = sweeps.SimulationTask.from_config(cfg, names=design.names, t_grid_end=t_grid_end,
                                             profiles=profiles)
    chunk = args.chunk if args.chunk is not None else table.get("chunk")
    # the store is built atomically by run_sweep; the marker is added once it exists
    with prepare_output(args.out, overwrite=args.overwrite, kind="sweep",
                        create=False) as folder, \
            scheduler_session(args, path, quiet=args.quiet) as dask_ex:
        try:
            summary = sweeps.run_sweep(
                task, design, args.out, executor=dask_ex or args.executor,
                workers=args.workers, retries=retries, progress=not args.quiet,
                retry_failed=args.retry_failed, chunk=chunk,
                attrs={"config_toml": path.read_text(), "config_path": str(path.resolve())})
        except KeyboardInterrupt:
            from ._guard import note_interrupt

            if Path(args.out).is_dir():
                write_marker(args.out, "sweep")
                note_interrupt(f"finished points are saved in {args.out!r} "
                               f"(`spheroid sweep --status {args.out}`); run the same "
                               "command again to resume")
            raise
        write_marker(folder.path, "sweep")
    print(summary.report())
    return 0 if summary.complete else 1
