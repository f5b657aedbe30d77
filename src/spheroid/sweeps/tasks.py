"""Tasks for the sweep engine: a simulation per point, and a near-zero-cost task.

A task is a picklable callable ``point -> result dict`` (see :mod:`.engine`).
:class:`SimulationTask` maps a point — overrides of a base run configuration — to one
:func:`spheroid.simulate` call and returns R(t) on a common time grid, the status and
message, summary quantities and optionally profiles. :func:`null_task` measures the
engine's own overhead in the benchmark. (The test doubles of the engine, which fail,
raise or kill their own process on purpose, live in ``tests/sweep_doubles.py``.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError
from ..model.loads import LoadLike
from ..model.parameters import Parameters
from ..radial.runner import varying_names
from ..radial.simulate import _output_times
from ..radial.solution import FIELD_INFO
from ..radial.solvers.grid import make_grid
from ..radial.solvers.options import SolverOptions, resolve_options

__all__ = ["SimulationTask", "SWEEPABLE", "PARAMETER_NAMES", "LOAD_NAMES", "null_task",
           "StandInTask"]

_VARYING = varying_names()
#: tumour parameters a point can set (the fields of Parameters, and L = sqrt(D))
PARAMETER_NAMES = _VARYING["parameters"]
#: load keys a point can set (the numeric fields of the load classes, release_time)
LOAD_NAMES = _VARYING["load"]
RUN_NAMES = ("R0", "t_end")
#: every name a simulation sweep can vary (plus the parameters of the task's growth law)
SWEEPABLE = PARAMETER_NAMES + LOAD_NAMES + RUN_NAMES
SUMMARIES = ("R_final", "R_max", "R_min", "t_final", "n_steps")
_MU = "in units of the tumour shear modulus mu (mu = 1), not Pa"
#: CF-style attributes of every sweepable name (the design's coordinates in a store)
SWEEP_NAME_ATTRS: dict[str, dict[str, str]] = {
    "eta": {"long_name": "growth-rate scaling eta", "units": "day-1",
            "units_note": "per day per unit of the shear modulus mu"},
    "k": {"long_name": "chemical energy coefficient k", "units": "1", "units_note": _MU},
    "gamma_c": {"long_name": "nutrient uptake rate gamma_c", "units": "day-1"},
    "D": {"long_name": "nutrient diffusion coefficient D = L^2", "units": "um2 day-1"},
    "L": {"long_name": "nutrient diffusion length L", "units": "um"},
    "beta": {"long_name": "rearrangement rate beta", "units": "day-1"},
    "K": {"long_name": "bulk modulus K", "units": "1", "units_note": _MU},
    "c_H": {"long_name": "gel stiffness c_H", "units": "1", "units_note": _MU},
    "P_ext": {"long_name": "applied pressure P_ext", "units": "1", "units_note": _MU},
    "R_ref": {"long_name": "stress-free radius of the gel", "units": "um"},
    "release_time": {"long_name": "time the load is removed", "units": "day"},
    "R0": {"long_name": "initial radius", "units": "um"},
    "t_end": {"long_name": "end time", "units": "day"},
}


def apply_load_overrides(load: LoadLike, ov: dict[str, float]) -> LoadLike:
    """``load`` with the load keys of ``ov`` set (c_H, R_ref, P_ext, removed_at or its
    old spelling release_time): :func:`spheroid.io.config.set_load_values`."""
    from ..io.config import OLD_SWITCH_KEYS, SWITCH_KEYS, set_load_values

    keys = {k: v for k, v in ov.items()
            if k in LOAD_NAMES or k in SWITCH_KEYS or k in OLD_SWITCH_KEYS}
    return set_load_values(load, keys)


@dataclass(frozen=True, init=False)
class SimulationTask:
    """One simulation per sweep point: a base :class:`~spheroid.io.config.RunConfig` and
    the values a point sets in it.

    A point sets values by path (:func:`spheroid.io.config.run_path`): ``parameters.k``,
    ``load.c_H``, ``load.removed_at``, ``growth.g0``, ``initial.R0``, ``time.t_end``; the
    old bare names (``k``, ``c_H``, ``release_time``, ``R0``, ...: :data:`SWEEPABLE`)
    still work, with a deprecation message when the task is made from a configuration.
    Everything else is the base run.

    Parameters
    ----------
    base : RunConfig
        The base run. (The former fields ``model, parameters, R0, load, t_end,
        output_interval, options, growth, growth_parameters`` are still accepted as
        keywords and read as attributes; they are the base run's.)
    t_grid_end : float, optional
        End [day] of the common time grid when ``t_end`` is swept (the largest swept
        value). R is NaN after the time a point reached (its own end time, or where it
        vanished or broke down; ``t_final`` says which time that was).
    profiles : tuple of str
        Fields (e.g. ``"sigma_rr"``, ``"c"``) to store on (time, ξ) for every point.

    Returns (per call)
    ------------------
    dict with ``status``, ``message``, ``R`` (on :attr:`time`; the convention of
    :mod:`spheroid.radial.runner`: 0 after the tumour vanished, NaN after a failure or after the
    point's own t_end), ``R_final``, ``R_max``, ``R_min`` [µm] (over the simulated
    times), ``t_final`` [day] (time reached), ``n_steps``, and the profiles.
    """

    base: Any
    t_grid_end: float | None = None
    profiles: tuple[str, ...] = ()

    sweep_name = "spheroid.simulate"

    def __init__(self, model: str | None = None, parameters: Parameters | None = None,
                 R0: float | None = None, load: LoadLike | None = None,
                 t_end: float | None = None, output_interval: float | None = None,
                 options: SolverOptions | None = None, t_grid_end: float | None = None,
                 profiles: tuple[str, ...] = (), growth: Any = "paper",
                 growth_parameters=(), *, base=None) -> None:
        from ..io.config import RunConfig

        if base is None:
            missing = [n for n, v in (("model", model), ("parameters", parameters),
                                      ("R0", R0), ("load", load), ("t_end", t_end),
                                      ("output_interval", output_interval)) if v is None]
            if missing:
                raise ConfigError(f"SimulationTask needs a base run (base=RunConfig) or "
                                  f"the fields {missing}")
            base = RunConfig(model=model, parameters=parameters, R0=float(R0), load=load,
                             t_end=float(t_end), output_interval=float(output_interval),
                             options=SolverOptions() if options is None else options,
                             growth=growth, growth_parameters=dict(growth_parameters))
        elif not isinstance(base, RunConfig):
            raise ConfigError(f"SimulationTask base must be a RunConfig, got {base!r}")
        # the base model's N and dt_max for every point (one grid for the store)
        base = base.replace(options=resolve_options(base.options, base.model))
        object.__setattr__(self, "base", base)
        object.__setattr__(self, "t_grid_end", t_grid_end)
        object.__setattr__(self, "profiles", tuple(profiles))
        unknown = [p for p in self.profiles if p not in FIELD_INFO]
        if unknown:
            raise ConfigError(f"profile field(s) {unknown} unknown; allowed: "
                              f"{', '.join(FIELD_INFO)}")

    # the base run's fields, read as before
    model = property(lambda self: self.base.model)
    parameters = property(lambda self: self.base.parameters)
    R0 = property(lambda self: self.base.R0)
    load = property(lambda self: self.base.load)
    t_end = property(lambda self: self.base.t_end)
    output_interval = property(lambda self: self.base.output_interval)
    options = property(lambda self: self.base.options)
    growth = property(lambda self: self.base.growth)
    growth_parameters = property(
        lambda self: tuple(sorted(dict(self.base.growth_parameters).items())))

    @classmethod
    def from_config(cls, config: Any, *, names: tuple[str, ...] = (),
                    t_grid_end: float | None = None,
                    profiles: tuple[str, ...] = (), growth: Any = None,
                    growth_parameters: dict[str, float] | None = None) -> SimulationTask:
        """From a :class:`~spheroid.io.config.RunConfig`, a TOML path or a parsed dict.

        ``names`` (the swept paths) are checked against the run's paths and the
        parameters of the growth law ``growth``; bare names of the former spelling give
        one :class:`DeprecationWarning` naming the paths. ``growth`` and
        ``growth_parameters`` default to the configuration's ``[growth]`` table (the
        paper's law without one).
        """
        from ..io.config import RunConfig, deprecated_names, load_config
        from ..model.growth import growth_law

        if not isinstance(config, RunConfig):
            config = load_config(config if isinstance(config, dict) else Path(config),
                                 extra_sections=("sweep",))
        if growth is None:  # the configuration's [growth] table (the paper's law if none)
            growth = config.growth
            if growth_parameters is None:
                growth_parameters = dict(config.growth_parameters)
        law = growth_law(growth)
        law.theta(growth_parameters)  # validated here, before any point runs
        check_names(names, law.parameter_names, _plugin_names(config.load))
        deprecated_names(names, law.parameter_names, _plugin_names(config.load),
                         where="sweep")
        # the store keeps R, summaries and profiles, not the per-output energy budget that
        # `spheroid run` configs switch on (it would cost more than the simulation)
        base = config.replace(options=config.options.replace(diagnostics=False),
                              growth=growth, growth_parameters=dict(growth_parameters or {}),
                              extra={}, times=None, profile_times=(), fields=())
        return cls(base=base, t_grid_end=t_grid_end, profiles=tuple(profiles))

    # ------------------------------------------------------------------ store schema
    @property
    def time(self) -> np.ndarray:
        """The common time grid [day] of R."""
        end = max(self.t_end, self.t_grid_end or 0.0)
        return _output_times(end, self.output_interval, None)

    @property
    def output_coords(self) -> dict[str, np.ndarray]:
        c = {"time": self.time}
        if self.profiles:
            c["xi"] = make_grid(self.options.N)
        return c

    @property
    def output_dims(self) -> dict[str, tuple[tuple[str, ...], Any]]:
        d: dict[str, tuple[tuple[str, ...], Any]] = {"R": (("time",), np.float64)}
        for s in SUMMARIES:
            d[s] = ((), np.float64)
        for p in self.profiles:
            d[p] = (("time", "xi"), np.float64)
        return d

    @property
    def output_attrs(self) -> dict[str, dict[str, str]]:
        """CF-style ``long_name`` and ``units`` of every output, coordinate and sweepable
        name (recorded in the store; quantities in units of μ carry ``units_note``)."""
        from ..io.config import path_of
        from ..radial.solution import variable_attrs

        d = dict(SWEEP_NAME_ATTRS)
        d.update({path_of(k): v for k, v in SWEEP_NAME_ATTRS.items()})
        d.update({
            "R": {"long_name": "tumour radius R at the sample times (NaN after a failure, "
                  "0 after vanishing)", "units": "um"},
            "time": {"long_name": "time", "units": "day"},
            "xi": {"long_name": "rescaled radius xi = r/R", "units": "1"},
            "R_final": {"long_name": "radius at the last saved time", "units": "um"},
            "R_max": {"long_name": "largest saved radius", "units": "um"},
            "R_min": {"long_name": "smallest saved radius", "units": "um"},
            "t_final": {"long_name": "last saved time", "units": "day"},
            "n_steps": {"long_name": "time steps taken", "units": "1"},
        })
        for p in self.profiles:
            d[p] = variable_attrs(p)
        from ..model.growth import growth_law

        law = growth_law(self.growth) if isinstance(self.growth, str) else self.growth
        for par in law.parameters:
            for key in (par.name, f"growth.{par.name}"):
                d.setdefault(key, {"long_name": f"{law.name} growth-law parameter "
                                   f"{par.name}: {par.meaning}", **_cf_unit(par.unit)})
        return d

    def config_dict(self) -> dict[str, Any]:
        """The base configuration as plain data (recorded in the store)."""
        law = self.growth if isinstance(self.growth, str) else self.growth.name
        return {"model": self.model, "parameters": self.parameters.to_dict(),
                "growth": law, "growth_parameters": dict(self.growth_parameters),
                "R0": self.R0, "load": self.load.to_dict(), "t_end": self.t_end,
                "output_interval": self.output_interval, "options": self.options.to_dict(),
                "t_grid_end": self.t_grid_end, "profiles": list(self.profiles)}

    # ------------------------------------------------------------------ one point
    def point_config(self, point: dict[str, float],
                     law_names: tuple[str, ...] | None = None):
        """The :class:`~spheroid.io.config.RunConfig` of ``point`` (the base run with the
        point's values set; validated, raises on bad values)."""
        from ..io.config import _with_values

        law_names = self.law_parameter_names if law_names is None else law_names
        check_names(tuple(point), law_names, _plugin_names(self.base.load))
        return _with_values(self.base, point, warn=False)

    def inputs(self, point: dict[str, float],
               law_names: tuple[str, ...] | None = None) -> dict[str, Any]:
        """The simulate() arguments of ``point`` (validated; raises on bad values)."""
        c = self.point_config(point, law_names)
        return {"parameters": c.parameters, "model": c.model,
                "growth_parameters": dict(c.growth_parameters), "load": c.load,
                "R0": c.R0, "t_end": c.t_end}

    @property
    def law_parameter_names(self) -> tuple[str, ...]:
        """The parameters of the task's growth law (a point may set them)."""
        from ..model.growth import growth_law

        return growth_law(self.growth).parameter_names

    def __call__(self, point: dict[str, float]) -> dict[str, Any]:
        """One point: the batch entry on a batch of one (so both give the same bits)."""
        return next(self._run([point], refused="raise"))

    def batch(self, points: list[dict[str, float]]):
        """Many points in one call: the executors' batch entry (one chunk per call).

        The points run on the solvers' batch entry (:mod:`spheroid.radial.solvers.batch`): the
        worker process's context of this task's structure (grid, growth law, compiled
        kernels, the model object), made once and kept across chunks; results
        are written into arrays preallocated for the whole chunk (R on (point, time),
        the summaries, the profiles); each point's outcome is yielded as soon as it is
        finished (a dict whose arrays are rows of those), so an executor can send it on
        at once. A point whose inputs are refused yields status ``error`` with the
        reason (as :func:`~.executors.call_task` records the exception of a single
        call) and the next point runs: a failed point fails alone.
        """
        return self._run(points, refused="record")

    def _run(self, points, refused: str):
        from ..radial.solvers.batch import BatchPoint, context_for

        points = list(points)
        law_names = self.law_parameter_names
        out = None
        for j, point in enumerate(points):
            try:
                args = self.inputs(point, law_names)
            except Exception as exc:  # bad point values: this point only
                if refused == "raise":
                    raise
                yield {"status": "error", "message": f"{type(exc).__name__}: {exc}"}
                continue
            # the process's context of this structure (one per model: a point may set
            # K), kept across chunks
            ctx = context_for(args["model"], self.options, self.time, growth=self.growth,
                              fields=self.profiles)
            if out is None:  # the chunk's arrays (the same grid for every model)
                out = ctx.outputs(len(points))
            ctx.run(BatchPoint(args["parameters"], args["load"], args["R0"],
                               args["t_end"], args["growth_parameters"]), out, j)
            result: dict[str, Any] = {"status": out.status[j], "message": out.message[j],
                                      "R": out.R[j]}
            for s, a in zip(SUMMARIES, (out.R_last, out.R_max, out.R_min, out.t_final,
                                        out.n_steps), strict=True):
                result[s] = float(a[j])
            if out.status[j] in ("invalid", "error"):
                result["n_steps"] = math.nan
            for p in self.profiles:
                result[p] = out.fields[p][j]
            yield result


def _cf_unit(unit: str) -> dict[str, str]:
    """A CF-style ``units`` (and ``units_note``) for a unit written as in the package
    (``"1/day"``, ``"mu"``, ``"1/(day*mu)"``, ``"um"``, ``"1"``)."""
    table = {"1/day": {"units": "day-1"}, "1": {"units": "1"}, "um": {"units": "um"},
             "day": {"units": "day"}, "um^2/day": {"units": "um2 day-1"},
             "mu": {"units": "1", "units_note": _MU},
             "1/(day*mu)": {"units": "day-1",
                            "units_note": "per day per unit of the shear modulus mu"}}
    return dict(table.get(unit, {"units": "1", "units_note": f"in units of {unit}"}))


def _plugin_names(load) -> tuple[str, ...]:
    from ..io.config import _plugin_parameter_names

    return _plugin_parameter_names(load)


def check_names(names: tuple[str, ...], law_names: tuple[str, ...] = (),
                load_names: tuple[str, ...] = ()) -> None:
    """Raise :class:`ConfigError` for a swept name that is no path into the run
    (:func:`spheroid.io.config.run_path`; ``law_names``: the parameters of the growth law,
    ``load_names``: those of a plug-in load)."""
    from ..io.config import path_of

    paths = []
    for n in names:
        try:
            paths.append(path_of(n, tuple(law_names), tuple(load_names)))
        except ConfigError as exc:
            law = f", growth-law parameters ({', '.join(law_names)})" if law_names else ""
            raise ConfigError(f"cannot sweep {n!r}; a simulation sweep varies parameters "
                              f"({', '.join(PARAMETER_NAMES)}), load keys "
                              f"({', '.join(LOAD_NAMES)}){law} or {', '.join(RUN_NAMES)}, "
                              f"written as paths 'table.key' ({exc})") from None
    if "parameters.D" in paths and "parameters.L" in paths:
        raise ConfigError("sweep either 'D' or 'L' (D = L^2), not both")
    if len(set(paths)) < len(paths):
        raise ConfigError(f"the swept names {list(names)} name one value twice")


# --------------------------------------------------------------------------- synthetic

def null_task(point: dict[str, float]) -> dict[str, Any]:
    """Near-zero-cost task (measures the engine's scheduling overhead per point)."""
    return {"value": 0.0}


@dataclass(frozen=True)
class StandInTask:
    """A near-zero-cost stand-in with the outputs of a simulation: measures the engine and
    its store at scale (memory, per-point overhead) where the physics would take hours.

    Returns ``R`` on ``n_time`` daily times, ``R(t) = 50 (1 + s t / 10)`` with ``s`` the
    sum of the point's values, ``R_final`` and a ``status``/``message`` like a
    simulation's; :meth:`batch` fills preallocated arrays as
    :meth:`SimulationTask.batch` does.
    """

    n_time: int = 26

    sweep_name = "spheroid.sweeps.stand-in"

    @property
    def output_coords(self) -> dict[str, np.ndarray]:
        return {"time": np.arange(self.n_time, dtype=float)}

    @property
    def output_dims(self) -> dict[str, tuple[tuple[str, ...], Any]]:
        return {"R": (("time",), np.float64), "R_final": ((), np.float64)}

    def __call__(self, point: dict[str, float]) -> dict[str, Any]:
        return next(self.batch([point]))

    def batch(self, points):
        points = list(points)
        t = np.arange(self.n_time, dtype=float)
        R = np.empty((len(points), self.n_time))
        for j, p in enumerate(points):
            R[j] = 50.0 * (1.0 + float(sum(p.values())) * t / 10.0)
            yield {"status": "success", "message": "stand-in", "R": R[j],
                   "R_final": float(R[j, -1])}
