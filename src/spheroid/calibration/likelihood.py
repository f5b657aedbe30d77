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

Several observables (:mod:`spheroid.model.observables`): each observable of the data gets its
own scale, ``sigma`` for the radius and ``sigma_<observable>`` for the others (e.g.
``sigma_inhibited_fraction``), with the same prior, and its own residual: relative for
lengths as above, **absolute** for fractions and profile values,
:math:`r_i = y(t_i) - y_i` and :math:`\ell_i = \log p_\varepsilon(r_i/\sigma_g) -
\log\sigma_g` (a density of yᵢ in its own unit). Every replicate is one data point.

Bounded noise for fractions (``[inference] noise_by_observable``, per observable, e.g.
``{ inhibited_fraction = "beta", necrotic_fraction = "beta" }``; the others keep
``noise``). A fraction lies in [0, 1]; the Gaussian above puts mass outside it, and its
spread does not shrink near 0 and 1, where the measured fractions pile up. With the model
fraction μᵢ = y(tᵢ) (clipped to [1e-9, 1 − 1e-9]):

``beta``
    yᵢ ~ Beta(μᵢκ, (1 − μᵢ)κ): mean μᵢ, variance μᵢ(1 − μᵢ)/(1 + κ), precision κ
    sampled (parameter ``kappa_<observable>``, prior log-uniform on [1, 1e4]).
    :math:`\ell_i = (\mu_i\kappa-1)\log y_i + ((1-\mu_i)\kappa-1)\log(1-y_i)
    - \log B(\mu_i\kappa, (1-\mu_i)\kappa)`.
``logit_normal``
    logit yᵢ ~ N(logit μᵢ, s²) (μᵢ is the median), s sampled (parameter
    ``s_logit_<observable>``, prior log-uniform on [1e-3, 10]).
    :math:`\ell_i = -\tfrac12\log 2\pi - \log s - \tfrac12 z_i^2 - \log(y_i(1-y_i))`,
    :math:`z_i = (\operatorname{logit} y_i - \operatorname{logit}\mu_i)/s`.

Both densities are 0 or infinite at exactly 0 and 1, where real data have values (no
necrotic core seen: η = 0). Measured values within the detection floor ``floor``
(``[inference] fraction_floor``, default 0.01) of a bound are therefore **censored**: they
contribute the probability of the band, :math:`\log P(y \le f)` or :math:`\log P(y
\ge 1-f)` (the Beta or normal CDF), not a density. The likelihood is then a density for
the values inside and a probability for those at the bounds; compare it (LOO, evidence)
only with runs using the same bounded model and floor.

The default stays ``gaussian`` (absolute residual) for fractions: it is what the
profiled objective of ``spheroid fit`` maximises, so the fit and the posterior agree, and
its LOO values compare with earlier runs. ``beta`` is the recommended bounded choice: its
mean is the model fraction, as the Gaussian's is, and its spread narrows towards the
bounds as the data do.

A failed or vanished simulation has zero likelihood (log-likelihood −inf).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.special import betainc, betaln, expit, gammaln, log_ndtr, logit

from ..core.errors import ConfigError

__all__ = ["NOISE_MODELS", "BOUNDED_NOISE_MODELS", "NoiseModel", "NOISE_PARAMETER_PRIORS",
           "noise_parameter_bounds", "relative_residuals"]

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

#: bounded noise models of a fraction (``[inference] noise_by_observable``) -> meaning
BOUNDED_NOISE_MODELS = {
    "beta": "Beta with mean = the model fraction and precision kappa_<observable> "
            "sampled; values within the floor of 0 or 1 censored",
    "logit_normal": "normal on logit(fraction) around logit(model fraction), scale "
                    "s_logit_<observable> sampled; values within the floor of 0 or 1 "
                    "censored",
}
_BOUNDED_PARAMETER = {"beta": "kappa", "logit_normal": "s_logit"}

#: default priors of the noise parameters: name -> (low, high) of a log-uniform prior
NOISE_PARAMETER_PRIORS = {"sigma": (1e-3, 1.0), "nu": (1.0, 100.0),
                          "inflation": (0.1, 10.0), "kappa": (1.0, 1e4),
                          "s_logit": (1e-3, 10.0)}

#: the model fraction is clipped to [_MU_CLIP, 1 - _MU_CLIP] in the bounded models
_MU_CLIP = 1e-9


def noise_parameter_bounds(name: str) -> tuple[float, float]:
    """(low, high) of the default log-uniform prior of the noise parameter ``name``: the
    entry of :data:`NOISE_PARAMETER_PRIORS`, ``sigma_<observable>`` as ``sigma``,
    ``kappa_<observable>`` as ``kappa``, ``s_logit_<observable>`` as ``s_logit``."""
    if name in NOISE_PARAMETER_PRIORS:
        return NOISE_PARAMETER_PRIORS[name]
    for prefix in ("s_logit", "kappa", "sigma"):
        if name.startswith(prefix + "_"):
            return NOISE_PARAMETER_PRIORS[prefix]
    raise KeyError(name)


def bounded_loglike(kind: str, y, mu, scale: float, floor: float) -> np.ndarray:
    r"""Pointwise log-likelihood of fractions ``y`` in [0, 1] given model fractions ``mu``
    under the bounded noise model ``kind`` (:data:`BOUNDED_NOISE_MODELS`) with precision
    κ (``beta``) or logit scale s (``logit_normal``) ``scale``; values within ``floor``
    of 0 or 1 give log P(y ≤ floor) or log P(y ≥ 1 − floor). Non-finite ``mu``: −inf."""
    y = np.asarray(y, dtype=float)
    mu_raw = np.asarray(mu, dtype=float)
    ok = np.isfinite(mu_raw)
    mu = np.clip(np.where(ok, mu_raw, 0.5), _MU_CLIP, 1.0 - _MU_CLIP)
    low, high = y <= floor, y >= 1.0 - floor
    inside = ~(low | high)
    yi = np.clip(y, floor, 1.0 - floor)      # finite logs everywhere; used inside only
    with np.errstate(divide="ignore"):
        if kind == "beta":
            a, b = mu * scale, (1.0 - mu) * scale
            dens = (a - 1.0) * np.log(yi) + (b - 1.0) * np.log1p(-yi) - betaln(a, b)
            p_low = np.log(betainc(a, b, floor))
            p_high = np.log(betainc(b, a, floor))      # P(y >= 1 - f) = I_f(b, a)
        elif kind == "logit_normal":
            m = logit(mu)
            z = (logit(yi) - m) / scale
            dens = -0.5 * _LOG_2PI - math.log(scale) - 0.5 * z ** 2 \
                - np.log(yi) - np.log1p(-yi)
            p_low = log_ndtr((logit(floor) - m) / scale)
            p_high = log_ndtr((m - logit(1.0 - floor)) / scale)
        else:
            raise ConfigError(f"bounded noise must be one of "
                              f"{', '.join(BOUNDED_NOISE_MODELS)}, got {kind!r}")
    out = np.where(inside, dens, np.where(low, p_low, p_high))
    return np.where(ok, out, -np.inf)


def bounded_draw(kind: str, mu, scale: float, floor: float,
                 rng: np.random.Generator) -> np.ndarray:
    """Replicated fractions under :func:`bounded_loglike`'s model; draws within ``floor``
    of a bound are reported at the bound (0 or 1), as censored data are."""
    mu = np.clip(np.asarray(mu, dtype=float), _MU_CLIP, 1.0 - _MU_CLIP)
    if kind == "beta":
        y = rng.beta(mu * scale, (1.0 - mu) * scale)
    else:
        y = expit(logit(mu) + scale * rng.standard_normal(mu.shape))
    return np.where(y <= floor, 0.0, np.where(y >= 1.0 - floor, 1.0, y))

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
    bounded : dict or None
        Observable → bounded noise model (:data:`BOUNDED_NOISE_MODELS`) for fractions;
        those observables get ``kappa_<observable>`` or ``s_logit_<observable>`` instead of
        ``sigma_<observable>``.
    floor : float
        Detection floor of the bounded models (values within it of 0 or 1 are censored).
    """

    kind: str
    R_data: np.ndarray
    half_width: np.ndarray | None = None
    nu: float | str = 4.0
    inflation: float | str = 1.0
    observables: np.ndarray | None = None
    relative: np.ndarray | None = None
    bounded: dict[str, str] | None = None
    floor: float = 0.01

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
        bounded = dict(self.bounded or {})
        for g, kind in bounded.items():
            if kind not in BOUNDED_NOISE_MODELS:
                raise ConfigError(f"[inference] noise_by_observable: {g} = {kind!r}; "
                                  f"allowed: {', '.join(BOUNDED_NOISE_MODELS)}")
            m = obs == g
            if not m.any():
                raise ConfigError(f"[inference] noise_by_observable: no curve measures "
                                  f"{g!r}; observables of the data: "
                                  f"{', '.join(dict.fromkeys(obs.tolist()))}")
            if rel[m].any() or (self.R_data[m] < 0).any() or (self.R_data[m] > 1).any():
                raise ConfigError(f"[inference] noise_by_observable: {g} = {kind!r} needs a "
                                  "fraction (values in [0, 1], absolute residual); "
                                  f"{g!r} is not one")
        object.__setattr__(self, "bounded", bounded)
        if isinstance(self.floor, bool) or not isinstance(self.floor, (int, float)) \
                or not 0.0 < self.floor < 0.5:
            raise ConfigError(f"[inference] fraction_floor must be a number in (0, 0.5), "
                              f"got {self.floor!r}")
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

    def scale_name(self, observable: str) -> str:
        """Name of the noise scale of ``observable``: ``sigma`` for the radius, else
        ``sigma_<observable>``; ``kappa_<observable>`` or ``s_logit_<observable>`` for a
        bounded one."""
        if observable in (self.bounded or {}):
            return f"{_BOUNDED_PARAMETER[self.bounded[observable]]}_{observable}"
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
        """σ of each point (NaN where its observable has no scale parameter or a bounded
        noise model)."""
        out = np.full(self.R_data.shape, np.nan)
        for g in self.groups:
            if g in self.bounded:
                continue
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
        for g, kind in self.bounded.items():
            m = self.observables == g
            out[m] = bounded_loglike(kind, Rd[m], Rm[m], p[self.scale_name(g)], self.floor)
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
        out = Rm + scale * eps
        for g, kind in self.bounded.items():
            m = self.observables == g
            out[m] = bounded_draw(kind, Rm[m], p[self.scale_name(g)], self.floor, rng)
        return out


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
