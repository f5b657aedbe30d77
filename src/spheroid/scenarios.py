r"""Mechanical loads on the spheroid boundary, as data.

Every load gives the compressive boundary traction :math:`F_{ext}(R)` with the sign
convention :math:`\sigma_{rr}(R) = -F_{ext}` (a positive value pushes inwards).

* :class:`Free` — traction-free growth, :math:`F_{ext} = 0`.
* :class:`Pressure` — a constant applied (osmotic) pressure :math:`F_{ext} = P_{ext}`.
* :class:`Gel` — confinement by an elastic gel of relative stiffness :math:`c_H`
  (paper Eq. ``chforceEQ``),
  :math:`F_{ext}(R) = \tfrac{c_H}{2}\bigl(5 - R_{ref}(R_{ref}^3 + 4R^3)/R^4\bigr)`.
* :class:`Protocol` — a sequence of loads switched at given times (e.g. a gel removed at
  time T, a pressure applied or released at T).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .constitutive import gel_traction, gel_traction_derivative
from .errors import ParameterError

__all__ = ["Free", "Pressure", "Gel", "Protocol", "Load", "LoadLike", "as_protocol"]


def _check(name: str, value: float, *, positive: bool = False, allow_none: bool = False):
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"load parameter {name!r} must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise ParameterError(f"load parameter {name!r} must be > 0, got {value!r}")
    if not positive and value < 0:
        raise ParameterError(f"load parameter {name!r} must be >= 0, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Free:
    """Traction-free boundary, :math:`F_{ext} = 0`."""

    kind = "free"

    def traction(self, R: float) -> float:
        """Compressive traction F_ext [μ] at radius R [µm]."""
        return 0.0

    def traction_derivative(self, R: float) -> float:
        """dF_ext/dR [μ/µm]."""
        return 0.0

    def resolve(self, R0: float) -> Free:
        """Fill defaults that depend on the initial radius (none here)."""
        return self

    def to_dict(self) -> dict:
        return {"kind": "free"}


@dataclass(frozen=True)
class Pressure:
    """Constant applied (osmotic) pressure :math:`F_{ext} = P_{ext}` [μ]."""

    P_ext: float
    kind = "pressure"

    def __post_init__(self) -> None:
        object.__setattr__(self, "P_ext", _check("P_ext", self.P_ext))

    def traction(self, R: float) -> float:
        return self.P_ext

    def traction_derivative(self, R: float) -> float:
        return 0.0

    def resolve(self, R0: float) -> Pressure:
        return self

    def to_dict(self) -> dict:
        return {"kind": "pressure", "P_ext": self.P_ext}


@dataclass(frozen=True)
class Gel:
    r"""Confinement by a neo-Hookean gel of relative shear stiffness :math:`c_H`.

    .. math:: F_{ext}(R) = \frac{c_H}{2}\left(5 - \frac{R_{ref}(R_{ref}^3 + 4R^3)}{R^4}\right)

    Parameters
    ----------
    c_H : float
        Gel shear modulus relative to the tumour's, ≥ 0.
    R_ref : float or None
        Radius [µm] at which the gel is stress-free; ``None`` means the initial radius
        R0 of the simulation (resolved by :meth:`resolve`).
    """

    c_H: float
    R_ref: float | None = None
    kind = "gel"

    def __post_init__(self) -> None:
        object.__setattr__(self, "c_H", _check("c_H", self.c_H))
        object.__setattr__(self, "R_ref", _check("R_ref", self.R_ref, positive=True,
                                                 allow_none=True))

    def _R_ref(self) -> float:
        if self.R_ref is None:
            raise ParameterError("Gel.R_ref is unset; call resolve(R0) or give R_ref")
        return self.R_ref

    def traction(self, R: float) -> float:
        return gel_traction(R, self.c_H, self._R_ref())

    def traction_derivative(self, R: float) -> float:
        return gel_traction_derivative(R, self.c_H, self._R_ref())

    def resolve(self, R0: float) -> Gel:
        return self if self.R_ref is not None else Gel(self.c_H, R0)

    def to_dict(self) -> dict:
        d = {"kind": "gel", "c_H": self.c_H}
        if self.R_ref is not None:
            d["R_ref"] = self.R_ref
        return d


Load = Free | Pressure | Gel


@dataclass(frozen=True)
class Protocol:
    """Loads switched at given times.

    Parameters
    ----------
    steps : tuple of (float, Load)
        ``(t_start, load)`` pairs; the first starts at t = 0 and times increase
        strictly. The load of a step holds until the next step starts.

    Examples
    --------
    Gel of the paper's 0.7 % agarose removed at day 26:

    >>> Protocol(((0.0, Gel(0.32)), (26.0, Free())))  # doctest: +ELLIPSIS
    Protocol(...)
    """

    steps: tuple[tuple[float, Load], ...]

    def __post_init__(self) -> None:
        steps = tuple((float(t), load) for t, load in self.steps)
        if not steps:
            raise ParameterError("a Protocol needs at least one (t_start, load) step")
        if steps[0][0] != 0.0:
            raise ParameterError(
                f"the first Protocol step must start at t = 0, got t = {steps[0][0]}")
        for (t0, _), (t1, _) in zip(steps, steps[1:], strict=False):
            if not t1 > t0:
                raise ParameterError(
                    f"Protocol step times must increase strictly; got {t0} then {t1}")
        for _, load in steps:
            if not isinstance(load, (Free, Pressure, Gel)):
                raise ParameterError(f"Protocol step load must be Free, Pressure or Gel, "
                                     f"got {load!r}")
        object.__setattr__(self, "steps", steps)

    @classmethod
    def release(cls, load: Load, T: float) -> Protocol:
        """``load`` until time ``T`` [day], then traction-free growth."""
        return cls(((0.0, load), (float(T), Free())))

    @classmethod
    def apply(cls, load: Load, T: float) -> Protocol:
        """Free growth until time ``T`` [day], then ``load``."""
        return cls(((0.0, Free()), (float(T), load)))

    @property
    def switch_times(self) -> tuple[float, ...]:
        """Times [day] at which the load changes (excluding t = 0)."""
        return tuple(t for t, _ in self.steps[1:])

    def load_at(self, t: float) -> Load:
        """The load in force at time t (a step holds on [t_start, next t_start))."""
        current = self.steps[0][1]
        for t_start, load in self.steps:
            if t >= t_start:
                current = load
        return current

    def resolve(self, R0: float) -> Protocol:
        return Protocol(tuple((t, load.resolve(R0)) for t, load in self.steps))

    def to_dict(self) -> dict:
        return {"kind": "protocol",
                "steps": [dict(t=t, **load.to_dict()) for t, load in self.steps]}


LoadLike = Free | Pressure | Gel | Protocol


def as_protocol(load: LoadLike) -> Protocol:
    """Wrap a single load as a one-step :class:`Protocol`."""
    if isinstance(load, Protocol):
        return load
    if isinstance(load, (Free, Pressure, Gel)):
        return Protocol(((0.0, load),))
    raise ParameterError(f"load must be Free, Pressure, Gel or Protocol, got {load!r}")
