"""The sweep engine: run a task over a design into a results store, resumably.

:func:`run_sweep` is the one loop behind every many-simulation feature: parameter studies,
phase diagrams, uncertainty bands and fits give it their own task (a picklable callable
``point dict -> result dict``) and a :class:`~.design.Design`; the engine asks the store
which points are still pending, hands them to an executor, and writes each outcome as it
arrives. :func:`evaluate` is the same loop without a store, for callers (such as an
optimiser's population step) that want the results back in memory.
"""

from __future__ import annotations

import re
import sys
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError, SpheroidError
from .design import Design, from_list
from .executors import EXECUTORS, ChunkPolicy, Executor, as_chunk_policy, make_executor
from .store import OK_STATUSES, PENDING, ResultsStore

__all__ = ["run_sweep", "evaluate", "map_points", "Mapper", "PointError", "SweepSummary",
           "sweep_status"]


class PointError(SpheroidError, RuntimeError):
    """A point of :func:`map_points` raised or lost its worker (``on_error="raise"``)."""


@dataclass
class SweepSummary:
    """What a sweep did and where the store stands.

    Attributes
    ----------
    store : Path
    n_points : int
        Points in the design.
    n_skipped : int
        Points already finished in the store before this run (not recomputed).
    n_run : int
        Points finished by this run.
    counts : dict
        Points per status over the whole store after this run.
    failures : list of (index, status, message)
        Failed points over the whole store.
    wall_s : float
        Wall time of this run [s].
    executor : str
    """

    store: Path
    n_points: int
    n_skipped: int
    n_run: int
    counts: dict[str, int]
    failures: list[tuple[int, str, str]] = field(default_factory=list)
    wall_s: float = 0.0
    executor: str = ""

    @property
    def n_failed(self) -> int:
        return len(self.failures)

    @property
    def n_pending(self) -> int:
        return self.counts.get(PENDING, 0)

    @property
    def complete(self) -> bool:
        """Every point finished (successfully or not)."""
        return self.n_pending == 0

    def report(self, max_reasons: int = 5) -> str:
        """A human-readable account: counts per status and why points failed."""
        rate = self.n_run / self.wall_s if self.wall_s > 0 else float("nan")
        lines = [f"sweep {self.store}: {self.n_points} points; this run finished {self.n_run} "
                 f"in {self.wall_s:.1f} s ({rate:.2f} points/s, {self.executor}); "
                 f"{self.n_skipped} were already done",
                 "status: " + ", ".join(f"{k} {v}" for k, v in sorted(self.counts.items()))]
        if self.failures:
            lines.append(f"{self.n_failed} point(s) failed:")
            by_reason = Counter((st, _first_line(msg)) for _, st, msg in self.failures)
            for (st, msg), n in by_reason.most_common(max_reasons):
                example = next(i for i, s, m in self.failures
                               if s == st and _first_line(m) == msg)
                lines.append(f"  {n} x {st}: {msg} (e.g. point {example})")
            if len(by_reason) > max_reasons:
                lines.append(f"  ... and {len(by_reason) - max_reasons} other reason(s); "
                             "see the store's 'message' variable")
        if self.n_pending:
            lines.append(f"{self.n_pending} point(s) still pending: run the same command again "
                         "to resume")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.report()


def _first_line(msg: str, width: int = 160) -> str:
    """The first line of ``msg`` with numbers replaced by '#', to group similar reasons."""
    line = (msg or "").strip().splitlines()[0] if (msg or "").strip() else ""
    line = re.sub(r"[-+]?\d+(\.\d*)?([eE][-+]?\d+)?", "#", line)
    return line if len(line) <= width else line[: width - 3] + "..."


def _task_name(task: Any) -> str:
    name = getattr(task, "sweep_name", None)
    if name:
        return str(name)
    t = task if hasattr(task, "__qualname__") else type(task)
    return f"{t.__module__}.{t.__qualname__}"


def _as_design(design: Design | Sequence[Mapping[str, float]]) -> Design:
    if isinstance(design, Design):
        return design
    points = list(design)
    if not points:
        raise ConfigError("the sweep has no points")
    names = list(points[0])
    for i, p in enumerate(points):
        if list(p) != names:
            raise ConfigError(f"sweep point {i} has names {list(p)}, expected {names} (every "
                              "point must give the same names)")
    return from_list({n: [p[n] for p in points] for n in names})


class _Points:
    """``(index, point)`` of the given indices, made one at a time (a 10⁶-point sweep
    never holds its point dicts in memory)."""

    def __init__(self, design: Design, indices: Sequence[int] | np.ndarray):
        self.design, self.indices = design, indices

    def __len__(self) -> int:
        return len(self.indices)

    def __iter__(self):
        for i in self.indices:
            yield int(i), self.design.point(int(i))


class _Progress:
    """Points done / failed, rate and time left: tqdm if installed, else plain lines."""

    def __init__(self, total: int, enabled: bool | Callable, initial_failed: int = 0):
        self.total, self.done, self.failed = total, 0, 0
        self.callback = enabled if callable(enabled) else None
        self.bar = None
        self.t0 = time.perf_counter()
        self._last = 0.0
        self.enabled = bool(enabled) and not callable(enabled) and total > 0
        if self.enabled:
            try:
                from tqdm import tqdm
                self.bar = tqdm(total=total, unit="sim", desc="sweep", dynamic_ncols=True,
                                file=sys.stderr)
            except ImportError:
                self.bar = None

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        if self.callback is not None:
            self.callback(self.done, self.failed, self.total)
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.set_postfix(failed=self.failed, refresh=False)
            self.bar.update(1)
            return
        now = time.perf_counter()
        if now - self._last > 2.0 or self.done == self.total:
            self._last = now
            el = now - self.t0
            rate = self.done / el if el > 0 else float("nan")
            left = (self.total - self.done) / rate if rate > 0 else float("nan")
            print(f"sweep: {self.done}/{self.total} done, {self.failed} failed, "
                  f"{rate:.2f} sim/s, {left:.0f} s left", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_sweep(task: Callable[[dict[str, float]], Mapping[str, Any]],
              design: Design | Sequence[Mapping[str, float]], store: str | Path, *,
              executor: str | Executor | None = "process", workers: int | None = None,
              scheduler: str | None = None, retries: int = 2,
              progress: bool | Callable[[int, int, int], None] = True,
              config: Any = None, retry_failed: bool = False,
              stop_after: int | None = None,
              attrs: Mapping[str, str] | None = None,
              chunk: int | ChunkPolicy | None = None) -> SweepSummary:
    """Run ``task`` on every pending point of ``design``, recording results in ``store``.

    Parameters
    ----------
    task : callable(point) -> dict
        Picklable (a top-level function or an instance of a top-level class) when the
        executor is not serial. The result dict has ``status`` (default ``"success"``),
        ``message`` and numbers or 1-D arrays; those are stored per point. A task may
        declare ``output_coords`` (dim -> values) and ``output_dims``
        (name -> (dims, dtype)) so that arrays such as ``R`` share a named ``time`` axis.
    design : Design or sequence of point dicts
        The points; their index is their identity in the store.
    store : path
        Zarr directory; created if absent, resumed if it holds the same sweep.
    executor : {"serial", "process", "dask"} or Executor
        Where points run (default: local processes on all cores).
    workers, scheduler
        Worker count; Dask scheduler address (implies the Dask executor).
    retries : int
        How many times a point whose worker died is started again before it is recorded
        as ``crashed``.
    progress : bool or callable(done, failed, total)
        Progress bar on stderr, or a callback.
    config : any JSON-like, optional
        The full configuration, recorded in the store and compared on resume.
    retry_failed : bool
        Also rerun points recorded as failed (e.g. crashed for lack of memory).
    stop_after : int, optional
        Stop after this many points of this run (the rest stay pending; used to test
        resuming, and to run a sweep in slices).
    attrs : mapping, optional
        Further attributes recorded in a new store (e.g. the TOML text); not compared
        on resume.
    chunk : int or ChunkPolicy, optional
        Points sent to a worker per task (default automatic: from the measured per-task
        overhead of the executor and cost per point, see
        :class:`~.executors.ChunkPolicy`); replaces the executor's own policy. Results
        and the store are the same whatever the chunking.

    Returns
    -------
    SweepSummary
        Counts per status, failures with their messages, wall time.
    """
    if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
        raise ConfigError(f"'retries' must be an integer >= 0, got {retries!r}")
    from ..core.version import __version__

    design = _as_design(design)
    if config is None and hasattr(task, "config_dict"):
        config = task.config_dict()
    t_start = time.perf_counter()
    rs = ResultsStore.create_or_resume(
        store, design, config=config, task_name=_task_name(task),
        coords=getattr(task, "output_coords", None), outputs=getattr(task, "output_dims", None),
        version=__version__, attrs=attrs,
        variable_attrs=getattr(task, "output_attrs", None))
    todo = rs.pending(retry_failed=retry_failed)
    n_skipped = len(design) - len(todo)
    if stop_after is not None:
        todo = todo[:stop_after]
    ex = make_executor(executor, workers=workers, scheduler=scheduler)
    if chunk is not None:  # the executor's own policy, so that its report names it
        ex.chunk = as_chunk_policy(chunk)
    n_run = 0
    bar = _Progress(len(todo), progress)
    try:
        if len(todo):
            for index, outcome, attempts in ex.map(task, _Points(design, todo), retries):
                rs.write(index, outcome, attempts)
                n_run += 1
                bar.update(str(outcome.get("status")) in OK_STATUSES)
    finally:
        rs.flush()
        bar.close()
    return SweepSummary(store=Path(store), n_points=len(design), n_skipped=n_skipped,
                        n_run=n_run, counts=rs.counts(), failures=rs.failures(),
                        wall_s=time.perf_counter() - t_start, executor=ex.describe())


def evaluate(task: Callable[[dict[str, float]], Mapping[str, Any]],
             points: Design | Sequence[Mapping[str, float]], *,
             executor: str | Executor | None = "serial", workers: int | None = None,
             scheduler: str | None = None, retries: int = 2,
             chunk: int | ChunkPolicy | None = None) -> list[dict[str, Any]]:
    """Run ``task`` on ``points`` and return the outcomes in point order (no store).

    The in-memory counterpart of :func:`run_sweep` for iterative callers (e.g. a fit
    evaluating a population of parameter vectors): same executors, same fault handling.
    """
    design = _as_design(points)
    ex = make_executor(executor, workers=workers, scheduler=scheduler)
    out: list[dict[str, Any] | None] = [None] * len(design)
    for index, outcome, attempts in ex.map(task, _Points(design, range(len(design))),
                                           retries, chunk):
        outcome = dict(outcome)
        outcome["attempts"] = attempts
        out[index] = outcome
    return [o for o in out if o is not None]


class _ValueTask:
    """Wrap ``fn(item) -> anything`` as a task ``item -> {"value": fn(item)}``."""

    def __init__(self, fn: Callable[[Any], Any]):
        self.fn = fn

    def __call__(self, item: Any) -> dict[str, Any]:
        return {"value": self.fn(item)}


class _ValueBatchTask(_ValueTask):
    """:class:`_ValueTask` of a function with a batch entry ``fn.batch(items)`` (an
    iterator of values, one per item): a chunk of items runs in one call."""

    def batch(self, items: Sequence[Any]):
        for value in self.fn.batch(items):
            yield {"value": value}


def map_points(fn: Callable[[Any], Any], items: Sequence[Any], executor: Any = None, *,
               workers: int | None = None, scheduler: str | None = None, retries: int = 2,
               progress: Callable[[int, int], None] | None = None,
               on_error: str = "raise",
               chunk: int | ChunkPolicy | None = None) -> list[Any]:
    """``[fn(item) for item in items]`` on one of the engine's executors, in input order.

    The one map of the package: sweeps' neighbours that keep their own bookkeeping (a
    fit's evaluation cache, emcee's half-ensembles, profile grids, a study's assembly into
    a Dataset, phase diagrams, designs) map their points here. A worker that dies costs
    only its item, which is retried ``retries`` times.

    Parameters
    ----------
    fn : callable
        Picklable (top-level) unless the executor is serial; items must be picklable.
        If ``fn`` has a ``batch(items)`` method (an iterator of ``fn(item)`` values, in
        order), a chunk of items runs through it in one call on the worker.
    executor : None, str, Executor, Mapper or object with ``map(fn, items)``
        ``None``: serially in this process when ``workers`` is None or 1 or there is one
        item, else a process pool of ``min(workers, len(items))`` workers started for
        this call. ``"serial"``, ``"process"``, ``"dask"`` (with ``workers``,
        ``scheduler``) or an :class:`~.executors.Executor`; a :class:`Mapper` maps on its
        executor (kept open between calls); any other object with a ``map(fn, items)``
        method in input order (a user's pool) is called as it is.
    progress : callable(done, total), optional
    on_error : {"raise", "return"}
        When ``fn`` raises or its worker keeps dying: raise :class:`PointError` naming the
        item (after the other items finished), or put ``{"status": "error" | "crashed",
        "message": ...}`` in its place.
    chunk : int or ChunkPolicy, optional
        Items per task (default: the executor's policy, automatic).
    """
    if on_error not in ("raise", "return"):
        raise ConfigError(f"on_error = {on_error!r} is unknown; allowed: 'raise', 'return'")
    items = list(items)
    if isinstance(executor, Mapper):
        return executor.map(fn, items, progress=progress, on_error=on_error)
    if executor is not None and not isinstance(executor, (str, Executor)):
        if not callable(getattr(executor, "map", None)):
            raise ConfigError(f"executor {executor!r} is neither an executor name "
                              f"({', '.join(EXECUTORS)}), an Executor nor an object with "
                              "a map(fn, items) method")
        return list(executor.map(fn, items))
    if executor is None:
        if workers is None or workers <= 1 or len(items) <= 1:
            executor, workers = "serial", None
        else:
            executor, workers = "process", min(int(workers), len(items))
    ex = make_executor(executor, workers=workers, scheduler=scheduler)
    out: list[Any] = [None] * len(items)
    bad: list[tuple[int, str, str]] = []
    done = 0
    wrapped = (_ValueBatchTask if callable(getattr(fn, "batch", None)) else _ValueTask)(fn)
    for index, outcome, _ in ex.map(wrapped, list(enumerate(items)), retries, chunk):
        if "value" in outcome and outcome.get("status") == "success":
            out[index] = outcome["value"]
        else:
            out[index] = {"status": outcome.get("status"), "message": outcome.get("message")}
            bad.append((index, str(outcome.get("status")), str(outcome.get("message"))))
        done += 1
        if progress is not None:
            progress(done, len(items))
    if bad and on_error == "raise":
        i, st, msg = min(bad)
        raise PointError(f"{len(bad)} of {len(items)} item(s) failed; first: item {i} "
                         f"({items[i]!r}): {st}: {msg}")
    return out


class Mapper:
    """One of the engine's executors kept between calls, with ``map(fn, items) -> list``
    (input order): :func:`map_points` on it.

    For code written against the ``executor.map`` protocol (the fitting engine's
    ``executor=`` argument, nested sampling's pool). Its executor stays open (a process
    pool's workers, a Dask cluster connection) until :meth:`close`. With ``lazy=True`` it
    is opened by the first call with more than one item, and single items run in this
    process (a fit's evaluator that may never need a pool).

    Examples
    --------
    >>> with Mapper("process", workers=2) as m:      # doctest: +SKIP
    ...     values = m.map(objective, population)
    """

    def __init__(self, executor: str | Executor | None = "process", *,
                 workers: int | None = None, scheduler: str | None = None,
                 retries: int = 2, chunk: int | ChunkPolicy | None = None,
                 lazy: bool = False):
        self.executor = make_executor(executor, workers=workers, scheduler=scheduler,
                                      chunk=chunk)
        self.retries = retries
        self.lazy = lazy
        self._opened = False
        if not lazy:
            self._open()

    def _open(self) -> None:
        if not self._opened and hasattr(self.executor, "open"):
            self.executor.open(self.retries)
        self._opened = True

    def map(self, fn: Callable[[Any], Any], items: Sequence[Any], *,
            progress: Callable[[int, int], None] | None = None,
            on_error: str = "raise") -> list[Any]:
        items = list(items)
        if self.lazy and not self._opened and len(items) <= 1:
            return map_points(fn, items, "serial", progress=progress, on_error=on_error)
        self._open()
        return map_points(fn, items, self.executor, retries=self.retries,
                          progress=progress, on_error=on_error)

    def close(self) -> None:
        if self._opened and hasattr(self.executor, "close"):
            self.executor.close()
        self._opened = False

    def __enter__(self) -> Mapper:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def sweep_status(store: str | Path) -> str:
    """A report of a store: points per status, failures grouped by reason, provenance."""
    rs = ResultsStore(store)
    counts = rs.counts()
    failures = rs.failures()
    attrs = rs.attrs
    names = ", ".join(rs.design().names)
    n = rs.n_points
    done = n - counts.get(PENDING, 0)
    lines = [f"store {store}: {attrs.get('design_kind')} design over {names}, {n} points; "
             f"{done} finished, {counts.get(PENDING, 0)} pending, {len(failures)} failed",
             "status: " + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())),
             f"task {attrs.get('task')}, spheroid {attrs.get('spheroid_version')}, "
             f"created {attrs.get('created')}"]
    if failures:
        by_reason = Counter((st, _first_line(msg)) for _, st, msg in failures)
        for (st, msg), k in by_reason.most_common(5):
            lines.append(f"  {k} x {st}: {msg}")
    wall = np.asarray(rs.group["wall_s"][:], dtype=float)
    if np.isfinite(wall).any():
        lines.append(f"mean wall time per finished point {np.nanmean(wall):.3g} s")
    return "\n".join(lines)
