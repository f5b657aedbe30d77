"""Model parameters and the paper's named, cited parameter sets.

Units follow the paper's non-dimensionalisation (Supplement A): length 1 µm, time
1 day, stresses in units of the tumour shear modulus μ (so μ = 1) and nutrient in units
of its boundary value c₀ (so c₀ = 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

from ..core.errors import ParameterError
from ..core.schema import unknown_message
from .loads import Free, Gel, Load, Pressure

__all__ = [
    "Parameters",
    "ParameterSet",
    "parameter_set",
    "parameter_sets",
    "PARAMETER_FIELDS",
]


def _field(meaning: str, units: str, low: float, high: float = math.inf, *, default=None,
           low_inclusive: bool = True):
    return field(default=default, metadata={
        "meaning": meaning, "units": units, "low": low, "high": high,
        "low_inclusive": low_inclusive,
    })


@dataclass(frozen=True, kw_only=True)
class Parameters:
    r"""Tumour parameters of the chemomechanical growth model.

    The growth law (paper Eq. ``eq:gamma_feedback`` with :math:`\mathcal{E}_c = kc^2/2`
    and scaling :math:`\eta c`) is

    .. math:: \gamma = \eta c\left(\tfrac12 k\rho c^2 + \sigma_N - J_e^{-1}W\right),

    the nutrient obeys :math:`\rho\,dc/dt = -(\gamma_c+\gamma)\rho c + \nabla\cdot(D\rho\nabla c)`
    and rearrangement relaxes the deviatoric elastic stretch at rate :math:`\beta`.

    Parameters
    ----------
    eta : float
        η, scaling of the volumetric growth rate γ [1/day per unit μ]; ≥ 0 (0 switches
        growth off, e.g. to verify the nutrient solver).
    k : float
        k, chemical energy coefficient, :math:`\mathcal{E}_c = k c^2/2` [μ]; > 0.
    gamma_c : float
        γ_c, nutrient uptake rate [1/day]; > 0.
    D : float
        D = L², nutrient diffusion coefficient [µm²/day]; > 0.
    beta : float
        β, tissue rearrangement (elastic relaxation) rate [1/day]; ≥ 0.
    K : float or None
        K, bulk modulus [μ]; required (> 0) for the compressible model and ``None``
        for the incompressible one.
    """

    eta: float = _field("scaling factor of the volumetric growth rate (0: no growth)",
                        "1/(day*mu)", 0.0)
    k: float = _field("chemical energy coefficient (E_c = k c^2/2)", "mu", 0.0,
                      low_inclusive=False)
    gamma_c: float = _field("nutrient uptake rate", "1/day", 0.0, low_inclusive=False)
    D: float = _field("nutrient diffusion coefficient D = L^2", "um^2/day", 0.0,
                      low_inclusive=False)
    beta: float = _field("tissue rearrangement (elastic relaxation) rate", "1/day", 0.0,
                         default=0.0)
    K: float | None = _field("bulk modulus (compressible model only)", "mu", 0.0,
                             low_inclusive=False, default=None)

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None:
                if f.name == "K":
                    continue
                raise ParameterError(
                    f"parameter {f.name!r} ({f.metadata['meaning']}) is required; "
                    f"give a number in [{f.metadata['units']}]"
                )
            _check_number(f.name, value, f.metadata)
            object.__setattr__(self, f.name, float(value))

    @property
    def L(self) -> float:
        """L = √D, nutrient diffusion length [µm]."""
        return math.sqrt(self.D)

    @property
    def model(self) -> str:
        """``"compressible"`` when K is set, else ``"incompressible"``."""
        return "incompressible" if self.K is None else "compressible"

    def replace(self, **changes: Any) -> Parameters:
        """Return a copy with the given fields changed (validated again).

        ``L`` may be given instead of ``D`` (D = L²).
        """
        changes = _L_to_D(changes)
        unknown = set(changes) - {f.name for f in fields(self)}
        if unknown:
            raise ParameterError(unknown_message("parameter", sorted(unknown)[0],
                                                  [f.name for f in fields(self)] + ["L"]))
        return replace(self, **changes)

    def to_dict(self) -> dict[str, float | None]:
        """The parameters as a plain dict (``K`` is ``None`` when incompressible)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> Parameters:
        """Build from a mapping; ``L`` is accepted in place of ``D``; unknown keys fail."""
        values = dict(values)
        names = [f.name for f in fields(cls)]
        for key in values:
            if key not in names and key != "L":
                raise ParameterError(unknown_message("parameter", key, names + ["L"]))
        values = _L_to_D(values)
        missing = [n for n in ("eta", "k", "gamma_c", "D") if n not in values]
        if missing:
            raise ParameterError(
                f"missing parameter(s) {', '.join(missing)}; required are eta, k, gamma_c, "
                "D (or L); optional beta (default 0) and K (compressible model)"
            )
        return cls(**values)


PARAMETER_FIELDS: dict[str, dict[str, Any]] = {
    f.name: dict(f.metadata) for f in fields(Parameters)
}


def _L_to_D(values: dict[str, Any]) -> dict[str, Any]:
    """Replace a diffusion length ``L`` [µm] by ``D = L²`` (refusing both at once)."""
    if "L" not in values:
        return dict(values)
    if "D" in values:
        raise ParameterError("give either 'D' or 'L' (D = L^2), not both")
    values = dict(values)
    L = values.pop("L")
    _check_number("L", L, {"low": 0.0, "high": math.inf, "low_inclusive": False, "units": "um"})
    values["D"] = float(L) ** 2
    return values


def _check_number(name: str, value: Any, meta: dict[str, Any]) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"parameter {name!r} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(f"parameter {name!r} must be finite, got {value!r}")
    low, high = meta["low"], meta["high"]
    ok_low = value >= low if meta.get("low_inclusive", True) else value > low
    if not ok_low or value > high:
        bracket = "[" if meta.get("low_inclusive", True) else "("
        raise ParameterError(
            f"parameter {name!r} = {value!r} is out of range; allowed {bracket}{low}, {high}] "
            f"[{meta.get('units', '')}]"
        )


@dataclass(frozen=True)
class ParameterSet:
    """A named, cited parameter set with the loads of each experimental condition.

    Attributes
    ----------
    name : str
        Registry name, e.g. ``"table1-incompressible"``.
    model : str
        ``"incompressible"`` or ``"compressible"``.
    parameters : Parameters
        Tumour parameters.
    loads : dict[str, Load]
        Load of each experimental condition (``"free"``, ``"gel-0.7%"``, ...).
    citation : str
        Paper, table and model variant the values come from.
    """

    name: str
    model: str
    parameters: Parameters
    loads: dict[str, Load]
    citation: str

    def load(self, condition: str) -> Load:
        """The load of one condition; an unknown condition lists the valid ones."""
        try:
            return self.loads[condition]
        except KeyError:
            raise ParameterError(
                unknown_message(f"condition of parameter set {self.name!r}", condition,
                                 list(self.loads))
            ) from None


_PAPER = ("Olaranont, Wei, Lowengrub & Wu, 'Chemomechanical regulation of growing tissues "
          "from a thermodynamically-consistent framework and its application to tumor "
          "spheroid growth'")

_SETS: dict[str, ParameterSet] = {
    "table1-incompressible": ParameterSet(
        name="table1-incompressible",
        model="incompressible",
        parameters=Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=65.0**2, beta=0.0),
        loads={"free": Free(), "gel-0.7%": Gel(c_H=0.32), "gel-1%": Gel(c_H=0.82)},
        citation=_PAPER + ", Supplement A, Table 1 (fit to Helmlinger et al. 1997 Fig 1A), "
        "incompressible column.",
    ),
    "table1-compressible": ParameterSet(
        name="table1-compressible",
        model="compressible",
        parameters=Parameters(eta=0.7, k=2.5, gamma_c=1.3, D=90.0**2, beta=0.0, K=10.0),
        loads={"free": Free(), "gel-0.7%": Gel(c_H=0.34), "gel-1%": Gel(c_H=0.87)},
        citation=_PAPER + ", Supplement A, Table 1 (fit to Helmlinger et al. 1997 Fig 1A), "
        "compressible column.",
    ),
    "table2-incompressible": ParameterSet(
        name="table2-incompressible",
        model="incompressible",
        parameters=Parameters(eta=1.2, k=3.5, gamma_c=1.2, D=70.0**2, beta=0.06),
        loads={"free": Free(), "500Pa": Pressure(P_ext=0.35), "2000Pa": Pressure(P_ext=0.45),
               "5000Pa": Pressure(P_ext=0.65)},
        citation=_PAPER + ", Supplement A, Table 2 (fit to Montel et al. 2011 PRL Fig 1b), "
        "incompressible column.",
    ),
    "table2-compressible": ParameterSet(
        name="table2-compressible",
        model="compressible",
        parameters=Parameters(eta=1.2, k=3.5, gamma_c=1.2, D=70.0**2, beta=0.08, K=30.0),
        loads={"free": Free(), "500Pa": Pressure(P_ext=0.35), "2000Pa": Pressure(P_ext=0.45),
               "5000Pa": Pressure(P_ext=0.65)},
        citation=_PAPER + ", Supplement A, Table 2 (fit to Montel et al. 2011 PRL Fig 1b), "
        "compressible column.",
    ),
}


def parameter_sets() -> list[str]:
    """Names of the bundled parameter sets."""
    return list(_SETS)


def parameter_set(name: str) -> ParameterSet:
    """Look up a bundled parameter set by name.

    Raises
    ------
    ParameterError
        For an unknown name; the message lists the valid names and close matches.
    """
    try:
        return _SETS[name]
    except KeyError:
        raise ParameterError(unknown_message("parameter set", name, list(_SETS))) from None
