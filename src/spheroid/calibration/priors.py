r"""Priors of the sampled parameters, from the fit configuration's bounds.

Every free parameter of ``[stage.parameters]`` gets, by default, a prior **uniform on its
stated scale** between its bounds: log-uniform (density ∝ 1/θ on [low, high]) where
``scale = "log"`` (the default of a fit configuration), uniform where
``scale = "linear"``. The sampler works in the same coordinates as the optimiser,
u = log₁₀θ or u = θ, so the default prior is flat in u. The noise parameters (``sigma``,
``nu``, ``inflation``; see :mod:`.likelihood`) are log-uniform on
:data:`~.likelihood.NOISE_PARAMETER_PRIORS` and sampled in log₁₀.

A parameter's prior is replaced in the TOML::

    [inference.priors]
    k = { dist = "normal", mu = 2.5, sigma = 0.5 }          # on k itself
    eta = { dist = "lognormal", median = 0.8, sigma = 0.3 }  # ln(eta) ~ N(ln 0.8, 0.3^2)
    L = { dist = "uniform", low = 30.0, high = 120.0 }       # uniform on L (linear)
    sigma = { dist = "loguniform", low = 0.005, high = 0.3 }

Every prior is truncated to its support: the ``low``/``high`` of the override if given,
else the bounds of ``[stage.parameters]`` (or the noise default); the truncation is
normalised, so every prior integrates to one. Densities are converted to the sampling
coordinate with the Jacobian |dθ/du| = θ ln 10 where u = log₁₀θ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import stats

from ..core.errors import ConfigError

__all__ = ["PRIOR_DISTRIBUTIONS", "Prior", "model_prior", "noise_prior"]

#: ``dist`` of an ``[inference.priors]`` entry -> (its keys, meaning)
PRIOR_DISTRIBUTIONS: dict[str, tuple[tuple[str, ...], str]] = {
    "uniform": (("low", "high"), "uniform on the value between low and high"),
    "loguniform": (("low", "high"), "uniform on log(value) between low and high"),
    "normal": (("mu", "sigma", "low", "high"),
               "normal on the value, mean mu, standard deviation sigma, truncated to the "
               "bounds"),
    "lognormal": (("median", "sigma", "low", "high"),
                  "ln(value) normal with mean ln(median), standard deviation sigma, "
                  "truncated to the bounds"),
}
_LN10 = math.log(10.0)


@dataclass(frozen=True)
class Prior:
    """The prior of one sampled parameter.

    Parameters
    ----------
    name : str
    dist : str
        ``"scale"`` (the default: flat in the sampling coordinate) or one of
        :data:`PRIOR_DISTRIBUTIONS`.
    low, high : float
        Support [low, high] of the value θ.
    log : bool
        Sampling coordinate u = log₁₀θ (else u = θ).
    args : dict
        ``mu``/``sigma`` (normal) or ``median``/``sigma`` (lognormal).
    """

    name: str
    dist: str
    low: float
    high: float
    log: bool
    args: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high)
                and self.low < self.high):
            raise ConfigError(f"prior of {self.name!r}: needs finite low < high, got "
                              f"[{self.low}, {self.high}]")
        if (self.log or self.dist in ("loguniform", "lognormal")) and self.low <= 0:
            raise ConfigError(f"prior of {self.name!r}: a log scale or a {self.dist} prior "
                              f"needs low > 0, got {self.low}")
        for key in ("sigma",):
            if key in self.args and not self.args[key] > 0:
                raise ConfigError(f"prior of {self.name!r}: sigma must be > 0")
        if self.dist == "lognormal" and not self.args.get("median", 0) > 0:
            raise ConfigError(f"prior of {self.name!r}: lognormal median must be > 0")

    # coordinates
    def to_u(self, value):
        v = np.asarray(value, dtype=float)
        return np.log10(v) if self.log else v

    def from_u(self, u):
        u = np.asarray(u, dtype=float)
        return 10.0 ** u if self.log else u

    @property
    def u_bounds(self) -> tuple[float, float]:
        return float(self.to_u(self.low)), float(self.to_u(self.high))

    def _trunc(self):
        """(scipy distribution of ln θ or θ, lower, upper) of normal/lognormal."""
        s = self.args["sigma"]
        if self.dist == "normal":
            mu = self.args["mu"]
            a, b = (self.low - mu) / s, (self.high - mu) / s
            return stats.truncnorm(a, b, loc=mu, scale=s)
        mu = math.log(self.args["median"])
        a, b = (math.log(self.low) - mu) / s, (math.log(self.high) - mu) / s
        return stats.truncnorm(a, b, loc=mu, scale=s)

    def logpdf_value(self, value: float) -> float:
        """log p(θ) of the value (density in 1/[unit of θ])."""
        v = float(value)
        if not (self.low <= v <= self.high):
            return -math.inf
        if self.dist == "scale":
            if self.log:
                return -math.log(v) - math.log(math.log(self.high / self.low))
            return -math.log(self.high - self.low)
        if self.dist == "uniform":
            return -math.log(self.high - self.low)
        if self.dist == "loguniform":
            return -math.log(v) - math.log(math.log(self.high / self.low))
        if self.dist == "normal":
            return float(self._trunc().logpdf(v))
        return float(self._trunc().logpdf(math.log(v))) - math.log(v)

    def logpdf(self, u: float) -> float:
        """log p(u) in the sampling coordinate (−inf outside the support)."""
        u = float(u)
        lo, hi = self.u_bounds
        if not (lo <= u <= hi):
            return -math.inf
        if self.dist == "scale":
            return -math.log(hi - lo)
        v = float(self.from_u(u))
        lp = self.logpdf_value(v)
        return lp + math.log(v * _LN10) if self.log else lp

    def sample_u(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` draws from the prior, in the sampling coordinate."""
        lo, hi = self.u_bounds
        if self.dist == "scale":
            return rng.uniform(lo, hi, n)
        if self.dist == "uniform":
            return self.to_u(rng.uniform(self.low, self.high, n))
        if self.dist == "loguniform":
            return self.to_u(np.exp(rng.uniform(math.log(self.low), math.log(self.high), n)))
        draws = self._trunc().rvs(size=n, random_state=rng)
        return self.to_u(draws if self.dist == "normal" else np.exp(draws))

    def ppf_u(self, q):
        """The sampling coordinate u at prior quantile ``q`` in [0, 1] (the inverse CDF;
        the prior transform of nested sampling: uniform ``q`` gives prior draws)."""
        q = np.asarray(q, dtype=float)
        lo, hi = self.u_bounds
        if self.dist == "scale":
            return lo + q * (hi - lo)
        if self.dist == "uniform":
            return self.to_u(self.low + q * (self.high - self.low))
        if self.dist == "loguniform":
            return self.to_u(np.exp(math.log(self.low) + q * math.log(self.high / self.low)))
        x = self._trunc().ppf(q)
        return self.to_u(x if self.dist == "normal" else np.exp(x))

    def describe(self) -> str:
        if self.dist == "scale":
            kind = "log-uniform" if self.log else "uniform"
            return f"{kind} on [{self.low:g}, {self.high:g}]"
        extra = ", ".join(f"{k} = {v:g}" for k, v in self.args.items())
        return f"{self.dist} ({extra}) on [{self.low:g}, {self.high:g}]"

    def to_dict(self) -> dict[str, Any]:
        return {"dist": "log-uniform" if (self.dist == "scale" and self.log) else
                ("uniform" if self.dist == "scale" else self.dist),
                "low": self.low, "high": self.high, **self.args,
                "sampled_in": "log10" if self.log else "linear"}


def _override(name: str, low: float, high: float, log: bool, table: Any) -> Prior:
    where = f"[inference.priors] {name}"
    if not isinstance(table, dict) or "dist" not in table:
        raise ConfigError(f"{where} must be a table with 'dist' = one of "
                          f"{', '.join(PRIOR_DISTRIBUTIONS)}, got {table!r}")
    dist = table["dist"]
    if dist not in PRIOR_DISTRIBUTIONS:
        raise ConfigError(f"{where}: dist must be one of {', '.join(PRIOR_DISTRIBUTIONS)}, "
                          f"got {dist!r}")
    keys, _ = PRIOR_DISTRIBUTIONS[dist]
    for k in table:
        if k != "dist" and k not in keys:
            raise ConfigError(f"{where}: key {k!r} is not allowed for dist = {dist!r}; "
                              f"allowed: {', '.join(keys)}")
    vals: dict[str, float] = {}
    for k, v in table.items():
        if k == "dist":
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ConfigError(f"{where}: {k} must be a number, got {v!r}")
        vals[k] = float(v)
    need = [k for k in keys if k not in ("low", "high") or dist in ("uniform", "loguniform")]
    missing = [k for k in need if k not in vals]
    if missing:
        raise ConfigError(f"{where}: dist = {dist!r} needs {', '.join(missing)}")
    lo, hi = vals.pop("low", low), vals.pop("high", high)
    return Prior(name, dist, lo, hi, log, vals)


def model_prior(free, overrides: dict[str, Any]) -> Prior:
    """Prior of a :class:`~spheroid.calibration.problem.FreeParameter` (default: uniform on
    its scale between its bounds) or its ``[inference.priors]`` override."""
    log = free.scale == "log"
    if free.name in overrides:
        return _override(free.name, free.low, free.high, log, overrides[free.name])
    return Prior(free.name, "scale", free.low, free.high, log)


def noise_prior(name: str, overrides: dict[str, Any]) -> Prior:
    """Prior of a noise parameter (default log-uniform on
    :data:`~.likelihood.NOISE_PARAMETER_PRIORS`)."""
    from .likelihood import noise_parameter_bounds

    # the scale of another observable (sigma_<observable>) has the prior of sigma
    low, high = noise_parameter_bounds(name)
    if name in overrides:
        return _override(name, low, high, True, overrides[name])
    return Prior(name, "scale", low, high, True)
