"""Thin layers over the engine: results on the design grid, and growth diagrams.

:func:`unstack` turns a grid sweep's ``point`` dimension back into one dimension per swept
name. :func:`growth_diagram` runs a two-name grid sweep of *simulations* (the
time-dependent counterpart of the equilibrium phase diagram
:func:`spheroid.analysis.phase.phase_diagram`) and classifies every point's
long-time behaviour from the end of its R(t):

``growing``    :math:`\\dot R / R > \\epsilon` at the end time,
``shrinking``  :math:`\\dot R / R < -\\epsilon`,
``steady``     :math:`|\\dot R / R| \\le \\epsilon` (the radius has equilibrated),
``vanished``   the run ended with status ``vanished``,
``failed``     any failure status (see the store's ``message``),

with :math:`\\dot R` the backward difference over the last output interval and
:math:`\\epsilon` = ``rate_tol`` [1/day].
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError
from .design import grid
from .engine import run_sweep
from .store import OK_STATUSES, open_results

__all__ = ["unstack", "classify", "growth_diagram", "OUTCOMES"]

OUTCOMES = ("growing", "steady", "shrinking", "vanished", "failed", "pending")


def unstack(ds):
    """A grid sweep's Dataset with one dimension per swept name instead of ``point``."""
    import json

    names = json.loads(ds.attrs.get("swept", "[]"))
    if ds.attrs.get("design_kind") != "grid":
        raise ConfigError(f"only a grid design unstacks onto its axes; this store's design is "
                          f"{ds.attrs.get('design_kind')!r} (index it by 'point' instead)")
    return ds.set_index(point=names).unstack("point")


def classify(ds, rate_tol: float = 1e-3):
    """Outcome (one of :data:`OUTCOMES`) and end growth rate Ṙ/R [1/day] per point.

    ``ds`` is a sweep Dataset with ``R(point, time)`` and ``status``; returns it with
    ``outcome`` and ``end_rate`` added.
    """
    R = np.asarray(ds["R"].values, dtype=float)
    t = np.asarray(ds["time"].values, dtype=float)
    status = np.array([str(s) for s in np.asarray(ds["status"].values).ravel()], dtype=object)
    rate = np.full(R.shape[0], np.nan)
    for i, row in enumerate(R):
        ok = np.flatnonzero(np.isfinite(row))
        if ok.size >= 2 and row[ok[-1]] > 0:
            j, k = ok[-2], ok[-1]
            rate[i] = (row[k] - row[j]) / ((t[k] - t[j]) * row[k])
    outcome = np.where(rate > rate_tol, "growing",
                       np.where(rate < -rate_tol, "shrinking", "steady")).astype(object)
    outcome[status == "vanished"] = "vanished"
    outcome[~np.isin(status, list(OK_STATUSES) + ["pending"])] = "failed"
    outcome[status == "pending"] = "pending"
    out = ds.assign(outcome=("point", outcome.astype(str)), end_rate=("point", rate))
    out["end_rate"].attrs.update(units="1/day", long_name="dR/dt / R over the last interval")
    out["outcome"].attrs["description"] = (f"growing / shrinking: |dR/dt|/R > {rate_tol} "
                                           "1/day at the end; steady otherwise; vanished; "
                                           "failed")
    return out


def growth_diagram(task: Any, axes: Mapping[str, Sequence[float] | Mapping[str, Any]],
                  store: str | Path, *, rate_tol: float = 1e-3, **run_kwargs: Any):
    """Run a grid sweep over two names and classify the outcome of every point.

    Parameters
    ----------
    task : callable
        A sweep task returning ``R`` on a ``time`` grid, e.g.
        :class:`~spheroid.sweeps.SimulationTask`.
    axes : mapping of two names -> values (or ``{min, max, num, scale}``)
    store : path
        Zarr store (resumable like any sweep).
    rate_tol : float
        Threshold [1/day] on Ṙ/R between growing, steady and shrinking.
    **run_kwargs
        Passed to :func:`~spheroid.sweeps.run_sweep` (executor, workers, scheduler, ...).

    Returns
    -------
    xarray.Dataset
        Dimensions the two names (and ``time``), with ``outcome``, ``end_rate``, ``R``,
        ``status`` and the task's summaries.
    """
    if len(axes) != 2:
        raise ConfigError(f"a growth diagram needs exactly two swept names, got {list(axes)}")
    run_sweep(task, grid(axes), store, **run_kwargs)
    return unstack(classify(open_results(store).load(), rate_tol))
