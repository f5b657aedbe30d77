r"""Goodness-of-fit measures and the information criterion of the paper (Sec 5.1, Supp B).

* :func:`relative_error` — the paper's ERR = Σᵢ |R(tᵢ) − Rᵢ| / Rᵢ (Section 5.1.1);
* :func:`sum_of_squares` — RSS = Σᵢ (R(tᵢ) − Rᵢ)² [µm²], the least-squares alternative;
* :func:`aicc` — the standard small-sample Akaike criterion
  AICc = n ln(RSS/n) + 2m + 2m(m+1)/(n − m − 1);
* :func:`aicc_paper_printed` — the formula as printed in Supplement B,
  n ln(ERR/n + 2mn/(n − m − 1)), which does not reproduce the paper's own Table 3.

A failed simulation (NaN or infinite radii) gives an infinite error: it is infinitely bad.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError, DataError, ParameterError

__all__ = ["relative_error", "sum_of_squares", "relative_sum_of_squares", "aicc",
           "aicc_paper_printed", "OBJECTIVES", "objective_value"]

#: objective names accepted by the fitting engine
OBJECTIVES = ("relative", "least_squares")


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


def objective_value(name: str, R_model, R_data) -> float:
    """The objective ``name`` (one of :data:`OBJECTIVES`)."""
    if name == "relative":
        return relative_error(R_model, R_data)
    if name == "least_squares":
        return sum_of_squares(R_model, R_data)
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
