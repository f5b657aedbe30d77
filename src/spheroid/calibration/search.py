"""Searches over parameter points: the paper's grids and a modern optimiser.

Every search goes through an :class:`Evaluator`, which

* serves points already in the on-disk cache (an append-only JSON-lines file keyed by the
  problem's fingerprint and the point), so an interrupted fit resumes without redoing
  finished simulations;
* maps the remaining points over an executor — :func:`spheroid.sweeps.map_points`, the
  package's one map — by default the sweep engine's local processes on all CPU cores
  (:class:`spheroid.sweeps.Mapper`; pass ``executor=Mapper("dask", scheduler=...)`` for
  a cluster);
* keeps every evaluated point (including failures, with their status) for the
  near-optimal sets, bands and the evaluations table.

Searches:

* :func:`grid_search` — the paper's protocol: a coarse tensor grid (logarithmic for
  log-scale parameters), then finer grids centred at the best point, each level halving
  the spacing;
* :func:`de_search` — :func:`scipy.optimize.differential_evolution` in log/linear
  coordinates, the population evaluated in parallel, optionally followed by a bounded
  Nelder–Mead polish;
* :func:`multistart_search` — trust-region least squares on the relative residuals from
  several starts (finite-difference Jacobians evaluated in parallel), then Nelder–Mead
  on ERR.
"""

from __future__ import annotations

import itertools
import json
import math
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import SolverError
from ..sweeps.engine import map_points
from ..sweeps.executors import default_workers
from .problem import FitProblem, evaluate_point, point_key

__all__ = ["Evaluator", "EvaluationCache", "map_points", "grid_search", "de_search",
           "multistart_search", "SearchResult", "default_workers", "ProblemPoints"]

_PENALTY = 1e12  # finite stand-in for an infinitely bad point inside scipy's optimisers


class ProblemPoints:
    """``x -> point_function(problem, x)`` with a batch entry, the unit of work of an
    :class:`Evaluator` on the sweep engine.

    :meth:`batch` runs a chunk of parameter vectors (a slice of an optimiser's
    population, of emcee's half-ensemble, of a profile grid) in one call on a worker:
    the problem (data, base run, settings) travels once per chunk instead of once per
    point, and the worker's compiled solver serves the whole chunk. Each record is
    yielded when it is finished; an exception at one vector is recorded for that vector
    only (the engine runs the rest one by one).
    """

    def __init__(self, point_function: Callable, problem: FitProblem):
        self.point_function = point_function
        self.problem = problem

    def __call__(self, x):
        return self.point_function(self.problem, x)

    def batch(self, xs):
        for x in xs:
            yield self.point_function(self.problem, x)


class EvaluationCache:
    """Append-only JSON-lines store of evaluated points, keyed by fingerprint and point.

    Lines of other problems (other fingerprints) in the same file are ignored.
    ``records`` (from :meth:`read_all` of the same file) skips reading the file again,
    for callers that evaluate many problems against one cache file (profile grids).
    """

    def __init__(self, path: str | Path | None, fingerprint: str,
                 records: dict[str, dict[str, Any]] | None = None):
        self.path = Path(path) if path is not None else None
        self.fingerprint = fingerprint
        if records is not None:
            self.records = records
        else:
            self.records = self.read_all(self.path).get(fingerprint, {})

    @staticmethod
    def read_all(path: str | Path | None) -> dict[str, dict[str, dict[str, Any]]]:
        """Every record of a cache file, as ``{fingerprint: {key: record}}`` (one parse)."""
        out: dict[str, dict[str, dict[str, Any]]] = {}
        if path is None or not Path(path).exists():
            return out
        with Path(path).open(encoding="utf-8") as fh:
            for line in fh:
                line = line.strip()
                if not line:
                    continue
                try:
                    rec = json.loads(line)
                except json.JSONDecodeError:
                    continue  # a line cut by an interruption
                if isinstance(rec, dict) and "fingerprint" in rec and "key" in rec:
                    out.setdefault(rec["fingerprint"], {})[rec["key"]] = _decode(rec)
        return out

    def get(self, key: str) -> dict[str, Any] | None:
        return self.records.get(key)

    def add(self, records: Iterable[dict[str, Any]]) -> None:
        records = list(records)
        for rec in records:
            self.records[rec["key"]] = rec
        if self.path is None or not records:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with self.path.open("a", encoding="utf-8") as fh:
            for rec in records:
                fh.write(json.dumps(_encode(dict(rec, fingerprint=self.fingerprint))) + "\n")
            fh.flush()


def _encode(rec: dict) -> dict:
    return {k: (str(v) if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in rec.items()}


def _decode(rec: dict) -> dict:
    out = dict(rec)
    for k in ("ERR", "RSS", "RSS_rel", "objective"):
        if isinstance(out.get(k), str):
            out[k] = float(out[k])
    out.pop("fingerprint", None)
    return out


class Evaluator:
    """Evaluate batches of points of one problem, with cache, executor and progress.

    Parameters
    ----------
    problem : FitProblem
    cache_path : path or None
        JSON-lines cache (resume); ``None`` keeps results in memory only.
    workers : int or None
        Processes (default: all cores); 1 runs serially in this process.
    executor : object with ``map`` or None
        Use this instead of a private process pool.
    progress : bool
        Print progress lines to stderr.
    point_function : callable, optional
        ``f(problem, x) -> record`` replacing :func:`evaluate_point` (same record keys),
        e.g. an algebraic test model run through the same searches; it must be picklable
        to run on worker processes.
    cache_records : dict, optional
        This problem's records of ``cache_path`` already read
        (:meth:`EvaluationCache.read_all`), so that the file is not parsed again.
    """

    def __init__(self, problem: FitProblem, cache_path=None, *, workers: int | None = None,
                 executor=None, progress: bool = False, label: str | None = None,
                 point_function: Callable | None = None,
                 cache_records: dict[str, dict[str, Any]] | None = None):
        self.problem = problem
        self.point_function = evaluate_point if point_function is None else point_function
        self.cache = EvaluationCache(cache_path, problem.fingerprint(), cache_records)
        self.workers = default_workers() if workers is None else max(1, int(workers))
        self._own_pool = executor is None
        if executor is None and self.workers > 1:  # the engine's processes, when needed
            from ..sweeps import Mapper

            executor = Mapper("process", workers=self.workers, lazy=True)
        self.executor = executor
        self.progress = progress
        self.label = label or problem.name
        self.order: list[str] = []          # keys in order of first request
        self.n_new = 0                       # simulations run by this evaluator
        self.n_cached = 0                    # points served from the cache
        self.sim_wall_s = 0.0
        self.t_start = time.perf_counter()
        self.best: dict[str, Any] | None = None
        self._last_print = 0.0

    def close(self) -> None:
        if self._own_pool and self.executor is not None:
            self.executor.close()

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def n_evaluations(self) -> int:
        """Distinct points evaluated (new + from the cache)."""
        return len(self.order)

    def records(self) -> list[dict[str, Any]]:
        """Every evaluated point of this run, in order of first request."""
        return [self.cache.records[k] for k in self.order]

    def evaluate(self, points: Sequence[Sequence[float]]) -> list[dict[str, Any]]:
        """Records of ``points`` (cached ones reused; new ones run on the executor)."""
        keys = [point_key(p) for p in points]
        todo: dict[str, list[float]] = {}
        for k, p in zip(keys, points, strict=True):
            if self.cache.get(k) is None and k not in todo:
                todo[k] = [float(v) for v in p]
        seen = set(self.order)
        for k in keys:
            if k not in seen:
                seen.add(k)
                self.order.append(k)
                if k not in todo:
                    self.n_cached += 1
        if todo:
            fn = ProblemPoints(self.point_function, self.problem)
            items = list(todo.values())
            # batches keep the cache file current, so an interruption loses little
            step = max(1, 4 * self.workers)
            for i in range(0, len(items), step):
                recs = map_points(fn, items[i:i + step], self.executor)
                self.cache.add(recs)
                self.n_new += len(recs)
                self.sim_wall_s += sum(r["wall_s"] for r in recs)
                self._update_best(recs)
                self._report()
        out = [self.cache.records[k] for k in keys]
        self._update_best(out)
        return out

    def _update_best(self, recs) -> None:
        for r in recs:
            if self.best is None or r["objective"] < self.best["objective"]:
                self.best = r

    def _report(self, force: bool = False) -> None:
        if not self.progress:
            return
        now = time.perf_counter()
        if not force and now - self._last_print < 2.0:
            return
        self._last_print = now
        best = self.best["objective"] if self.best else math.inf
        print(f"[{self.label}] {self.n_new} simulated, {self.n_cached} cached, best "
              f"{self.problem.objective} {best:.5g}, {now - self.t_start:.0f} s",
              file=sys.stderr, flush=True)

    def objective(self, points) -> list[float]:
        """Objective values with failures replaced by a large finite penalty."""
        return [r["objective"] if math.isfinite(r["objective"]) else _PENALTY
                for r in self.evaluate(points)]


class SearchResult(dict):
    """Summary of one search: ``best`` record, ``x``, ``evaluations``, ``wall_s``, ...."""


def _finish(ev: Evaluator, method: str, t0: float, **extra) -> SearchResult:
    ok = [r for r in ev.records() if math.isfinite(r["objective"])]
    if not ok:
        from collections import Counter

        causes = Counter(f"{r['status']}: {r.get('message', '')}".strip()
                         for r in ev.records())
        cause, count = causes.most_common(1)[0] if causes else ("none recorded", 0)
        raise SolverError(f"[{ev.label}] every one of {ev.n_evaluations} evaluated points "
                          f"failed (most common cause, {count} points: {cause}); widen or "
                          "move the bounds, or refine the solver settings")
    best = min(ok, key=lambda r: r["objective"])
    ev._report(force=True)
    return SearchResult(method=method, best=best, x=best["x"],
                        values=ev.problem.values(best["x"]), evaluations=ev.n_evaluations,
                        simulated=ev.n_new, cached=ev.n_cached,
                        failed=sum(1 for r in ev.records() if r["status"] != "success"),
                        wall_s=time.perf_counter() - t0, **extra)


def _refined_axis(p, centre: float, half_width: float, points: int) -> np.ndarray:
    lo, hi = p.unit_bounds
    u = p.to_unit(centre) if (p.scale == "linear" or centre > 0) else lo
    axis = np.linspace(u - half_width, u + half_width, points)
    axis = np.unique(np.clip(axis, lo, hi))
    return np.array([p.from_unit(v) for v in axis])


def grid_search(ev: Evaluator, *, points: int = 3, levels: int = 1,
                refine_points: int = 3) -> SearchResult:
    """The paper's search: a coarse grid, then ``levels`` finer grids around the best.

    Parameters
    ----------
    points : int
        Values per parameter of the coarse grid (when a parameter has no explicit grid),
        spaced logarithmically (``scale="log"``) or linearly between its bounds.
    levels : int
        Refinement levels; each spans ± half the previous spacing around the best
        point so far (so with 3 points per axis it halves the spacing).
    refine_points : int
        Values per parameter of each finer grid (odd keeps the best point on the grid).
    """
    t0 = time.perf_counter()
    problem = ev.problem
    axes = [p.coarse_grid(points) for p in problem.free]
    ev.evaluate([list(c) for c in itertools.product(*axes)])
    # spacing in optimiser coordinates of each axis
    spacing = []
    for p, ax in zip(problem.free, axes, strict=True):
        u = np.array([p.to_unit(v) if (p.scale == "linear" or v > 0) else np.nan
                      for v in ax])
        u = u[np.isfinite(u)]
        lo, hi = p.unit_bounds
        spacing.append(float(np.max(np.diff(u))) if u.size > 1 else (hi - lo) / 2)
    sizes = [len(a) for a in axes]
    for _level in range(levels):
        best = min(ev.records(), key=lambda r: r["objective"])
        if not math.isfinite(best["objective"]):
            break
        half = [h / 2 for h in spacing]
        axes = [_refined_axis(p, c, h, refine_points)
                for p, c, h in zip(problem.free, best["x"], half, strict=True)]
        ev.evaluate([list(c) for c in itertools.product(*axes)])
        sizes.append(int(np.prod([len(a) for a in axes])))
        spacing = [2 * h / max(refine_points - 1, 1) for h in half]
    return _finish(ev, "grid", t0, grid_sizes=sizes)


def de_search(ev: Evaluator, *, maxiter: int = 30, popsize: int = 8, seed: int = 0,
              tol: float = 1e-3, polish: bool = True, polish_maxfev: int = 200,
              init: Sequence[Sequence[float]] | None = None) -> SearchResult:
    """Differential evolution (scipy) in log/linear coordinates, then Nelder–Mead.

    The population of each generation is evaluated as one parallel batch
    (``updating="deferred"``). With a fixed ``seed`` a rerun asks for the same points,
    which the cache serves, so an interrupted search resumes where it stopped.

    Parameters
    ----------
    maxiter, popsize, tol, seed : see :func:`scipy.optimize.differential_evolution`
        (population = popsize × number of free parameters).
    polish : bool
        Bounded Nelder–Mead from the best point (serial evaluations, cached).
    polish_maxfev : int
        Evaluation budget of the polish.
    init : points, optional
        Extra physical points seeded into the initial population (e.g. a published set).
    """
    from scipy.optimize import differential_evolution, minimize

    t0 = time.perf_counter()
    problem = ev.problem
    free = problem.free
    bounds = [p.unit_bounds for p in free]

    def to_x(u) -> list[float]:
        return [p.from_unit(float(v)) for p, v in zip(free, u, strict=True)]

    def batch(fn, us) -> list[float]:  # scipy's `workers` map: all members at once
        return ev.objective([to_x(u) for u in us])

    def single(u) -> float:
        return ev.objective([to_x(u)])[0]

    rng = np.random.default_rng(seed)
    npop = max(5, popsize * len(free))
    # Latin hypercube start, as scipy does, with optional seeded points
    cut = (np.arange(npop)[:, None] + rng.random((npop, len(free)))) / npop
    pop = np.empty_like(cut)
    for j in range(len(free)):
        pop[:, j] = cut[rng.permutation(npop), j]
    lo = np.array([b[0] for b in bounds])
    hi = np.array([b[1] for b in bounds])
    pop = lo + pop * (hi - lo)
    if init is not None:
        for i, x in enumerate(list(init)[:npop]):
            pop[i] = np.clip([p.to_unit(v) if (p.scale == "linear" or v > 0) else b[0]
                              for p, v, b in zip(free, x, bounds, strict=True)], lo, hi)
    res = differential_evolution(single, bounds, maxiter=maxiter, init=pop, tol=tol,
                                 seed=seed, polish=False, updating="deferred",
                                 workers=batch)
    nfev_de = ev.n_evaluations
    if polish:
        best = min(ev.records(), key=lambda r: r["objective"])
        u0 = [p.to_unit(v) if (p.scale == "linear" or v > 0) else b[0]
              for p, v, b in zip(free, best["x"], bounds, strict=True)]
        minimize(single, u0, method="Nelder-Mead", bounds=bounds,
                 options={"maxfev": polish_maxfev, "xatol": 1e-4, "fatol": 1e-5})
    return _finish(ev, "de", t0, de_message=str(res.message), de_evaluations=nfev_de)


def _residuals(problem: FitProblem, rec: dict[str, Any],
               weights: np.ndarray | None = None) -> np.ndarray:
    """Residual vector of a record: (R − Rᵢ)/Rᵢ (relative; absolute for observables
    that declare it, e.g. fractions) or R − Rᵢ [µm] (least squares); failures large.
    With ``"profiled"`` the residuals are multiplied by ``weights`` (per point, held
    fixed for one least-squares run: :func:`_profiled_weights`)."""
    from .objective import residuals

    Rd = problem.data_values
    if rec.get("R") is None:
        return np.full(Rd.size, 1e6 if problem.objective == "least_squares" else 1e3)
    Rm = problem.model_values(rec)
    if problem.objective == "least_squares":
        return Rm - Rd
    r = residuals(Rm, Rd, problem.point_relative)
    return r if weights is None else r * weights


def _profiled_weights(problem: FitProblem, rec: dict[str, Any]) -> np.ndarray | None:
    r"""Per point 1/RMS of its observable's residuals at ``rec`` (``None`` unless the
    objective is ``"profiled"`` and the point succeeded).

    The profiled statistic :math:`\sum_g n_g\log\mathrm{RSS}_g` has the gradient
    :math:`\sum_g (n_g/\mathrm{RSS}_g)\,\nabla\mathrm{RSS}_g`: that of the sum of
    squares with these weights *held fixed*. Least squares with weights re-computed at
    every point would see a constant cost (n for one observable) and never move; with
    fixed weights, re-weighted between runs until they settle, its stationary point is the
    statistic's (iteratively re-weighted least squares)."""
    if problem.objective != "profiled" or rec.get("R") is None:
        return None
    from .objective import residuals

    r = residuals(problem.model_values(rec), problem.data_values, problem.point_relative)
    if not np.all(np.isfinite(r)):
        return None
    w = np.empty_like(r)
    g = problem.point_observables
    for name in np.unique(g):
        m = g == name
        w[m] = 1.0 / max(float(np.sqrt(np.mean(r[m] ** 2))), 1e-12)
    return w


#: re-weighting rounds of a profiled-objective least-squares descent (one observable
#: needs one: a common weight does not move the minimum)
PROFILED_ROUNDS = 6


def multistart_search(ev: Evaluator, *, starts: int = 4, seed: int = 0, max_nfev: int = 30,
                      fd_step: float = 1e-3, polish: bool = True, polish_maxfev: int = 200,
                      init: Sequence[Sequence[float]] | None = None) -> SearchResult:
    r"""Multistart trust-region least squares, then Nelder–Mead on the objective itself.

    From each start (the ``init`` points, then ``starts`` Latin-hypercube points) run
    :func:`scipy.optimize.least_squares` (``trf``, bounded, in log/linear coordinates) on
    the residuals (R(tᵢ) − Rᵢ)/Rᵢ — a smooth surrogate of ERR = Σ|·| — with a forward
    finite-difference Jacobian whose m + 1 points are evaluated as one parallel batch.
    The best point over all starts is then polished by bounded Nelder–Mead on ERR
    (which is not smooth where a residual changes sign).
    With ``objective = "profiled"`` (one σ per observable, maximised) each observable's
    residuals are weighted by 1/RMS at the run's start point, held fixed during the run,
    and re-weighted at its end point until the weights settle (at most
    :data:`PROFILED_ROUNDS` runs; one for a single observable): the stationary point of
    :math:`\sum_g n_g\log\mathrm{RSS}_g` (:func:`_profiled_weights`).

    Parameters
    ----------
    starts : int
        Random starts in addition to ``init``.
    max_nfev : int
        Iteration budget (residual evaluations, each with a Jacobian) per start (per
        re-weighting run of a profiled objective).
    fd_step : float
        Finite-difference step in the search coordinate (log10 units for log scale).
    polish, polish_maxfev : bool, int
        Nelder–Mead polish and its budget.
    init : points, optional
        Physical starting points (e.g. a published parameter set).
    """
    from scipy.optimize import least_squares, minimize

    t0 = time.perf_counter()
    problem = ev.problem
    free = problem.free
    lo = np.array([p.unit_bounds[0] for p in free])
    hi = np.array([p.unit_bounds[1] for p in free])

    def to_x(u) -> list[float]:
        return [p.from_unit(float(v)) for p, v in zip(free, u, strict=True)]

    def to_u(x) -> np.ndarray:
        return np.clip([p.to_unit(v) if (p.scale == "linear" or v > 0) else b
                        for p, v, b in zip(free, x, lo, strict=True)], lo, hi)

    def steps(u) -> np.ndarray:
        h = np.full(len(free), fd_step)
        return np.where(u + h > hi, -h, h)  # step inwards at an upper bound

    weights: list[np.ndarray | None] = [None]  # of the current least-squares run

    def fun(u) -> np.ndarray:
        return _residuals(problem, ev.evaluate([to_x(u)])[0], weights[0])

    def jac(u) -> np.ndarray:
        h = steps(u)
        pts = [to_x(u)] + [to_x(u + h[j] * np.eye(len(free))[j]) for j in range(len(free))]
        recs = ev.evaluate(pts)
        r0 = _residuals(problem, recs[0], weights[0])
        return np.column_stack([(_residuals(problem, recs[j + 1], weights[0]) - r0) / h[j]
                                for j in range(len(free))])

    def descend(u0, rec0) -> None:
        """Least squares from ``u0``; for the profiled objective re-weighted at each
        run's end point until the weights settle (:func:`_profiled_weights`)."""
        groups = len(problem.observables) if problem.objective == "profiled" else 1
        rec = rec0
        for _ in range(PROFILED_ROUNDS if groups > 1 else 1):
            w = _profiled_weights(problem, rec)
            if weights[0] is not None and w is not None \
                    and np.allclose(w, weights[0], rtol=1e-4, atol=0.0):
                return
            weights[0] = w
            sol = least_squares(fun, u0, jac=jac, bounds=(lo, hi), method="trf",
                                max_nfev=max_nfev, x_scale="jac")
            u0 = np.clip(sol.x, lo + 1e-12, hi - 1e-12)
            rec = ev.evaluate([to_x(sol.x)])[0]

    rng = np.random.default_rng(seed)
    u_starts = [to_u(x) for x in (init or [])]
    if starts > 0:
        cut = (np.arange(starts)[:, None] + rng.random((starts, len(free)))) / starts
        for j in range(len(free)):
            cut[:, j] = cut[rng.permutation(starts), j]
        u_starts += list(lo + cut * (hi - lo))
    # evaluate all starts at once, then descend from each (best first)
    recs = ev.evaluate([to_x(u) for u in u_starts])
    order = np.argsort([r["objective"] for r in recs])
    for i in order:
        u0 = np.clip(u_starts[i], lo + 1e-12, hi - 1e-12)
        weights[0] = None
        try:
            descend(u0, recs[i])
        except (ValueError, np.linalg.LinAlgError):
            continue  # a degenerate start: keep what it evaluated and go on
    if polish:
        best = min(ev.records(), key=lambda r: r["objective"])
        minimize(lambda u: ev.objective([to_x(u)])[0], to_u(best["x"]),
                 method="Nelder-Mead", bounds=list(zip(lo, hi, strict=True)),
                 options={"maxfev": polish_maxfev, "xatol": 1e-4, "fatol": 1e-5})
    return _finish(ev, "multistart", t0, starts=len(u_starts))
