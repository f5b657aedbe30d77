"""Test doubles of the sweep engine (not part of the package).

:class:`SyntheticTask` is a cheap deterministic task that can fail, raise, interrupt
itself (Ctrl-C) or kill its own process on purpose, to exercise the engine's resume and
fault handling without physics. ``tests/conftest.py`` puts this folder on PYTHONPATH so
that worker and subprocess interpreters can unpickle it.
"""

from __future__ import annotations

import dataclasses
import os
import signal
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


@dataclass(frozen=True)
class SyntheticTask:
    """A cheap deterministic task for tests and benchmarks.

    Returns ``y = sum of point values squared`` and ``curve = y * (1 + time)`` on a time
    grid of ``n_time`` values, after sleeping ``sleep`` seconds.

    Parameters
    ----------
    sleep : float
        Seconds to sleep per point (so that a kill lands mid-sweep).
    fail_where : tuple of (name, value)
        Points with ``point[name] == value`` return status ``breakdown``.
    raise_where : tuple of (name, value)
        Points with ``point[name] == value`` raise ``ValueError`` (recorded as ``error``).
    interrupt_after_file : str, optional
        Raise ``KeyboardInterrupt`` once the file holds this many lines (each call appends
        one): simulates Ctrl-C in the middle of a serial sweep.
    interrupt_after : int
    kill_where : tuple of (name, value)
        Points with ``point[name] == value`` kill their own process with SIGKILL (the
        worker dies). With ``kill_once_file`` only the first such call dies.
    kill_once_file : str, optional
    """

    sleep: float = 0.0
    n_time: int = 5
    fail_where: tuple[tuple[str, float], ...] = ()
    raise_where: tuple[tuple[str, float], ...] = ()
    interrupt_after_file: str | None = None
    interrupt_after: int = 0
    kill_where: tuple[tuple[str, float], ...] = ()
    kill_once_file: str | None = None
    log_file: str | None = None

    @property
    def output_coords(self) -> dict[str, np.ndarray]:
        return {"time": np.arange(self.n_time, dtype=float)}

    @property
    def output_dims(self) -> dict[str, tuple[tuple[str, ...], Any]]:
        return {"curve": (("time",), np.float64), "y": ((), np.float64)}

    @staticmethod
    def _match(point, where) -> bool:
        return any(point.get(n) == v for n, v in where)

    def __call__(self, point: dict[str, float]) -> dict[str, Any]:
        if self.log_file:
            with open(self.log_file, "a") as fh:
                fh.write(f"{os.getpid()} {sorted(point.items())}\n")
        if self.interrupt_after_file:
            with open(self.interrupt_after_file, "a+") as fh:
                fh.seek(0)
                n = len(fh.readlines())
                fh.write("x\n")
            if n >= self.interrupt_after:
                raise KeyboardInterrupt
        if self.sleep:
            time.sleep(self.sleep)
        if self._match(point, self.kill_where):
            first = True
            if self.kill_once_file:
                first = not os.path.exists(self.kill_once_file)
                Path(self.kill_once_file).touch()
            if first:
                os.kill(os.getpid(), signal.SIGKILL)
        if self._match(point, self.raise_where):
            raise ValueError(f"synthetic failure at {point}")
        y = float(sum(v * v for v in point.values()))
        out = {"y": y, "curve": y * (1.0 + np.arange(self.n_time, dtype=float))}
        if self._match(point, self.fail_where):
            out.update(status="breakdown", message=f"synthetic breakdown at {point}")
        return out


class BatchCountingTask(SyntheticTask):
    """:class:`SyntheticTask` with a batch entry: appends the size of every batch call to
    ``log_file`` (the per-point call logs nothing); raises inside the batch at
    ``raise_where`` (the engine then records that point and runs the rest one by one)."""

    def __call__(self, point):
        return SyntheticTask.__call__(dataclasses.replace(self, log_file=None), point)

    def batch(self, points):
        with open(self.log_file, "a") as fh:
            fh.write(f"{len(points)}\n")
        for p in points:
            if self._match(p, self.raise_where):
                raise ValueError(f"batch failure at {p}")
            yield self(p)
