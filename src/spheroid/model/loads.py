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

**Plug-in loads.** Further loads are declared like growth laws, by a :class:`LoadPlugin`:
its parameters (unit, meaning, default, bounds, scale: :class:`LoadParameter`), its
traction :math:`F_{ext}(R, t; \theta)` as a plain-arithmetic function
``traction(R, t, theta)`` and optionally its derivative and its potential (the work
:math:`\int F_{ext}\,4\pi s^2 ds` it stores, for the energy budget). A plug-in is
registered with :func:`register_load`, through the entry-point group ``spheroid.loads``,
or named by an import path ``"package.module:NAME"`` (resolved by the growth laws' own
resolver); configurations name it ``[load] kind = "NAME"`` with its parameters as keys.
:func:`make_load` builds any load by kind; a plug-in load (:class:`PluginLoad`) has the
same API as the built-in ones. Shipped plug-in: ``"capsule"``, an elastic shell
(:func:`spheroid.model.constitutive.capsule_traction`).

**One kind of load.** :class:`Free`, :class:`Pressure` and :class:`Gel` are loads of
plug-ins too (:data:`FREE`, :data:`PRESSURE`, :data:`GEL`: their traction written once,
here); every load has ``plugin`` and ``theta`` (its parameter values in the order of the
plug-in's parameters), and that is all a solver's kernels read: they compile the
plug-in's traction into the time loop (:mod:`spheroid.radial.solvers.stepping`, "load
slots"), built-in or not. The plug-ins of :data:`SHIPPED_LOADS` are compiled into every
loop; a new load is one :class:`LoadPlugin` declaration.
"""

from __future__ import annotations

import math
import types
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.errors import ParameterError
from ..core.plugins import Registry
from .constitutive import capsule_traction, gel_traction, gel_traction_derivative
from .growth.base import LawParameter

__all__ = ["Free", "Pressure", "Gel", "Protocol", "Load", "LoadLike", "as_protocol",
           "LoadParameter", "LoadPlugin", "PluginLoad", "register_load", "load_plugin",
           "load_kinds", "make_load", "LOAD_ENTRY_POINT_GROUP", "BUILTIN_LOADS", "FREE",
           "PRESSURE", "GEL", "CAPSULE", "SHIPPED_LOADS"]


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


class Load:
    """A load on the spheroid boundary: a :class:`LoadPlugin` (``plugin``) with its
    parameter values (``theta``, in the order of ``plugin.parameters``).

    ``traction(R, t)`` and ``traction_derivative(R, t)`` evaluate the plug-in's
    declaration (the same functions the compiled kernels run)."""

    plugin: LoadPlugin

    @property
    def theta(self):
        """The parameter values of the load, in the order of ``plugin.parameters``."""
        raise NotImplementedError

    def traction(self, R: float, t: float = 0.0) -> float:
        """Compressive traction F_ext [μ] at radius R [µm] and time t [day]."""
        return self.plugin.traction(R, t, self.theta)

    def traction_derivative(self, R: float, t: float = 0.0) -> float:
        """dF_ext/dR [μ/µm] (the plug-in's declared derivative, else a central
        difference)."""
        return self.plugin.slope(R, t, self.theta)


@dataclass(frozen=True)
class Free(Load):
    """Traction-free boundary, :math:`F_{ext} = 0`."""

    kind = "free"

    @property
    def theta(self) -> tuple[float, ...]:
        return ()

    def resolve(self, R0: float) -> Free:
        """Fill defaults that depend on the initial radius (none here)."""
        return self

    def to_dict(self) -> dict:
        return {"kind": "free"}


@dataclass(frozen=True)
class Pressure(Load):
    """Constant applied (osmotic) pressure :math:`F_{ext} = P_{ext}` [μ]."""

    P_ext: float
    kind = "pressure"

    def __post_init__(self) -> None:
        object.__setattr__(self, "P_ext", _check("P_ext", self.P_ext))

    @property
    def theta(self) -> tuple[float, ...]:
        return (self.P_ext,)

    def resolve(self, R0: float) -> Pressure:
        return self

    def to_dict(self) -> dict:
        return {"kind": "pressure", "P_ext": self.P_ext}


@dataclass(frozen=True)
class Gel(Load):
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

    @property
    def theta(self) -> tuple[float, ...]:
        return (self.c_H, self._R_ref())

    def resolve(self, R0: float) -> Gel:
        return self if self.R_ref is not None else Gel(self.c_H, R0)

    def to_dict(self) -> dict:
        d = {"kind": "gel", "c_H": self.c_H}
        if self.R_ref is not None:
            d["R_ref"] = self.R_ref
        return d


# ---------------------------------------------------------------- plug-in loads
#: entry-point group through which an installed package can register loads
LOAD_ENTRY_POINT_GROUP = "spheroid.loads"
#: the loads with classes of their own (and compiled codes)
BUILTIN_LOADS = ("free", "pressure", "gel")


class LoadParameter(LawParameter):
    """One parameter of a plug-in load (as :class:`spheroid.model.growth.LawParameter`)."""

    def check(self, value: Any, law: str) -> float:
        lo, hi = self.bounds
        if isinstance(value, bool) or not isinstance(value, (int, float)) \
                or not math.isfinite(value) or not lo <= value <= hi:
            raise ParameterError(f"load {law!r}: parameter {self.name!r} = {value!r} is not "
                                 f"allowed; it must be a number in [{lo:g}, {hi:g}] "
                                 f"({self.unit}; {self.meaning})")
        return float(value)



#: relative step of the central difference of a traction that declares no derivative
SLOPE_STEP = 1e-6


def _traction(R, t, theta):
    """The traction :func:`central_slope` differentiates (bound per plug-in)."""
    return 0.0


def central_slope(R, t, theta):
    """dF_ext/dR of ``_traction`` by the central difference (F(R + d) − F(R − d)) / (2d),
    d = :data:`SLOPE_STEP` · max(|R|, 1 µm): the slope of a plug-in that declares none,
    in Python (:meth:`LoadPlugin.slope`, ``_traction`` rebound to the plug-in's traction)
    and in the compiled kernels (the same function, compiled with that binding)."""
    d = SLOPE_STEP * max(abs(R), 1.0)
    return (_traction(R + d, t, theta) - _traction(R - d, t, theta)) / (2.0 * d)


@dataclass(frozen=True, eq=False)
class LoadPlugin:
    r"""The declaration of a load: written once, used by every solver and by the configs.

    Parameters
    ----------
    name
        Registry key (``[load] kind = "NAME"``).
    traction
        ``traction(R, t, theta) -> F_ext`` [μ]: the compressive traction at radius R [µm]
        and time t [day], θ the parameter values in the order of ``parameters``; plain
        arithmetic on floats.
    parameters
        :class:`LoadParameter` declarations (unit, meaning, default, bounds, scale).
    description
        One line for listings.
    traction_derivative
        ``(R, t, theta) -> dF_ext/dR`` [μ/µm]; default a central difference.
    energy
        ``(R, t, theta) -> Π`` [μ·µm³], the potential of the load
        (:math:`d\Pi/dR = 4\pi R^2 F_{ext}`); default the quadrature of
        :math:`4\pi s^2 F_{ext}` from 0.
    """

    name: str
    traction: Callable
    parameters: tuple = ()
    description: str = ""
    traction_derivative: Callable | None = None
    energy: Callable | None = None

    def slope(self, R: float, t: float, theta) -> float:
        """dF_ext/dR [μ/µm]: the declared ``traction_derivative``, else
        :func:`central_slope` of ``traction`` (the function the kernels compile)."""
        if self.traction_derivative is not None:
            return self.traction_derivative(R, t, theta)
        return types.FunctionType(central_slope.__code__, {
            **central_slope.__globals__, "_traction": self.traction})(R, t, theta)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name or ":" in self.name:
            raise ParameterError(f"a load plug-in needs a name without ':', got {self.name!r}")
        self._check_name()
        if not callable(self.traction):
            raise ParameterError(f"load {self.name!r}: 'traction' must be a function "
                                 "traction(R, t, theta)")
        object.__setattr__(self, "parameters", tuple(self.parameters))
        for prm in self.parameters:
            if not isinstance(prm, LawParameter):
                raise ParameterError(f"load {self.name!r}: parameters must be "
                                     f"LoadParameter declarations, got {prm!r}")

    def _check_name(self) -> None:
        if self.name in BUILTIN_LOADS:
            raise ParameterError(f"load name {self.name!r} is a built-in load")

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.parameters)

    def __call__(self, **values: float) -> PluginLoad:
        """The load with these parameter values (defaults for the omitted ones)."""
        return PluginLoad(self, values)


class PluginLoad(Load):
    """A load of a :class:`LoadPlugin` with its parameter values; the load API of
    :class:`Free`, :class:`Pressure` and :class:`Gel` (``kind``, ``traction(R, t)``,
    ``traction_derivative(R, t)``, ``resolve(R0)``, ``to_dict()``), plus ``energy`` and
    the parameters as attributes."""

    def __init__(self, plugin: LoadPlugin, values: Mapping[str, Any] | None = None):
        values = dict(values or {})
        unknown = set(values) - set(plugin.parameter_names)
        if unknown:
            raise ParameterError(f"load {plugin.name!r} has no parameter "
                                 f"{sorted(unknown)[0]!r}; its parameters: "
                                 f"{', '.join(plugin.parameter_names) or '(none)'}")
        self.plugin = plugin
        self.values = {p.name: p.check(values.get(p.name, p.default), plugin.name)
                       for p in plugin.parameters}
        self._theta = np.array([self.values[n] for n in plugin.parameter_names],
                               dtype=float)

    @property
    def theta(self) -> np.ndarray:
        return self._theta

    @property
    def kind(self) -> str:
        return _LOADS.imported.get(self.plugin.name, self.plugin.name)

    def __getattr__(self, name: str):
        values = self.__dict__.get("values", {})
        if name in values:
            return values[name]
        raise AttributeError(name)

    def __eq__(self, other) -> bool:
        return isinstance(other, PluginLoad) and other.plugin is self.plugin \
            and other.values == self.values

    def __hash__(self) -> int:
        return hash((self.plugin.name, tuple(self.values.items())))

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v:g}" for k, v in self.values.items())
        return f"PluginLoad({self.plugin.name!r}, {args})"

    def traction(self, R: float, t: float = 0.0) -> float:
        return float(super().traction(float(R), float(t)))

    def traction_derivative(self, R: float, t: float = 0.0) -> float:
        return float(super().traction_derivative(float(R), float(t)))

    def energy(self, R: float, t: float = 0.0) -> float:
        """The load's potential Π(R) [μ·µm³] (dΠ/dR = 4πR² F_ext)."""
        if self.plugin.energy is not None:
            return float(self.plugin.energy(float(R), float(t), self.theta))
        from scipy.integrate import quad

        val, _ = quad(lambda s: 4.0 * math.pi * s * s * self.traction(s, t), 0.0, float(R),
                      limit=200)
        return float(val)

    def resolve(self, R0: float) -> PluginLoad:
        return self

    def to_dict(self) -> dict:
        return {"kind": self.kind, **self.values}


_LOADS = Registry("load", LoadPlugin, LOAD_ENTRY_POINT_GROUP, BUILTIN_LOADS,
                  what_name="load kind")


def register_load(plugin: LoadPlugin, *, replace: bool = False) -> LoadPlugin:
    """Add a load plug-in to the registry (``replace=True`` to overwrite one)."""
    return _LOADS.register(plugin, replace=replace)


def load_kinds() -> list[str]:
    """The load kinds: the built-in ones and the registered plug-ins."""
    return _LOADS.names()


def load_plugin(name: str) -> LoadPlugin:
    """The registered plug-in ``name``, or the one an import path
    ``"package.module:NAME"`` names (registered under its own name)."""
    return _LOADS.get(name)


def make_load(kind: str, **values: Any):
    """The load of ``kind`` with its parameters: :class:`Free`, :class:`Pressure`,
    :class:`Gel` for the built-in kinds, a :class:`PluginLoad` for a plug-in."""
    if kind == "free":
        if values:
            raise ParameterError(f"load 'free' has no parameters, got {sorted(values)}")
        return Free()
    if kind == "pressure":
        return Pressure(**values)
    if kind == "gel":
        return Gel(**values)
    return load_plugin(kind)(**values)


def _capsule_traction(R, t, theta):
    return capsule_traction(R, theta[0], theta[1], theta[2])


#: the shipped plug-in: an elastic (alginate) capsule
CAPSULE = register_load(LoadPlugin(
    name="capsule", traction=_capsule_traction,
    description="elastic capsule: a neo-Hookean spherical shell, in contact once R > R_c",
    parameters=(
        LoadParameter("mu_c", "mu", "shear modulus of the shell, relative to the tumour's",
                      10.0, (0.0, math.inf), "log"),
        LoadParameter("R_c", "um", "stress-free inner radius of the shell", 100.0,
                      (1e-3, math.inf), "log"),
        LoadParameter("h", "um", "stress-free thickness of the shell", 10.0,
                      (1e-6, math.inf), "log"))))


class _BuiltinPlugin(LoadPlugin):
    """The declaration of a built-in load (its name is reserved, its class of its own)."""

    def _check_name(self) -> None:
        pass


def _free_traction(R, t, theta):
    """F_ext = 0."""
    return 0.0


def _no_slope(R, t, theta):
    """dF_ext/dR = 0: a traction that does not depend on R."""
    return 0.0


def _pressure_traction(R, t, theta):
    """F_ext = P_ext = θ₀."""
    return theta[0]


def _pressure_energy(R, t, theta):
    """Π = P_ext · 4πR³/3."""
    return theta[0] * 4.0 * math.pi * R**3 / 3.0


def _gel_traction(R, t, theta):
    """The gel's traction (paper Eq. ``chforceEQ``), θ = (c_H, R_ref)."""
    return gel_traction(R, theta[0], theta[1])


def _gel_slope(R, t, theta):
    return gel_traction_derivative(R, theta[0], theta[1])


#: the built-in loads' declarations (:class:`Free`, :class:`Pressure`, :class:`Gel`)
FREE = _BuiltinPlugin("free", _free_traction, (), "traction-free growth", _no_slope,
                      lambda R, t, theta: 0.0)
PRESSURE = _BuiltinPlugin(
    "pressure", _pressure_traction,
    (LoadParameter("P_ext", "mu", "applied (osmotic) pressure", 0.0, (0.0, math.inf)),),
    "constant applied (osmotic) pressure", _no_slope, _pressure_energy)
GEL = _BuiltinPlugin(
    "gel", _gel_traction,
    (LoadParameter("c_H", "mu", "gel shear modulus, relative to the tumour's", 0.0,
                   (0.0, math.inf)),
     LoadParameter("R_ref", "um", "radius at which the gel is stress-free", 1.0,
                   (1e-300, math.inf))),
    "confinement by a neo-Hookean gel", _gel_slope)
Free.plugin = FREE
Pressure.plugin = PRESSURE
Gel.plugin = GEL
#: the loads compiled into every time loop of the compiled kernels (further plug-ins of a
#: run are compiled into the loop's remaining load slots)
SHIPPED_LOADS = (FREE, PRESSURE, GEL, CAPSULE)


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
            if not isinstance(load, Load):
                raise ParameterError(f"Protocol step load must be Free, Pressure, Gel or a "
                                     f"plug-in load (make_load), got {load!r}")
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


LoadLike = Load | Protocol


def as_protocol(load: LoadLike) -> Protocol:
    """Wrap a single load as a one-step :class:`Protocol`."""
    if isinstance(load, Protocol):
        return load
    if isinstance(load, Load):
        return Protocol(((0.0, load),))
    raise ParameterError(f"load must be Free, Pressure, Gel, a plug-in load (make_load) or "
                         f"a Protocol, got {load!r}")
