r"""Nested sampling (dynesty): the evidence and a posterior sample (``sampler = "nested"``).

The evidence of a fit configuration's first stage is

.. math:: Z = \int L(\theta)\, p(\theta)\, d\theta, \qquad
   \log L(\theta) = \sum_i \ell_i(\theta),

with ℓᵢ the pointwise log-likelihood of :mod:`.likelihood` (a density of the measured
radii in 1/µm, so Z is a density of the data in µm⁻ⁿ and log Z of two models fitted to the
same data can be compared: their difference is the log Bayes factor) and p the priors of
:mod:`.priors` (each normalised on its support). Static nested sampling (Skilling 2006)
with dynesty (Speagle 2020): ``nlive`` live points drawn through the prior transform
:meth:`~.priors.Prior.ppf_u` (inverse CDF of every prior), bounded by multiple ellipsoids,
new points by random walks (``sample = "rwalk"``, default) or slices; the run stops when
the estimated evidence of the remaining prior volume changes log Z by less than ``dlogz``.
``log_evidence_err`` is dynesty's statistical uncertainty of log Z (from the spread of the
prior-volume shrinkage, Skilling 2006 / Speagle 2020 Sec. 3), not a bound on the error of
a random walk that mixes badly: a second run with another seed is the check.

The posterior sample is the weighted dead points resampled to equal weight
(systematic resampling, :func:`dynesty.utils.resample_equal`).

Every likelihood evaluation is :func:`spheroid.calibration.problem.evaluate_point` (nothing
random happens in it). With ``workers`` > 1 dynesty's batches of proposals run on the sweep
engine's processes (:class:`spheroid.sweeps.Mapper`, ``queue_size`` = workers). The
sampler state is saved to ``nested.save`` every ``check_every`` iterations (and at the
end); re-running the same command resumes from it.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError
from .likelihood import NoiseModel
from .priors import Prior

__all__ = ["NestedRun", "StageLogLikelihood", "run_nested_sampling", "import_dynesty",
           "DYNESTY_INSTALL_HINT", "NESTED_SAMPLES"]

DYNESTY_INSTALL_HINT = ("[inference] sampler = \"nested\" needs dynesty; install it with  "
                        "pip install 'spheroid[design]'")
#: ``[inference] nested_sample`` -> meaning (dynesty's ``sample`` argument)
NESTED_SAMPLES = {"rwalk": "random walk from a live point (default; robust in 5-20 "
                           "dimensions)",
                  "rslice": "random slices", "slice": "slices along the principal axes",
                  "unif": "uniform in the bounding ellipsoids (low dimensions only)"}
#: a failed simulation: zero likelihood (a finite stand-in, dynesty wants finite values)
_FAILED = -1e300


def import_dynesty():
    try:
        import dynesty
    except ImportError as exc:
        raise ConfigError(f"{DYNESTY_INSTALL_HINT} ({exc})") from None
    return dynesty


class StageLogLikelihood:
    """log L(u) of one point in sampling coordinates (picklable, for the workers).

    Parameters
    ----------
    problem : FitProblem
        Its :func:`evaluate_point` simulates the first ``m`` values; its
        :meth:`~spheroid.calibration.problem.FitProblem.model_values` gives the model value
        at every data point (replicates expanded), as for the emcee posterior.
    noise : NoiseModel
    priors : list of Prior
        The sampled parameters (model, then noise); only their coordinate maps are used.
    """

    def __init__(self, problem, noise: NoiseModel, priors: list[Prior], m: int):
        self.problem, self.noise, self.priors, self.m = problem, noise, list(priors), m

    def __call__(self, u) -> float:
        from .problem import evaluate_point

        theta = np.array([p.from_u(x) for p, x in zip(self.priors, u, strict=True)],
                         dtype=float)
        Rm = self.problem.model_values(evaluate_point(self.problem, list(theta[:self.m])))
        if Rm is None:
            return _FAILED
        v = self.noise.loglike(Rm, theta[self.m:])
        return v if math.isfinite(v) else _FAILED


class _Transform:
    """The prior transform: unit cube -> sampling coordinates (picklable)."""

    def __init__(self, priors: list[Prior]):
        self.priors = list(priors)

    def __call__(self, q) -> np.ndarray:
        return np.array([float(p.ppf_u(x)) for p, x in zip(self.priors, q, strict=True)])


@dataclass
class NestedRun:
    """Outcome of :func:`run_nested_sampling`."""

    log_evidence: float
    log_evidence_err: float
    information: float             # H [nats]: log of the prior-to-posterior shrinkage
    draws_u: np.ndarray            # (n, ndim) equal-weight posterior draws, sampling coords
    draws_logl: np.ndarray         # (n,)
    converged: bool
    reason: str
    niter: int
    evaluations: int
    wall_s: float
    nlive: int
    delta_logz: float
    resumed_from: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    def draws(self) -> np.ndarray:
        """Posterior draws (1, draws, ndim): one chain of equal-weight draws."""
        return self.draws_u[None]

    def draws_log_prob(self) -> np.ndarray:
        """log-likelihood of the draws (1, draws); add the log-prior for the posterior."""
        return self.draws_logl[None]


def run_nested_sampling(loglike, priors: list[Prior], *, nlive: int = 250,
                        dlogz: float = 0.1, sample: str = "rwalk", seed: int = 0,
                        checkpoint: Path | None = None, meta: dict[str, Any] | None = None,
                        pool=None, queue_size: int = 1, max_evaluations: int = 10**7,
                        max_wall_s: float = math.inf, check_every: int = 500,
                        max_draws: int | None = None, progress: bool = True) -> NestedRun:
    """Run (or resume) static nested sampling of ``loglike`` under ``priors``.

    Parameters
    ----------
    loglike : callable u -> float
        log-likelihood at sampling coordinates ``u`` (picklable when ``pool`` is given).
    priors : list of Prior
        One per dimension; the prior transform is their :meth:`Prior.ppf_u`.
    nlive, dlogz, sample
        Live points, stopping tolerance on log Z, proposal (:data:`NESTED_SAMPLES`).
    checkpoint : path, optional
        dynesty save file; ``checkpoint.with_suffix(".json")`` holds ``meta`` (a run with
        other ``meta`` refuses to resume from it) and the wall time so far.
    pool : object with ``map``, optional
        Where dynesty's proposal batches run (``queue_size`` of them at a time).
    max_evaluations, max_wall_s
        Budgets: stop with ``converged = False`` when one runs out.
    max_draws : int, optional
        Cap on the equal-weight posterior draws returned.
    """
    dynesty = import_dynesty()
    from dynesty.utils import resample_equal

    if sample not in NESTED_SAMPLES:
        raise ConfigError(f"[inference] nested_sample must be one of "
                          f"{', '.join(NESTED_SAMPLES)}, got {sample!r}")
    ndim = len(priors)
    meta = json.loads(json.dumps(meta or {}, default=str))
    info_path = checkpoint.with_suffix(".json") if checkpoint is not None else None
    wall_before, resumed_from = 0.0, 0
    t0 = time.perf_counter()
    kw = {"pool": pool, "queue_size": queue_size} if pool is not None else {}
    if checkpoint is not None and checkpoint.exists() and info_path.exists():
        info = json.loads(info_path.read_text())
        if info.get("meta") != meta:
            raise ConfigError(f"the checkpoint {checkpoint} belongs to a different "
                              "configuration or settings; use another --out folder or "
                              "--overwrite to start afresh")
        wall_before = float(info.get("wall_s", 0.0))
        sampler = dynesty.NestedSampler.restore(str(checkpoint), pool=pool)
        resumed_from = int(sampler.it - 1)
        resume = True
        finished = info.get("finished")
    else:
        sampler = dynesty.NestedSampler(loglike, _Transform(priors), ndim, nlive=nlive,
                                        bound="multi", sample=sample,
                                        rstate=np.random.default_rng(seed), **kw)
        resume, finished = False, None

    def elapsed() -> float:
        return wall_before + time.perf_counter() - t0

    def save(done: dict | None = None) -> None:
        if checkpoint is None:
            return
        tmp = checkpoint.with_name(checkpoint.name + ".part")
        sampler.save(str(tmp))
        tmp.replace(checkpoint)
        info_path.write_text(json.dumps({"meta": meta, "wall_s": elapsed(),
                                         "iteration": int(sampler.it - 1),
                                         "finished": done}, indent=1))

    delta, reason, last_print = math.inf, "", 0.0
    maxcall = max(1, int(max_evaluations) - int(sampler.ncall)) if resume else \
        int(max_evaluations)
    loop = iter(()) if finished else sampler.sample(maxcall=maxcall, dlogz=dlogz,
                                                     resume=resume)
    if finished:
        delta, reason = float(finished["delta_logz"]), str(finished["reason"])
    for k, res in enumerate(loop):
        delta = float(res.delta_logz)
        if (k + 1) % check_every == 0:
            save()
        if elapsed() > max_wall_s:
            reason = f"wall-time budget of {max_wall_s:g} s ran out"
            break
        if progress and time.perf_counter() - last_print > 5:
            last_print = time.perf_counter()
            print(f"[infer] nested: iteration {sampler.it - 1}, {sampler.ncall} "
                  f"evaluations, log Z = {res.logz:.3f}, remaining dlogz {delta:.3g} "
                  f"(stop < {dlogz:g}), {elapsed():.0f} s", file=sys.stderr, flush=True)
    if finished:
        converged = bool(finished["converged"])
    else:
        # dynesty's loop ends by itself when the remaining dlogz falls below dlogz (the
        # value of the last yielded iteration is the one just before) or at maxcall
        converged = not reason and sampler.ncall < max_evaluations
        if not reason:
            reason = (f"remaining evidence changes log Z by < dlogz = {dlogz:g}"
                      if converged else
                      f"budget of {max_evaluations} evaluations ran out (remaining dlogz "
                      f"{delta:.3g} >= {dlogz:g})")
        save()
        for _ in sampler.add_live_points():
            pass
        # the finished state (live points added): a rerun reads it instead of sampling
        save({"delta_logz": delta, "reason": reason, "converged": converged})
    r = sampler.results
    w = np.exp(r.logwt - r.logz[-1])
    w = w / w.sum()
    idx = resample_equal(np.arange(len(w)), w, rstate=np.random.default_rng(seed + 1))
    if max_draws is not None and len(idx) > max_draws:
        idx = idx[:max_draws]            # resample_equal shuffles: a random subset
    out = NestedRun(log_evidence=float(r.logz[-1]), log_evidence_err=float(r.logzerr[-1]),
                    information=float(r.information[-1]),
                    draws_u=np.asarray(r.samples)[idx],
                    draws_logl=np.asarray(r.logl)[idx], converged=bool(converged),
                    reason=reason, niter=int(r.niter), evaluations=int(np.sum(r.ncall)),
                    wall_s=elapsed(), nlive=int(sampler.nlive), delta_logz=delta,
                    resumed_from=resumed_from)
    return out
