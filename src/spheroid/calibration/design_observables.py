"""Observables of a simulated experiment, through one private helper.

:func:`observe` maps ``(solution, observable name, times, values) -> values``: the
radius from the per-step trace (``Solution.radius_at``), every other observable of
:mod:`spheroid.model.observables` (inhibited / necrotic radius and fraction, profile values)
through ``get_observable(name).evaluate`` with its observation parameters (e.g. the
thresholds ``c_i``, ``c_n``) taken from the point's values (sampled or fixed) or their
defaults. ``spheroid design`` and ``spheroid sensitivity`` both go through it.

:class:`Experiment` is one simulated condition (a load or protocol, an initial radius,
observation times, an observable) and :class:`ExperimentTask` the sweep-engine task that
simulates a list of them at one parameter point (the unit of work of both commands).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.errors import ConfigError, ParameterError
from ..core.status import OK_STATUSES

__all__ = ["Experiment", "ExperimentTask", "observe", "run_points", "simulate_radius"]




def _observable(name: str, where: str = "experiment"):
    """The registered observable ``name`` (:func:`spheroid.model.observables.get_observable`),
    refused as a configuration error naming ``where``."""
    from ..model.observables import get_observable

    try:
        return get_observable(name)
    except ParameterError as exc:
        raise ConfigError(f"{where}: observable {name!r} is not available ({exc})") from None
def simulate_radius(problem, values: Mapping[str, float], load, R0: float, times
                    ) -> tuple[str, str, np.ndarray]:
    """``(status, message, R at times [um])`` of one run of ``problem``'s model at
    ``values`` under ``load`` from ``R0``, saved at ``times`` [day] only: the row path of
    the batch entry (:func:`spheroid.radial.solvers.batch.context_for`, one context per
    structure and set of times in the process, reused by every later point), with no
    fields and no :class:`~spheroid.Solution` assembled. R is the saved radius at each
    time (the run lands on every time), NaN where the run did not reach it, 0 after the
    tumour vanished — what :func:`observe` gives for ``"radius"``. Raises on refused
    input, as :func:`spheroid.simulate` does."""
    from ..radial.solvers.batch import BatchPoint, context_for

    times = np.asarray(times, dtype=float)
    grid = np.unique(times)
    ctx = context_for(problem.model, problem.options, grid, growth=problem.growth)
    row = ctx.simulate(BatchPoint(problem.tumour_parameters(values), load, float(R0), None,
                                  problem.growth_parameters(values)))
    R = row.radius_on(row.times, *row.saved_index())
    return row.status, row.message, R[np.searchsorted(grid, times)]


LOAD_KEYS = {"free": (), "gel": ("c_H",), "pressure": ("P_ext",)}
SWITCH_KEYS = ("release", "apply")


def observe(solution, name: str, times, values: Mapping[str, float] | None = None
             ) -> np.ndarray:
    """Values of observable ``name`` of ``solution`` at ``times`` [day] (NaN where the
    run failed before; the radius is 0 after the tumour vanished); ``values`` holds the
    observation parameters of a structure observable (defaults where absent)."""
    obs = _observable(name, "observable")
    times = np.asarray(times, dtype=float)
    if name != "radius":
        params = {p.name: float(values[p.name]) for p in obs.parameters
                  if values is not None and p.name in values}
        return np.asarray(obs.evaluate(solution, times, params), dtype=float)
    out = np.asarray(solution.radius_at(times), dtype=float)
    if solution.status == "vanished" and solution.t.size:
        out = np.where(times > float(solution.t[-1]) + 1e-9, 0.0, out)
    return out


@dataclass(frozen=True)
class Experiment:
    """One condition to simulate: load, switch, initial radius, times, observable.

    Parameters
    ----------
    load : dict
        ``{"kind": "free" | "gel" | "pressure", "c_H" | "P_ext": value or parameter
        name, "release": T or "apply": T (optional, day since the start)}``: a gel or
        pressure throughout, removed at T (``Protocol.release``) or applied at T
        (``Protocol.apply``).
    R0 : float
        Initial radius [µm].
    times : tuple of float
        Observation days since the start (≥ 0).
    observable : str
        A registered observable (:func:`spheroid.model.observables.observables`).
    """

    load: tuple[tuple[str, Any], ...]
    R0: float
    times: tuple[float, ...]
    observable: str = "radius"

    @classmethod
    def make(cls, load: Mapping[str, Any], R0: float, times: Sequence[float],
             observable: str = "radius", where: str = "experiment") -> Experiment:
        load = dict(load)
        kind = load.get("kind")
        if kind not in LOAD_KEYS:
            raise ConfigError(f"{where}: load kind must be one of {', '.join(LOAD_KEYS)}, "
                              f"got {kind!r}")
        allowed = set(LOAD_KEYS[kind]) | set(SWITCH_KEYS) | {"kind"}
        for k in load:
            if k not in allowed:
                raise ConfigError(f"{where}: load key {k!r} is not allowed for kind "
                                  f"{kind!r}; allowed: {', '.join(sorted(allowed))}")
        for k in LOAD_KEYS[kind]:
            if k not in load:
                raise ConfigError(f"{where}: load kind {kind!r} needs {k!r}")
        if "release" in load and "apply" in load:
            raise ConfigError(f"{where}: give 'release' or 'apply', not both")
        if kind == "free" and set(load) & set(SWITCH_KEYS):
            raise ConfigError(f"{where}: a free load has nothing to release or apply")
        t = tuple(sorted(float(v) for v in times))
        if not t or t[0] < 0 or t[-1] <= 0:
            raise ConfigError(f"{where}: observation days must be >= 0 with one > 0, "
                              f"got {list(times)}")
        _observable(observable, where)
        if not (isinstance(R0, (int, float)) and R0 > 0):
            raise ConfigError(f"{where}: R0 must be a positive number [um], got {R0!r}")
        return cls(tuple(sorted(load.items())), float(R0), t, observable)

    @property
    def load_dict(self) -> dict[str, Any]:
        return dict(self.load)

    @property
    def parameter_names(self) -> list[str]:
        return [v for v in self.load_dict.values() if isinstance(v, str)
                and v not in LOAD_KEYS]

    def make_load(self, values: Mapping[str, float]):
        """The load object (Free, Gel, Pressure or Protocol) at parameter ``values``."""
        from ..model.loads import Free, Gel, Pressure, Protocol

        d = self.load_dict

        def val(key):
            v = d[key]
            if isinstance(v, str):
                if v not in values:
                    raise ConfigError(f"load parameter {v!r} is neither sampled nor fixed")
                return float(values[v])
            return float(v)

        kind = d["kind"]
        base = Free() if kind == "free" else (Gel(c_H=val("c_H")) if kind == "gel"
                                               else Pressure(P_ext=val("P_ext")))
        if "release" in d:
            T = val("release")
            return Gel(c_H=val("c_H")) if T >= self.times[-1] and kind == "gel" else (
                Free() if T <= 0 else Protocol.release(base, T))
        if "apply" in d:
            T = val("apply")
            return base if T <= 0 else (Free() if T >= self.times[-1]
                                        else Protocol.apply(base, T))
        return base

    def key(self) -> tuple:
        """What determines the simulation (not the times or the observable)."""
        return (self.load, self.R0)

    def describe(self) -> str:
        d = self.load_dict
        s = d["kind"] + "".join(f" {k} = {d[k]:g}" if not isinstance(d[k], str)
                                else f" {k} = {d[k]}" for k in ("c_H", "P_ext") if k in d)
        for k in SWITCH_KEYS:
            if k in d:
                s += f", {k}d at day {d[k]:g}" if not isinstance(d[k], str) else \
                    f", {k}d at {d[k]}"
        return s


class ExperimentTask:
    """Sweep task: a parameter point -> the observables of every experiment.

    Parameters
    ----------
    problem : FitProblem
        Model, fixed parameters, growth law and solver options of every simulation.
    experiments : list of Experiment
        Simulated once each per point; ``Y`` is the concatenation of their observables
        at their times (in order), NaN after a failure.
    """

    sweep_name = "spheroid.design.ExperimentTask"

    def __init__(self, problem, experiments: Sequence[Experiment]):
        self.problem = problem
        self.experiments = list(experiments)
        self.sizes = [len(e.times) for e in self.experiments]

    @property
    def output_coords(self) -> dict[str, np.ndarray]:
        return {"obs": np.arange(sum(self.sizes))}

    @property
    def output_dims(self) -> dict[str, tuple[tuple[str, ...], Any]]:
        return {"Y": (("obs",), np.float64)}

    def config_dict(self) -> dict[str, Any]:
        return {"fingerprint": self.problem.fingerprint(),
                "experiments": [[e.load, e.R0, e.times, e.observable]
                                for e in self.experiments]}

    def simulate(self, values: Mapping[str, float], e: Experiment):
        """The Solution of experiment ``e`` at ``values`` (raises on bad parameters)."""
        from ..radial.solvers.batch import simulate_on_context

        p = self.problem
        return simulate_on_context(p.tumour_parameters(values), e.make_load(values), e.R0,
                                   float(e.times[-1]), model=p.model, options=p.options,
                                   t_eval=sorted(set(e.times) | {e.times[-1]}),
                                   growth=p.growth,
                                   growth_parameters=p.growth_parameters(values))

    def __call__(self, point: Mapping[str, float]) -> dict[str, Any]:
        values = dict(self.problem.fixed)
        values.update({k: float(v) for k, v in point.items()})
        Y = np.full(sum(self.sizes), np.nan)
        status, message, start = "success", "", 0
        for e, n in zip(self.experiments, self.sizes, strict=True):
            try:
                if e.observable == "radius":     # R only: no fields, no Solution
                    st, msg, y = simulate_radius(self.problem, values,
                                                 e.make_load(values), e.R0, e.times)
                else:
                    sol = self.simulate(values, e)
                    st, msg = sol.status, sol.message
                    y = observe(sol, e.observable, e.times, values) \
                        if st in OK_STATUSES else None
                if st not in OK_STATUSES:
                    status, message = st, f"{e.describe()}: {msg}"
                    break
                Y[start:start + n] = y
            except Exception as exc:  # noqa: BLE001 - a failed point is an outcome
                status, message = "error", f"{e.describe()}: {type(exc).__name__}: {exc}"
                break
            start += n
        if status == "success" and not np.all(np.isfinite(Y)):
            status, message = "nonfinite", "non-finite observable"
        return {"status": status, "message": message, "Y": Y}


def run_points(task: ExperimentTask, names: Sequence[str], X: np.ndarray, store, *,
               workers: int | None = None, scheduler=None,
               progress: bool = True, attrs: Mapping[str, str] | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """``task`` at every row of ``X`` (columns ``names``) on the sweep engine, into the
    resumable store ``store``; returns ``(Y (rows, outputs), ok (rows,))``.
    ``scheduler`` is a Dask scheduler address or an opened executor (the command line's
    ``--scheduler``, e.g. a SLURM cluster it started)."""
    from ..sweeps import from_list, open_results, run_sweep

    X = np.asarray(X, dtype=float)
    design = from_list({n: X[:, j].tolist() for j, n in enumerate(names)})
    if scheduler is not None and not isinstance(scheduler, str):
        executor, n, scheduler = scheduler, workers, None
    elif scheduler is not None:
        executor, n = "dask", workers
    else:
        from .search import default_workers

        n = default_workers() if workers is None else max(1, int(workers))
        executor = "process" if n > 1 else "serial"
    summary = run_sweep(task, design, store, executor=executor, workers=n,
                        scheduler=scheduler, progress=progress, attrs=attrs)
    if not summary.complete:
        raise ConfigError(f"{summary.n_pending} point(s) of {store} are unfinished; run the "
                          "same command again to resume")
    ds = open_results(store)
    Y = np.asarray(ds["Y"].values, dtype=float) if "Y" in ds else np.full(
        (len(X), sum(task.sizes)), np.nan)
    st = np.array([str(v) for v in ds["status"].values], dtype=object)
    ok = np.isin(st, list(OK_STATUSES)) & np.all(np.isfinite(Y), axis=1)
    return Y, ok


def _finite(v):
    return float(v) if v is not None and math.isfinite(float(v)) else None
