r"""The growth-law interface.

A growth law gives, at every point of the tumour, the volumetric growth rate
:math:`\gamma = \operatorname{tr}\boldsymbol\Gamma` [1/day] and the deviatoric
(rearrangement) rate :math:`\boldsymbol\Gamma_D` [1/day] of the growth velocity gradient
:math:`\boldsymbol\Gamma = \dot{\mathbf F}_g\mathbf F_g^{-1}
= \tfrac13\gamma\mathbf I + \boldsymbol\Gamma_D` (paper Sec. 3.3) from the local state.
In radial symmetry :math:`\boldsymbol\Gamma_D = \operatorname{diag}(\Gamma_{D,rr},
\Gamma_{D,\theta\theta}, \Gamma_{D,\theta\theta})` with
:math:`\Gamma_{D,rr} + 2\Gamma_{D,\theta\theta} = 0`.

The law's ``rates`` function is plain arithmetic (like the formulas of
:mod:`spheroid.model.constitutive`), so that the same function runs on NumPy arrays in the
reference path and is compiled by Numba into the time loop of the fast path; it is
written once. Its signature is fixed::

    rates(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi, R, tumour, theta)
        -> (gamma, Gamma_D_rr, Gamma_D_tt)

=========== ==============================================================================
argument    meaning
=========== ==============================================================================
c           nutrient concentration (dimensionless, c = 1 at the rim)
J_e, J_g    elastic and growth Jacobians det F_e, det F_g
fe_r        radial elastic stretch f_er
fe_theta    hoop elastic stretch f_eθ
sigma_rr    radial Cauchy stress σ_rr [μ]
sigma_tt    hoop Cauchy stress σ_θθ [μ]
p           pressure: the Lagrange multiplier (incompressible) or I_1/3 − σ_N
            (compressible) [μ]
rho         density ρ = 1/J_e (1 in the incompressible model)
xi          ξ = r/R(t) ∈ [0, 1]
R           tumour radius R(t) [µm] (a scalar)
tumour      float64 array (eta, k, gamma_c, D, beta, K) of the tumour parameters
            (:data:`TUMOUR_FIELDS`); K is NaN in the incompressible model
theta       float64 array of the law's own parameters, in the order of
            :attr:`GrowthLaw.parameters`
=========== ==============================================================================

Every argument but ``R``, ``tumour`` and ``theta`` is either a scalar or an array of the
same shape; the result has that shape. ``tumour`` and ``theta`` are float64 arrays in the
reference path and tuples of floats in the compiled one (so that the compiler keeps them
in registers): index them (``tumour[0]``), do not use array operations on them. The
function must not branch on array values (use ``np.where``-free arithmetic, or branch
only on scalars such as ``tumour`` and ``theta`` entries) so that it works both ways.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...core.errors import ParameterError
from ...core.plugins import Registry

__all__ = [
    "TUMOUR_FIELDS",
    "LawParameter",
    "GrowthLaw",
    "register_growth_law",
    "growth_law",
    "growth_laws",
    "ENTRY_POINT_GROUP",
    "import_growth_law",
]

#: order of the entries of the ``tumour`` array passed to :attr:`GrowthLaw.rates`
TUMOUR_FIELDS: tuple[str, ...] = ("eta", "k", "gamma_c", "D", "beta", "K")

#: entry-point group through which an installed package can register growth laws
ENTRY_POINT_GROUP = "spheroid.growth_laws"

MODELS = ("incompressible", "compressible")


@dataclass(frozen=True)
class LawParameter:
    """One parameter of a growth law: name, unit, meaning, default and allowed range.

    ``bounds`` is the closed interval a value must lie in (``math.inf`` for no upper
    bound); ``scale`` (``"linear"`` or ``"log"``) is the scale on which a fit or a sweep
    should search it.
    """

    name: str
    unit: str
    meaning: str
    default: float
    bounds: tuple[float, float] = (-math.inf, math.inf)
    scale: str = "linear"

    def __post_init__(self) -> None:
        lo, hi = self.bounds
        if not lo <= self.default <= hi:
            raise ParameterError(f"law parameter {self.name!r}: default {self.default} is "
                                 f"outside its bounds [{lo}, {hi}]")
        if self.scale not in ("linear", "log"):
            raise ParameterError(f"law parameter {self.name!r}: scale {self.scale!r} is "
                                 "unknown; allowed: 'linear', 'log'")

    def check(self, value: Any, law: str) -> float:
        """``value`` as a float, or a :class:`ParameterError` naming law, key and range."""
        lo, hi = self.bounds
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or not lo <= value <= hi:
            raise ParameterError(f"growth law {law!r}: parameter {self.name!r} = {value!r} "
                                 f"is not allowed; it must be a number in [{lo:g}, {hi:g}] "
                                 f"({self.unit}; {self.meaning})")
        return float(value)


@dataclass(frozen=True)
class GrowthLaw:
    """A growth law: its rates function, parameters, scope and citation.

    Parameters
    ----------
    name
        Registry key, used as ``[growth] law = "NAME"``.
    rates
        The plain-arithmetic rates function (signature in the module docstring).
    parameters
        The law's own parameters, in the order ``rates`` receives them in ``theta``.
    citation
        Where the law comes from; where the package assumed a form the source does not
        fix, :attr:`assumptions` says so.
    dissipative
        Whether the law is energy-dissipative in the sense of the paper (its growth and
        rearrangement dissipation are non-negative, so the energy identity holds with
        non-negative dissipation terms).
    models
        The models the law applies to; :meth:`require_model` refuses the others with
        :attr:`refusal`.
    uses
        Which tumour parameters of :data:`TUMOUR_FIELDS` the law's rates read; η, k and β
        not listed are reported as ignored (:meth:`ignored`). K is the elasticity of the
        compressible model and is never ignored.
    reads_nutrient
        Whether the rates depend on the nutrient c. The nutrient is always solved, but
        for a law that does not read it γ_c and D cannot change R(t) and are reported as
        ignored too.
    refusal
        Why the law does not apply to the models it leaves out (used by
        :meth:`require_model`).
    assumptions
        What the package assumed where the cited source does not fix the form (or was
        not available); shown in the documentation and ``spheroid info``.
    """

    name: str
    rates: Callable
    parameters: tuple[LawParameter, ...] = ()
    citation: str = ""
    dissipative: bool = False
    models: tuple[str, ...] = MODELS
    uses: tuple[str, ...] = ("eta", "k", "beta")
    refusal: str = ""
    assumptions: str = ""
    description: str = ""
    reads_nutrient: bool = True
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for m in self.models:
            if m not in MODELS:
                raise ParameterError(f"growth law {self.name!r}: model {m!r} is unknown; "
                                     f"allowed: {', '.join(MODELS)}")
        for u in self.uses:
            if u not in TUMOUR_FIELDS:
                raise ParameterError(f"growth law {self.name!r}: 'uses' entry {u!r} is not "
                                     f"a tumour parameter; allowed: {', '.join(TUMOUR_FIELDS)}")

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def defaults(self) -> dict[str, float]:
        return {p.name: p.default for p in self.parameters}

    def theta(self, values: Mapping[str, Any] | None = None) -> np.ndarray:
        """The validated ``theta`` array from ``values`` (defaults for what is omitted)."""
        values = dict(values or {})
        unknown = sorted(set(values) - set(self.parameter_names))
        if unknown:
            allowed = ", ".join(self.parameter_names) or "none"
            raise ParameterError(f"growth law {self.name!r} has no parameter "
                                 f"{unknown[0]!r}; its parameters: {allowed}")
        return np.array([p.check(values.get(p.name, p.default), self.name)
                         for p in self.parameters], dtype=float)

    def require_model(self, model: str) -> None:
        """Raise a :class:`ParameterError` saying why if the law does not apply to
        ``model``."""
        if model not in self.models:
            why = f": {self.refusal}" if self.refusal else ""
            raise ParameterError(f"growth law {self.name!r} applies to the "
                                 f"{' and '.join(self.models)} model only, not to "
                                 f"model = {model!r}{why}")

    def ignored(self) -> tuple[str, ...]:
        """Tumour parameters that cannot change R(t) under this law.

        η, k and β when the rates do not read them; γ_c and D (L) as well when the rates
        do not read the nutrient (it is still solved, but does not feed back). K is
        never ignored: it is the elasticity of the compressible model.
        """
        out = [f for f in ("eta", "k", "beta") if f not in self.uses]
        if not self.reads_nutrient:
            out += ["gamma_c", "D"]
        return tuple(out)


def tumour_array(parameters) -> np.ndarray:
    """The ``tumour`` array (:data:`TUMOUR_FIELDS`) of a :class:`~spheroid.Parameters`."""
    K = parameters.K if parameters.K is not None else math.nan
    return np.array([parameters.eta, parameters.k, parameters.gamma_c, parameters.D,
                     parameters.beta, K], dtype=float)


_LAWS = Registry("growth law", GrowthLaw, ENTRY_POINT_GROUP)


def register_growth_law(law: GrowthLaw, *, replace: bool = False) -> GrowthLaw:
    """Add ``law`` to the registry (``replace=True`` to overwrite a law of that name)."""
    return _LAWS.register(law, replace=replace)


def growth_laws() -> list[str]:
    """Names of the registered growth laws (shipped ones and user-registered ones)."""
    return _LAWS.names()


def import_growth_law(path: str, *, allow_import: bool | None = None) -> GrowthLaw:
    """Import a law from ``"package.module:NAME"`` and register it under its own name.

    ``NAME`` is a :class:`GrowthLaw` or a function without arguments returning one. This
    is how a configuration uses a law that is not shipped (``[growth] law =
    "mypkg.laws:MY_LAW"``) without editing the package or installing an entry point.
    The import goes through :func:`spheroid.core.plugins.import_plugin`: a module not yet
    imported is imported only when allowed (``--allow-import``, ``SPHEROID_ALLOW_IMPORT``,
    or ``allow_import=True`` from Python).
    """
    return _LAWS.import_path(path, allow_import=allow_import)


def growth_law(name: str | GrowthLaw) -> GrowthLaw:
    """The registered law ``name`` (a :class:`GrowthLaw` is returned as it is).

    ``name`` may also be an import path ``"package.module:NAME"``
    (:func:`import_growth_law`).
    """
    return _LAWS.get(name)
