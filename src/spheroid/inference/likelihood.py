r"""Noise models: the likelihood of measured radii given the simulated ones.

All noise models act on the relative residual of each data point,

.. math:: r_i = \frac{R(t_i) - R_i}{R_i},

with R(tᵢ) the simulated radius at the data time and Rᵢ the measured one [µm]. The
measurement model is that the error of a point scales with the measured radius,

.. math:: R_i = R(t_i) + R_i\,\sigma\,\varepsilon_i,

(the weighting of the paper's ERR = Σ |rᵢ|). The pointwise log-likelihood returned here is
the log-density of Rᵢ in 1/µm, :math:`\ell_i = \log p_\varepsilon(r_i/\sigma) - \log\sigma
- \log R_i`, so that values of different noise models and different models fitted to the
same data can be compared (PSIS-LOO, evidence).

``gaussian`` (default)
    εᵢ ~ N(0, 1) with an unknown σ that is sampled (parameter ``sigma``; prior log-uniform
    on [1e-3, 1], i.e. relative errors between 0.1 % and 100 %).
    :math:`\ell_i = -\tfrac12\log 2\pi - \log\sigma - \tfrac12 (r_i/\sigma)^2 - \log R_i`.
``laplace``
    εᵢ ~ Laplace(0, 1) with scale ``sigma`` (same prior).
    :math:`\ell_i = -\log 2\sigma - |r_i|/\sigma - \log R_i`. At any fixed σ the maximum
    over the model parameters is the minimum of the paper's ERR = Σ|rᵢ|, and the maximum
    over σ is at σ = ERR/n.
``student_t``
    εᵢ ~ Student t with ν degrees of freedom and scale ``sigma``. ν is fixed (``nu``,
    default 4) or sampled (``nu = "sampled"``: parameter ``nu``, prior log-uniform on
    [1, 100]).
    :math:`\ell_i = \log\Gamma(\tfrac{\nu+1}{2}) - \log\Gamma(\tfrac{\nu}{2})
    - \tfrac12\log(\nu\pi) - \log\sigma - \tfrac{\nu+1}{2}\log(1 + r_i^2/(\nu\sigma^2))
    - \log R_i`.
``error_bars``
    Gaussian with each point's own error bar: sᵢ = λ (Rᵢ⁺ − Rᵢ⁻)/2 is taken as the standard
    deviation of Rᵢ [µm] (half the width of the bar; whether the bars of a source are
    standard deviations or standard errors is not known, hence the optional common
    inflation factor λ: ``inflation = "sampled"``, parameter ``inflation``, prior
    log-uniform on [0.1, 10]; default λ = 1 fixed).
    :math:`\ell_i = -\tfrac12\log 2\pi - \log s_i - \tfrac12 ((R(t_i)-R_i)/s_i)^2`.
    **Missing bars**: a point whose curve has no error bars, or whose bar has zero width
    (both ends equal the value: not digitised), gets the default Gaussian term with the
    sampled relative σ. If no point has a bar, this is refused (use the default).

Several observables (:mod:`spheroid.observables`): each observable of the data gets its
own scale, ``sigma`` for the radius and ``sigma_<observable>`` for the others (e.g.
``sigma_inhibited_fraction``), with the same prior, and its own residual: relative for
lengths as above, **absolute** for fractions and profile values,
:math:`r_i = y(t_i) - y_i` and :math:`\ell_i = \log p_\varepsilon(r_i/\sigma_g) -
\log\sigma_g` (a density of yᵢ in its own unit). Every replicate is one data point.

A failed or vanished simulation has zero likelihood (log-likelihood −inf).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.special import gammaln

from ..errors import ConfigError

__all__ = ["NOISE_MODELS", "NoiseModel", "NOISE_PARAMETER_PRIORS", "relative_residuals"]

#: noise model name -> meaning (the values of ``[inference] noise``)
NOISE_MODELS = {
    "gaussian": "Gaussian on the relative residual, sigma sampled",
    "laplace": "Laplace on the relative residual (maximum = the paper's ERR minimum), "
               "scale sigma sampled",
    "student_t": "Student t on the relative residual (robust to outliers), scale sigma "
                 "sampled, nu fixed (default 4) or sampled",
    "error_bars": "Gaussian with each point's own error bar (half-width x inflation); "
                  "points without bars use a sampled relative sigma",
}

#: default priors of the noise parameters: name -> (low, high) of a log-uniform prior
NOISE_PARAMETER_PRIORS = {"sigma": (1e-3, 1.0), "nu": (1.0, 100.0),
                          "inflation": (0.1, 10.0)}

_LOG_2PI = math.log(2.0 * math.pi)


def relative_residuals(R_model, R_data) -> np.ndarray:
    r"""rᵢ = (R(tᵢ) − Rᵢ)/Rᵢ (dimensionless)."""
    m = np.asarray(R_model, dtype=float)
    d = np.asarray(R_data, dtype=float)
    return (m - d) / d


@dataclass(frozen=True)
class NoiseModel:
    """A noise model on given data (see the module docstring for the formulas).

    Parameters
    ----------
    kind : str
        One of :data:`NOISE_MODELS`.
    R_data : array
        Measured radii Rᵢ [µm] of all curves, concatenated.
    half_width : array or None
        Half-widths (Rᵢ⁺ − Rᵢ⁻)/2 of the error bars [µm], NaN or 0 where a point has none
        (``error_bars`` only).
    observables : array of str or None
        The observable of each point (default: all ``"radius"``); one scale per
        observable.
    relative : array of bool or None
        Per point: relative (True, default) or absolute residual.
    nu : float or "sampled"
        Degrees of freedom of ``student_t``.
    inflation : float or "sampled"
        Common factor λ of the error bars (``error_bars``).
    """

    kind: str
    R_data: np.ndarray
    half_width: np.ndarray | None = None
    nu: float | str = 4.0
    inflation: float | str = 1.0
    observables: np.ndarray | None = None
    relative: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.kind not in NOISE_MODELS:
            raise ConfigError(f"[inference] noise must be one of {', '.join(NOISE_MODELS)}, "
                              f"got {self.kind!r}")
        object.__setattr__(self, "R_data", np.asarray(self.R_data, dtype=float))
        n = self.R_data.shape
        obs = (np.full(n, "radius") if self.observables is None
               else np.asarray(self.observables, dtype=str))
        rel = (np.ones(n, dtype=bool) if self.relative is None
               else np.asarray(self.relative, dtype=bool))
        if obs.shape != n or rel.shape != n:
            raise ValueError("observables and relative must have the shape of R_data")
        object.__setattr__(self, "observables", obs)
        object.__setattr__(self, "relative", rel)
        for key, val in (("nu", self.nu), ("inflation", self.inflation)):
            if isinstance(val, str):
                if val != "sampled":
                    raise ConfigError(f"[inference] {key} must be a positive number or "
                                      f"\"sampled\", got {val!r}")
            elif isinstance(val, bool) or not (isinstance(val, (int, float)) and val > 0):
                raise ConfigError(f"[inference] {key} must be a positive number or "
                                  f"\"sampled\", got {val!r}")
        if self.kind == "error_bars":
            hw = (np.full(self.R_data.shape, np.nan) if self.half_width is None
                  else np.asarray(self.half_width, dtype=float))
            if hw.shape != self.R_data.shape:
                raise ValueError("half_width must have the shape of R_data")
            object.__setattr__(self, "half_width", hw)
            if not self.has_bar.any():
                raise ConfigError("[inference] noise = \"error_bars\": none of the data "
                                  "points has an error bar; use noise = \"gaussian\"")

    @property
    def has_bar(self) -> np.ndarray:
        """Points with a usable error bar (finite, > 0 width); ``error_bars`` only."""
        if self.half_width is None:
            return np.zeros(self.R_data.shape, dtype=bool)
        hw = self.half_width
        return np.isfinite(hw) & (hw > 1e-12 * self.R_data)

    @property
    def groups(self) -> list[str]:
        """The observables of the data, in order of first appearance."""
        return list(dict.fromkeys(self.observables.tolist()))

    @staticmethod
    def scale_name(observable: str) -> str:
        """Name of the noise scale of ``observable``: ``sigma`` for the radius, else
        ``sigma_<observable>``."""
        return "sigma" if observable == "radius" else f"sigma_{observable}"

    @property
    def parameter_names(self) -> list[str]:
        """Sampled noise parameters, in the order they follow the model parameters."""
        if self.kind == "error_bars":
            bar = self.has_bar
            names = [self.scale_name(g) for g in self.groups
                     if not bar[self.observables == g].all()]
            return names + (["inflation"] if self.inflation == "sampled" else [])
        names = [self.scale_name(g) for g in self.groups]
        if self.kind == "student_t" and self.nu == "sampled":
            names.append("nu")
        return names

    def _scales(self, p: dict[str, float]) -> np.ndarray:
        """σ of each point (NaN where its observable has no scale parameter)."""
        out = np.full(self.R_data.shape, np.nan)
        for g in self.groups:
            name = self.scale_name(g)
            if name in p:
                out[self.observables == g] = p[name]
        return out

    def pointwise(self, R_model, theta: Sequence[float]) -> np.ndarray:
        """Pointwise log-likelihood ℓᵢ [log(1/unit of yᵢ)] at simulated values
        ``R_model``.

        ``theta`` holds the values of :attr:`parameter_names`. Non-finite simulated
        values give −inf.
        """
        Rm = np.asarray(R_model, dtype=float)
        Rd = self.R_data
        p = dict(zip(self.parameter_names, (float(v) for v in theta), strict=True))
        out = np.full(Rd.shape, -np.inf)
        ok = np.isfinite(Rm)
        rel = self.relative
        den = np.where(rel, Rd, 1.0)
        r = np.where(ok, (Rm - Rd) / den, 0.0)
        logJ = np.where(rel, np.log(den), 0.0)   # the relative residual's Jacobian
        sig = self._scales(p)
        with np.errstate(invalid="ignore"):
            z = r / sig
            log_sig = np.log(sig)
        if self.kind == "error_bars":
            lam = p.get("inflation", self.inflation)
            bar = self.has_bar
            s = np.where(bar, lam * np.nan_to_num(self.half_width, nan=1.0), 1.0)
            ll = -0.5 * _LOG_2PI - np.log(s) - 0.5 * ((Rm - Rd) / s) ** 2
            if not bar.all():
                ll_rel = -0.5 * _LOG_2PI - log_sig - 0.5 * z ** 2 - logJ
                ll = np.where(bar, ll, ll_rel)
        else:
            if self.kind == "gaussian":
                ll = -0.5 * _LOG_2PI - log_sig - 0.5 * z ** 2
            elif self.kind == "laplace":
                ll = -math.log(2.0) - log_sig - np.abs(z)
            else:
                nu = float(p.get("nu", self.nu))
                ll = (gammaln(0.5 * (nu + 1)) - gammaln(0.5 * nu) - 0.5 * math.log(nu * math.pi)
                      - log_sig - 0.5 * (nu + 1) * np.log1p(z ** 2 / nu))
            ll = ll - logJ
        out[ok] = ll[ok]
        return out

    def loglike(self, R_model, theta: Sequence[float]) -> float:
        """Σᵢ ℓᵢ; −inf for a failed simulation (``R_model`` None or not finite)."""
        if R_model is None:
            return -math.inf
        v = float(np.sum(self.pointwise(R_model, theta)))
        return v if math.isfinite(v) else -math.inf

    def replicate(self, R_model, theta: Sequence[float], rng: np.random.Generator
                  ) -> np.ndarray:
        """A draw of replicated data: yᵢ(model) + yᵢ σ εᵢ (relative), + σ εᵢ (absolute),
        or + sᵢ εᵢ (error bars)."""
        Rm = np.asarray(R_model, dtype=float)
        Rd = self.R_data
        p = dict(zip(self.parameter_names, (float(v) for v in theta), strict=True))
        n = Rd.shape
        scale = np.nan_to_num(self._scales(p), nan=0.0) * np.where(self.relative, Rd, 1.0)
        if self.kind == "error_bars":
            lam = p.get("inflation", self.inflation)
            bar = self.has_bar
            s = np.where(bar, lam * np.nan_to_num(self.half_width, nan=0.0), scale)
            return Rm + s * rng.standard_normal(n)
        if self.kind == "gaussian":
            eps = rng.standard_normal(n)
        elif self.kind == "laplace":
            eps = rng.laplace(0.0, 1.0, n)
        else:
            eps = rng.standard_t(float(p.get("nu", self.nu)), n)
        return Rm + scale * eps


def half_widths(curves) -> np.ndarray:
    """(Rᵢ⁺ − Rᵢ⁻)/2 of all points of ``curves`` concatenated, NaN where a curve has no
    error bars [µm]."""
    out = []
    for c in curves:
        if c.has_error_bars:
            out.append(0.5 * (np.asarray(c.R_upper) - np.asarray(c.R_lower)))
        else:
            out.append(np.full(c.n, np.nan))
    return np.concatenate(out) if out else np.zeros(0)
