r"""Posterior sampling with emcee, its convergence rule and its checkpoint.

The log-posterior of a point u (sampling coordinates, see :mod:`.priors`) is

.. math:: \log p(u \mid R) = \sum_j \log p_j(u_j) + \sum_i \ell_i(u),

with ℓᵢ the pointwise log-likelihood of :mod:`.likelihood`. The model part of every
proposal is simulated through :class:`spheroid.calibration.search.Evaluator`, i.e.
:func:`spheroid.calibration.problem.evaluate_point` on the sweep engine: emcee runs with
``vectorize=True`` and hands over half of the ensemble at a time, which the evaluator maps
over its executor (local processes with ``workers``, or a Dask cluster). A proposal
outside the prior support is not simulated; a failed or vanished simulation has
log-likelihood −inf. Nothing random happens in the workers, so a run is the same for a
fixed seed whatever the executor.

Convergence (checked every ``check_every`` steps, from the whole stored chain): the chain
is at least ``tau_factor`` (50) integrated autocorrelation times τ long for every
parameter **and for every principal coordinate** of the chain (its projections on the
eigenvectors of its covariance: the long axis of a ridge such as η k = const mixes
slowest, and a walker ensemble can decorrelate in η and k separately long before it has
travelled along the ridge; τ from :func:`emcee.autocorr.integrated_time`), **and** every
parameter's τ changed by less than ``tau_rtol`` (2 %) since the previous check. With
``runs`` > 1 (:func:`spheroid.calibration.infer.run_inference`) independent runs from
dispersed starts must in addition agree: split-R̂ across the runs below ``rhat_max``.
A run whose budget (log-posterior evaluations or wall time) runs out first ends with
``converged = False``. The posterior sample then drops a burn-in of 2 max τ steps
(parameters and principal axes) and keeps every ⌈min τ / 2⌉-th step.

Proposals (``moves``): ``"de"`` (default) mixes emcee's differential-evolution move
(80 %: a walker jumps by γ times the difference of two other walkers, γ = 2.38/√(2 d))
with its snooker variant (20 %), ter Braak & Vrugt (2008); ``"stretch"`` is emcee's
affine-invariant stretch move (Goodman & Weare 2010). On the paper's gel fit, whose
posterior follows a curved ridge, the DE mixture has the shorter autocorrelation time per
step (τ ≈ 145 vs ≈ 440 steps; ``benchmarks/README.md``); both leave the posterior invariant and
are held to the same convergence rule.

Checkpoint: after every ``check_every`` steps, and at least every ``checkpoint_s``
(30) seconds of sampling in between, the chain, the acceptance counts and the random
state are written (atomically) to an ``.npz`` file; re-running resumes from the last
checkpoint (saying "resumed from step N") and gives the same chain as an uninterrupted
run (an interruption loses at most ``check_every`` steps or 30 s of sampling). emcee's
HDF5 backend was not used: it reopens the file
several times per step (≈ 50 ms per step on the loaded test machine).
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

__all__ = ["LogPosterior", "SamplerRun", "run_emcee", "EMCEE_INSTALL_HINT", "import_emcee",
           "principal_axes", "split_rhat_across_runs", "CHECKPOINT_SECONDS"]

#: wall time [s] of sampling after which the chain is saved even between checks
CHECKPOINT_SECONDS = 30.0

EMCEE_INSTALL_HINT = ("spheroid infer needs the optional dependencies emcee, arviz and "
                      "corner; install them with  pip install 'spheroid[infer]'")


def import_emcee():
    try:
        import emcee
    except ImportError as exc:
        raise ConfigError(f"{EMCEE_INSTALL_HINT} ({exc})") from None
    return emcee


class LogPosterior:
    """The vectorised log-posterior of a :class:`~spheroid.calibration.problem.FitProblem`.

    Parameters
    ----------
    evaluator : spheroid.calibration.search.Evaluator
        Simulates batches of model points (its problem defines the model parameters).
    noise : NoiseModel
    priors : list of Prior
        One per sampled parameter: the problem's free parameters, then
        ``noise.parameter_names``.
    """

    def __init__(self, evaluator, noise: NoiseModel, priors: list[Prior]):
        self.evaluator = evaluator
        self.noise = noise
        self.priors = list(priors)
        self.m = evaluator.problem.m
        names = evaluator.problem.names + noise.parameter_names
        if [p.name for p in self.priors] != names:
            raise ValueError(f"priors {[p.name for p in self.priors]} do not match the "
                             f"sampled parameters {names}")
        self.names = names
        self.n_calls = 0          # log-posterior evaluations
        self.n_failed = 0         # simulations that failed or vanished

    @property
    def ndim(self) -> int:
        return len(self.priors)

    def to_values(self, u) -> np.ndarray:
        """Parameter values θ of sampling coordinates ``u`` (..., ndim)."""
        u = np.asarray(u, dtype=float)
        return np.stack([p.from_u(u[..., j]) for j, p in enumerate(self.priors)], axis=-1)

    def log_prior(self, u) -> float:
        return float(sum(p.logpdf(v) for p, v in zip(self.priors, u, strict=True)))

    def evaluate(self, U) -> list[dict[str, Any] | None]:
        """Records of :func:`evaluate_point` for the model part of each row of ``U``
        (``None`` where the prior is zero: not simulated)."""
        U = np.atleast_2d(np.asarray(U, dtype=float))
        lp = np.array([self.log_prior(u) for u in U])
        ok = np.isfinite(lp)
        recs: list[dict[str, Any] | None] = [None] * len(U)
        if ok.any():
            X = self.to_values(U[ok])[:, :self.m]
            got = self.evaluator.evaluate([list(x) for x in X])
            # an MCMC run never asks for the same point twice (except rejected proposals
            # already evaluated in the same batch): do not keep every record in memory
            self.evaluator.cache.records.clear()
            self.evaluator.order.clear()
            for i, r in zip(np.flatnonzero(ok), got, strict=True):
                recs[i] = r
        return recs

    def model_radii(self, rec) -> np.ndarray | None:
        """Model values at every data point (replicates expanded), None on failure."""
        return self.evaluator.problem.model_values(rec)

    def __call__(self, U) -> np.ndarray:
        U = np.atleast_2d(np.asarray(U, dtype=float))
        recs = self.evaluate(U)
        out = np.full(len(U), -np.inf)
        for i, (u, rec) in enumerate(zip(U, recs, strict=True)):
            self.n_calls += 1
            if rec is None:
                continue
            Rm = self.model_radii(rec)
            if Rm is None:
                self.n_failed += 1
                continue
            theta = self.to_values(u)[self.m:]
            out[i] = self.log_prior(u) + self.noise.loglike(Rm, theta)
        return out


@dataclass
class SamplerRun:
    """Outcome of :func:`run_emcee`."""

    chain: np.ndarray              # (steps, walkers, ndim) full stored chain, sampling coords
    log_prob: np.ndarray           # (steps, walkers)
    acceptance: np.ndarray         # (walkers,) acceptance fraction
    converged: bool
    reason: str
    tau: np.ndarray                # (ndim,) at the last check
    tau_history: list[tuple[int, list[float]]]
    discard: int
    thin: int
    evaluations: int               # log-posterior evaluations (all sessions)
    wall_s: float                  # sampler wall time (all sessions)
    resumed_from: int = 0          # steps found in the checkpoint
    tau_principal: np.ndarray | None = None   # (ndim,) τ on the principal axes
    extra: dict[str, Any] = field(default_factory=dict)

    def draws(self) -> np.ndarray:
        """Posterior draws (walkers, draws, ndim) after burn-in and thinning."""
        return np.swapaxes(self.chain[self.discard::self.thin], 0, 1)

    def draws_log_prob(self) -> np.ndarray:
        return np.swapaxes(self.log_prob[self.discard::self.thin], 0, 1)


def _restore(backend, path: Path, walkers: int, ndim: int) -> None:
    """Load a checkpoint written by :func:`run_emcee` into an in-memory emcee backend."""
    with np.load(path) as z:
        chain, log_prob = z["chain"], z["log_prob"]
        if chain.shape[1:] != (walkers, ndim):
            raise ConfigError(f"the checkpoint {path} holds {chain.shape[1]} walkers x "
                              f"{chain.shape[2]} parameters, expected {walkers} x {ndim}")
        backend.reset(walkers, ndim)
        backend.grow(chain.shape[0], None)
        backend.chain[:] = chain
        backend.log_prob[:] = log_prob
        backend.accepted[:] = z["accepted"]
        backend.iteration = chain.shape[0]
        backend.random_state = (str(z["rs_key"]), z["rs_keys"], int(z["rs_pos"]),
                                int(z["rs_has_gauss"]), float(z["rs_cached"]))


def _moves(emcee, name: str):
    if name == "de":
        return [(emcee.moves.DEMove(), 0.8), (emcee.moves.DESnookerMove(), 0.2)]
    return emcee.moves.StretchMove()


def _tau(emcee, chain: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):  # a walker that never moved
        return np.asarray(emcee.autocorr.integrated_time(chain, tol=0, quiet=True), dtype=float)


def principal_axes(chain: np.ndarray) -> np.ndarray:
    """Unit eigenvectors (ndim, ndim, columns) of the covariance of the second half of
    ``chain`` (steps, walkers, ndim), in the sampling coordinates, scaled per parameter by
    its spread: the first column is the long axis of the posterior (along a ridge such
    as η k = const), the last its narrowest direction."""
    half = chain[chain.shape[0] // 2:].reshape(-1, chain.shape[-1])
    sd = np.std(half, axis=0)
    sd = np.where(sd > 0, sd, 1.0)
    c = np.atleast_2d(np.cov(half / sd, rowvar=False))
    w, v = np.linalg.eigh(c)
    return (v / sd[:, None])[:, np.argsort(w)[::-1]]


def _tau_principal(emcee, chain: np.ndarray) -> np.ndarray:
    """τ of the chain projected on its principal axes (:func:`principal_axes`)."""
    if chain.shape[0] < 4:
        return np.full(chain.shape[-1], np.nan)
    return _tau(emcee, chain @ principal_axes(chain))


def _check(tau: np.ndarray, prev: np.ndarray | None, it: int, factor: float,
           rtol: float, tau_pc: np.ndarray | None = None) -> bool:
    """The τ rule: chain ≥ factor × the largest τ (of the parameters and, if given, of
    the principal coordinates) and every parameter's τ changed < rtol since ``prev``."""
    if prev is None or not np.all(np.isfinite(tau)):
        return False
    longest = float(np.max(tau))
    if tau_pc is not None:
        if not np.all(np.isfinite(tau_pc)):
            return False
        longest = max(longest, float(np.max(tau_pc)))
    return bool(it >= factor * longest and np.all(np.abs(tau - prev) < rtol * tau))


def run_emcee(logpost: LogPosterior, init, *, walkers: int, seed: int, checkpoint: Path,
              meta: dict[str, Any], moves: str = "de", check_every: int = 100,
              tau_factor: float = 50.0, tau_rtol: float = 0.02,
              max_evaluations: int = 400_000, max_wall_s: float = math.inf,
              max_draws: int = 200, init_evaluations: int = 0,
              progress: bool = True,
              checkpoint_s: float | None = None) -> SamplerRun:
    """Run (or resume) the ensemble until convergence or the budget; see module docstring.

    Parameters
    ----------
    init : callable () -> ndarray (walkers, ndim)
        Initial positions (sampling coordinates); called only for a fresh run.
    checkpoint : Path
        ``.npz`` file of the chain; ``checkpoint.with_suffix(".json")`` holds ``meta`` (a run
        with other ``meta`` refuses to resume from it) and the wall time.
    meta : dict
        Everything that determines the chain (problem fingerprint, settings).
    init_evaluations : int
        Evaluations spent before sampling (the initial fit), counted in ``evaluations``.
    checkpoint_s : float, optional
        Save the chain at least this often [s of wall time], also between checks
        (default :data:`CHECKPOINT_SECONDS`).
    """
    if checkpoint_s is None:
        checkpoint_s = CHECKPOINT_SECONDS
    emcee = import_emcee()
    checkpoint = Path(checkpoint)
    info_path = checkpoint.with_suffix(".json")
    ndim = logpost.ndim
    meta = json.loads(json.dumps(meta, default=str))
    wall_before = 0.0
    backend = emcee.backends.Backend()       # in memory; saved to `checkpoint` per chunk
    resume = checkpoint.exists() and info_path.exists()
    if resume:
        info = json.loads(info_path.read_text())
        if info.get("meta") != meta:
            raise ConfigError(f"the checkpoint {checkpoint} belongs to a different "
                              "configuration or settings; use another --out folder or "
                              "--overwrite to start afresh")
        wall_before = float(info.get("wall_s", 0.0))
        init_evaluations = int(info.get("init_evaluations", init_evaluations))
        _restore(backend, checkpoint, walkers, ndim)
    else:
        backend.reset(walkers, ndim)
    sampler = emcee.EnsembleSampler(walkers, ndim, logpost, vectorize=True,
                                    backend=backend, moves=_moves(emcee, moves))
    # emcee's wrapper of the log-probability prints every exception that passes through
    # it with a dump of the parameters (a Ctrl-C, a refused input): call ours directly,
    # so that they reach the command line's one handler as they are
    sampler.log_prob_fn = logpost
    t0 = time.perf_counter()

    def elapsed() -> float:
        return time.perf_counter() - t0

    def save() -> None:
        """Chain, acceptance and random state (atomically), then the run's info."""
        tmp = checkpoint.with_name(checkpoint.name + ".part.npz")
        it = backend.iteration
        key, keys, pos, has_gauss, cached = backend.random_state
        np.savez(tmp, chain=backend.chain[:it], log_prob=backend.log_prob[:it],
                 accepted=backend.accepted, rs_key=np.array(key), rs_keys=keys,
                 rs_pos=np.array(pos), rs_has_gauss=np.array(has_gauss),
                 rs_cached=np.array(cached))
        tmp.replace(checkpoint)
        info_path.write_text(json.dumps({"meta": meta, "wall_s": wall_before + elapsed(),
                                         "init_evaluations": init_evaluations,
                                         "iteration": int(it)}, indent=1))

    resumed_from = backend.iteration if resume else 0
    if resume:
        print(f"[infer] resumed from step {resumed_from} ({checkpoint})", file=sys.stderr,
              flush=True)
    if resume:
        state = backend.get_last_sample()
    else:
        p0 = np.asarray(init(), dtype=float)
        state = emcee.State(p0, random_state=np.random.RandomState(seed).get_state())
    # tau at every earlier check, recomputed from the stored chain (deterministic)
    history: list[tuple[int, list[float]]] = []
    it = backend.iteration
    full = backend.get_chain() if it else None
    for k in range(check_every, it + 1, check_every):
        history.append((k, _tau(emcee, full[:k]).tolist()))
    converged, reason = False, ""
    if len(history) >= 2:
        converged = _check(np.array(history[-1][1]), np.array(history[-2][1]),
                           history[-1][0], tau_factor, tau_rtol,
                           _tau_principal(emcee, full[:history[-1][0]]))
        if converged and history[-1][0] == it:
            reason = "converged before the interruption"
    last_print = 0.0

    def evaluations() -> int:
        return init_evaluations + walkers * (backend.iteration + 1)

    while not converged:
        it = backend.iteration
        n = check_every - it % check_every
        if evaluations() + n * walkers > max_evaluations:
            reason = (f"budget of {max_evaluations} evaluations would be exceeded "
                      f"(used {evaluations()})")
            break
        if wall_before + elapsed() > max_wall_s:
            reason = f"wall-time budget of {max_wall_s:g} s ran out"
            break
        last_save = time.perf_counter()
        for reached in sampler.sample(state, iterations=n, progress=False,  # noqa: B007
                                      skip_initial_state_check=resume):
            if time.perf_counter() - last_save > checkpoint_s:
                save()   # by wall time too: a slow chunk is not lost to an interruption
                last_save = time.perf_counter()
        state = reached
        resume = True
        save()
        it = backend.iteration
        if it % check_every == 0:
            full = backend.get_chain()
            tau = _tau(emcee, full)
            tau_pc = _tau_principal(emcee, full)
            prev = np.array(history[-1][1]) if history else None
            history.append((it, tau.tolist()))
            converged = _check(tau, prev, it, tau_factor, tau_rtol, tau_pc)
            if converged:
                reason = (f"chain of {it} steps >= {tau_factor:g} x max tau "
                          f"({max(np.max(tau), np.max(tau_pc)):.1f}, parameters and "
                          f"principal axes) and tau changed < {100 * tau_rtol:g} %")
        if progress and (time.perf_counter() - last_print > 5 or converged):
            last_print = time.perf_counter()
            tau_s = (f"max tau {max(history[-1][1]):.1f} (need chain >= "
                     f"{tau_factor * max(history[-1][1]):.0f})" if history else "tau -")
            acc = float(np.mean(backend.accepted / max(it, 1)))
            print(f"[infer] step {it}, {evaluations()} evaluations, acceptance {acc:.2f}, "
                  f"{tau_s}, {wall_before + elapsed():.0f} s", file=sys.stderr, flush=True)
    if backend.iteration == 0:
        raise ConfigError(f"the sampler took no step: {reason or 'no budget'}; raise the "
                          "budget ([inference] budget.evaluations or "
                          "--max-evaluations, budget.wall_s or --max-wall)")
    chain = backend.get_chain()
    log_prob = backend.get_log_prob()
    it = chain.shape[0]
    tau = np.array(history[-1][1]) if history else _tau(emcee, chain)
    # of the whole chain, here rather than in the loop: a resumed run whose budget had
    # run out, or that had already converged, takes no step
    tau_pc = _tau_principal(emcee, chain) if it else np.full(ndim, np.nan)
    if np.all(np.isfinite(tau)) and it:
        longest = np.nanmax(np.concatenate([tau, tau_pc]))
        discard = min(int(math.ceil(2 * longest)), it // 2)
        thin = max(1, int(math.ceil(0.5 * np.min(tau))))
    else:
        discard, thin = it // 2, 1
    thin = max(thin, int(math.ceil((it - discard) / max_draws)))
    return SamplerRun(chain=chain, log_prob=log_prob, tau_principal=tau_pc,
                      acceptance=np.asarray(backend.accepted, dtype=float) / max(it, 1),
                      converged=converged, reason=reason or "not converged", tau=tau,
                      tau_history=history, discard=discard, thin=thin,
                      evaluations=evaluations(), wall_s=wall_before + elapsed(),
                      resumed_from=resumed_from)


#: independent runs whose medians differ by more than this many Monte-Carlo standard
#: errors (:func:`median_offsets`) are not converged
MEDIAN_Z_MAX = 4.0


def median_offsets(runs: list[SamplerRun], axes: np.ndarray | None = None) -> np.ndarray:
    """Largest offset between the medians of independent runs, in units of their
    Monte-Carlo standard errors, per coordinate (the parameters, or the columns of
    ``axes``, e.g. :func:`principal_axes`): max over run pairs of
    |m_i - m_j| / sqrt(se_i² + se_j²), with se = sqrt(π/2) s / sqrt(n_eff) the normal
    approximation of a median's error, s the run's spread ((q84 - q16) / 2) and
    n_eff = walkers × kept steps / τ, τ the run's largest (of its parameters and
    principal coordinates).

    Split-R̂ compares the offset with the posterior's width: two runs a fifth of a
    standard deviation apart give R̂ ≈ 1.007, under 1.01. This compares it with the
    error each run claims: a run that walks a long ridge slower than its τ says (the
    paper's gel fit) claims a far smaller error than the offset between runs."""
    meds, ses = [], []
    for r in runs:
        d = r.draws().reshape(-1, r.chain.shape[-1])
        x = d if axes is None else d @ axes
        q16, q50, q84 = np.quantile(x, [0.16, 0.5, 0.84], axis=0)
        taus = [np.nanmax(r.tau)]
        if r.tau_principal is not None and np.isfinite(r.tau_principal).any():
            taus.append(np.nanmax(r.tau_principal))
        tau = max(1.0, float(np.nanmax(taus)))
        kept = max(1, r.chain.shape[0] - r.discard)
        n_eff = max(1.0, r.chain.shape[1] * kept / tau)
        meds.append(q50)
        ses.append(math.sqrt(math.pi / 2) * 0.5 * (q84 - q16) / math.sqrt(n_eff))
    z = np.zeros(len(meds[0]))
    for i in range(len(runs)):
        for j in range(i + 1, len(runs)):
            se = np.hypot(ses[i], ses[j])
            with np.errstate(invalid="ignore", divide="ignore"):
                zij = np.where(se > 0, np.abs(meds[i] - meds[j]) / se, 0.0)
            z = np.maximum(z, zij)
    return z


def split_rhat_across_runs(draws: list[np.ndarray], axes: np.ndarray | None = None
                           ) -> np.ndarray:
    """Rank-normalised split-R̂ (Vehtari et al. 2021, :func:`arviz.rhat`) with each
    independent run as one chain: ``draws`` is one (walkers, draws, ndim) array per run
    (the same number of draws), flattened per run in step order; with ``axes`` the
    draws are first projected on those columns (e.g. :func:`principal_axes`). Returns R̂
    per coordinate: > 1.01 says the runs sample different distributions."""
    import arviz as az

    n = min(d.shape[1] for d in draws)
    chains = []
    for d in draws:
        x = np.swapaxes(d[:, -n:], 0, 1).reshape(-1, d.shape[-1])   # step-major
        chains.append(x if axes is None else x @ axes)
    arr = np.stack(chains)                                          # (runs, draws, ndim)
    return np.array([float(az.rhat(arr[:, :, j])) for j in range(arr.shape[-1])])
