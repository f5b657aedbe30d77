r"""Observables: what a measurement sees of a simulated spheroid, declared once.

An :class:`Observable` turns a :class:`~spheroid.Solution` into the numbers a data set
holds at its measurement times: the outer radius R(t), the radius (or fraction of R) of
the inhibited region or of the necrotic core, or a profile value such as the nutrient
c(ξ) at a given ξ. Each declares its name, unit, a description, and the
*observation-model parameters* it adds (e.g. the nutrient threshold below which cells
are inhibited), each declared with default, bounds, unit and scale like a growth-law
parameter (:class:`~spheroid.model.growth.LawParameter`). A fit or inference curve names its
observable with ``observable = "NAME"``; its parameters are fitted, fixed or left at
their defaults like any other parameter.

Built-in observables
--------------------
=========================== ====== ==========================================================
name                        unit   value at a data time
=========================== ====== ==========================================================
``radius`` (default)        µm     outer radius R(t)
``inhibited_radius``        µm     R_i = ξ_i R: outer edge of the region with c < c_i
``inhibited_fraction``      1      φ = R_i/R
``necrotic_radius``         µm     R_n = ξ_n R: outer edge of the region with c < c_n
``necrotic_fraction``       1      η = R_n/R
``inhibited_radius_gamma``  µm     outer edge of the region where γ ≤ 0 (no net growth)
``inhibited_fraction_gamma`` 1     its fraction of R
``c_at_xi``                 1      nutrient c at ξ = ``xi``
``gamma_at_xi``             1/day  volumetric growth rate γ at ξ = ``xi``
``sigma_rr_at_xi``          μ      radial stress σ_rr at ξ = ``xi`` (units of μ)
``J_e_at_xi``               1      elastic volume ratio J_e at ξ = ``xi``
=========================== ====== ==========================================================

Which inhibition criterion
--------------------------
Two criteria are offered for the inhibited region. **Nutrient thresholds** (``c_i`` for
inhibition, ``c_n`` < ``c_i`` for death; observables without the ``_gamma`` suffix) are
the observation model of the data's source (Browning et al. 2021, a Greenspan-type model
in which cells arrest below one oxygen level and die below a lower one), and they are
what a FUCCI G1-arrest marker reports: a cell state set by the local nutrient, not the
net volume change of the tissue. They are the defaults and the choice consistent with
the structure data. **γ ≤ 0** (``inhibited_*_gamma``) uses the model's own growth rate:
the tissue that does not grow on balance. For the paper's law (Olaranont et al.) this
adds no parameter, but the paper never identifies γ ≤ 0 with cell-cycle arrest (its law
is a net volumetric rate, in which proliferation and loss are not separated), and with
free growth its γ stays positive wherever c > 0 unless the stresses exceed ½kc², so the
γ-criterion typically predicts no inhibited region at all. The nutrient thresholds are
the paper-consistent reading too, in the sense that the paper's model states the nutrient
profile but no proliferation criterion: the thresholds add one explicitly.

Interpolation and accuracy
--------------------------
All observables read the solver's saved fields on the uniform grid ξ_j = j/N. A
threshold radius is the outermost ξ where the field is at or below the threshold, found
as the root of the quadratic interpolant through the three nodes around the crossing; a
profile value is the quadratic interpolant at ``xi``. Quadratic interpolation of a
smooth field has an error O(h³), h = 1/N, below the solver's O(h²) spatial error, so the
observables converge at the solver's second order in N: verified by the observed order
of a refinement series (N = 20…160, ``tests/test_observables.py``) and against the
closed-form steady nutrient profile of a non-growing sphere, ``c = sinh(ξR/ℓ)/(ξ
sinh(R/ℓ))`` with ℓ = √(D/γ_c), whose threshold radii solve a scalar equation to machine
precision. At times between saved times the value is interpolated linearly in t (the
fitting code always saves the data times, so this is not used there). A crossing exists
only where the field crosses the threshold: c ≥ c_i everywhere gives R_i = 0, c < c_i
everywhere gives R_i = R. Where the field is not monotone, the outermost crossing is
reported (the outer edge of the region, which is what a confocal section measures).

Plug-ins
--------
Register your own with :func:`register_observable`, through the entry-point group
``spheroid.observables`` of an installed package, or name it in a configuration as
``"package.module:NAME"`` (imported by the same resolver as growth laws; NAME is an
:class:`Observable` or a function returning one).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.errors import ParameterError
from ..core.plugins import Registry
from .growth.base import LawParameter

__all__ = ["Observable", "ObservationParameter", "register_observable", "get_observable",
           "observables", "ENTRY_POINT_GROUP", "threshold_radius", "profile_value",
           "check_thresholds", "RESIDUALS"]

#: entry-point group through which an installed package registers observables
ENTRY_POINT_GROUP = "spheroid.observables"

#: how a residual of an observable is measured: relative to the data value (lengths,
#: whose error grows with the size) or absolute (fractions, profile values)
RESIDUALS = ("relative", "absolute")

#: an observation-model parameter is declared exactly like a growth-law parameter
ObservationParameter = LawParameter


@dataclass(frozen=True)
class Observable:
    """A measurable quantity of a simulated spheroid.

    Parameters
    ----------
    name : str
        Registry key (``observable = "NAME"`` in configurations).
    unit : str
        Unit of the value (``"um"``, ``"1"``, ``"1/day"``, ``"mu"``).
    description : str
        What is measured.
    compute : callable
        ``compute(solution, params) -> ndarray (n_saved,)``: the value at every saved
        time of ``solution`` (NaN where the state is not finite). :meth:`evaluate`
        interpolates it to the requested times.
    parameters : tuple of ObservationParameter
        The observation-model parameters it adds (name, unit, meaning, default, bounds,
        scale), read from the ``params`` mapping of :meth:`evaluate`.
    residual : {"relative", "absolute"}
        Default residual of the value (relative for lengths, absolute for fractions and
        profile values): the noise model and the fit objective use it.
    bounds : tuple of float
        Range of a valid measured value (e.g. (0, 1) for a fraction); the readers refuse
        data outside it.
    fields : tuple of str
        Saved fields the observable reads (documentation, and the check that the
        solution has them).
    """

    name: str
    unit: str
    description: str
    compute: Callable[[Any, Mapping[str, float]], np.ndarray]
    parameters: tuple[ObservationParameter, ...] = ()
    residual: str = "absolute"
    bounds: tuple[float, float] = (-math.inf, math.inf)
    fields: tuple[str, ...] = ()
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError(f"an observable needs a non-empty name, got {self.name!r}")
        if self.residual not in RESIDUALS:
            raise ParameterError(f"observable {self.name!r}: residual {self.residual!r} is "
                                 f"unknown; allowed: {', '.join(RESIDUALS)}")

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def defaults(self) -> dict[str, float]:
        return {p.name: p.default for p in self.parameters}

    def resolve(self, params: Mapping[str, Any] | None = None) -> dict[str, float]:
        """The observation parameters from ``params`` (defaults for the omitted ones),
        each checked against its bounds; other keys of ``params`` are ignored, except
        that c_n < c_i is enforced whenever ``params`` holds both thresholds."""
        params = params or {}
        out = {}
        for p in self.parameters:
            v = params.get(p.name, p.default)
            lo, hi = p.bounds
            if isinstance(v, bool) or not isinstance(v, (int, float)) \
                    or not math.isfinite(v) or not lo <= v <= hi:
                raise ParameterError(f"observable {self.name!r}: parameter {p.name!r} = "
                                     f"{v!r} is not allowed; it must be a number in "
                                     f"[{lo:g}, {hi:g}] ({p.unit}; {p.meaning})")
            out[p.name] = float(v)
        both = {k: params[k] for k in ("c_i", "c_n") if k in params}
        check_thresholds({**both, **out})
        return out

    def evaluate(self, solution, times, params: Mapping[str, float] | None = None
                 ) -> np.ndarray:
        """The observable at ``times`` [day on the solution's axis].

        Values at the saved times of ``solution`` are exact (up to the spatial
        interpolation); between saved times they are interpolated linearly in t; at a
        load switch saved twice the state after the switch (T⁺) is used. Times after the
        end of the run give NaN.
        """
        p = self.resolve(params)
        times = np.asarray(times, dtype=float)
        missing = [f for f in self.fields if f not in solution.fields]
        if missing:
            raise ParameterError(f"observable {self.name!r} needs the saved field(s) "
                                 f"{missing}, which the solution does not have")
        t = np.asarray(solution.t, dtype=float)
        vals = np.asarray(self.compute(solution, p), dtype=float)
        keep = np.ones(t.size, dtype=bool)
        if t.size > 1:  # a switch time saved twice: keep the T+ row (the later one)
            keep[:-1] = np.diff(t) > 0.0
        t, vals = t[keep], vals[keep]
        if t.size == 1:
            out = np.full(times.shape, vals[0])
        else:
            out = np.interp(times, t, vals)
        tol = 1e-9 * max(1.0, float(t[-1]))
        return np.where((times > t[-1] + tol) | (times < t[0] - tol), np.nan, out)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "unit": self.unit, "description": self.description,
                "residual": self.residual, "bounds": list(self.bounds),
                "parameters": [{"name": p.name, "unit": p.unit, "meaning": p.meaning,
                                "default": p.default, "bounds": list(p.bounds),
                                "scale": p.scale} for p in self.parameters]}


# ------------------------------------------------------------------ interpolation kernels
def _quadratic_nodes(f: np.ndarray, j: np.ndarray) -> tuple[np.ndarray, ...]:
    """Values (f_{j-1}, f_j, f_{j+1}) per row, with the even ghost f_{-1} = f_1 at the
    centre (all fields are even functions of ξ)."""
    rows = np.arange(f.shape[0])
    left = np.where(j >= 1, f[rows, np.maximum(j - 1, 0)], f[rows, 1])
    return left, f[rows, j], f[rows, j + 1]


def threshold_radius(xi: np.ndarray, f: np.ndarray, level: float) -> np.ndarray:
    r"""The outermost ξ where the field ``f`` is at or below ``level``, per row.

    ``f`` has shape (n_t, N+1) on the uniform grid ``xi``. Let j be the last node with
    f_j ≤ level (so f_{j+1} > level). The crossing in [ξ_j, ξ_{j+1}] is the root of the
    quadratic through the nodes j−1, j, j+1 (the even ghost f_{-1} = f_1 at the centre),
    :math:`f_j + s\,(f_{j+1}-f_{j-1})/2 + s^2 (f_{j+1}-2f_j+f_{j-1})/2 = level`,
    ξ* = ξ_j + s h, s ∈ [0, 1]: interpolation error O(h³), below the solver's O(h²), so
    that the observable converges at the solver's second order with a smooth error
    constant (linear interpolation is also O(h²) but its constant jumps with where the
    crossing falls in its cell, which spoils an observed-order test). Where the quadratic
    has no root in the cell (a kink), the linear crossing is used. No node at or below
    ``level``: 0; the last node at or below it: 1. Rows with non-finite values: NaN.
    """
    f = np.atleast_2d(np.asarray(f, dtype=float))
    xi = np.asarray(xi, dtype=float)
    n = xi.size
    h = xi[1] - xi[0]
    below = f <= level
    any_below = below.any(axis=1)
    j = n - 1 - np.argmax(below[:, ::-1], axis=1)   # last node at or below the level
    j_in = np.clip(j, 0, n - 2)
    fm, f0, f1 = _quadratic_nodes(f, j_in)
    with np.errstate(invalid="ignore", divide="ignore"):
        lin = np.clip(np.where(f1 > f0, (level - f0) / (f1 - f0), 0.0), 0.0, 1.0)
        a = 0.5 * (f1 - 2.0 * f0 + fm)
        b = 0.5 * (f1 - fm)
        c0 = f0 - level
        disc = np.sqrt(np.maximum(b * b - 4.0 * a * c0, 0.0))
        # the root near the linear one, in the cancellation-free form 2c/(-b -+ sqrt)
        q = -0.5 * (b + np.copysign(disc, b))
        r1 = np.where(q != 0.0, c0 / q, 0.0)
        r2 = np.where(a != 0.0, q / a, np.inf)
        s = np.where(np.abs(r1 - lin) <= np.abs(r2 - lin), r1, r2)
        ok = np.isfinite(s) & (s >= -1e-12) & (s <= 1.0 + 1e-12) & (b * b >= 4.0 * a * c0)
    s = np.clip(np.where(ok, s, lin), 0.0, 1.0)
    x = xi[j_in] + s * h
    x = np.where(j >= n - 1, 1.0, x)
    x = np.where(any_below, x, 0.0)
    return np.where(np.all(np.isfinite(f), axis=1), x, np.nan)


def profile_value(xi: np.ndarray, f: np.ndarray, at: float) -> np.ndarray:
    """The quadratic interpolant of ``f`` (n_t, N+1) at ξ = ``at`` through the nodes
    j−1, j, j+1 around it (even ghost at the centre; j ≤ N−1), per row: error O(h³)."""
    f = np.atleast_2d(np.asarray(f, dtype=float))
    xi = np.asarray(xi, dtype=float)
    h = xi[1] - xi[0]
    j = int(np.clip(np.rint(at / h), 0, xi.size - 2))
    s = (at - xi[j]) / h
    jj = np.full(f.shape[0], j)
    fm, f0, f1 = _quadratic_nodes(f, jj)
    return f0 + 0.5 * s * (f1 - fm) + 0.5 * s * s * (f1 - 2.0 * f0 + fm)


def check_thresholds(values: Mapping[str, float]) -> None:
    """Refuse c_n ≥ c_i (cells must be inhibited before they die) when both are given."""
    if "c_i" in values and "c_n" in values and not values["c_n"] < values["c_i"]:
        raise ParameterError(f"the necrotic threshold c_n = {values['c_n']:g} must be below "
                             f"the inhibition threshold c_i = {values['c_i']:g} (cells are "
                             "inhibited before they die)")


# ------------------------------------------------------------------ built-ins
_C_I = ObservationParameter("c_i", "1", "nutrient level (units of the rim value c_0) "
                            "below which cells are inhibited (stop proliferating)", 0.5,
                            (0.0, 1.0), "linear")
_C_N = ObservationParameter("c_n", "1", "nutrient level (units of c_0) below which cells "
                            "die (necrotic core); must be below c_i", 0.2, (0.0, 1.0),
                            "linear")
_XI = ObservationParameter("xi", "1", "position xi = r/R of the profile value", 0.0,
                           (0.0, 1.0), "linear")


def _rows(solution, name: str) -> np.ndarray:
    return np.asarray(solution.fields[name], dtype=float)


def _radius(solution, p) -> np.ndarray:
    return np.asarray(solution.R, dtype=float)


def _c_threshold(key: str, fraction: bool):
    def compute(solution, p):
        x = threshold_radius(solution.xi, _rows(solution, "c"), p[key])
        return x if fraction else x * np.asarray(solution.R, dtype=float)
    return compute


def _gamma_threshold(fraction: bool):
    def compute(solution, p):
        x = threshold_radius(solution.xi, _rows(solution, "gamma"), 0.0)
        return x if fraction else x * np.asarray(solution.R, dtype=float)
    return compute


def _profile(name: str):
    def compute(solution, p):
        return profile_value(solution.xi, _rows(solution, name), p["xi"])
    return compute


_OBSERVABLES = Registry("observable", Observable, ENTRY_POINT_GROUP)


def register_observable(obs: Observable, *, replace: bool = False) -> Observable:
    """Add ``obs`` to the registry (``replace=True`` to overwrite one of that name)."""
    return _OBSERVABLES.register(obs, replace=replace)


_BUILTINS = (
    Observable("radius", "um", "outer radius R(t) of the spheroid", _radius,
               residual="relative", bounds=(0.0, math.inf)),
    Observable("inhibited_radius", "um", "radius R_i of the inhibited region: outer edge "
               "of the region where the nutrient is below c_i", _c_threshold("c_i", False),
               (_C_I,), residual="relative", bounds=(0.0, math.inf), fields=("c",)),
    Observable("inhibited_fraction", "1", "phi = R_i/R, the inhibited region (nutrient "
               "below c_i) as a fraction of the outer radius", _c_threshold("c_i", True),
               (_C_I,), bounds=(0.0, 1.0), fields=("c",)),
    Observable("necrotic_radius", "um", "radius R_n of the necrotic core: outer edge of "
               "the region where the nutrient is below c_n", _c_threshold("c_n", False),
               (_C_N,), residual="relative", bounds=(0.0, math.inf), fields=("c",)),
    Observable("necrotic_fraction", "1", "eta = R_n/R, the necrotic core (nutrient below "
               "c_n) as a fraction of the outer radius", _c_threshold("c_n", True),
               (_C_N,), bounds=(0.0, 1.0), fields=("c",)),
    Observable("inhibited_radius_gamma", "um", "outer edge of the region where the growth "
               "rate gamma <= 0 (the model's own criterion, no parameter)",
               _gamma_threshold(False), residual="relative", bounds=(0.0, math.inf),
               fields=("gamma",)),
    Observable("inhibited_fraction_gamma", "1", "outer edge of the region where gamma <= 0, "
               "as a fraction of R", _gamma_threshold(True), bounds=(0.0, 1.0),
               fields=("gamma",)),
    Observable("c_at_xi", "1", "nutrient concentration c (units of c_0) at xi",
               _profile("c"), (_XI,), fields=("c",)),
    Observable("gamma_at_xi", "1/day", "volumetric growth rate gamma at xi",
               _profile("gamma"), (_XI,), fields=("gamma",)),
    Observable("sigma_rr_at_xi", "mu", "radial Cauchy stress sigma_rr (units of mu) at xi",
               _profile("sigma_rr"), (_XI,), fields=("sigma_rr",)),
    Observable("J_e_at_xi", "1", "elastic volume ratio J_e at xi", _profile("J_e"), (_XI,),
               fields=("J_e",)),
)
for _o in _BUILTINS:
    register_observable(_o)


def observables() -> list[str]:
    """Names of the registered observables (built-in and plug-in)."""
    return _OBSERVABLES.names()


def get_observable(name: str | Observable) -> Observable:
    """The registered observable ``name`` (an :class:`Observable` is returned as it is);
    ``"package.module:NAME"`` imports it under the plug-in import policy."""
    return _OBSERVABLES.get(name)
