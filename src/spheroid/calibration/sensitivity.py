r"""Global variance-based sensitivity of the observables to the parameters
(``spheroid sensitivity CONFIG --out DIR``).

For an observable Y (the radius of one curve of the fit configuration at one of its data
times) and independent inputs X₁ … X_d, the first-order and total Sobol indices are

.. math:: S_i = \frac{\mathrm{Var}[\mathbb E(Y\mid X_i)]}{\mathrm{Var}\,Y}, \qquad
   S_{Ti} = \frac{\mathbb E[\mathrm{Var}(Y\mid X_{\sim i})]}{\mathrm{Var}\,Y}

(S_i: the share of the variance X_i explains alone; S_Ti: with all its interactions;
S_Ti ≈ 0 means Y does not depend on X_i over the box). They are estimated with SALib on
its Saltelli/Sobol design (scrambled Sobol' sequence, N (d + 2) model runs,
:func:`SALib.sample.sobol.sample` with ``calc_second_order = False``) by the estimators
of Saltelli et al. (2010) — first order — and Jansen (1999) — total order
(those of :func:`SALib.analyze.sobol.analyze`, on its normalised output, evaluated for
every parameter and bootstrap resample at once as matrix products: the same numbers,
tested); the ``level`` intervals are from ``resamples`` bootstrap resamples of the N base
rows (SALib's resamples, drawn with its generator and seed). Morris screening
(``method = "morris"``, r (d + 1) runs, Morris 1991 with the μ* of Campolongo et al.
2007) is the cheap option: μ* ranks the parameters, σ flags nonlinearity or
interactions.

The output Y is, by default (``output = "log"``), the natural log of the radius, ln R
(R floored at the solver's vanishing radius ``vanish_fraction`` × R0, where a run ends
as ``vanished``): its indices apportion *relative* changes of R, the scale of the fit's
relative residuals, and over a wide prior box they are estimable. ``output = "linear"``
takes R itself [µm]; over the paper's prior box R spans five decades (10 µm to 6e7 µm at
the box's corners), its variance is set by a few runs, and the bootstrap intervals of
its indices are wider than the indices themselves.

Each run has a step budget (``max_steps``, default 100,000; the runs that succeed over
the gel fit's prior box take a few hundred to a few thousand steps): three of 110,592
curve runs took 80–180 s each (millions of steps, or step halving down to dt ~ 1e-232
before a breakdown), a third of the whole design's cost; with the budget they fail in
about 2 s, and the indices are the same to the last digit (those runs failed anyway).

A curve whose simulation fails at a point (``breakdown`` at a corner of the box) leaves
the other curves of that point as they are; SALib's estimators need every row, so the
failed curve's values are replaced by the mean of that data point over the successful
runs (counted in ``failed_curve_runs``). Replacing the whole point instead would make
the free curve appear to depend on a gel's stiffness.

The reported half-width of an index is SALib's ``*_conf``: the half-width of the
``level`` (95 %) normal interval of the bootstrap distribution (z × its standard
deviation over ``resamples`` resamples of the N base rows), absolute (in units of the
index). ``max_half_width`` is the largest over S1 and ST, every parameter and every
data point.

The inputs are uniform on the box of the fit configuration's ``[stage.parameters]``
bounds in the parameters' own coordinates (log₁₀ for a log-scale parameter: the default
prior of ``spheroid infer``), or (``over = "posterior"``) uniform on the box of a
posterior's central ``posterior_mass`` (default 99 %) marginal intervals. Sobol indices
need independent inputs, so the posterior's correlations (its ridges) are not kept:
the indices say which parameters move an observable within the region the data allow,
not how the posterior would change.

Simulations run on the sweep engine (``run_sweep``: ``--workers``, ``--scheduler``,
resumable from ``DIR/samples.zarr``, progress). Outputs: ``sensitivity.json``,
``sensitivity.nc``, ``sensitivity.png``.

Configuration (a fit configuration with a ``[sensitivity]`` table; keys
:data:`SENSITIVITY_KEYS`)::

    [sensitivity]
    method = "sobol"        # or "morris"
    samples = 1024          # Sobol: N base rows (a power of 2); Morris: trajectories
    over = "prior"          # or "posterior" with posterior = "infer-out/posterior.nc"
"""

from __future__ import annotations

import json
import math
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError
from ..core.schema import only
from ..core.status import OK_STATUSES

__all__ = ["SENSITIVITY_KEYS", "sobol_indices", "morris_screening", "run_sensitivity",
           "SALIB_INSTALL_HINT"]

SALIB_INSTALL_HINT = ("spheroid sensitivity needs SALib; install it with  pip install "
                      "'spheroid[design]'")

#: key of ``[sensitivity]`` -> (type, default, meaning)
SENSITIVITY_KEYS: dict[str, tuple[str, Any, str]] = {
    "method": ("str", "sobol", "sobol (first and total order) or morris (screening)"),
    "output": ("str", "log", "log (ln R, R floored at the vanishing radius: relative "
                             "changes) or linear (R [um])"),
    "samples": ("int", 1024, "sobol: base rows N (power of 2; N (d + 2) runs); morris: "
                             "trajectories r (r (d + 1) runs)"),
    "levels": ("int", 4, "morris: grid levels"),
    "resamples": ("int", 200, "bootstrap resamples of the intervals"),
    "level": ("float", 0.95, "confidence level of the bootstrap intervals"),
    "seed": ("int", 0, "seed of the design and of the bootstrap"),
    "over": ("str", "prior", "prior (the [stage.parameters] box) or posterior (the box of "
                             "a posterior's central intervals)"),
    "posterior": ("str", None, "over = posterior: the posterior.nc of spheroid infer "
                               "(relative to the configuration file)"),
    "posterior_mass": ("float", 0.99, "over = posterior: central mass of each marginal "
                                      "interval"),
    "parameters": ("list", None, "the inputs (default: every free parameter of the first "
                                 "stage)"),
    "solver": ("table", None, "SolverOptions of the runs replacing entries of the "
                              "[inference] solver (default: the sampler's settings)"),
    "max_steps": ("int", 100_000, "step budget of each run (SolverOptions.max_steps, "
                                  "unless solver sets it): a run at a corner of the box "
                                  "that would take millions of steps ends as max_steps, a "
                                  "failed curve"),
}


def _salib():
    try:
        import SALib  # noqa: F401
    except ImportError as exc:
        raise ConfigError(f"{SALIB_INSTALL_HINT} ({exc})") from None


def _problem(names: Sequence[str], bounds) -> dict[str, Any]:
    return {"num_vars": len(names), "names": list(names),
            "bounds": [[float(a), float(b)] for a, b in bounds]}


def sobol_design(names, bounds, samples: int, seed: int = 0) -> np.ndarray:
    """SALib's Saltelli/Sobol design: N (d + 2) rows in the box ``bounds``."""
    _salib()
    from SALib.sample import sobol as sobol_sample

    n = int(samples)
    if n < 2 or n & (n - 1):
        raise ConfigError(f"[sensitivity] samples must be a power of 2 >= 2 for Sobol "
                          f"(the convergence of the Sobol' sequence), got {samples!r}")
    return sobol_sample.sample(_problem(names, bounds), n, calc_second_order=False,
                               seed=seed)


def sobol_analyse(names, bounds, X, Y, *, resamples: int = 200, level: float = 0.95,
                  seed: int = 0) -> dict[str, np.ndarray]:
    """First- and total-order indices of each column of ``Y`` (rows of the design ``X``):
    ``S1``, ``S1_conf``, ``ST``, ``ST_conf`` (outputs, d); ``conf`` is the half-width of
    the ``level`` bootstrap interval. A column with zero variance gives NaN."""
    _salib()
    from scipy.stats import norm

    Y = np.atleast_2d(np.asarray(Y, dtype=float).T).T
    d = len(names)
    if len(Y) % (d + 2):
        raise ConfigError(f"a Sobol design of {d} parameters has N ({d} + 2) rows; got "
                          f"{len(Y)} outputs")
    n = len(Y) // (d + 2)
    out = {k: np.full((Y.shape[1], d), np.nan) for k in ("S1", "S1_conf", "ST", "ST_conf")}
    # the bootstrap resamples of SALib's sobol.analyze (its generator, seeded with
    # seed + 1: SALib seeds only a truthy seed, and 0 is a valid seed), as counts:
    # W[k, i] = how often base row i is drawn in resample k
    r = np.random.default_rng(int(seed) + 1).integers(n, size=(n, int(resamples)))
    W = np.bincount((r.T + n * np.arange(r.shape[1])[:, None]).ravel(),
                    minlength=r.shape[1] * n).reshape(r.shape[1], n) / n
    drawn = W.sum(axis=0) > 0
    z = norm.ppf(0.5 + level / 2)
    for j in range(Y.shape[1]):
        y = Y[:, j]
        if not np.all(np.isfinite(y)) or np.var(y) <= 1e-24 * max(1.0, np.mean(y) ** 2):
            continue
        y = (y - y.mean()) / y.std()         # SALib's normalisation of the output
        A, AB, B = y[0::d + 2], np.column_stack([y[i + 1::d + 2] for i in range(d)]), \
            y[d + 1::d + 2]
        out["S1"][j], out["ST"][j] = _saltelli_jansen(np.ones((1, n)) / n, A, AB, B)
        s1, st = _saltelli_jansen(W, A, AB, B)
        if np.ptp(np.concatenate([A[drawn], B[drawn]])) != 0.0:
            out["S1_conf"][j] = z * s1.std(axis=0, ddof=1)
            out["ST_conf"][j] = z * st.std(axis=0, ddof=1)
        else:
            out["S1_conf"][j] = out["ST_conf"][j] = 0.0
    return out


def _saltelli_jansen(W, A, AB, B):
    """The first-order (Saltelli et al. 2010) and total (Jansen 1999) estimators of
    SALib's ``sobol.analyze`` (``first_order``, ``total_order``: means over the base rows
    of B (AB_i − A) and ½ (A − AB_i)², over the variance of the A and B rows), for every
    parameter i (columns of ``AB``) and every row of weights ``W`` (one row per bootstrap
    resample, its base-row counts / N; 1/N for the estimate itself) at once, as matrix
    products. The same numbers as SALib's loop, which gathers A[r], B[r], AB[r] and
    recomputes their variance for each parameter and index (equal to 1e-12, tested)."""
    mA, mB = W @ A, W @ B
    var = 0.5 * (W @ A ** 2 + W @ B ** 2) - (0.5 * (mA + mB)) ** 2
    ok = (var > np.finfo(float).eps)[:, None]
    s1 = np.divide(W @ (B[:, None] * (AB - A[:, None])), var[:, None],
                   out=np.zeros((len(W), AB.shape[1])), where=ok)
    st = np.divide(0.5 * (W @ (A[:, None] - AB) ** 2), var[:, None], out=np.zeros_like(s1),
                   where=ok)
    return (s1[0], st[0]) if len(W) == 1 else (s1, st)


def sobol_indices(fn: Callable[[np.ndarray], np.ndarray], names, bounds, *,
                  samples: int = 1024, resamples: int = 200, level: float = 0.95,
                  seed: int = 0) -> dict[str, np.ndarray]:
    """Sobol indices of a vectorised ``fn(X) -> Y`` (rows of X -> rows of Y) over the
    uniform box ``bounds`` (see :func:`sobol_analyse`)."""
    X = sobol_design(names, bounds, samples, seed)
    return sobol_analyse(names, bounds, X, fn(X), resamples=resamples, level=level,
                         seed=seed)


def morris_design(names, bounds, trajectories: int, levels: int = 4,
                  seed: int = 0) -> np.ndarray:
    _salib()
    from SALib.sample import morris as morris_sample

    return morris_sample.sample(_problem(names, bounds), int(trajectories),
                                num_levels=int(levels), seed=seed)


def morris_analyse(names, bounds, X, Y, *, levels: int = 4, resamples: int = 200,
                   level: float = 0.95, seed: int = 0) -> dict[str, np.ndarray]:
    """Morris elementary effects of each column of ``Y``: ``mu_star`` (mean absolute
    effect), ``mu_star_conf`` (bootstrap half-width), ``sigma`` (spread of the effects),
    each (outputs, d), in units of Y (SALib's unscaled effects: the change of Y over a
    step of Δ = levels / (2 (levels - 1)) of each parameter's box, as a fraction of it)."""
    _salib()
    from SALib.analyze import morris

    Y = np.atleast_2d(np.asarray(Y, dtype=float).T).T
    d = len(names)
    out = {k: np.full((Y.shape[1], d), np.nan) for k in ("mu_star", "mu_star_conf",
                                                          "sigma")}
    prob = _problem(names, bounds)
    for j in range(Y.shape[1]):
        y = Y[:, j]
        if not np.all(np.isfinite(y)):
            continue
        r = morris.analyze(prob, X, y, num_resamples=resamples, conf_level=level,
                           num_levels=levels, seed=int(seed) + 1)
        for k in out:
            out[k][j] = np.asarray(r[k], dtype=float)
    return out


def morris_screening(fn, names, bounds, *, trajectories: int = 20, levels: int = 4,
                     resamples: int = 200, level: float = 0.95, seed: int = 0):
    X = morris_design(names, bounds, trajectories, levels, seed)
    return morris_analyse(names, bounds, X, fn(X), levels=levels, resamples=resamples,
                          level=level, seed=seed)


# --------------------------------------------------------------------------- the command
def _settings(table: dict[str, Any] | None) -> dict[str, Any]:
    t = dict(table or {})
    only(t, SENSITIVITY_KEYS, "[sensitivity]")
    s = {k: v[1] for k, v in SENSITIVITY_KEYS.items()}
    s.update(t)
    if s["method"] not in ("sobol", "morris"):
        raise ConfigError(f"[sensitivity] method must be 'sobol' or 'morris', got "
                          f"{s['method']!r}")
    if s["output"] not in ("log", "linear"):
        raise ConfigError(f"[sensitivity] output must be 'log' or 'linear', got "
                          f"{s['output']!r}")
    if s["over"] not in ("prior", "posterior"):
        raise ConfigError(f"[sensitivity] over must be 'prior' or 'posterior', got "
                          f"{s['over']!r}")
    for k in ("samples", "levels", "resamples", "seed", "max_steps"):
        v = s[k]
        if isinstance(v, bool) or not isinstance(v, int) or v < (0 if k == "seed" else 2):
            raise ConfigError(f"[sensitivity] {k} must be an integer >= "
                              f"{0 if k == 'seed' else 2}, got {v!r}")
    for k in ("level", "posterior_mass"):
        if not (isinstance(s[k], (int, float)) and 0 < s[k] < 1):
            raise ConfigError(f"[sensitivity] {k} must be in (0, 1), got {s[k]!r}")
    if s["solver"] is not None and not isinstance(s["solver"], dict):
        raise ConfigError(f"[sensitivity] solver must be a table of SolverOptions entries "
                          f"(e.g. {{N = 25, dt_max = 0.2}}), got {s['solver']!r}")
    if s["over"] == "posterior" and not s["posterior"]:
        raise ConfigError("[sensitivity] over = 'posterior' needs posterior = "
                          "\"path/to/posterior.nc\" (from spheroid infer)")
    return s


def _box(config, problem, s, names) -> tuple[list[tuple[float, float]], list[bool], str]:
    """Bounds (in the sampling coordinates), log flags and a description of the box."""
    free = {p.name: p for p in problem.free}
    logs = [free[n].scale == "log" for n in names]
    if s["over"] == "prior":
        b = [free[n].unit_bounds for n in names]
        return b, logs, "uniform on the [stage.parameters] bounds (log10 where log-scale)"
    import xarray as xr

    path = Path(s["posterior"])
    if not path.is_absolute() and config.source:
        path = Path(config.source).parent / path
    if not path.is_file():
        raise ConfigError(f"[sensitivity] posterior {str(path)!r} not found (the "
                          "posterior.nc of spheroid infer)")
    post = xr.open_dataset(path, group="posterior")
    a = 0.5 * (1 - s["posterior_mass"])
    b = []
    for n, lg in zip(names, logs, strict=True):
        if n not in post:
            raise ConfigError(f"[sensitivity] the posterior {path} has no parameter {n!r}")
        x = np.asarray(post[n]).ravel()
        lo, hi = np.quantile(np.log10(x) if lg else x, [a, 1 - a])
        b.append((float(lo), float(hi)))
    return b, logs, (f"uniform on the box of the central {100 * s['posterior_mass']:g} % "
                     f"marginal intervals of {path.name} (correlations not kept)")


def run_sensitivity(config, out: str | Path, *, workers: int | None = None,
                    scheduler=None, progress: bool = True,
                    figures: bool = True, **overrides) -> dict[str, Any]:
    """Sobol indices (or Morris screening) of every data point's radius of ``config``'s
    first stage to its free parameters; writes ``out`` (see the module docstring)."""
    from .design_observables import Experiment, run_points
    from .infer import build_posterior
    from .infer_settings import inference_settings

    _salib()
    t0 = time.perf_counter()
    s = _settings(dict(config.sensitivity, **{k: v for k, v in overrides.items()
                                              if v is not None}))
    inference = dict(config.inference)
    inference["solver"] = {**inference.get("solver", {}), "max_steps": s["max_steps"],
                           **(s["solver"] or {})}
    problem, _, _ = build_posterior(config, inference_settings(inference))
    names = list(s["parameters"] or problem.names)
    for n in names:
        if n not in problem.names:
            raise ConfigError(f"[sensitivity] parameters: {n!r} is not a free parameter "
                              f"of the first stage; free: {', '.join(problem.names)}")
    if len(names) < 2:
        raise ConfigError("[sensitivity] needs at least two parameters")
    bounds, logs, box = _box(config, problem, s, names)
    # parameters not varied stay at the middle of their box
    mid = {p.name: p.from_unit(0.5 * sum(p.unit_bounds)) for p in problem.free
           if p.name not in names}
    from dataclasses import replace

    prob = replace(problem, free=tuple(p for p in problem.free if p.name in names),
                   fixed={**problem.fixed, **mid})
    exps, labels = [], []
    for t in problem.targets:
        exps.append(Experiment.make({"kind": "free"}, t.initial_radius, t.t_sim.tolist()))
        labels += [(t.curve.condition, float(tt)) for tt in t.curve.t]
    task = _TargetTask(prob, list(problem.targets), exps)
    if s["method"] == "sobol":
        U = sobol_design(names, bounds, s["samples"], s["seed"])
    else:
        U = morris_design(names, bounds, s["samples"], s["levels"], s["seed"])
    X = np.column_stack([10.0 ** U[:, j] if lg else U[:, j]
                         for j, lg in enumerate(logs)])
    # a curve is simulated once per distinct value of the inputs it depends on: the rows
    # of the design that differ only in another curve's load parameter (AB_i of a gel's
    # c_H for the free curve) reuse that curve's run
    src = reused_rows(U, names, [curve_inputs(prob, t) for t in problem.targets])
    rows = np.arange(len(U))
    mask = ((src == rows[:, None]) << np.arange(src.shape[1])).sum(axis=1)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if progress:
        print(f"[sensitivity] {config.name}: {s['method']} over {len(names)} parameters "
              f"({', '.join(names)}), {len(X)} points x {len(exps)} curves, {box}",
              file=sys.stderr, flush=True)
    if progress:
        print(f"[sensitivity] {int((src == rows[:, None]).sum())} curve runs of "
              f"{src.size} (the others reuse a run with the same inputs)",
              file=sys.stderr, flush=True)
    Y, _ = run_points(task, [*names, CURVES_KEY], np.column_stack([X, mask]),
                      out / "samples.zarr", workers=workers, scheduler=scheduler,
                      progress=progress)
    start = 0
    for c, n in enumerate(task.sizes):
        Y[:, start:start + n] = Y[src[:, c], start:start + n]
        start += n
    n_failed = int((~np.all(np.isfinite(Y), axis=1)).sum())
    Y, n_failed_curves = _response(Y, exps, task.sizes, s["output"],
                                   prob.options.vanish_fraction)
    kw = dict(resamples=s["resamples"], level=s["level"], seed=s["seed"])
    if s["method"] == "sobol":
        res = sobol_analyse(names, bounds, U, Y, **kw)
    else:
        res = morris_analyse(names, bounds, U, Y, levels=s["levels"], **kw)
    summary = _summary(config, s, names, logs, bounds, box, labels, res, len(X), n_failed,
                       time.perf_counter() - t0)
    summary["failed_curve_runs"] = n_failed_curves
    summary["curve_runs"] = {"simulated": int((src == rows[:, None]).sum()),
                             "of": int(src.size)}
    _write(out, summary, res, names, labels, figures, s)
    return summary


def _response(Y, experiments, sizes, output: str, vanish_fraction: float):
    """The analysed output from the simulated radii ``Y`` (runs, data points): ln R floored
    at each curve's vanishing radius (``output = "log"``) or R; the values of a failed
    curve (NaN) are replaced by the mean of that data point over the successful runs.
    Returns ``(Y, failed curve runs)``."""
    Y = np.array(Y, dtype=float)
    if output == "log":
        floor = np.concatenate([np.full(n, vanish_fraction * e.R0)
                                for e, n in zip(experiments, sizes, strict=True)])
        with np.errstate(invalid="ignore"):
            Y = np.log(np.maximum(Y, floor))        # NaN (failed) stays NaN
    bad = ~np.isfinite(Y)
    n_failed = 0
    start = 0
    for n in sizes:
        n_failed += int(bad[:, start:start + n].any(axis=1).sum())
        start += n
    if bad.any():
        with np.errstate(invalid="ignore"):
            mean = np.nanmean(np.where(bad, np.nan, Y), axis=0)
        Y = np.where(bad, mean, Y)
    return Y, n_failed


#: design column of the sensitivity runs: bit c set = simulate curve c at this point
CURVES_KEY = "curves_run"


def curve_inputs(problem, target) -> set[str]:
    """The parameter names a curve's simulation depends on: the tumour and growth-law
    parameters (shared by every curve) and the curve's own load, R0 and observation
    parameters (e.g. its gel's c_H)."""
    from .problem import TUMOUR_PARAMETERS

    return set(TUMOUR_PARAMETERS) | set(problem.law_parameter_names) | set(
        target.parameter_names)


def reused_rows(U: np.ndarray, names: Sequence[str], inputs: Sequence[set[str]]
                ) -> np.ndarray:
    """``src`` (rows, curves): for each row of the design ``U`` (columns ``names``) and
    each curve (depending on the names ``inputs[c]``), the first row with the same values
    of those inputs — the row whose run of that curve this row reuses (itself when it is
    the first)."""
    U = np.asarray(U, dtype=float)
    out = np.empty((len(U), len(inputs)), dtype=np.int64)
    for c, used in enumerate(inputs):
        cols = [j for j, n in enumerate(names) if n in used]
        if len(cols) == len(names):
            out[:, c] = np.arange(len(U))
            continue
        key = U[:, cols] if cols else np.zeros((len(U), 1))
        _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
        out[:, c] = first[np.ravel(inv)]
    return out


class _TargetTask:
    """The fit's curves at a parameter point: Target.make_load gives each curve's load
    (gels stress-free at R0, release times on the curve's axis). The point's
    :data:`CURVES_KEY` (a bit mask, default all) says which curves to simulate; the
    others stay NaN (run_sensitivity fills them from the run they reuse). Only R at the
    data times is kept (:func:`~.design_observables.simulate_radius`)."""

    sweep_name = "spheroid.sensitivity.TargetTask"

    def __init__(self, problem, targets, experiments):
        from .design_observables import ExperimentTask

        self.inner = ExperimentTask(problem, experiments)
        self.targets = list(targets)
        self.sizes = self.inner.sizes
        self.output_coords = self.inner.output_coords
        self.output_dims = self.inner.output_dims

    def config_dict(self):
        return {"fingerprint": self.inner.problem.fingerprint()}

    def __call__(self, point):
        from .design_observables import simulate_radius

        p = self.inner.problem
        point = dict(point)
        mask = int(point.pop(CURVES_KEY, (1 << len(self.targets)) - 1))
        values = dict(p.fixed)
        values.update({k: float(v) for k, v in point.items()})
        Y = np.full(sum(self.sizes), np.nan)
        start = 0
        failed = None
        # a failed curve leaves NaN in its own values only: the other curves of the
        # point stay usable (run_sensitivity replaces just the failed values)
        for c, (t, e, n) in enumerate(zip(self.targets, self.inner.experiments,
                                          self.sizes, strict=True)):
            if not mask >> c & 1:
                start += n
                continue
            try:
                status, message, y = simulate_radius(p, values, t.make_load(values), e.R0,
                                                     e.times)
            except Exception as exc:  # noqa: BLE001 - a failed point is an outcome
                failed = failed or ("error", f"{t.curve.condition}: "
                                             f"{type(exc).__name__}: {exc}")
            else:
                if status in OK_STATUSES:
                    Y[start:start + n] = y
                else:
                    failed = failed or (status, f"{t.curve.condition}: {message}")
            start += n
        if failed:
            return {"status": failed[0], "message": failed[1], "Y": Y}
        return {"status": "success", "message": "", "Y": Y}


def _summary(config, s, names, logs, bounds, box, labels, res, n_runs, n_failed, wall):
    rows = []
    for i, (cond, t) in enumerate(labels):
        row = {"curve": cond, "t": t}
        for k, v in res.items():
            row[k] = {n: (float(v[i, j]) if math.isfinite(v[i, j]) else None)
                      for j, n in enumerate(names)}
        rows.append(row)
    conf_key = "ST_conf" if s["method"] == "sobol" else "mu_star_conf"
    obs = ("ln R (R [um] floored at the vanishing radius) of each curve at each data time"
           if s["output"] == "log" else "radius [um] of each curve at each data time")
    conf = res[conf_key]
    max_hw = float(np.nanmax(conf)) if np.isfinite(conf).any() else None
    out = {"name": config.name, "method": s["method"], "parameters": names,
           "coordinates": {n: "log10" if lg else "linear" for n, lg in zip(names, logs,
                                                                             strict=True)},
           "box": {n: list(b) for n, b in zip(names, bounds, strict=True)},
           "box_kind": box, "runs": n_runs, "failed_runs": n_failed,
           "failed_runs_note": "points where at least one curve failed; the failed "
                               "curve's values are replaced by the mean of the "
                               "successful runs of each data point" if n_failed else None,
           "observable": obs,
           "settings": s, "wall_s": wall, "indices": rows}
    if s["method"] == "sobol":
        out["max_ST_half_width"] = max_hw
        out["max_S1_half_width"] = (float(np.nanmax(res["S1_conf"]))
                                    if np.isfinite(res["S1_conf"]).any() else None)
        both = [v for v in (max_hw, out["max_S1_half_width"]) if v is not None]
        out["max_half_width"] = max(both) if both else None
        out["half_width"] = (f"half-width of the {100 * s['level']:g} % bootstrap "
                             "interval (z x the sd of the bootstrap estimates), absolute; "
                             "max_half_width: the largest over S1 and ST, every parameter "
                             "and every data point")
        st = np.nanmean(res["ST"], axis=0)
        out["mean_ST"] = {n: float(v) for n, v in zip(names, st, strict=True)}
        out["estimator"] = ("SALib sobol.analyze on the Saltelli/Sobol design "
                            "(calc_second_order = False): first order Saltelli et al. "
                            "2010, total order Jansen 1999; *_conf = half-width of the "
                            f"{100 * s['level']:g} % bootstrap interval "
                            f"({s['resamples']} resamples)")
    else:
        mu = np.nanmean(res["mu_star"], axis=0)
        out["mean_mu_star"] = {n: float(v) for n, v in zip(names, mu, strict=True)}
        out["estimator"] = ("SALib morris.analyze: mu_star (mean |elementary effect|, "
                            "um per unit box), sigma; *_conf = half-width of the "
                            f"{100 * s['level']:g} % bootstrap interval")
    return out


def _write(out: Path, summary, res, names, labels, figures: bool, s) -> None:
    import xarray as xr

    from .summaries import finite

    with tempfile.TemporaryDirectory(dir=out, prefix=".sensitivity.") as tmp:
        tmpd = Path(tmp)
        (tmpd / "sensitivity.json").write_text(json.dumps(finite(summary), indent=2,
                                                          allow_nan=False) + "\n")
        ds = xr.Dataset({k: (("obs", "parameter"), v) for k, v in res.items()},
                        coords={"parameter": names, "obs": np.arange(len(labels)),
                                "curve": ("obs", [c for c, _ in labels]),
                                "t": ("obs", [t for _, t in labels])},
                        attrs={"method": s["method"], "box": summary["box_kind"]})
        ds.to_netcdf(tmpd / "sensitivity.nc")
        if figures:
            fig = sensitivity_figure(summary, res, names, labels)
            fig.savefig(tmpd / "sensitivity.png", dpi=100)
            import matplotlib.pyplot as plt

            plt.close(fig)
        for f in tmpd.iterdir():
            shutil.move(str(f), out / f.name)


def sensitivity_figure(summary, res, names, labels):
    """Per curve: the total (solid) and first-order (dashed) index of each parameter
    against time, with the bootstrap intervals (Morris: μ*)."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    curves = list(dict.fromkeys(c for c, _ in labels))
    fig, axes = plt.subplots(1, len(curves), figsize=(3.8 * len(curves), 3.3), squeeze=False,
                             sharey=True)
    sob = summary["method"] == "sobol"
    for ax, cond in zip(axes[0], curves, strict=True):
        idx = [i for i, (c, _) in enumerate(labels) if c == cond]
        t = np.array([labels[i][1] for i in idx])
        for j, n in enumerate(names):
            col = f"C{j % 10}"
            if sob:
                y, e = res["ST"][idx, j], res["ST_conf"][idx, j]
                ax.plot(t, y, "-o", ms=2, color=col, label=n)
                ax.fill_between(t, y - e, y + e, color=col, alpha=0.15, lw=0)
                ax.plot(t, res["S1"][idx, j], "--", color=col, lw=0.8)
            else:
                ax.errorbar(t, res["mu_star"][idx, j], yerr=res["mu_star_conf"][idx, j],
                            fmt="-o", ms=2, color=col, label=n, capsize=1)
        ax.set_title(cond, fontsize=9)
        ax.set_xlabel("t [day]")
    axes[0][0].set_ylabel("total (solid) / first-order (dashed) Sobol index" if sob
                          else f"Morris mu* [{summary['settings']['output']} R]")
    axes[0][-1].legend(fontsize=6, loc="best")
    what = "ln R" if summary["settings"]["output"] == "log" else "R"
    fig.suptitle(f"{summary['name']}: {summary['method']} sensitivity of {what}, "
                 f"{summary['runs']} runs", fontsize=9)
    fig.tight_layout()
    return fig
