r"""Goodness-of-fit measures and the information criterion of the paper (Sec 5.1, Supp B).

* :func:`relative_error` — the paper's ERR = Σᵢ |R(tᵢ) − Rᵢ| / Rᵢ (Section 5.1.1);
* :func:`sum_of_squares` — RSS = Σᵢ (R(tᵢ) − Rᵢ)² [µm²], the least-squares alternative;
* :func:`aicc` — the standard small-sample Akaike criterion
  AICc = n ln(RSS/n) + 2m + 2m(m+1)/(n − m − 1);
* :func:`aicc_paper_printed` — the formula as printed in Supplement B,
  n ln(ERR/n + 2mn/(n − m − 1)), which does not reproduce the paper's own Table 3.

A failed simulation (NaN or infinite radii) gives an infinite error: it is infinitely bad.

Several observables (:mod:`spheroid.model.observables`): a length (radius, inhibited or
necrotic radius) keeps the relative residual (R(tᵢ) − Rᵢ)/Rᵢ, a fraction or profile value
the absolute one (yᵢ(model) − yᵢ), as each observable declares (``residual``); ERR is
then Σᵢ |rᵢ| over all of them. The objective ``"profiled"`` is the scale-free choice for
several observables: −log L of independent Gaussian residuals with one unknown σ per
observable, maximised over each σ,

.. math:: \tfrac12\sum_g n_g\left(\log\frac{2\pi\,\mathrm{RSS}_g}{n_g} + 1\right),
   \qquad \mathrm{RSS}_g = \sum_{i\in g} r_i^2,

so that no weighting between the radius and the fractions has to be chosen.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.errors import ConfigError, DataError, ParameterError

__all__ = ["relative_error", "sum_of_squares", "relative_sum_of_squares", "aicc",
           "aicc_paper_printed", "OBJECTIVES", "objective_value", "residuals",
           "profiled_gaussian"]

#: objective names accepted by the fitting engine
OBJECTIVES = ("relative", "least_squares", "profiled")


def _pair(model, data) -> tuple[np.ndarray, np.ndarray]:
    m = np.asarray(model, dtype=float)
    d = np.asarray(data, dtype=float)
    if m.shape != d.shape:
        raise DataError(f"model and data radii differ in shape: {m.shape} vs {d.shape}")
    return m, d


def relative_error(R_model, R_data) -> float:
    r"""The paper's relative error :math:`\mathrm{ERR} = \sum_i |R(t_i) - R_i| / R_i`.

    Parameters
    ----------
    R_model, R_data : array_like
        Simulated and measured radii [µm] at the data times.

    Returns
    -------
    float
        ERR (dimensionless); ``inf`` if any simulated radius is not finite.
    """
    m, d = _pair(R_model, R_data)
    if not np.all(np.isfinite(m)):
        return math.inf
    return float(np.sum(np.abs(m - d) / d))


def sum_of_squares(R_model, R_data) -> float:
    r"""RSS :math:`= \sum_i (R(t_i) - R_i)^2` [µm²]; ``inf`` for non-finite radii."""
    m, d = _pair(R_model, R_data)
    if not np.all(np.isfinite(m)):
        return math.inf
    return float(np.sum((m - d) ** 2))


def relative_sum_of_squares(R_model, R_data) -> float:
    r"""Σᵢ ((R(tᵢ) − Rᵢ)/Rᵢ)² (dimensionless); ``inf`` for non-finite radii."""
    m, d = _pair(R_model, R_data)
    if not np.all(np.isfinite(m)):
        return math.inf
    return float(np.sum(((m - d) / d) ** 2))


def residuals(model, data, relative=None) -> np.ndarray:
    """rᵢ = (mᵢ − dᵢ)/dᵢ where ``relative`` (default: everywhere), else mᵢ − dᵢ."""
    m, d = _pair(model, data)
    if relative is None:
        return (m - d) / d
    rel = np.asarray(relative, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(rel, (m - d) / np.where(rel, d, 1.0), m - d)


def profiled_gaussian(r, groups) -> float:
    r"""−2 log L of Gaussian residuals ``r`` with one σ per group, maximised over each σ:
    :math:`\sum_g n_g(\log(2\pi\,\mathrm{RSS}_g/n_g) + 1)` (``inf`` for non-finite
    residuals, ``-inf`` for an exact fit of a group)."""
    r = np.asarray(r, dtype=float)
    if not np.all(np.isfinite(r)):
        return math.inf
    codes = np.asarray(groups)
    if codes.dtype.kind not in "iu" or (codes.size and codes.min() < 0):
        # labels of any kind: their codes (an integer code array, e.g.
        # FitProblem.point_groups, is used as it is: no sort per evaluation)
        _, codes = np.unique(codes, return_inverse=True)
    total = 0.0
    for g in range(int(codes.max()) + 1 if codes.size else 0):
        rg = r[codes == g]
        if rg.size == 0:  # an unused code (integer codes need not be contiguous)
            continue
        rss = float(np.sum(rg ** 2))
        if rss <= 0.0:
            return -math.inf
        total += rg.size * (math.log(2.0 * math.pi * rss / rg.size) + 1.0)
    return total


def objective_value(name: str, R_model, R_data, *, relative=None, groups=None) -> float:
    """The objective ``name`` (one of :data:`OBJECTIVES`).

    ``relative`` (per point, default all True) selects relative or absolute residuals;
    ``groups`` (per point, e.g. the observable) the σ groups of ``"profiled"``.
    """
    if name == "relative":
        if relative is None:
            return relative_error(R_model, R_data)
        r = residuals(R_model, R_data, relative)
        return float(np.sum(np.abs(r))) if np.all(np.isfinite(r)) else math.inf
    if name == "least_squares":
        return sum_of_squares(R_model, R_data)
    if name == "profiled":
        r = residuals(R_model, R_data, relative)
        g = np.zeros(r.size, dtype=int) if groups is None else groups
        return 0.5 * profiled_gaussian(r, g)
    raise ConfigError(f"unknown objective {name!r}; allowed: {', '.join(OBJECTIVES)}")


def aicc(rss: float, n: int, m: int) -> float:
    r"""Corrected Akaike information criterion for least squares (Burnham & Anderson 2002).

    .. math:: \mathrm{AICc} = n\ln\frac{\mathrm{RSS}}{n} + 2m + \frac{2m(m+1)}{n-m-1}

    Parameters
    ----------
    rss : float
        Residual sum of squares (e.g. :func:`sum_of_squares`, µm²). Only differences of
        AICc between models fitted to the same data with the same error measure matter.
    n : int
        Number of data points.
    m : int
        Number of fitted parameters; needs n > m + 1.
    """
    if n <= m + 1:
        raise ParameterError(f"AICc needs more data points than parameters + 1 (n > m + 1), "
                             f"got n = {n}, m = {m}")
    if not math.isfinite(rss):
        return math.inf
    if rss <= 0:
        return -math.inf
    return n * math.log(rss / n) + 2 * m + 2 * m * (m + 1) / (n - m - 1)


def aicc_paper_printed(err: float, n: int, m: int) -> float:
    r"""The AICc formula as printed in the paper's Supplement B:
    :math:`n\ln(\mathrm{ERR}/n + 2mn/(n-m-1))`.

    Kept for comparison only: with the paper's ERR, n and any m it does not give the
    values of the paper's Table 3.
    """
    if n <= m + 1:
        raise ParameterError(f"AICc needs more data points than parameters + 1 (n > m + 1), "
                             f"got n = {n}, m = {m}")
    if not math.isfinite(err):
        return math.inf
    return n * math.log(err / n + 2 * m * n / (n - m - 1))
