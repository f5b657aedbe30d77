r"""A calibration problem: curves, their loads, free and fixed parameters, the objective.

One *point* is a vector of the free parameters. :func:`evaluate_point` simulates every
curve of the group at that point and returns the objective, the status and the simulated
radii — the unit of work an executor maps over points.

Each curve is simulated from its first data point: t_sim = t − t₀ (t₀ = day of the first
point), R(0) = R₀ = the first measured radius (or a stated initial radius), and a gel is
stress-free at R₀ (``Gel(c_H)`` with R_ref = R₀). A release time T is given on the day
axis of the experiment (``release_origin="experiment"``, the gel is removed at
t_sim = T − t₀) or since the first point (``release_origin="first_point"``, t_sim = T);
the same holds for a load's ``applied_at`` and ``removed_at``. (Fit configurations write
the axis as ``load_times = "experiment" | "simulation"``.)
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.errors import ConfigError, DataError, ParameterError
from ..io.data.curves import Curve
from ..model.loads import Free, Gel, Pressure, Protocol
from ..model.parameters import Parameters
from ..radial.runner import run_point, varying_names
from ..radial.solvers.options import SolverOptions
from .objective import (
    OBJECTIVES,
    objective_value,
    profiled_gaussian,
    residuals,
    sum_of_squares,
)

__all__ = ["FreeParameter", "LoadSpec", "Target", "FitProblem", "evaluate_point",
           "TUMOUR_PARAMETERS", "LOAD_KINDS", "RELEASE_ORIGINS"]

#: tumour parameters a fit may set: the fields of Parameters (``L`` = √D may replace ``D``)
TUMOUR_PARAMETERS = varying_names()["parameters"]
LOAD_KINDS = ("free", "gel", "pressure", "release")
RELEASE_ORIGINS = ("experiment", "first_point")
SCALES = ("log", "linear")


@dataclass(frozen=True)
class FreeParameter:
    """A fitted parameter with its search range.

    Parameters
    ----------
    name : str
        Tumour parameter (``eta``, ``k``, ``gamma_c``, ``L``/``D``, ``beta``, ``K``) or
        a load parameter referred to by the curves' loads (e.g. ``c_H_07``).
    low, high : float
        Bounds of the search.
    scale : {"log", "linear"}
        Spacing of grids and coordinates of the optimiser (log needs low > 0).
    grid : tuple of float or None
        Explicit coarse-grid values (default: ``points`` values spaced by ``scale``).
    """

    name: str
    low: float
    high: float
    scale: str = "log"
    grid: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.scale not in SCALES:
            raise ConfigError(f"parameter {self.name!r}: scale must be one of "
                              f"{', '.join(SCALES)}, got {self.scale!r}")
        if not (math.isfinite(self.low) and math.isfinite(self.high)
                and self.low < self.high):
            raise ConfigError(f"parameter {self.name!r}: bounds must be finite with low < "
                              f"high, got [{self.low}, {self.high}]")
        if self.scale == "log" and self.low <= 0:
            raise ConfigError(f"parameter {self.name!r}: log scale needs low > 0, got "
                              f"{self.low}; use scale = \"linear\"")
        if self.grid is not None:
            g = tuple(float(v) for v in self.grid)
            if not g or any(not self.low <= v <= self.high for v in g):
                raise ConfigError(f"parameter {self.name!r}: grid values {g} must lie in "
                                  f"[{self.low}, {self.high}]")
            object.__setattr__(self, "grid", g)

    def to_unit(self, value: float) -> float:
        """Optimiser coordinate: log10(value) or value."""
        return math.log10(value) if self.scale == "log" else float(value)

    def from_unit(self, u: float) -> float:
        return 10.0 ** u if self.scale == "log" else float(u)

    @property
    def unit_bounds(self) -> tuple[float, float]:
        return self.to_unit(self.low), self.to_unit(self.high)

    def at_bound(self, value: float, tol: float = 0.01) -> str | None:
        """``"low"``/``"high"`` when ``value`` lies within ``tol`` × the range of a bound,
        measured on the parameter's scale (log10 or linear); else ``None``."""
        lo, hi = self.unit_bounds
        u = self.to_unit(value) if (self.scale == "linear" or value > 0) else -math.inf
        if u <= lo + tol * (hi - lo):
            return "low"
        if u >= hi - tol * (hi - lo):
            return "high"
        return None

    def coarse_grid(self, points: int) -> np.ndarray:
        """The coarse grid: explicit ``grid`` or ``points`` values spaced by ``scale``."""
        if self.grid is not None:
            return np.array(self.grid)
        lo, hi = self.unit_bounds
        return np.array([self.from_unit(u) for u in np.linspace(lo, hi, points)])


@dataclass(frozen=True)
class LoadSpec:
    """The load of a curve, with numbers or names of fitted/fixed parameters.

    ``kind`` any load kind (``free``; ``gel`` with ``c_H`` and optionally ``R_ref``;
    ``pressure`` with ``P_ext``; a plug-in load with its declared parameters), plus the
    switch times ``applied_at`` / ``removed_at`` [day] (see the module docstring for
    their time axis). The former ``kind = "release"`` with ``c_H`` and ``T`` (gel until
    T) is the same as ``gel`` with ``removed_at = T`` and is still accepted. Values are
    floats or parameter names.
    """

    kind: str
    values: dict[str, float | str] = field(default_factory=dict)

    _KEYS = {"free": (), "gel": ("c_H",), "pressure": ("P_ext",), "release": ("c_H", "T")}
    _OPTIONAL = {"gel": ("R_ref",)}

    def __post_init__(self) -> None:
        from ..io.config import SWITCH_KEYS

        switches = set(self.values) & set(SWITCH_KEYS)
        if self.kind not in LOAD_KINDS:  # a plug-in load: its declared parameters
            from ..core.errors import ParameterError
            from ..model.loads import load_plugin

            try:
                plugin = load_plugin(self.kind)
            except ParameterError as exc:
                raise ConfigError(f"load kind must be one of {', '.join(LOAD_KINDS)} or a "
                                  f"plug-in load: {exc}") from None
            extra = set(self.values) - set(plugin.parameter_names) - switches
            if extra:
                raise ConfigError(f"load kind {self.kind!r} has the keys "
                                  f"{list(plugin.parameter_names)}, got {sorted(extra)}")
            return
        need = set(self._KEYS[self.kind])
        got = set(self.values) - switches - set(self._OPTIONAL.get(self.kind, ()))
        if got != need or (self.kind == "release" and switches):
            raise ConfigError(f"load kind {self.kind!r} needs exactly the keys "
                              f"{sorted(need) or 'none'}, got {sorted(got)}")

    @property
    def parameter_names(self) -> list[str]:
        return [v for v in self.values.values() if isinstance(v, str)]

    def value(self, key: str, values: dict[str, float]) -> float:
        v = self.values[key]
        return float(values[v]) if isinstance(v, str) else float(v)


@dataclass(frozen=True, eq=False)
class Target:
    """One curve to fit: data, load, initial radius, observable.

    ``R0`` defaults to the first measured radius; it may be a number [µm] or the name of
    a fitted/fixed parameter (an unknown initial radius, e.g. one per seeding condition,
    shared by the curves that name it). ``release_origin`` sets the time axis of a
    release time (see module docstring). ``observable`` names what the data measure
    (:mod:`spheroid.model.observables`, default ``"radius"``); ``observation`` maps the
    observable's parameters to numbers or parameter names (default: the parameter of the
    same name if the problem has one, else the declared default). ``t_start`` is the day
    the simulation starts (R(t_start) = R0; default the first data time): curves that
    share it, the load and R0 are computed from one simulation.
    """

    curve: Curve
    load: LoadSpec
    R0: float | str | None = None
    release_origin: str = "experiment"
    observable: str = "radius"
    observation: dict[str, float | str] = field(default_factory=dict)
    t_start: float | None = None

    def __post_init__(self) -> None:
        if self.release_origin not in RELEASE_ORIGINS:
            raise ConfigError(f"release_origin must be one of {', '.join(RELEASE_ORIGINS)},"
                              f" got {self.release_origin!r}")
        obs = self.observable_object
        declared = set(obs.parameter_names)
        for k, v in self.observation.items():
            if k not in declared:
                raise ConfigError(f"curve {self.curve.name!r}: observable {obs.name!r} has no "
                                  f"parameter {k!r}; its parameters: "
                                  f"{', '.join(declared) or 'none'}")
            if isinstance(v, bool) or not isinstance(v, (int, float, str)):
                raise ConfigError(f"curve {self.curve.name!r}: observation {k!r} must be a "
                                  f"number or a parameter name, got {v!r}")
        data_obs = getattr(self.curve, "observable", "radius")
        if data_obs != self.observable:
            raise ConfigError(f"curve {self.curve.name!r} holds {data_obs!r} data but is "
                              f"fitted as observable {self.observable!r}")
        if self.R0 is None and self.observable != "radius":
            raise ConfigError(f"curve {self.curve.name!r} observes {self.observable!r}: give "
                              "its initial radius R0 (a number or a parameter name, shared "
                              "with the radius curve of the same condition)")
        if self.t_start is not None and not (math.isfinite(self.t_start)
                                             and self.t_start >= 0):
            raise ConfigError(f"curve {self.curve.name!r}: t_start must be a day >= 0, got "
                              f"{self.t_start!r}")
        if (self.t_sim < -1e-12).any():
            raise DataError(f"curve {self.curve.name!r}: data at day {self.curve.t0:g} come "
                            f"before the simulation start t_start = {self.t_start:g}")
        span = float(self.t_sim[-1]) if len(self.t_sim) else 0.0
        if not span > 0:
            raise DataError(
                f"curve {self.curve.name!r} ({self.curve.condition}): its {len(self.t_sim)} "
                f"data point(s) span no time (simulated time 0 to {span:g} day), so there "
                "is nothing to fit; a curve needs data at two or more times")

    @property
    def observable_object(self):
        """The :class:`~spheroid.model.observables.Observable` of the curve."""
        from ..model.observables import get_observable

        try:
            return get_observable(self.observable)
        except ParameterError as exc:
            raise ConfigError(f"curve {self.curve.name!r}: {exc}") from None

    @property
    def t_origin(self) -> float:
        """Day of the experiment at which the simulation starts."""
        return float(self.t_start) if self.t_start is not None else self.curve.t0

    @property
    def initial_radius(self) -> float | str:
        """The stated R0 (number or parameter name), else the first measured radius."""
        return self.R0 if self.R0 is not None else self.curve.R0

    def initial_radius_value(self, values: dict[str, float]) -> float:
        """R0 [µm] at the parameter values ``values``."""
        r = self.initial_radius
        return float(values[r]) if isinstance(r, str) else float(r)

    @property
    def parameter_names(self) -> list[str]:
        """Names of parameters the curve refers to (load, R0, observation)."""
        names = list(self.load.parameter_names)
        if isinstance(self.R0, str):
            names.append(self.R0)
        names += [v for v in self.observation.values() if isinstance(v, str)]
        return names

    def observation_values(self, values: dict[str, float]) -> dict[str, float]:
        """The observable's parameters at ``values`` (mapped names, same-name parameters,
        declared defaults), plus both thresholds c_i, c_n when ``values`` has them (so
        that c_n < c_i is enforced)."""
        out = {}
        for p in self.observable_object.parameters:
            spec = self.observation.get(p.name, p.name)
            if isinstance(spec, str):
                if spec in values:
                    out[p.name] = float(values[spec])
            else:
                out[p.name] = float(spec)
        for k in ("c_i", "c_n"):
            if k in values and k not in out:
                out[k] = float(values[k])
        return out

    @property
    def t_sim(self) -> np.ndarray:
        """Data times on the simulation axis, t − t_start [day] (replicates repeated)."""
        return self.curve.t - self.t_origin

    @functools.cached_property
    def t_sim_unique(self) -> np.ndarray:
        """The distinct data times on the simulation axis (one model value each)."""
        return np.asarray(getattr(self.curve, "t_unique", self.curve.t)) - self.t_origin

    @functools.cached_property
    def inverse(self) -> np.ndarray:
        """Index into :attr:`t_sim_unique` of every data point."""
        inv = getattr(self.curve, "inverse", None)
        return np.arange(self.curve.n) if inv is None else np.asarray(inv)

    @property
    def residual(self) -> str:
        """``"relative"`` or ``"absolute"``: how the observable's residuals are measured."""
        return self.observable_object.residual

    def dense_times(self, n: int = 81) -> np.ndarray:
        """Times [day, simulation axis] of the smooth curves used for bands and plots."""
        return np.linspace(0.0, float(self.t_sim[-1]), n)

    def make_load(self, values: dict[str, float]):
        k = self.load.kind
        switches = {key: self.load.value(key, values) for key in ("applied_at", "removed_at")
                    if key in self.load.values}
        if k == "free":
            base = Free()
        elif k == "pressure":
            base = Pressure(P_ext=self.load.value("P_ext", values))
        elif k in ("gel", "release"):
            R_ref = self.load.value("R_ref", values) if "R_ref" in self.load.values else None
            base = Gel(c_H=self.load.value("c_H", values), R_ref=R_ref)
            if k == "release":
                switches = {"removed_at": self.load.value("T", values)}
        else:  # a plug-in load (defaults for the keys not given)
            from ..model.loads import load_plugin

            base = load_plugin(k)(**{key: self.load.value(key, values)
                                     for key in self.load.values if key not in switches})
        if not switches:
            return base
        shift = self.t_origin if self.release_origin == "experiment" else 0.0
        end = float(self.t_sim[-1])
        on = switches.get("applied_at", 0.0) - (shift if "applied_at" in switches else 0.0)
        off = switches["removed_at"] - shift if "removed_at" in switches else math.inf
        if off <= 0 or on >= end or off <= on:  # never in force within the curve
            return Free()
        steps = [(0.0, base)] if on <= 0 else [(0.0, Free()), (on, base)]
        if off < end:
            steps.append((off, Free()))
        return steps[0][1] if len(steps) == 1 else Protocol(tuple(steps))

    def run_config(self, problem: FitProblem, values: dict[str, float], params: Parameters,
                   law_values: dict[str, float], times, profile_times=()):
        """The run of this curve at the parameter values ``values``: a
        :class:`~spheroid.io.config.RunConfig` sampled at ``times`` [day, simulation axis]
        (the curve is a run whose free parameters the fit sets)."""
        from ..io.config import RunConfig

        times = tuple(float(t) for t in times)
        t_end = max(times) if times else math.nan
        return RunConfig(model=problem.model, parameters=params, R0=self.initial_radius_value(
            values), load=self.make_load(values), t_end=t_end, output_interval=t_end,
            options=problem.options, growth=problem.growth, growth_parameters=law_values,
            times=times, profile_times=tuple(float(t) for t in profile_times))

    def simulation_key(self, values: dict[str, float]) -> tuple:
        """Curves with equal keys are computed from one simulation."""
        return (self.load.kind, tuple(sorted((k, self.load.value(k, values))
                                             for k in self.load.values)),
                self.initial_radius_value(values), self.t_origin, self.release_origin)


@dataclass(frozen=True, eq=False)
class FitProblem:
    """Curves sharing tumour parameters, the free parameters and the fixed ones.

    Parameters
    ----------
    model : {"incompressible", "compressible"}
    targets : tuple of Target
    free : tuple of FreeParameter
    fixed : dict
        Values of the parameters that are not fitted.
    objective : {"relative", "least_squares"}
    options : SolverOptions
        Solver settings of every simulation of the search.
    name : str
        Label (e.g. the stage name).
    growth : str or GrowthLaw
        Growth law of every simulation (default the paper's); its parameters may be free
        or fixed like the tumour parameters.
    """

    model: str
    targets: tuple[Target, ...]
    free: tuple[FreeParameter, ...]
    fixed: dict[str, float]
    objective: str = "relative"
    options: SolverOptions = field(default_factory=lambda: SolverOptions(N=40, dt_max=0.05))
    name: str = "fit"
    growth: Any = "paper"

    def __post_init__(self) -> None:
        object.__setattr__(self, "targets", tuple(self.targets))
        object.__setattr__(self, "free", tuple(self.free))
        object.__setattr__(self, "fixed", {k: float(v) for k, v in self.fixed.items()})
        if self.objective not in OBJECTIVES:
            raise ConfigError(f"objective must be one of {', '.join(OBJECTIVES)}, got "
                              f"{self.objective!r}")
        if self.model not in ("incompressible", "compressible"):
            raise ConfigError(f"model must be 'incompressible' or 'compressible', got "
                              f"{self.model!r}")
        if not self.targets:
            raise ConfigError("a fit needs at least one curve")
        names = [p.name for p in self.free]
        if len(set(names)) != len(names):
            raise ConfigError(f"free parameters listed twice: {names}")
        both = set(names) & set(self.fixed)
        if both:
            raise ConfigError(f"parameters both free and fixed: {sorted(both)}")
        known = set(names) | set(self.fixed)
        for t in self.targets:
            for pname in t.parameter_names:
                if pname not in known:
                    raise ConfigError(f"curve {t.curve.name!r}: parameter {pname!r} is "
                                      "neither free nor fixed (the curve's load, R0 or "
                                      f"observation names it); known: {sorted(known)}")
        try:
            self.law.require_model(self.model)
        except ParameterError as exc:
            raise ConfigError(str(exc)) from None
        law_names = set(self.law_parameter_names)
        clash = law_names & set(TUMOUR_PARAMETERS)
        if clash:
            raise ConfigError(f"growth-law parameter(s) {sorted(clash)} clash with tumour "
                              "parameter names")
        tum = known & set(TUMOUR_PARAMETERS)
        if "D" in tum and "L" in tum:
            raise ConfigError("give either 'D' or 'L' (D = L^2), not both")
        for need in ("eta", "k", "gamma_c"):
            if need not in tum:
                raise ConfigError(f"tumour parameter {need!r} must be free or fixed")
        if "D" not in tum and "L" not in tum:
            raise ConfigError("tumour parameter 'L' (or 'D') must be free or fixed")
        if (self.model == "compressible") != ("K" in tum):
            raise ConfigError("the compressible model needs 'K' (free or fixed) and the "
                              "incompressible model must not have it")

    @property
    def law(self):
        """The growth law (:class:`~spheroid.model.growth.GrowthLaw`) of every simulation."""
        from ..model.growth import growth_law

        return growth_law(self.growth)

    @property
    def law_parameter_names(self) -> tuple[str, ...]:
        """Parameters of the growth law (free or fixed like the tumour parameters)."""
        from ..model.growth import growth_law

        return growth_law(self.growth).parameter_names

    def growth_parameters(self, values: dict[str, float]) -> dict[str, float]:
        """The growth-law parameters among ``values``."""
        return {k: float(values[k]) for k in self.law_parameter_names if k in values}

    @property
    def names(self) -> list[str]:
        """Names of the free parameters (order of a point)."""
        return [p.name for p in self.free]

    @property
    def m(self) -> int:
        """Number of fitted parameters."""
        return len(self.free)

    @property
    def n(self) -> int:
        """Number of data points of the group."""
        return sum(t.curve.n for t in self.targets)

    def values(self, x) -> dict[str, float]:
        """All parameter values (fixed and free) at point ``x``."""
        d = dict(self.fixed)
        d.update({p.name: float(v) for p, v in zip(self.free, x, strict=True)})
        return d

    def tumour_parameters(self, values: dict[str, float]) -> Parameters:
        kw = {k: values[k] for k in TUMOUR_PARAMETERS if k in values and k != "L"}
        if "L" in values:
            kw["D"] = values["L"] ** 2
        return Parameters(**kw)

    @functools.cached_property
    def data_values(self) -> np.ndarray:
        """Measured values of every data point, curves concatenated."""
        return np.concatenate([np.asarray(t.curve.R, dtype=float) for t in self.targets])

    @functools.cached_property
    def point_observables(self) -> np.ndarray:
        """The observable of every data point."""
        return np.concatenate([[t.observable] * t.curve.n for t in self.targets]).astype(str)

    @functools.cached_property
    def point_groups(self) -> np.ndarray:
        """Integer code of every point's observable (index in :attr:`observables`)."""
        names = self.observables
        return np.concatenate([np.full(t.curve.n, names.index(t.observable))
                               for t in self.targets])

    @functools.cached_property
    def point_relative(self) -> np.ndarray:
        """True where a point's residual is relative (lengths), False where absolute."""
        return np.concatenate([np.full(t.curve.n, t.residual == "relative")
                               for t in self.targets])

    @functools.cached_property
    def observables(self) -> list[str]:
        """The observables of the curves, in order of first appearance."""
        return list(dict.fromkeys(t.observable for t in self.targets))

    def model_values(self, rec: dict[str, Any] | None) -> np.ndarray | None:
        """Simulated values at every data point (replicates expanded) of a record of
        :func:`evaluate_point`; ``None`` for a failed point."""
        if rec is None or rec.get("status") != "success" or rec.get("R") is None:
            return None
        return np.concatenate([np.asarray(r, dtype=float)[t.inverse]
                               for t, r in zip(self.targets, rec["R"], strict=True)])

    def fingerprint(self) -> str:
        """Hash of everything that determines the result of a point (for the cache):
        package version, model, objective, parameters, solver options and data."""
        from ..core.version import __version__

        desc = {
            "version": __version__, "model": self.model, "objective": self.objective,
            "growth": self.growth if isinstance(self.growth, str) else self.growth.name,
            "fixed": self.fixed,
            "free": [p.name for p in self.free], "options": self.options.to_dict(),
            "targets": [{"curve": t.curve.to_dict(), "load": [t.load.kind, t.load.values],
                         "R0": t.initial_radius, "origin": t.release_origin,
                         **({"observable": t.observable, "observation": t.observation,
                             "t_start": t.t_origin} if t.observable != "radius"
                            or t.t_start is not None else {})}
                        for t in self.targets],
        }
        blob = json.dumps(desc, sort_keys=True, default=str).encode()
        return hashlib.sha1(blob).hexdigest()[:16]


def point_key(x) -> str:
    """Cache key of a point: its values to 12 significant digits."""
    return ",".join(f"{float(v):.12g}" for v in x)


def _simulate_group(problem: FitProblem, targets, values, params, law_values):
    """One simulation shared by ``targets`` (same load, R0, start); per target the model
    values at its distinct data times and on its dense times, or a failure (status,
    message)."""
    first = targets[0]
    structure = any(t.observable != "radius" for t in targets)
    data_t = np.unique(np.concatenate([t.t_sim_unique for t in targets]))
    dense_t = np.unique(np.concatenate([t.dense_times() for t in targets])) if structure \
        else np.zeros(0)
    res = run_point(first.run_config(problem, values, params, law_values, data_t, dense_t),
                    keep_solution=structure)
    if res.status != "success":  # vanished or failed: infinitely bad
        return res.status, f"{first.curve.name}: {res.message}", None
    out = []
    for t in targets:
        at_t, dense_t = t.t_sim_unique, t.dense_times()
        both = np.concatenate([at_t, dense_t])  # one evaluation for both sets of times
        if t.observable == "radius":
            v = res.radius_at(both)
        else:
            v = t.observable_object.evaluate(res.solution, both, t.observation_values(values))
        out.append((v[:at_t.size], v[at_t.size:]))
    return "success", "", out


def evaluate_point(problem: FitProblem, x) -> dict[str, Any]:
    """Simulate all curves of ``problem`` at point ``x``.

    Curves with the same load, initial radius and start (e.g. the radius, inhibited and
    necrotic fraction of one seeding condition) are computed from one simulation.

    Returns
    -------
    dict
        ``x`` (list), ``key``, ``objective`` (the problem's objective), ``ERR`` (Σ|rᵢ|
        with the residual each observable declares: relative for lengths, absolute for
        fractions), ``RSS`` (Σ(yᵢ(model) − yᵢ)², µm² for radii), ``RSS_rel`` (Σrᵢ²),
        ``m2ll`` (−2 log L of Gaussian residuals with one σ per observable, maximised
        over each σ), ``status`` (``"success"`` or the first failure: a solver status,
        ``"vanished"``, ``"invalid"`` for parameters out of range, ``"error"``),
        ``message``, ``R`` (per curve, model values at its distinct data times: for a
        curve with replicates one value per time; :meth:`FitProblem.model_values`
        expands them to every point) and ``R_dense`` (per curve, at
        :meth:`Target.dense_times`), ``wall_s``. A failure has ERR = RSS = inf: it is
        infinitely bad and never raises.
    """
    from ..model.observables import check_thresholds

    t_start = time.perf_counter()
    x = [float(v) for v in x]
    out: dict[str, Any] = {"x": x, "key": point_key(x), "status": "success", "message": ""}
    R_all: list[list[float]] = [[] for _ in problem.targets]
    R_dense: list[list[float]] = [[] for _ in problem.targets]
    try:
        values = problem.values(x)
        check_thresholds(values)
        params = problem.tumour_parameters(values)
        law_values = problem.growth_parameters(values)
        groups: dict[tuple, list[int]] = {}
        for i, t in enumerate(problem.targets):
            groups.setdefault(t.simulation_key(values), []).append(i)
        for idx in groups.values():
            status, message, got = _simulate_group(
                problem, [problem.targets[i] for i in idx], values, params, law_values)
            if status != "success":
                out["status"], out["message"] = status, message
                break
            for i, (at, dense) in zip(idx, got, strict=True):
                R_all[i] = np.asarray(at, dtype=float).tolist()
                R_dense[i] = np.round(np.asarray(dense, dtype=float), 6).tolist()
    except ParameterError as exc:
        out["status"], out["message"] = "invalid", str(exc)
    except Exception as exc:  # noqa: BLE001 -- a failed point is an outcome, not a crash
        out["status"], out["message"] = "error", f"{type(exc).__name__}: {exc}"
    if out["status"] == "success":
        out["R"] = R_all
        Rm = problem.model_values(out)
        Rd = problem.data_values
        rel = problem.point_relative
        groups_pt = problem.point_groups
        r = residuals(Rm, Rd, rel)
        ok = bool(np.all(np.isfinite(r)))
        out["ERR"] = float(np.sum(np.abs(r))) if ok else math.inf
        out["RSS"] = sum_of_squares(Rm, Rd)
        out["RSS_rel"] = float(np.sum(r ** 2)) if ok else math.inf
        out["m2ll"] = profiled_gaussian(r, groups_pt)
        out["objective"] = (0.5 * out["m2ll"] if problem.objective == "profiled" else
                            objective_value(problem.objective, Rm, Rd, relative=rel,
                                            groups=groups_pt))
        out["R_dense"] = R_dense
        if not math.isfinite(out["objective"]) or not ok:
            out["status"], out["message"] = "nonfinite", "non-finite model value at a data time"
    if out["status"] != "success":
        out.update(ERR=math.inf, RSS=math.inf, RSS_rel=math.inf, m2ll=math.inf,
                   objective=math.inf, R=None, R_dense=None)
    out["wall_s"] = time.perf_counter() - t_start
    return out
