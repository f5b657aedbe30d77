"""``--scheduler ADDRESS | KIND`` and ``--chunk N``: one helper for every command that runs
many simulations (``sweep``, ``fit``, ``infer``).

:func:`add_scheduler_arguments` registers the options; :func:`scheduler_session` opens
the executor they (and the configuration's ``[scheduler]`` table) ask for — an external
Dask scheduler, a local Dask cluster or a SLURM / PBS cluster it starts, scales and tears
down (:mod:`spheroid.sweeps.cluster`) — or yields ``None`` when the command should use its
local processes.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import sys
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..core.errors import ConfigError

__all__ = ["add_scheduler_arguments", "scheduler_session", "scheduler_table",
           "scheduler_workers"]


def add_scheduler_arguments(p: argparse.ArgumentParser, *, chunk: bool = True) -> None:
    """Add ``--scheduler`` (and ``--chunk``) to a subcommand's parser."""
    p.add_argument("--scheduler", metavar="ADDR|KIND", default=None,
                   help="run on Dask: a scheduler address (tcp://10.0.0.5:8786), or "
                   "local, slurm, pbs or subprocess with the parameters of the "
                   "configuration's [scheduler] table (the cluster is started, scaled and "
                   "torn down by the command); needs pip install 'spheroid[dask]'")
    if chunk:
        p.add_argument("--chunk", type=int, default=None, metavar="N",
                       help="simulations sent to a worker per task (default: chosen from "
                       "the measured per-task overhead and cost per simulation)")


def scheduler_table(config_path: str | Path | None) -> dict[str, Any] | None:
    """The ``[scheduler]`` table of a TOML file (``None`` if absent or no file)."""
    if config_path is None:
        return None
    path = Path(config_path)
    if not path.is_file():
        return None
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError):
        return None  # the command's own reader reports the file's problem
    table = raw.get("scheduler")
    if table is not None and not isinstance(table, dict):
        raise ConfigError(f"{path}: [scheduler] must be a table, got {table!r}")
    return table


@contextlib.contextmanager
def scheduler_session(args: argparse.Namespace, config_path: str | Path | None = None,
                      *, quiet: bool = False) -> Iterator[Any]:
    """The Dask executor ``args.scheduler`` and ``[scheduler]`` ask for, or ``None``.

    ``--executor serial`` or ``process`` (where the command has it) runs locally and
    ignores the table.

    Raises :class:`~spheroid.ConfigError` for a bad option or table (naming the key, the
    value and what is allowed) before anything starts.
    """
    from ..sweeps.cluster import open_executor, resolve_scheduler

    chunk = getattr(args, "chunk", None)
    if chunk is not None and chunk < 1:
        raise ConfigError(f"--chunk must be >= 1 (simulations per task), got {chunk}")
    option = getattr(args, "scheduler", None)
    local = getattr(args, "executor", None) in ("serial", "process")
    if local and option is not None:
        raise ConfigError(f"--executor {args.executor} contradicts --scheduler {option}; "
                          "drop one of them")
    if local:  # an explicit local executor runs here whatever the [scheduler] table says
        yield None
        return
    try:
        spec = resolve_scheduler(option, scheduler_table(config_path))
    except ConfigError as exc:
        raise ConfigError(f"{config_path}: {exc}" if config_path else str(exc)) from None
    if spec is None:
        yield None
        return
    if spec.kind == "local" and getattr(args, "workers", None):
        spec = dataclasses.replace(spec, workers=args.workers)

    def log(line: str) -> None:
        if not quiet:
            print(f"spheroid: {line}", file=sys.stderr, flush=True)

    log(f"running on {spec.describe()}")
    with open_executor(spec, chunk=chunk, log=log) as ex:
        yield ex


def scheduler_workers(ex: Any, default: int | None) -> int | None:
    """Worker threads of an opened Dask executor's cluster (``default`` if unknown)."""
    client = getattr(ex, "client", None) or (ex._session[0] if getattr(ex, "_session", None)
                                             else None)
    expected = getattr(ex, "expected_threads", None)
    try:
        now = sum(client.nthreads().values()) if client is not None else 0
    except Exception:  # a cluster still waiting for its jobs
        now = 0
    return max(now, expected or 0) or default
