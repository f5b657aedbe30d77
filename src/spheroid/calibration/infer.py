"""Bayesian calibration of a fit configuration end to end (``spheroid infer``).

:func:`run_inference` samples the posterior of the **first stage** of a fit configuration
(the shared tumour parameters and the load parameters of its curves, e.g. c_H of the
0.7 % and 1 % gels of the paper's gel fit). Later stages of a multi-stage configuration
(the paper's test gels, each refitting one c_H with the tumour parameters fixed) are not
sampled: their posteriors would be conditional on fixed tumour parameters, which is what
the first stage's posterior is meant to replace. They are listed in ``summary.json`` as
``stages_not_inferred``.

Output folder ``DIR`` (results are written to a temporary folder and moved in at the end;
the checkpoint lives in ``DIR`` so that re-running the same command resumes):

* ``posterior.nc`` — ArviZ InferenceData (:mod:`.outputs`);
* ``summary.json`` — per parameter ``mean``, ``median``, ``q005`` … ``q995``, ``r_hat``,
  ``ess_bulk``, ``identifiability``, ``prior``; and ``sampler``, ``noise``,
  ``n_samples``, ``evaluations``, ``wall_s``, ``converged``, ``convergence``, ``tau``,
  ``elpd_loo``, ``elpd_loo_se``, ``p_loo``, ``log_evidence`` (null: not computed),
  ``model``, ``growth_law``, ``n_data``, ``n_params``, ``ERR_best``, ``AICc``;
* ``corner.png``, ``predictive.png``;
* ``checkpoint.npz`` / ``checkpoint.json`` (the chain, written every ``check_every``
  steps; resume), ``init_evaluations.jsonl`` (the initial fit's cache).
"""

from __future__ import annotations

import json
import math
import shutil
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError
from ..core.schema import only
from ..core.version import __version__
from .config import FitConfig
from .infer_outputs import corner_figure, inference_data, parameter_summary, predictive_figure
from .infer_settings import InferenceSettings, inference_settings
from .likelihood import NoiseModel, half_widths
from .objective import aicc
from .priors import model_prior, noise_prior
from .sampler import LogPosterior, import_emcee, run_emcee
from .search import Evaluator
from .summaries import finite, json_default

__all__ = ["run_inference", "build_posterior", "SUMMARY_KEYS"]

#: keys of summary.json shared with the model-comparison table
SUMMARY_KEYS = ("model", "growth_law", "n_data", "n_params", "ERR_best", "AICc", "elpd_loo",
                "elpd_loo_se", "log_evidence", "converged")
CHECKPOINT_FILES = ("checkpoint.npz", "checkpoint.json", "init_evaluations.jsonl",
                    "nested.save", "nested.json")
#: checkpoints of the independent runs 2, 3, ... (``runs`` > 1)
RUN_CHECKPOINT_GLOB = "checkpoint-run*"


def build_posterior(config: FitConfig, settings: InferenceSettings):
    """The first stage's problem, its noise model and the priors of every sampled
    parameter: ``(problem, noise, priors)``."""
    from .stages import stage_problem

    problem = stage_problem(config, config.stages[0], {})
    if settings.solver:
        from dataclasses import fields, replace

        from ..core.errors import ParameterError
        from ..radial.solvers.options import SolverOptions

        only(settings.solver, [f.name for f in fields(SolverOptions)], "[inference.solver]")
        try:
            options = replace(problem.options, **settings.solver)
        except (ParameterError, TypeError) as exc:
            raise ConfigError(f"[inference.solver] {exc}") from None
        problem = replace(problem, options=options)
    curves = [t.curve for t in problem.targets]
    noise = NoiseModel(settings.noise, problem.data_values, half_widths(curves),
                       nu=settings.nu, inflation=settings.inflation,
                       observables=problem.point_observables,
                       relative=problem.point_relative,
                       bounded=settings.noise_by_observable, floor=settings.fraction_floor)
    clash = set(noise.parameter_names) & set(problem.names)
    if clash:
        raise ConfigError(f"parameter name(s) {sorted(clash)} are reserved for the noise "
                          "model; rename the fit parameter")
    names = problem.names + noise.parameter_names
    unknown = set(settings.priors) - set(names)
    if unknown:
        raise ConfigError(f"[inference.priors]: {sorted(unknown)} are not sampled "
                          f"parameters; sampled: {', '.join(names)}")
    priors = ([model_prior(f, settings.priors) for f in problem.free]
              + [noise_prior(n, settings.priors) for n in noise.parameter_names])
    return problem, noise, priors


def _noise_start(noise: NoiseModel, Rm: np.ndarray) -> dict[str, float]:
    """Noise parameters that fit the residuals of the initial point (one scale per
    observable)."""
    r = (Rm - noise.R_data) / np.where(noise.relative, noise.R_data, 1.0)
    out: dict[str, float] = {}
    bar = noise.has_bar if noise.kind == "error_bars" else np.zeros(r.size, dtype=bool)
    for g in noise.groups:
        m = (noise.observables == g) & ~bar
        if not m.any():
            continue
        rg = r[m]
        if g in noise.bounded:  # moments of the fractions around the model's
            mu = np.clip(Rm[m], 0.02, 0.98)
            var = max(float(np.mean(rg ** 2)), 1e-6)
            val = (float(np.clip(np.mean(mu * (1 - mu)) / var - 1.0, 2.0, 5e3))
                   if noise.bounded[g] == "beta" else
                   float(np.clip(np.sqrt(np.mean(rg ** 2 / (mu * (1 - mu)) ** 2)), 0.01, 5.0)))
        else:
            val = float(np.mean(np.abs(rg))) if noise.kind == "laplace" else \
                float(np.sqrt(np.mean(rg ** 2)))
        out[noise.scale_name(g)] = max(val, 1e-6)
    if noise.kind == "error_bars" and noise.inflation == "sampled":
        z = (Rm - noise.R_data)[bar] / noise.half_width[bar]
        out["inflation"] = float(np.sqrt(np.mean(z ** 2)))
    if noise.kind == "student_t" and noise.nu == "sampled":
        out["nu"] = 10.0
    return out


def _initial_ensemble(logpost: LogPosterior, settings: InferenceSettings, walkers: int,
                      centre_x: list[float] | None, centre_rec) -> tuple[np.ndarray, int]:
    """Walkers with finite log-posterior: a ball around the fit (init = "fit") or prior
    draws; returns (positions, evaluations used)."""
    rng = np.random.default_rng(settings.seed)
    priors = logpost.priors
    lo = np.array([p.u_bounds[0] for p in priors])
    hi = np.array([p.u_bounds[1] for p in priors])
    span = hi - lo
    if centre_x is not None:
        Rm = logpost.model_radii(centre_rec)
        start = dict(zip(logpost.names[:logpost.m], centre_x, strict=True))
        start.update(_noise_start(logpost.noise, Rm))
        u0 = np.array([float(p.to_u(min(max(start[p.name], p.low), p.high)))
                       for p in priors])

        def draw(k: int, shrink: float) -> np.ndarray:
            u = u0 + shrink * 0.01 * span * rng.standard_normal((k, len(priors)))
            return np.clip(u, lo + 1e-9 * span, hi - 1e-9 * span)
    else:
        def draw(k: int, shrink: float) -> np.ndarray:
            return np.column_stack([p.sample_u(rng, k) for p in priors])
    pos = draw(walkers, 1.0)
    used = 0
    lp = logpost(pos)
    used += walkers
    for attempt in range(50):
        bad = ~np.isfinite(lp)
        if not bad.any():
            return pos, used
        pos[bad] = draw(int(bad.sum()), 0.7 ** (attempt + 1))
        lp[bad] = logpost(pos[bad])
        used += int(bad.sum())
    raise ConfigError(f"could not place {walkers} walkers where the simulation succeeds "
                      f"({int((~np.isfinite(lp)).sum())} still fail after 50 attempts); "
                      "narrow the parameter bounds or use init = \"fit\"")


def _make_executor(workers: int | None, scheduler: str | None):
    from ..sweeps import Mapper
    from ..sweeps.executors import default_workers

    if scheduler is not None:
        return Mapper("dask", scheduler=scheduler), workers or 4
    n = default_workers() if workers is None else max(1, int(workers))
    return (Mapper("process", workers=n) if n > 1 else None), n


def _profile_hook(problem, out: Path, best_x, *, noise: str, workers: int,
                  progress: bool, executor=None,
                  options: dict[str, Any] | None = None) -> dict[str, Any]:
    """Profile likelihoods of every free parameter; their entries per parameter
    (on ``executor`` if given — the caller's, e.g. a cluster — else ``workers``
    local processes; ``options``: the configuration's ``[profile]`` table)."""
    from .profile import profile_likelihood

    prof = profile_likelihood(problem, best=best_x,
                              noise=noise if noise in ("gaussian", "laplace") else "gaussian",
                              workers=workers, executor=executor,
                              cache_path=out / "profile_evaluations.jsonl",
                              progress=progress, **(options or {}))
    d = prof.to_dict()
    (out / "profile.json").write_text(json.dumps(finite(d), indent=2, default=json_default,
                                                 allow_nan=False) + "\n")
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from ..plotting.profile import plot_profiles_likelihood

    fig = plot_profiles_likelihood(prof)
    fig.savefig(out / "profile.png", dpi=100)
    plt.close(fig)
    return {nm: d["parameters"][nm] for nm in problem.names if nm in d["parameters"]}


def _batch_workers(workers: int, walkers: int) -> int:
    """The ``workers`` given to the sampler's Evaluator: it maps points in chunks of
    4 x workers, so this sends each half-ensemble (emcee's batch) in one map call — a
    round trip per chunk costs more than a cheap simulation."""
    return max(workers, -(-walkers // 8))


def _sample_emcee(problem, noise, priors, settings, out, executor, n_workers, walkers,
                  config, progress):
    """The initial fit and the emcee run: ``(run, evaluator, logpost, n_fit, fit_records)``."""
    ndim = len(priors)
    # the initial fit (its evaluations are cached in DIR: resumed on a rerun)
    centre_x, centre_rec, fit_records = None, None, []
    with Evaluator(problem, out / "init_evaluations.jsonl", workers=n_workers,
                   executor=executor, progress=progress,
                   label=f"{config.name}:initial fit") as ev_fit:
        if settings.init == "fit":
            from .stages import run_search

            res = run_search(ev_fit, config.stages[0].search)
            centre_x, centre_rec = res["x"], res["best"]
            fit_records = [r for r in ev_fit.records() if math.isfinite(r["ERR"])]
        n_fit = ev_fit.n_evaluations
    # half-ensemble chunks on an executor; without one (workers = 1) serial in this
    # process: an Evaluator given workers > 1 and no executor starts its own pool
    ev = Evaluator(problem, None,
                   workers=_batch_workers(n_workers, walkers) if executor is not None
                   else 1, executor=executor, progress=False)
    logpost = LogPosterior(ev, noise, priors)
    meta = {"fingerprint": problem.fingerprint(), "walkers": walkers,
            "settings": {k: v for k, v in settings.to_dict().items()
                         if k not in ("budget", "max_draws", "tau_factor", "tau_rtol",
                                      "nlive", "dlogz", "nested_sample")},
            "names": logpost.names}
    init_used = {"n": 0}

    def init():
        pos, used = _initial_ensemble(logpost, settings, walkers, centre_x, centre_rec)
        init_used["n"] = used
        return pos

    if progress:
        print(f"[infer] {config.name}: {ndim} sampled parameters "
              f"({', '.join(logpost.names)}), {walkers} walkers, noise {noise.kind}, "
              f"stage {config.stages[0].name!r}", file=sys.stderr, flush=True)
    runs = []
    for r in range(settings.runs):
        if r:
            # an independent run from dispersed starts: prior draws, its own seed
            other = replace(settings, init="prior", seed=settings.seed + 1000 * r)

            def init(other=other):
                return _initial_ensemble(logpost, other, walkers, None, None)[0]

            if progress:
                print(f"[infer] independent run {r + 1}/{settings.runs} from prior draws "
                      f"(seed {other.seed})", file=sys.stderr, flush=True)
        runs.append(run_emcee(
            logpost, init, walkers=walkers, seed=settings.seed + 1000 * r,
            checkpoint=out / ("checkpoint.npz" if r == 0 else f"checkpoint-run{r + 1}.npz"),
            meta=meta if r == 0 else dict(meta, run=r), moves=settings.moves,
            check_every=settings.check_every,
            tau_factor=settings.tau_factor, tau_rtol=settings.tau_rtol,
            max_evaluations=settings.max_evaluations,
            max_wall_s=settings.max_wall_s / settings.runs, max_draws=settings.max_draws,
            init_evaluations=n_fit if r == 0 else 0, progress=progress))
    run = runs[0] if len(runs) == 1 else _MultiRun(runs, settings.rhat_max, logpost.names)
    return run, ev, logpost, n_fit, fit_records


class _MultiRun:
    """Independent emcee runs as one posterior: every run's walkers are chains; converged
    when every run converged, split-R̂ across the runs < ``rhat_max`` and the runs'
    medians agree within ``MEDIAN_Z_MAX`` Monte-Carlo standard errors
    (:func:`~.sampler.median_offsets`), for every parameter and every principal
    coordinate (of the pooled draws)."""

    def __init__(self, runs, rhat_max: float, names):
        from .sampler import MEDIAN_Z_MAX, median_offsets, principal_axes, split_rhat_across_runs

        self.runs = runs
        d = [r.draws() for r in runs]
        n = min(x.shape[1] for x in d)
        self._draws = np.concatenate([x[:, -n:] for x in d], axis=0)
        self._lp = np.concatenate([r.draws_log_prob()[:, -n:] for r in runs], axis=0)
        pooled = np.swapaxes(self._draws, 0, 1)                 # (draws, chains, ndim)
        self.rhat = split_rhat_across_runs(d)
        self.rhat_principal = split_rhat_across_runs(d, principal_axes(pooled))
        worst = float(np.nanmax(np.concatenate([self.rhat, self.rhat_principal])))
        self.median_z = median_offsets(runs)
        self.median_z_principal = median_offsets(runs, principal_axes(pooled))
        zmax = float(np.nanmax(np.concatenate([self.median_z, self.median_z_principal])))
        each = all(r.converged for r in runs)
        self.converged = bool(each and worst < rhat_max and zmax < MEDIAN_Z_MAX)
        self.reason = (f"{len(runs)} independent runs: "
                       + ("each converged by the tau rule" if each else
                          "not every run converged by the tau rule (" + "; ".join(
                              r.reason for r in runs if not r.converged) + ")")
                       + f"; largest split-R-hat across runs {worst:.4f} "
                       + ("<" if worst < rhat_max else ">=") + f" {rhat_max:g}"
                       + f"; medians differ by up to {zmax:.1f} Monte-Carlo standard "
                       + "errors " + ("<" if zmax < MEDIAN_Z_MAX else ">=")
                       + f" {MEDIAN_Z_MAX:g}")
        self.chain = runs[0].chain
        self.tau = np.nanmax(np.stack([r.tau for r in runs]), axis=0)
        self.tau_principal = np.nanmax(np.stack([r.tau_principal for r in runs]), axis=0)
        self.discard, self.thin = runs[0].discard, runs[0].thin
        self.acceptance = np.concatenate([r.acceptance for r in runs])
        self.evaluations = int(sum(r.evaluations for r in runs))
        self.wall_s = float(sum(r.wall_s for r in runs))
        self.resumed_from = runs[0].resumed_from
        self.names = list(names)
        self.medians = [dict(zip(self.names, np.median(r.draws().reshape(
            -1, len(self.names)), axis=0).tolist(), strict=True)) for r in runs]

    def draws(self) -> np.ndarray:
        return self._draws

    def draws_log_prob(self) -> np.ndarray:
        return self._lp


def _sample_nested(problem, noise, priors, settings, out, executor, n_workers, config,
                   progress):
    """The dynesty run (:mod:`.nested`): ``(run, evaluator, logpost)``."""
    from .nested import StageLogLikelihood, import_dynesty, run_nested_sampling

    import_dynesty()
    ev = Evaluator(problem, None,
                   workers=_batch_workers(n_workers, 2 * n_workers) if executor is not None
                   else 1, executor=executor, progress=False)
    logpost = LogPosterior(ev, noise, priors)
    meta = {"fingerprint": problem.fingerprint(), "sampler": "nested",
            "settings": {k: v for k, v in settings.to_dict().items()
                         if k not in ("budget", "max_draws", "check_every")},
            "names": logpost.names}
    if progress:
        print(f"[infer] {config.name}: nested sampling of {len(priors)} parameters "
              f"({', '.join(logpost.names)}), {settings.nlive} live points, noise "
              f"{noise.kind}, stage {config.stages[0].name!r}", file=sys.stderr, flush=True)
    loglike = StageLogLikelihood(problem, noise, priors, problem.m)
    nrun = run_nested_sampling(
        loglike, priors, nlive=settings.nlive, dlogz=settings.dlogz,
        sample=settings.nested_sample, seed=settings.seed,
        checkpoint=out / "nested.save", meta=meta, pool=executor,
        queue_size=n_workers if executor is not None else 1,
        max_evaluations=settings.max_evaluations, max_wall_s=settings.max_wall_s,
        check_every=settings.check_every, max_draws=5 * settings.max_draws,
        progress=progress)
    return nrun, ev, logpost


def run_inference(config: FitConfig, out: str | Path, *, workers: int | None = None,
                  scheduler: str | None = None, executor=None, overwrite: bool = False,
                  progress: bool = True, figures: bool = True,
                  profile: bool | Callable[..., dict[str, Any]] = False,
                  **overrides) -> dict[str, Any]:
    """Sample the posterior of ``config``'s first stage and write the results to ``out``.

    Parameters
    ----------
    config : FitConfig
        A fit configuration; its ``[inference]`` table (see
        :mod:`spheroid.calibration.infer_settings`) sets sampler, noise, priors and budget.
    out : path
        Output folder. Re-running into the same folder resumes from its checkpoint.
    workers : int, optional
        Local processes (default: all cores; 1 = serial in this process).
    scheduler : str, optional
        Dask scheduler address (``tcp://host:port``); overrides ``workers``.
    executor : object with ``map``, optional
        Use this executor (e.g. a :class:`spheroid.sweeps.Mapper`) instead.
    overwrite : bool
        Discard an existing checkpoint in ``out``.
    profile : bool or callable, optional
        ``True``: profile likelihoods (:func:`spheroid.calibration.profile.profile_likelihood`,
        from the best posterior draw, noise "gaussian" or "laplace" as sampled, else
        "gaussian") fill ``identifiability`` per parameter and write ``profile.json`` and
        ``profile.png``; a callable ``profile(problem, out, best_x, noise=, workers=,
        progress=) -> {parameter: entry}`` replaces that.
    **overrides
        Entries of ``[inference]`` (e.g. ``seed=1``, ``budget={...}``).
    """
    settings = inference_settings(config.inference, **overrides)
    if settings.sampler == "emcee":
        import_emcee()
    else:
        from .nested import import_dynesty

        import_dynesty()
    try:
        import arviz as az
    except ImportError as exc:
        from .sampler import EMCEE_INSTALL_HINT

        raise ConfigError(f"{EMCEE_INSTALL_HINT} ({exc})") from None

    problem, noise, priors = build_posterior(config, settings)
    if progress:
        from .config import print_data_report

        print_data_report(config)
    ndim = len(priors)
    walkers = settings.walkers or max(32, 4 * ndim)
    if walkers < 2 * ndim + 2:
        raise ConfigError(f"[inference] walkers = {walkers} is too few for {ndim} sampled "
                          f"parameters; use at least {2 * ndim + 2}")
    if walkers % 2:
        raise ConfigError(f"[inference] walkers must be even (emcee splits the ensemble in "
                          f"halves), got {walkers}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {str(out)!r} is a file; give a folder")
    out.mkdir(parents=True, exist_ok=True)
    if overwrite:
        for name in CHECKPOINT_FILES:
            (out / name).unlink(missing_ok=True)
        for f in out.glob(RUN_CHECKPOINT_GLOB):
            f.unlink()
    t0 = time.perf_counter()
    own = None
    if executor is None:
        own, n_workers = _make_executor(workers, scheduler)
        executor = own
    else:
        n_workers = workers or 4
    try:
        if settings.sampler == "nested":
            run, ev, logpost = _sample_nested(problem, noise, priors, settings, out,
                                              executor, n_workers, config, progress)
            n_fit, fit_records = 0, []
        else:
            run, ev, logpost, n_fit, fit_records = _sample_emcee(
                problem, noise, priors, settings, out, executor, n_workers, walkers,
                config, progress)
        # posterior draws: re-simulated once for the predictive and pointwise likelihood
        U = run.draws()                                  # (chain, draw, ndim)
        W, D, _ = U.shape
        flat = U.reshape(-1, ndim)
        uniq, inv = np.unique(flat, axis=0, return_inverse=True)
        recs = logpost.evaluate(uniq)
        ev.close()
    finally:
        if own is not None:
            own.close()
    nobs = noise.R_data.size
    n_curves = len(problem.targets)
    n_dense = len(problem.targets[0].dense_times())
    R_model = np.full((len(uniq), nobs), np.nan)
    R_dense = np.full((len(uniq), n_curves, n_dense), np.nan)
    ll = np.full((len(uniq), nobs), -np.inf)
    errs, rss = [], []
    for i, rec in enumerate(recs):
        Rm = logpost.model_radii(rec)
        if Rm is None:
            continue
        R_model[i] = Rm
        R_dense[i] = np.asarray(rec["R_dense"], dtype=float)
        ll[i] = noise.pointwise(Rm, logpost.to_values(uniq[i])[logpost.m:])
        errs.append(rec["ERR"])
        rss.append(rec["RSS"])
    values = logpost.to_values(U)
    rng = np.random.default_rng(settings.seed + 1)
    R_rep = np.stack([noise.replicate(R_model[inv[k]], values.reshape(-1, ndim)[k,
                                      logpost.m:], rng) for k in range(W * D)])
    shape = (W, D)
    R_model_d = R_model[inv].reshape(*shape, nobs)
    ll_d = ll[inv].reshape(*shape, nobs)
    R_dense_d = R_dense[inv].reshape(*shape, n_curves, n_dense)
    t_dense = np.stack([t.dense_times(n_dense) + t.t_origin for t in problem.targets])
    lp = run.draws_log_prob()
    if settings.sampler == "nested":     # log-likelihood + log-prior (unnormalised)
        lp = lp + np.array([logpost.log_prior(u) for u in flat]).reshape(shape)
    attrs = {"spheroid_version": __version__, "config": config.name, "model": config.model,
             "noise": noise.kind, "sampler": settings.sampler,
             "converged": int(run.converged),
             "stage": config.stages[0].name,
             "sampling_coordinates": json.dumps({p.name: "log10" if p.log else "linear"
                                                 for p in priors})}
    idata = inference_data(logpost.names, values, lp, ll_d, R_model_d,
                           R_rep.reshape(*shape, nobs), R_dense_d, t_dense, problem, attrs)
    params = parameter_summary(idata, logpost.names)
    for p in priors:
        params[p.name]["prior"] = p.to_dict()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        loo = az.loo(idata, pointwise=True)
    pareto_k = np.asarray(loo.pareto_k)
    best_err = min([r["ERR"] for r in fit_records] + errs, default=math.inf)
    best_rss = min([r["RSS"] for r in fit_records] + rss, default=math.inf)
    n, m = problem.n, problem.m
    identifiability = None
    if profile:
        ll_sum = ll.sum(axis=1)
        k_best = int(np.argmax(np.where(np.isfinite(ll_sum), ll_sum, -np.inf)))
        best_x = [float(v) for v in logpost.to_values(uniq[k_best])[:logpost.m]]
        if profile is True:  # on the caller's executor (a cluster) if one was given
            identifiability = _profile_hook(problem, out, best_x, noise=noise.kind,
                                            workers=n_workers, progress=progress,
                                            executor=executor if own is None else None,
                                            options=config.profile)
        else:
            identifiability = profile(problem, out, best_x, noise=noise.kind,
                                      workers=n_workers, progress=progress)
        for name, cls in (identifiability or {}).items():
            if name in params:
                params[name]["identifiability"] = cls
    summary: dict[str, Any] = {
        "name": config.name, "model": config.model,
        "growth_law": getattr(config, "growth", None) and getattr(config.growth, "name",
                                                                  config.growth),
        "stage": config.stages[0].name,
        "stages_not_inferred": [s.name for s in config.stages[1:]],
        "n_data": n, "n_params": m, "n_noise_params": len(noise.parameter_names),
        "noise": noise.kind, "noise_parameters": noise.parameter_names,
        "ERR_best": best_err,
        "AICc": aicc(best_rss, n, m) if n > m + 1 and math.isfinite(best_rss) else None,
        "AICc_at": "min-RSS",
        "elpd_loo": float(loo.elpd_loo), "elpd_loo_se": float(loo.se),
        "p_loo": float(loo.p_loo), "loo_pareto_k_above_0.7": int(np.sum(pareto_k > 0.7)),
        "loo_warnings": sorted({str(w.message).split("\n")[0] for w in caught}),
        "log_evidence": None, "log_evidence_err": None, "converged": bool(run.converged),
        "convergence": run.reason,
        "parameters": params, "sampler": settings.sampler, "n_samples": int(W * D),
        "evaluations": int(run.evaluations), "initial_fit_evaluations": n_fit,
        "simulated_this_session": int(ev.n_new), "failed_this_session": logpost.n_failed,
        "sampler_wall_s": run.wall_s, "wall_s": time.perf_counter() - t0,
        "settings": settings.to_dict(),
        "error_measure": ("ERR_best = min over the initial fit and the posterior draws of "
                          "sum_i |R(t_i) - R_i| / R_i; AICc = n ln(RSS/n) + 2m + 2m(m+1)/"
                          "(n-m-1) at the smallest RSS [um^2] among the same points, m = "
                          "n_params (model parameters, noise excluded); elpd_loo: PSIS-LOO "
                          "of the pointwise log-density of R_i in 1/um"),
        "profile": None if identifiability is None else
        "profile likelihoods (profile.json, profile.png; spheroid.calibration.profile)",
        "source": config.source, "spheroid_version": __version__,
        "observables": _observables_summary(problem, noise),
        "data_rows_dropped": list(getattr(config, "data_report", ())),
    }
    summary.update(_sampler_summary(run, settings, logpost.names, walkers))
    if not run.converged:
        print(f"[infer] WARNING: not converged ({run.reason}); the posterior summaries are "
              "from an unconverged chain", file=sys.stderr, flush=True)
    _write(out, idata, summary, problem, logpost, priors, U, R_dense_d, t_dense, R_rep,
           figures, config)
    return summary



def _observables_summary(problem, noise: NoiseModel) -> list[dict[str, Any]]:
    """Per observable: unit, residual, noise model and its parameter, number of data
    points, curves."""
    out = []
    for o in problem.observables:
        ts = [t for t in problem.targets if t.observable == o]
        obj = ts[0].observable_object
        out.append({"observable": o, "unit": obj.unit, "residual": obj.residual,
                    "noise": noise.bounded.get(o, noise.kind),
                    "noise_scale": noise.scale_name(o), "n": sum(t.curve.n for t in ts),
                    "curves": [t.curve.name for t in ts],
                    "parameters": sorted({p.name for t in ts for p in
                                          t.observable_object.parameters})})
    return out


def _sampler_summary(run, settings: InferenceSettings, names, walkers) -> dict[str, Any]:
    """The entries of summary.json that depend on the sampler."""
    if settings.sampler == "nested":
        return {"log_evidence": run.log_evidence, "log_evidence_err": run.log_evidence_err,
                "information_nats": run.information, "nlive": run.nlive,
                "iterations": run.niter, "remaining_dlogz": run.delta_logz,
                "nested_sample": settings.nested_sample,
                "resumed_from_iteration": run.resumed_from,
                "convergence_rule": (f"nested sampling stops when the remaining prior "
                                     f"volume changes log Z by < dlogz = {settings.dlogz:g}"),
                "evidence_measure": ("log_evidence = log of the integral of the likelihood "
                                     "(density of the radii in 1/um^n) over the "
                                     "normalised priors; log_evidence_err: dynesty's "
                                     "statistical error of log Z")}
    rule = (f"chain >= {settings.tau_factor:g} integrated autocorrelation times of every "
            f"parameter and every principal coordinate, and tau changed < "
            f"{100 * settings.tau_rtol:g} % between checks every {settings.check_every} "
            "steps")
    if settings.runs > 1:
        rule += (f"; {settings.runs} independent runs (the others from prior draws) each "
                 f"so, and split-R-hat across them < {settings.rhat_max:g}")
    return {"convergence_rule": rule,
            "moves": settings.moves, "walkers": walkers,
            "steps": int(run.chain.shape[0]), "burn_in": run.discard, "thin": run.thin,
            "tau": dict(zip(names, map(float, run.tau), strict=True)),
            "acceptance_fraction": float(np.mean(run.acceptance)),
            "resumed_from_step": run.resumed_from,
            "tau_principal": [float(v) for v in run.tau_principal]
            if getattr(run, "tau_principal", None) is not None else None,
            **_runs_summary(run, names)}


def _runs_summary(run, names) -> dict[str, Any]:
    """Entries of summary.json about independent runs (``runs`` > 1)."""
    if not isinstance(run, _MultiRun):
        return {"runs": 1}
    return {"runs": len(run.runs),
            "rhat_across_runs": dict(zip(names, map(float, run.rhat), strict=True)),
            "rhat_across_runs_principal": [float(v) for v in run.rhat_principal],
            "median_offset_se": dict(zip(names, map(float, run.median_z), strict=True)),
            "median_offset_se_principal": [float(v) for v in run.median_z_principal],
            "run_converged": [bool(r.converged) for r in run.runs],
            "run_medians": run.medians, "run_steps": [int(r.chain.shape[0])
                                                      for r in run.runs]}


def _write(out: Path, idata, summary, problem, logpost, priors, U, R_dense, t_dense, R_rep,
           figures: bool, config) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=out.parent, prefix=f".{out.name}.") as tmp:
        tmpd = Path(tmp)
        idata.to_netcdf(str(tmpd / "posterior.nc"))
        text = json.dumps(finite(summary), indent=2, default=json_default, allow_nan=False)
        (tmpd / "summary.json").write_text(text + "\n")
        if figures:
            import matplotlib
            matplotlib.use("Agg", force=False)
            import matplotlib.pyplot as plt

            labels = [("log10 " if p.log else "") + p.name for p in priors]
            fig = corner_figure(U.reshape(-1, U.shape[-1]), labels)
            fig.savefig(tmpd / "corner.png", dpi=90)
            plt.close(fig)
            conv = "converged" if summary["converged"] else "NOT converged"
            fig = predictive_figure(problem, R_dense, t_dense, R_rep.reshape(
                *U.shape[:2], -1), title=f"{config.name} ({config.model}, noise "
                f"{summary['noise']}): posterior, {summary['n_samples']} draws, {conv}")
            fig.savefig(tmpd / "predictive.png", dpi=110)
            plt.close(fig)
        for f in tmpd.iterdir():
            dest = out / f.name
            if dest.exists():
                dest.unlink()
            shutil.move(str(f), dest)
