r"""Expected information gain of an experiment from simulations at M draws of the current
knowledge (posterior or prior), every simulation reused across the inner sum.

Measurement model of a candidate: at each observation time tᵢ and replicate,
yᵢ = Gᵢ(θ) + sᵢ(θ) εᵢ with εᵢ ~ N(0, 1) independent and the scale sᵢ = σ Gᵢ(θ)
(``"relative"``, the default: a relative error σ, as the noise model of
``spheroid infer``, here scaled by the model value so that the density is exact) or
sᵢ = σ (``"absolute"``, σ in the unit of the observable). σ is fixed or, from a posterior
with a noise parameter ``sigma``, that draw's value.

**Full-parameter EIG (nested Monte Carlo with reuse).** With draws θ₁ … θ_M of the
current knowledge, one simulation Gₘ = G(θₘ) each, and one synthetic data set
yₘ ~ p(y | θₘ) per draw,

.. math:: \widehat{\mathrm{EIG}} = \frac1M \sum_{m=1}^M \Big[\log p(y_m\mid\theta_m)
   - \log \frac1M \sum_{k=1}^M p(y_m\mid\theta_k)\Big],

the inner (evidence) sum reusing the same M simulations, the term k = m included. This is
the prior-contrastive estimator of Foster et al. (2020, AISTATS, "A unified stochastic
gradient approach to designing Bayesian-optimal experiments") with L = M − 1 contrastive
draws: it is a **lower bound in expectation**, E[EIG^] ≤ EIG, with a bias that vanishes as
O(1/M) once the evidence sum is well resolved, and it can never exceed log M (a
candidate with EIG^ close to log M is saturated: more draws are needed to rank it;
``saturated`` in the output). The standard error is the sample standard deviation of the
M bracketed terms over √M (the terms share the inner sum, so this is the usual, slightly
optimistic, estimate).

**EIG about parameters of interest and interval shrinkage (importance-reweighted
posteriors).** For each synthetic data set yₘ the updated posterior is the current draws
reweighted by wₘₖ ∝ p(yₘ | θₖ) (the same M × M likelihood matrix). Its covariance
Σₘ of the parameters of interest (in their sampling coordinates, log₁₀ for log-scale
parameters) gives the Gaussian information gain
½ log det Σ_now − ½ log det Σₘ, averaged over m (exact for a Gaussian knowledge and a
linear model; for a curved posterior it measures the shrinkage of the covariance, not of
the entropy), and each parameter's 90 % interval width after the experiment as a
fraction of today's (``width_ratio``). It is reliable while the weights keep enough
effective draws: ``ess_median`` = the median over m of 1/Σₖ wₘₖ²; below about 20 the
updated posterior is resolved by too few draws (raise ``draws``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.special import logsumexp

__all__ = ["NOISE_KINDS", "loglik_matrix", "synthetic_data", "information_gain",
           "weighted_quantile"]

NOISE_KINDS = ("relative", "absolute")
_LOG2PI = math.log(2.0 * math.pi)
#: smallest model value used as the centre of a relative error [unit of the observable]
G_FLOOR = 1e-3


def _scale(G: np.ndarray, sigma: np.ndarray, kind: str) -> np.ndarray:
    if kind == "relative":
        return sigma[:, None] * np.maximum(G, G_FLOOR)
    return np.broadcast_to(sigma[:, None], G.shape)


def synthetic_data(G: np.ndarray, sigma: np.ndarray, kind: str, replicates: int,
                   rng: np.random.Generator) -> np.ndarray:
    """One synthetic data set per draw: (M, replicates · n) = G tiled + s ε."""
    Gt = np.tile(G, (1, replicates))
    return Gt + _scale(Gt, sigma, kind) * rng.standard_normal(Gt.shape)


def loglik_matrix(Y: np.ndarray, G: np.ndarray, sigma: np.ndarray, kind: str,
                  replicates: int) -> np.ndarray:
    """L[m, k] = log p(y_m | θ_k) for data ``Y`` (M, r·n), simulations ``G`` (K, n) and
    noise scales ``sigma`` (K,), by three matrix products (no M × K × n array)."""
    Gt = np.tile(G, (1, replicates))
    s = _scale(Gt, sigma, kind)
    a = 1.0 / s ** 2
    b = Gt * a
    c = np.sum(Gt * b, axis=1)
    quad = (Y ** 2) @ a.T - 2.0 * Y @ b.T + c[None, :]
    norm = -np.sum(np.log(s), axis=1) - 0.5 * Gt.shape[1] * _LOG2PI
    return norm[None, :] - 0.5 * quad


def weighted_quantile(x: np.ndarray, w: np.ndarray, qs) -> np.ndarray:
    """Quantiles ``qs`` of the weighted sample ``x`` (K,) with weights ``w`` (M, K):
    (M, len(qs))."""
    order = np.argsort(x)
    xs = x[order]
    cw = np.cumsum(w[:, order], axis=1)
    cw /= cw[:, -1:]
    out = np.empty((w.shape[0], len(qs)))
    for j, q in enumerate(qs):
        idx = np.minimum((cw < q).sum(axis=1), len(xs) - 1)
        out[:, j] = xs[idx]
    return out


def information_gain(L: np.ndarray, U_interest: np.ndarray | None = None,
                     widths_q=(0.05, 0.95)) -> dict[str, Any]:
    """EIG estimates from the likelihood matrix ``L`` (M, M) (module docstring).

    Parameters
    ----------
    L : ndarray (M, M)
        L[m, k] = log p(y_m | θ_k), y_m simulated from θ_m.
    U_interest : ndarray (M, p), optional
        The parameters of interest of the draws (sampling coordinates).

    Returns
    -------
    dict
        ``eig``, ``eig_se`` (nats), ``saturated``; with ``U_interest`` also
        ``eig_interest``, ``eig_interest_se``, ``width_ratio`` (p,) and its spread over
        the synthetic data sets ``width_ratio_sd`` (p,), ``ess_median``.
    """
    M = L.shape[0]
    lse = logsumexp(L, axis=1)
    terms = np.diag(L) - lse + math.log(M)
    eig = float(np.mean(terms))
    out: dict[str, Any] = {"eig": eig, "eig_se": float(np.std(terms, ddof=1) / math.sqrt(M)),
                           "saturated": bool(eig > math.log(M) - 1.0),
                           "log_M": math.log(M)}
    if U_interest is None:
        return out
    W = np.exp(L - lse[:, None])
    out["ess_median"] = float(np.median(1.0 / np.sum(W ** 2, axis=1)))
    U = np.atleast_2d(np.asarray(U_interest, dtype=float).T).T
    C0 = np.atleast_2d(np.cov(U, rowvar=False))
    mean = W @ U                                     # (M, p)
    second = np.einsum("mk,ki,kj->mij", W, U, U)
    C = second - mean[:, :, None] * mean[:, None, :]
    p = U.shape[1]
    C += 1e-12 * np.eye(p) * np.trace(C0) / p
    _, ld0 = np.linalg.slogdet(C0)
    _, ld = np.linalg.slogdet(C)
    g = 0.5 * (ld0 - ld)
    out["eig_interest"] = float(np.mean(g))
    out["eig_interest_se"] = float(np.std(g, ddof=1) / math.sqrt(M))
    ratios, spread = [], []
    for j in range(p):
        now = np.quantile(U[:, j], widths_q)
        after = weighted_quantile(U[:, j], W, widths_q)
        r = (after[:, 1] - after[:, 0]) / (now[1] - now[0])     # one per data set y_m
        ratios.append(float(np.mean(r)))
        spread.append(float(np.std(r, ddof=1)))
    out["width_ratio"] = ratios
    # the ratio one experiment (one data set) gives scatters by this sd around the mean
    out["width_ratio_sd"] = spread
    return out
