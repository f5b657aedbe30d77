r"""Profile likelihoods and the identifiability of each fitted parameter.

For a free parameter :math:`\theta_j` of a :class:`~spheroid.calibration.FitProblem` the
*profile* is

.. math:: \mathrm{PL}(\theta_j) = \min_{\theta_{-j}} \; -2\log L(\theta_j, \theta_{-j}),

the best value of the statistic over all other free parameters with :math:`\theta_j`
held at a grid value. Each grid point is a fit of the reduced problem (the other free
parameters) by the existing :func:`~spheroid.calibration.search.multistart_search`,
warm-started from the optimum of the neighbouring grid point; the walk starts at the
best fit and goes outwards on both sides. Every simulation runs through an
:class:`~spheroid.calibration.search.Evaluator` (so on the sweep engine: processes or Dask).

Statistic (−2 log L with the noise scale profiled out)
------------------------------------------------------
``noise = "gaussian"`` (default; the likelihood of ``spheroid infer``'s default noise
model): the relative residuals :math:`r_i = (R(t_i) - R_i)/R_i` are independent
:math:`\mathcal N(0, \sigma^2)`. With :math:`\sigma^2` at its maximum
:math:`\hat\sigma^2 = \mathrm{RSS_{rel}}/n`,

.. math:: -2\log L = n\log\!\left(2\pi\,\mathrm{RSS_{rel}}/n\right) + n
   + 2\textstyle\sum_i \log R_i,
   \qquad \mathrm{RSS_{rel}} = \textstyle\sum_i r_i^2

(the last term makes it a density of the radii in 1/µm, as in
:mod:`spheroid.calibration.likelihood`; it is constant and cancels in every difference).

(With ``objective = "least_squares"`` the absolute residuals :math:`R(t_i) - R_i` [µm]
and RSS [µm²] take their place.) The reduced fits minimise RSS_rel directly
(trust-region least squares on the residual vector).

``noise = "laplace"``: :math:`r_i` Laplace with scale :math:`b`; at
:math:`\hat b = \mathrm{ERR}/n`, :math:`-2\log L = 2n\log(2\,\mathrm{ERR}/n) + 2n` — its
minimum is the paper's ERR minimum (reduced fits polish on ERR by Nelder–Mead); the same
:math:`2\sum_i\log R_i` is added.

Classification (Raue et al. 2009, Bioinformatics 25:1923)
---------------------------------------------------------
The pointwise confidence interval at level α is
:math:`\{\theta_j: \mathrm{PL}(\theta_j) - \min \mathrm{PL} < \Delta_\alpha\}` with
:math:`\Delta_\alpha` the α-quantile of :math:`\chi^2_1` (3.841 for 95 %); its ends are
found by linear interpolation (in the parameter's search coordinate, log10 or linear)
between the grid points on either side of the threshold, after ``refine`` bisections.

* ``identifiable`` — the profile crosses the threshold on both sides within the bounds:
  a finite interval;
* ``practically_non_identifiable`` — the profile rises, but stays below the threshold up
  to one or both bounds: the interval is open on that side (``lo_open``/``hi_open``) and
  its end is reported as the bound;
* ``structurally_non_identifiable`` — the profile is flat: it varies by less than
  ``flat_tolerance`` (default 0.05·Δ) over the whole range.

How well an identifiable parameter is determined (``determination``, from the width of
its interval): on a log scale the width in decades w = log₁₀(hi/lo) (``width_decades``):
``well determined`` (w ≤ 0.3, within a factor 2), ``moderately determined`` (w ≤ 1, a
factor 10), ``weakly determined`` (w > 1: e.g. [0.04, 2.1] spans 1.7 decades); on a
linear scale the fraction f of the search range it covers: ≤ 0.1, ≤ 0.33, > 0.33. The
``label`` joins both ("identifiable, weakly determined"): a finite interval is not a
narrow one.

A finite range can only tell "flat" from "rising slowly" up to ``flat_tolerance``: a
structurally non-identifiable direction with a noisy optimiser may show up as
practically non-identifiable, never as identifiable.

A simulation that fails or vanishes has zero likelihood (PL = ∞ where every point of a
reduced fit fails): it closes an interval like any value above the threshold.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.errors import ConfigError, SpheroidError
from .config import PROFILE_KEYS, profile_settings
from .problem import FitProblem

__all__ = ["profile_likelihood", "ProfileResult", "ParameterProfile", "statistic",
           "chi2_threshold", "table_from_dict", "CLASSIFICATIONS", "NOISE_MODELS",
           "DETERMINATIONS", "PROFILE_KEYS", "profile_settings", "default_max_nfev"]

IDENTIFIABLE = "identifiable"
PRACTICAL = "practically_non_identifiable"
STRUCTURAL = "structurally_non_identifiable"
#: the classifications, in order of increasing trouble
CLASSIFICATIONS = (IDENTIFIABLE, PRACTICAL, STRUCTURAL)
#: determination of an identifiable parameter: (name, largest width in decades on a log
#: scale, largest fraction of the search range on a linear scale)
DETERMINATIONS = (("well determined", 0.3, 0.1), ("moderately determined", 1.0, 1 / 3),
                  ("weakly determined", math.inf, math.inf))
#: noise models of the statistic (see the module docstring)
NOISE_MODELS = ("gaussian", "laplace")

#: a profile that improves on the fit by more than this fraction of Δ makes every
#: profile walk again from the better point
REWALK_FRACTION = 0.1

def default_max_nfev(m: int) -> int:
    """Iterations per start of a reduced fit with ``m`` free parameters.

    What a profile needs is a reduced fit *converged* along the ridges of the problem
    (an unconverged one makes the profile too high and the interval too narrow), not a
    precision that grows with the number n of data points: the least-squares stopping
    rule (relative cost change 1e-8) already puts −2 log L within n·1e-8 of its local
    minimum. The iterations a ridge takes grow with its dimension: 10 per parameter,
    at least 20 (the old fixed default, which on a 983b fit left the re-fit at a
    parameter's own best value 4–8 above the minimum)."""
    return max(20, 10 * int(m))


def chi2_threshold(level: float = 0.95, df: int = 1) -> float:
    r"""Δ_α: the ``level`` quantile of :math:`\chi^2_{df}` (3.841 for 0.95, df = 1)."""
    from scipy.stats import chi2

    if not 0.0 < level < 1.0:
        raise ConfigError(f"profile confidence level must be in (0, 1), got {level!r}")
    return float(chi2.ppf(level, df))


def statistic(record: dict[str, Any], n: int, noise: str = "gaussian",
              objective: str = "relative", R_data=None) -> float:
    r"""−2 log L of an evaluated point with the noise scale at its maximum.

    Parameters
    ----------
    record : dict
        A record of :func:`~spheroid.calibration.evaluate_point` (``RSS_rel``, ``RSS``,
        ``ERR``, ``status``).
    n : int
        Number of data points.
    noise : {"gaussian", "laplace"}
        Gaussian: :math:`n\log(2\pi\,\mathrm{RSS_{rel}}/n) + n` (RSS in µm² for
        ``objective = "least_squares"``); Laplace: :math:`2n\log(2\,\mathrm{ERR}/n) + 2n`.
    objective : {"relative", "least_squares"}
        The problem's objective (which residuals).
    R_data : array, optional
        Measured radii [µm]: with relative residuals adds :math:`2\sum_i\log R_i`, so
        the value is −2 × the maximum over σ of ``spheroid infer``'s log-likelihood
        (a density of the radii in 1/µm); without it the value omits that constant.

    Returns
    -------
    float
        ``inf`` for a failed or vanished point (zero likelihood), ``-inf`` for an exact
        fit.
    """
    const = 0.0
    if R_data is not None and objective == "relative":
        const = 2.0 * float(np.sum(np.log(np.asarray(R_data, dtype=float))))
    if noise == "gaussian":
        s = record.get("RSS" if objective == "least_squares" else "RSS_rel", math.inf)
        return _nlog(s, n, 2.0 * math.pi, 1.0) + const
    if noise == "laplace":
        return _nlog(record.get("ERR", math.inf), n, 2.0, 2.0) + const
    raise ConfigError(f"profile noise must be one of {', '.join(NOISE_MODELS)}, got "
                      f"{noise!r}")


def _nlog(s: float, n: int, c: float, w: float) -> float:
    # w·n·log(c·s/n) + w·n  (w = 1 Gaussian, 2 Laplace)
    if s is None or not math.isfinite(s):
        return math.inf
    if s <= 0.0:
        return -math.inf
    return w * n * math.log(c * s / n) + w * n


@dataclass
class ParameterProfile:
    """The profile of one parameter and what follows from it.

    Attributes
    ----------
    name, scale, low, high
        The parameter and its search range (``scale`` "log" or "linear").
    best : float
        Its value at the best fit.
    grid : ndarray
        Grid values (sorted, physical units), including ``best`` and the bisection points.
    profile : ndarray
        −2 log L minimised over the other parameters at each grid value (NaN: not
        computed because the walk stopped beyond the threshold).
    others : list of dict
        The re-optimised values of the other free parameters at each grid value.
    delta, threshold : float
        Δ_α and the absolute threshold min PL + Δ_α.
    lo, hi : float
        Ends of the confidence interval (the bound where open).
    lo_open, hi_open : bool
        The profile stays below the threshold up to that bound.
    classification : str
        One of :data:`CLASSIFICATIONS`.
    rise : float
        max − min of the computed profile (the flatness measure).
    evaluations : int
        Distinct points evaluated for this profile.
    limited_by : dict
        ``{"lo": [...], "hi": [...]}``: other parameters that sit on one of their bounds
        where the profile crosses the threshold (and are not on it at the best fit) —
        that end is set (at least partly) by those bounds, not by the data alone.
    gap_at_best : float
        PL at the parameter's own best value minus the minimum over all profiles: the
        precision of the reduced fits (≪ Δ when they converge; a gap near or above Δ
        makes the interval meaningless).
    """

    name: str
    scale: str
    low: float
    high: float
    best: float
    grid: np.ndarray
    profile: np.ndarray
    others: list[dict[str, float]]
    delta: float
    threshold: float
    lo: float
    hi: float
    lo_open: bool
    hi_open: bool
    classification: str
    rise: float
    evaluations: int = 0
    limited_by: dict[str, list[str]] = field(default_factory=lambda: {"lo": [], "hi": []})
    gap_at_best: float = math.nan

    @property
    def interval(self) -> tuple[float, float]:
        return (self.lo, self.hi)

    @property
    def width_decades(self) -> float | None:
        """log₁₀(hi/lo) of the interval (None when lo ≤ 0)."""
        return math.log10(self.hi / self.lo) if self.lo > 0 and self.hi > 0 else None

    @property
    def range_fraction(self) -> float:
        """Width of the interval as a fraction of the search range, on the parameter's
        scale (log10 or linear)."""
        lo_u, hi_u = (math.log10(self.low), math.log10(self.high)) if self.scale == "log" \
            else (self.low, self.high)
        a, b = ((math.log10(self.lo), math.log10(self.hi)) if self.scale == "log"
                and self.lo > 0 else (self.lo, self.hi))
        return float((b - a) / (hi_u - lo_u))

    @property
    def determination(self) -> str | None:
        """How narrow the interval of an identifiable parameter is (module docstring);
        None for a non-identifiable one."""
        if self.classification != IDENTIFIABLE:
            return None
        w = self.width_decades
        for name, max_dec, max_frac in DETERMINATIONS:
            if (self.scale == "log" and w is not None and w <= max_dec) or (
                    (self.scale != "log" or w is None) and self.range_fraction <= max_frac):
                return name
        return DETERMINATIONS[-1][0]

    @property
    def label(self) -> str:
        """The class as a reader should read it, e.g. "identifiable, weakly determined"."""
        base = self.classification.replace("_", " ")
        return f"{base}, {self.determination}" if self.determination else base

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready entry (``identifiability`` of summary.json; non-finite as null)."""
        return {
            "classification": self.classification,
            "label": self.label,
            "determination": self.determination,
            "best": self.best,
            "interval": [self.lo, self.hi],
            "width_decades": self.width_decades,
            "range_fraction": self.range_fraction,
            "lo_open": self.lo_open,
            "hi_open": self.hi_open,
            "bounds": [self.low, self.high],
            "scale": self.scale,
            "threshold": _finite(self.threshold),
            "delta": self.delta,
            "rise": _finite(self.rise),
            "grid": [float(v) for v in self.grid],
            "profile": [_finite(v) for v in self.profile],
            "evaluations": self.evaluations,
            "limited_by": self.limited_by,
            "gap_at_best": _finite(self.gap_at_best),
        }


def _finite(v) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


@dataclass
class ProfileResult:
    """Profiles of every profiled parameter of one problem (:func:`profile_likelihood`).

    ``parameters`` maps a name to its :class:`ParameterProfile`; ``best_x`` and
    ``best_statistic`` are the best point found (by the initial fit or, if lower, along
    a profile — then ``improved`` is true and the intervals refer to the better point);
    ``evaluations`` counts distinct points per reduced problem, ``simulated`` those not
    served by the cache; ``at_bound`` lists the free parameters on a bound there (every
    interval is conditional on the bounds: a parameter pinned at a bound cannot
    compensate beyond it).
    """

    problem: str
    names: list[str]
    noise: str
    level: float
    delta: float
    n: int
    best_x: list[float]
    best_statistic: float
    parameters: dict[str, ParameterProfile]
    evaluations: int
    wall_s: float
    improved: bool = False
    at_bound: list[str] = field(default_factory=list)
    simulated: int = 0
    settings: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> ParameterProfile:
        return self.parameters[name]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict: method, statistic, level, Δ, best point and per parameter
        :meth:`ParameterProfile.to_dict` under ``parameters``."""
        return {
            "method": "profile likelihood (Raue et al. 2009), others re-optimised by "
                      "multistart least squares warm-started from the neighbouring point",
            "statistic": _STAT_TEXT[self.noise],
            "noise": self.noise, "level": self.level, "delta": self.delta, "n": self.n,
            "best": dict(zip(self.names, self.best_x, strict=True)),
            "best_statistic": _finite(self.best_statistic),
            "improved_on_initial_fit": self.improved,
            "at_bound": self.at_bound,
            "evaluations": self.evaluations, "simulated": self.simulated,
            "wall_s": self.wall_s,
            "settings": self.settings,
            "parameters": {k: v.to_dict() for k, v in self.parameters.items()},
        }

    def table(self, fmt: str = "text") -> str:
        """The identifiability table (``fmt`` "text" or "markdown")."""
        return table_from_dict(self.to_dict(), fmt)


def table_from_dict(d: dict[str, Any], fmt: str = "text") -> str:
    """The identifiability table of a :meth:`ProfileResult.to_dict` (e.g. read back from
    summary.json): parameter, best, interval (an open end marked ≤/≥ the bound), its width
    in decades, class with determination (``label``), the other parameters on a bound
    where an end was found (``limited_by``) and the profile's gap above the minimum at its
    own best value (``gap_at_best``: the reduced fits' precision, to compare with Δ)."""
    head = ["parameter", "best", f"{100 * d['level']:g} % interval", "decades",
            "classification", "end set by bound of", "gap at best"]
    rows = []
    for name, p in d["parameters"].items():
        lo = ("≤ " if p["lo_open"] else "") + f"{p['interval'][0]:.4g}"
        hi = ("≥ " if p["hi_open"] else "") + f"{p['interval'][1]:.4g}"
        lim = sorted(set(p.get("limited_by", {}).get("lo", []))
                     | set(p.get("limited_by", {}).get("hi", [])))
        w = p.get("width_decades")
        rows.append([name, f"{p['best']:.4g}", f"[{lo}, {hi}]",
                     "" if w is None else f"{w:.2f}",
                     p.get("label", p["classification"].replace("_", " ")),
                     ", ".join(lim),
                     "" if p.get("gap_at_best") is None else f"{p['gap_at_best']:.3g}"])
    if fmt == "markdown":
        lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        lines += ["| " + " | ".join(r) + " |" for r in rows]
        return "\n".join(lines)
    if fmt != "text":
        raise ConfigError(f"table format must be 'text' or 'markdown', got {fmt!r}")
    w = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(head)]
    lines = ["  ".join(h.ljust(w[i]) for i, h in enumerate(head))]
    lines += ["  ".join(c.ljust(w[i]) for i, c in enumerate(r)) for r in rows]
    return "\n".join(lines)


_STAT_TEXT = {
    "gaussian": "-2 log L = n log(2 pi RSS_rel / n) + n + 2 sum log R_i (Gaussian relative "
                "residuals, sigma at its maximum sqrt(RSS_rel/n); with objective "
                "least_squares: absolute residuals, RSS in um^2, no sum log R_i)",
    "laplace": "-2 log L = 2n log(2 ERR / n) + 2n + 2 sum log R_i (Laplace relative "
               "residuals, scale at its maximum ERR/n)",
}


def _as_problem(problem_or_config) -> tuple[FitProblem, list[list[float]]]:
    """The main-stage problem of a config (with the config's start points) or the
    problem itself."""
    if isinstance(problem_or_config, FitProblem):
        return problem_or_config, []
    from .config import FitConfig, load_fit_config
    from .stages import init_points, stage_problem

    cfg = problem_or_config
    if not isinstance(cfg, FitConfig):
        cfg = load_fit_config(cfg)
    stage = cfg.stages[0]
    problem = stage_problem(cfg, stage, {})
    init = stage.search.get("init")
    pts = init_points(problem, init) if init else []
    ref = (cfg.paper or {}).get("parameters") or {}
    if ref and all(nm in ref for nm in problem.names):
        pts.append([min(max(float(ref[nm]), p.low), p.high)
                    for nm, p in zip(problem.names, problem.free, strict=True)])
    return problem, pts


def _reduced(problem: FitProblem, j: int, value: float) -> FitProblem:
    """The problem with free parameter ``j`` fixed at ``value`` (same model, targets,
    objective, solver options and growth law)."""
    p = problem.free[j]
    free = tuple(q for i, q in enumerate(problem.free) if i != j)
    fixed = dict(problem.fixed)
    fixed[p.name] = float(value)
    return FitProblem(problem.model, problem.targets, free, fixed,
                      objective=problem.objective, options=problem.options,
                      name=f"{problem.name}|{p.name}={value:.6g}", growth=problem.growth)


class _Fitter:
    """Best statistic of a (reduced) problem from given starts, through an Evaluator."""

    def __init__(self, *, noise, starts, max_nfev, seed, cache_path, executor,
                 point_function, progress):
        self.noise = noise
        self.starts = starts
        self.max_nfev = max_nfev
        self.seed = seed
        self.cache_path = cache_path
        self.executor = executor
        self.point_function = point_function
        self.progress = progress
        self.evaluations = 0
        self.simulated = 0
        self._store: dict[str, dict[str, dict]] | None = None

    def _records(self, fingerprint: str) -> dict[str, dict]:
        """The cached records of one problem, from a single read of the cache file."""
        if self._store is None:
            from .search import EvaluationCache

            self._store = EvaluationCache.read_all(self.cache_path)
        return self._store.setdefault(fingerprint, {})

    def __call__(self, problem: FitProblem, init: Sequence[Sequence[float]],
                 starts: int | None = None, max_nfev: int | None = None
                 ) -> tuple[float, list[float]]:
        from .search import Evaluator, multistart_search

        # one parse of the cache file for all reduced problems (not one per grid point)
        with Evaluator(problem, self.cache_path, workers=1, executor=self.executor,
                       progress=False, point_function=self.point_function,
                       cache_records=self._records(problem.fingerprint())) as ev:
            if problem.m == 0:
                ev.evaluate([[]])
            else:
                try:
                    multistart_search(ev, starts=self.starts if starts is None else starts,
                                      seed=self.seed,
                                      max_nfev=self.max_nfev if max_nfev is None
                                      else max_nfev,
                                      polish=self.noise == "laplace", init=list(init))
                except (RuntimeError, SpheroidError):
                    pass  # every point failed: the profile is +inf here
            recs = ev.records()
            self.evaluations += ev.n_evaluations
            self.simulated += ev.n_new
        Rd = problem.data_values
        if len(problem.observables) > 1 and self.noise == "gaussian":
            # one sigma per observable, each maximised (relative points: density in 1/um)
            const = 2.0 * float(np.sum(np.log(Rd[problem.point_relative])))
            vals = [r.get("m2ll", math.inf) + const for r in recs]
        else:
            vals = [statistic(r, problem.n, self.noise, problem.objective, Rd)
                    for r in recs]
        i = int(np.argmin(vals))
        return float(vals[i]), list(recs[i]["x"])


def profile_likelihood(problem_or_config, *, points: int = 11,
                       parameters: Sequence[str] | None = None,
                       best: Sequence[float] | dict[str, float] | None = None,
                       level: float = 0.95, noise: str = "gaussian", starts: int = 0,
                       fit_starts: int = 3, max_nfev: int | None = None,
                       best_max_nfev: int | None = None, refine: int = 2,
                       stop_factor: float = 2.0, flat_tolerance: float | None = None,
                       seed: int = 0, workers: int | None = 1, executor=None,
                       scheduler: str | None = None, cache_path=None,
                       point_function: Callable | None = None,
                       progress: bool = False) -> ProfileResult:
    """Profile likelihood of each free parameter and its identifiability class.

    Parameters
    ----------
    problem_or_config : FitProblem, FitConfig or path to a fit TOML
        A config is profiled on its main (first) stage, started from its search's
        ``init`` points and its ``[paper]`` parameters.
    points : int
        Grid values per parameter, spaced on its scale across its bounds (the best
        value is added).
    parameters : names, optional
        Profile only these (default: every free parameter).
    best : point or {name: value}, optional
        The best fit (e.g. from ``spheroid fit``), from which the maximum of the
        likelihood is found by a local re-fit (for the Gaussian statistic it differs from
        the minimum of ERR); default: found here by
        :func:`~spheroid.calibration.search.multistart_search` with ``fit_starts`` random
        starts besides the config's start points.
    level : float
        Confidence level of the intervals (threshold Δ = χ²₁ quantile).
    noise : {"gaussian", "laplace"}
        The statistic (module docstring).
    starts : int
        Random starts of each reduced fit in addition to the warm start.
    max_nfev : int, optional
        Least-squares iterations per start of each reduced fit (default
        :func:`default_max_nfev` of the number of free parameters).
    best_max_nfev : int, optional
        Iterations of the re-fit of ``best`` (or of the fit found here) before the
        walk (default 100 per free parameter: to the optimiser's own tolerance). Every
        profile passes through this point, so its imprecision is the profiles' error at
        their own best values.
    refine : int
        Bisections of the grid interval where the profile crosses the threshold.
    stop_factor : float
        A side of the walk stops at the first grid value with PL − min >
        ``stop_factor`` · Δ (later values are not computed: NaN).
    flat_tolerance : float, optional
        Largest rise of a flat profile (default 0.05 · Δ).
    workers, executor, scheduler
        Where simulations run: ``executor`` (any object with ``map``), else the sweep
        engine's processes (``workers`` > 1) or a Dask cluster (``scheduler``), else in
        this process (``workers = 1``, the default: a point takes milliseconds and the
        batches of a reduced fit are small).
    cache_path : path, optional
        JSON-lines cache of evaluated points (resume).
    point_function : callable, optional
        Replaces :func:`~spheroid.calibration.evaluate_point` (tests: algebraic models).
    progress : bool
        One line per grid point on stderr.

    Returns
    -------
    ProfileResult
    """
    t0 = time.perf_counter()
    if noise not in NOISE_MODELS:
        raise ConfigError(f"profile noise must be one of {', '.join(NOISE_MODELS)}, got "
                          f"{noise!r}")
    if noise == "laplace" and getattr(problem_or_config, "objective", "relative") != \
            "relative":
        raise ConfigError("noise = 'laplace' profiles ERR and needs objective = 'relative'")
    if int(points) < 2:
        raise ConfigError(f"profile points must be >= 2, got {points!r}")
    problem, init = _as_problem(problem_or_config)
    names = problem.names
    todo = list(names) if parameters is None else list(parameters)
    for nm in todo:
        if nm not in names:
            raise ConfigError(f"cannot profile {nm!r}: not a free parameter; free: "
                              f"{', '.join(names)}")
    delta = chi2_threshold(level)
    flat_tol = 0.05 * delta if flat_tolerance is None else float(flat_tolerance)
    own = None
    if executor is None and (scheduler is not None or (workers or 0) != 1):
        from ..sweeps import Mapper

        own = executor = Mapper("dask" if scheduler else "process", workers=workers,
                                scheduler=scheduler)
    if max_nfev is None:
        max_nfev = default_max_nfev(max(problem.m - 1, 1))
    if best_max_nfev is None:
        best_max_nfev = 100 * max(problem.m, 1)
    fitter = _Fitter(noise=noise, starts=starts, max_nfev=max_nfev, seed=seed,
                     cache_path=cache_path, executor=executor,
                     point_function=point_function, progress=progress)
    try:
        if best is None:
            s_best, x_best = fitter(problem, init, starts=fit_starts)
            s_best, x_best = fitter(problem, [x_best], starts=0, max_nfev=best_max_nfev)
        else:
            x_best = ([float(best[nm]) for nm in names] if isinstance(best, dict)
                      else [float(v) for v in best])
            if len(x_best) != len(names):
                raise ConfigError(f"best point has {len(x_best)} values, the problem has "
                                  f"{len(names)} free parameters ({', '.join(names)})")
            s_best, x_best = fitter(problem, [x_best], starts=0, max_nfev=best_max_nfev)
        if not math.isfinite(s_best):
            raise ConfigError(f"[{problem.name}] no finite likelihood at the best fit "
                              f"{dict(zip(names, x_best, strict=True))}; fit first")
        raw = {}
        for nm in todo:
            raw[nm] = _walk(problem, names.index(nm), x_best, s_best, fitter, points,
                            delta, stop_factor, refine, progress)
        # the reference minimum: the best over the fit and every profile. If a profile
        # found a better point than the fit (by more than REWALK_FRACTION·Δ), every
        # profile is walked again from that
        # point, so that all intervals are measured from one minimum through which every
        # profile passes (a profile walked around the old point need not come near it).
        s_min, improved = s_best, False
        for _ in range(2):
            s_new = min([s_min] + [float(np.nanmin(r[1])) for r in raw.values()])
            # an improvement well inside the threshold moves no interval end by much
            # (each profile's gap_at_best reports it); a re-walk costs a whole profile
            if not s_new < s_min - REWALK_FRACTION * delta:
                break
            for nm, (g, v, oth, _ev) in raw.items():
                i = int(np.nanargmin(v))
                if v[i] <= s_new:
                    j = names.index(nm)
                    x_best = [oth[i][q] if q in oth[i] else g[i] for q in names]
                    x_best[j] = float(g[i])
                    break
            print(f"[{problem.name}] a profile found a better point than the fit "
                  f"(-2 log L {s_min:.6g} -> {s_new:.6g}); every profile is walked again "
                  "from it", file=sys.stderr)
            s_min, improved = s_new, True
            for nm in todo:
                raw[nm] = _walk(problem, names.index(nm), x_best, s_min, fitter, points,
                                delta, stop_factor, refine, progress)
        s_min = min([s_min] + [float(np.nanmin(r[1])) for r in raw.values()])
    finally:
        if own is not None:
            own.close()
    by_name = {q.name: q for q in problem.free}
    pinned = [q.name for q, x in zip(problem.free, x_best, strict=True)
              if q.at_bound(x) is not None]
    out = {nm: _classify(problem.free[names.index(nm)], x_best[names.index(nm)], *raw[nm],
                         s_min, delta, flat_tol, by_name, set(pinned)) for nm in todo}
    settings = dict(points=points, starts=starts, fit_starts=fit_starts, max_nfev=max_nfev,
                    best_max_nfev=best_max_nfev, refine=refine, stop_factor=stop_factor,
                    flat_tolerance=flat_tol, seed=seed)
    return ProfileResult(problem=problem.name, names=names, noise=noise, level=level,
                         delta=delta, n=problem.n, best_x=list(x_best),
                         best_statistic=s_min, parameters=out,
                         evaluations=fitter.evaluations,
                         wall_s=time.perf_counter() - t0, improved=improved,
                         at_bound=pinned, simulated=fitter.simulated, settings=settings)


def _walk(problem, j, x_best, s_best, fitter, points, delta, stop_factor, refine,
          progress):
    """Grid, profile values and re-optimised others of parameter ``j``."""
    p = problem.free[j]
    lo_u, hi_u = p.unit_bounds
    u_best = p.to_unit(x_best[j]) if (p.scale == "linear" or x_best[j] > 0) else lo_u
    grid_u = np.linspace(lo_u, hi_u, int(points))
    tol = 1e-9 * (hi_u - lo_u)
    grid_u = np.unique(np.concatenate([grid_u[np.abs(grid_u - u_best) > tol], [u_best]]))
    others = [x for i, x in enumerate(x_best) if i != j]
    onames = [q.name for i, q in enumerate(problem.free) if i != j]
    ev0 = fitter.evaluations
    vals: dict[float, float] = {}
    opt: dict[float, list[float]] = {}

    def at(u: float, warm: list[float]) -> float:
        s, x = fitter(_reduced(problem, j, p.from_unit(u)), [warm])
        vals[u], opt[u] = s, x
        if progress:
            print(f"[{problem.name}] profile {p.name} = {p.from_unit(u):.5g}: -2 log L = "
                  f"{s:.6g}", file=sys.stderr, flush=True)
        return s

    at(u_best, others)
    stop = s_best + stop_factor * delta
    ib = int(np.searchsorted(grid_u, u_best))
    for side in (grid_u[ib + 1:], grid_u[:ib][::-1]):
        prev = u_best
        for u in side:
            s = at(float(u), opt[prev])
            prev = float(u)
            if s > stop:
                break
    # bisect the grid interval where each side crosses the threshold (of the fit's min)
    thr = min(s_best, min(vals.values())) + delta
    for _ in range(max(0, int(refine))):
        us = sorted(vals)
        ib = us.index(u_best)
        added = False
        for inner, outer in ((_cross(us, vals, ib, +1, thr)), (_cross(us, vals, ib, -1, thr))):
            if inner is None:
                continue
            at(0.5 * (inner + outer), opt[inner])
            added = True
        if not added:
            break
    us = sorted(vals)
    g = np.array([p.from_unit(u) for u in us])
    v = np.array([vals[u] for u in us])
    oth = [dict(zip(onames, opt[u], strict=True)) for u in us]
    # grid values not computed (beyond the stop): NaN on the full grid for the figure
    missing = [u for u in grid_u if u not in vals]
    if missing:
        g = np.concatenate([g, [p.from_unit(u) for u in missing]])
        v = np.concatenate([v, np.full(len(missing), np.nan)])
        oth += [{} for _ in missing]
        order = np.argsort(g)
        g, v, oth = g[order], v[order], [oth[i] for i in order]
    return g, v, oth, fitter.evaluations - ev0


def _cross(us, vals, ib, step, thr):
    """(inner, outer) neighbours from the best outwards where the profile first reaches
    ``thr``, or (None, None)."""
    i = ib
    while 0 <= i + step < len(us):
        if vals[us[i + step]] >= thr and vals[us[i]] < thr:
            return us[i], us[i + step]
        if vals[us[i + step]] >= thr:
            return None, None
        i += step
    return None, None


def _classify(p, best, g, v, oth, evaluations, s_min, delta, flat_tol,
              free_by_name, pinned_at_best) -> ParameterProfile:
    thr = s_min + delta
    u = np.array([p.to_unit(x) if (p.scale == "linear" or x > 0) else p.unit_bounds[0]
                  for x in g])
    ok = ~np.isnan(v)
    uu, vv = u[ok], v[ok]
    # walk outwards from the profile's own minimum (the grid point of the best fit, or
    # where a profile improved on it), so that an end is never inside the interval
    fin_v = np.where(np.isfinite(vv), vv, np.inf)
    ib = int(np.argmin(fin_v))

    oth_ok = [o for o, k in zip(oth, ok, strict=True) if k]

    def pinned(i: int) -> set[str]:  # others on a bound at grid point i, not at the best
        return {q for q, x in oth_ok[i].items()
                if q in free_by_name and free_by_name[q].at_bound(x) is not None
                and q not in pinned_at_best}

    def end(step: int) -> tuple[float, bool, list[str]]:
        i = ib
        while 0 <= i + step < len(uu):
            a, b = vv[i], vv[i + step]
            if b >= thr:
                lim = sorted(pinned(i) | pinned(i + step))
                if not math.isfinite(b):
                    return p.from_unit(float(uu[i + step])), False, lim
                f = min(1.0, max(0.0, (thr - a) / (b - a))) if b > a else 1.0
                return p.from_unit(float(uu[i] + f * (uu[i + step] - uu[i]))), False, lim
            i += step
        return (p.low if step < 0 else p.high), True, []

    lo, lo_open, lim_lo = end(-1)
    hi, hi_open, lim_hi = end(+1)
    fin = vv[np.isfinite(vv)]
    rise = float(fin.max() - fin.min()) if fin.size else math.inf
    if rise < flat_tol and np.all(np.isfinite(vv)):
        cls = STRUCTURAL
    elif lo_open or hi_open:
        cls = PRACTICAL
    else:
        cls = IDENTIFIABLE
    return ParameterProfile(name=p.name, scale=p.scale, low=p.low, high=p.high,
                            best=float(best), grid=g, profile=v, others=oth, delta=delta,
                            threshold=thr, lo=float(lo), hi=float(hi), lo_open=lo_open,
                            hi_open=hi_open, classification=cls, rise=rise,
                            evaluations=evaluations,
                            limited_by={"lo": lim_lo, "hi": lim_hi},
                            gap_at_best=_gap_at(g, v, best, s_min))


def _gap_at(g: np.ndarray, v: np.ndarray, best: float, s_min: float) -> float:
    """PL at the grid value nearest ``best`` (where the walk started) minus ``s_min``."""
    ok = np.isfinite(v)
    if not ok.any():
        return math.nan
    i = int(np.argmin(np.where(ok, np.abs(g - best), np.inf)))
    return float(v[i] - s_min)
