r"""Parameter studies: one parameter swept, everything else fixed (paper Sec. 5.2).

:func:`parameter_study` runs :func:`~spheroid.radial.simulate.simulate` once per value of one
parameter — a tumour parameter (``eta``, ``k``, ``gamma_c``, ``D``, ``L``, ``beta``, ``K``)
or a load parameter (``c_H`` of a :class:`~spheroid.model.loads.Gel`, ``P_ext`` of a
:class:`~spheroid.model.loads.Pressure`) — and collects R(t) and the profiles of chosen
fields at chosen times into one :class:`xarray.Dataset`.

:func:`paper_study` sets up the paper's base cases (free growth and the 0.7 % gel with the
Table 1 parameters, 5000 Pa with the Table 2 parameters, T = 100 days) and its sweep
values (:data:`PAPER_SWEEPS`). :func:`case_study` runs a list of named single cases
(used by Figures 3-5).

The points are independent; :func:`run_specs` maps them with the sweep engine's map
executors (:mod:`spheroid.sweeps`; process pool over all cores by default).

Units: µm, day, stresses in units of μ.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr

from ..core.errors import ParameterError
from ..model.loads import Gel, LoadLike, Pressure
from ..model.parameters import Parameters, parameter_set
from ..radial.runner import varying_names
from ..radial.solution import FIELD_INFO
from ..radial.solvers.options import SolverOptions, resolve_options

__all__ = ["parameter_study", "paper_study", "case_study", "PAPER_CASES",
           "PAPER_SWEEPS", "STUDY_PARAMETERS", "LOAD_PARAMETERS", "paper_base",
           "Plan", "DEFAULT_FIELDS", "quick_options", "full_options"]

#: Parameters fields that can be swept (the fields of Parameters, and L = sqrt(D))
STUDY_PARAMETERS = varying_names()["parameters"]
#: load parameters that can be swept (and the load they belong to)
LOAD_PARAMETERS = {"c_H": Gel, "P_ext": Pressure}
#: profiles saved by default
DEFAULT_FIELDS = ("sigma_N", "gamma", "J_e", "v", "c")

#: the paper's base cases: case -> (parameter table, condition, R0 [µm], long name).
#: R0 is the first Helmlinger et al. (1997) data point (free: 75 µm at day 4;
#: 0.7 %/1 % gel: 50 µm at day 9) and the Montel et al. (2011) initial radius (100 µm).
PAPER_CASES: dict[str, tuple[str, str, float, str]] = {
    "free": ("table1", "free", 75.0, "free growth (Table 1)"),
    "gel-0.7%": ("table1", "gel-0.7%", 50.0, "0.7 % agarose gel (Table 1)"),
    "gel-1%": ("table1", "gel-1%", 50.0, "1 % agarose gel (Table 1)"),
    "free-table2": ("table2", "free", 100.0, "free growth (Table 2)"),
    "5000Pa": ("table2", "5000Pa", 100.0, "5000 Pa external pressure (Table 2)"),
}

#: the sweep values of the paper's studies (full run, quick run). The paper's figures are
#: not in its source, so the values are chosen to bracket the best-fit values of
#: Tables 1/2 and to include k = 1 (tumour shrinkage under 5000 Pa, Sec. 5.2.1) and
#: β = 0 (Sec. 5.2.2). K starts at 5: with K = 3 the compressible model breaks down
#: (J_e -> 0 at the rim, t ~ 3 day) under 5000 Pa at every resolution tried (N = 24, 100).
PAPER_SWEEPS: dict[str, tuple[tuple[float, ...], tuple[float, ...]]] = {
    "k": ((1.0, 1.5, 2.5, 3.5, 5.0), (1.0, 2.5, 5.0)),
    "beta": ((0.0, 0.02, 0.06, 0.1, 0.2), (0.0, 0.06, 0.2)),
    "K": ((5.0, 10.0, 30.0, 100.0), (5.0, 30.0)),
    "gamma_c": ((0.4, 0.8, 1.2, 1.6), (0.4, 1.6)),
    "L": ((40.0, 65.0, 90.0, 120.0), (40.0, 120.0)),
}

PAPER_T_END = 100.0  # days, as in the paper's parameter studies


def full_options() -> SolverOptions:
    """Solver options of the reference (full) run: N = 100, the default time step and
    backend (``"auto"``: the compiled path for the incompressible model)."""
    return SolverOptions(N=100)


def quick_options() -> SolverOptions:
    """Solver options of ``--quick``: N = 24 (time step as in the full run)."""
    return SolverOptions(N=24)


def paper_base(case: str, model: str) -> tuple[Parameters, LoadLike, float]:
    """(parameters, load, R0) of the paper's base ``case`` (see :data:`PAPER_CASES`)."""
    if case not in PAPER_CASES:
        raise ParameterError(f"unknown paper case {case!r}; allowed: {', '.join(PAPER_CASES)}")
    if model not in ("incompressible", "compressible"):
        raise ParameterError(f"'model' must be 'incompressible' or 'compressible', got "
                             f"{model!r}")
    table, condition, R0, _ = PAPER_CASES[case]
    ps = parameter_set(f"{table}-{model}")
    return ps.parameters, ps.load(condition), R0


# ----------------------------------------------------------------------------------------
# points

def _run_point(spec) -> dict[str, Any]:
    """Simulate one point (a :class:`~spheroid.io.config.RunConfig`) with
    :meth:`~spheroid.io.config.RunConfig.sample`; return R on its sample times (0 after
    vanishing, NaN after a failure: the runner's convention) and the profiles at its
    ``profile_times``. Never raises: a failure becomes its status."""
    res = spec.sample()
    return {"R": res.R, "profiles": res.profiles, "status": res.status,
            "message": res.message, "wall_s": res.wall_s}


def _point(parameters: Parameters, load: LoadLike, R0: float, t_end: float, model: str,
           options: SolverOptions, times, profile_times, fields, growth="paper",
           growth_parameters=None):
    """The :class:`~spheroid.io.config.RunConfig` of one study point."""
    from ..io.config import RunConfig

    return RunConfig(model=model, parameters=parameters, R0=float(R0), load=load,
                     t_end=float(t_end), output_interval=float(t_end), options=options,
                     growth=growth, growth_parameters=dict(growth_parameters or {}),
                     times=tuple(float(t) for t in times),
                     profile_times=tuple(float(t) for t in profile_times),
                     fields=tuple(fields))


def _failed_point(spec, status: str, message: str) -> dict[str, Any]:
    n_t, n_xi = len(spec.times), spec.options.N + 1
    return {"R": np.full(n_t, np.nan),
            "profiles": {f: np.full((len(spec.profile_times), n_xi), np.nan)
                         for f in spec.fields},
            "status": status, "message": message, "wall_s": 0.0}


def run_specs(specs: Sequence, workers: int | None = None,
              progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """Results of ``specs`` in their order, mapped by :func:`spheroid.sweeps.map_points`
    on ``workers`` processes (default: every core this process may use; 1: serially). A
    point whose worker died becomes a result with that status (NaN radius), never an
    exception."""
    from ..sweeps.engine import map_points
    from ..sweeps.executors import default_workers

    out = map_points(_run_point, list(specs), None,
                     workers=default_workers() if workers is None else int(workers),
                     progress=progress, on_error="return")
    return [r if isinstance(r, dict) and "R" in r else
            _failed_point(s, str(r.get("status")), str(r.get("message")))
            for s, r in zip(specs, out, strict=True)]


@dataclass(frozen=True)
class Plan:
    """The points of a study and how to assemble their results into a Dataset. Plans of
    several studies can be mapped together (one pool for all points) and assembled after."""

    specs: list
    assemble: Callable[[list], xr.Dataset]

    def key(self) -> str:
        """A hash of everything that determines the result (for caching)."""
        import hashlib

        return hashlib.sha256(repr(self.specs).encode()).hexdigest()[:16]

    def run(self, workers: int | None = None,
            progress: Callable[[int, int], None] | None = None) -> xr.Dataset:
        return self.assemble(run_specs(self.specs, workers, progress))


def _times(t_end: float, output_interval: float, profile_times) -> tuple[np.ndarray, tuple]:
    n = int(math.floor(t_end / output_interval + 1e-9))
    grid = output_interval * np.arange(n + 1)
    pts = tuple(float(p) for p in (profile_times if profile_times is not None else (t_end,)))
    for p in pts:
        if not 0.0 <= p <= t_end:
            raise ParameterError(f"profile time {p!r} is outside [0, t_end={t_end}]")
    t = np.unique(np.round(np.concatenate([grid, pts, [t_end]]), 9))
    return t, pts


def _assemble(dim: str, coord, specs: Sequence, results, attrs: dict,
              coord_attrs: dict | None = None) -> xr.Dataset:
    s0 = specs[0]
    t = np.asarray(s0.times)
    xi = np.linspace(0.0, 1.0, s0.options.N + 1)
    data = {
        "R": ((dim, "time"), np.stack([r["R"] for r in results]),
              {"long_name": "tumour radius R", "units": "um"}),
        "status": ((dim,), np.array([r["status"] for r in results], dtype=object)),
        "message": ((dim,), np.array([r["message"] for r in results], dtype=object)),
        "wall_s": ((dim,), np.array([r["wall_s"] for r in results]),
                   {"units": "s"}),
    }
    for f in s0.fields:
        long, units = FIELD_INFO.get(f, (f, ""))
        data[f] = ((dim, "profile_time", "xi"),
                   np.stack([r["profiles"][f] for r in results]),
                   {"long_name": long, "units": units})
    ds = xr.Dataset(
        {k: xr.Variable(v[0], v[1], v[2] if len(v) > 2 else {}) for k, v in data.items()},
        coords={dim: (dim, np.asarray(coord), coord_attrs or {}),
                "time": ("time", t, {"units": "day"}),
                "profile_time": ("profile_time", np.asarray(s0.profile_times),
                                 {"units": "day"}),
                "xi": ("xi", xi, {"long_name": "rescaled radius xi = r/R", "units": "1"})})
    ds.attrs.update({k: v for k, v in attrs.items() if v is not None})
    return ds


def _with_value(base, name: str, value: float):
    """The study point ``base`` with the value at path ``name`` set (the grammar of
    :func:`spheroid.io.config.run_path`; a bare name is a tumour or load parameter)."""
    from ..core.errors import ConfigError
    from ..io.config import path_of

    try:
        path = path_of(name, base.growth_law.parameter_names)
        return base.with_values({path: float(value)})
    except ConfigError as exc:
        raise ParameterError(f"cannot sweep {name!r}: {exc}") from None


def parameter_study(parameters: Parameters, name: str, values: Sequence[float],
                    load: LoadLike, R0: float, t_end: float, *, model: str | None = None,
                    options: SolverOptions | None = None,
                    profile_times: Sequence[float] | None = None,
                    fields: Sequence[str] = DEFAULT_FIELDS, output_interval: float = 1.0,
                    workers: int | None = None,
                    progress: Callable[[int, int], None] | None = None,
                    growth: Any = "paper", growth_parameters: dict | None = None,
                    _plan_only: bool = False) -> xr.Dataset:
    """Sweep one parameter and collect R(t) and profiles.

    Parameters
    ----------
    parameters : Parameters
        Base parameters; ``K`` set for the compressible model.
    name : str
        What to sweep: a path into the run (:func:`spheroid.io.config.run_path`:
        ``parameters.k``, ``load.c_H``, ``growth.g0``, ``initial.R0``, ...), or a bare
        tumour parameter (``eta, k, gamma_c, D, L, beta, K``) or load parameter (``c_H``
        of a gel, ``P_ext`` of a pressure load).
    values : sequence of float
        The swept values.
    load : Free, Gel, Pressure or Protocol
        Base load.
    R0 : float
        Initial radius [µm].
    t_end : float
        End time [day].
    model : {"incompressible", "compressible"}, optional
        Defaults to ``parameters.model``.
    options : SolverOptions, optional
        Solver options of every point.
    profile_times : sequence of float, optional
        Times [day] at which profiles are saved (default: ``t_end``).
    fields : sequence of str
        Profiles to save (names of :data:`spheroid.radial.solution.FIELD_INFO`).
    output_interval : float
        Spacing [day] of the saved radius.
    workers : int, optional
        Processes (default: all cores; 1 runs serially).
    progress : callable(done, total), optional
        Called after each point.
    growth, growth_parameters : optional
        The growth law of every point and its parameters (default the paper's law).

    Returns
    -------
    xarray.Dataset
        Dims ``value`` (the swept values, coordinate named ``value`` with attribute
        ``parameter``), ``time``, ``profile_time``, ``xi``. Variables ``R(value, time)``
        [µm] (NaN where not computed, 0 after the tumour vanished), one
        ``field(value, profile_time, xi)`` per saved field, ``status(value)``,
        ``message(value)``, ``wall_s(value)``; attributes: the base configuration.
    """
    values = [float(v) for v in values]
    if not values:
        raise ParameterError("'values' must hold at least one value to sweep")
    model = model or parameters.model
    options = resolve_options(options, model)  # one grid for every point
    t, pts = _times(float(t_end), float(output_interval), profile_times)
    base = _point(parameters, load, R0, t_end, model, options, t.tolist(), pts, fields,
                  growth, growth_parameters)
    specs = []
    for v in values:
        spec = _with_value(base, name, v)
        if model == "compressible" and spec.parameters.K is None:
            raise ParameterError("the compressible model needs 'K' in the parameters")
        specs.append(spec)
    attrs = {"parameter": name, "model": model, "R0_um": float(R0),
             "t_end_day": float(t_end), "load": repr(load),
             "base_parameters": repr(parameters.to_dict()), "options": repr(options)}
    plan = Plan(specs, lambda res: _assemble("value", values, specs, res, attrs,
                                             {"parameter": name}))
    return plan if _plan_only else plan.run(workers, progress)


def case_study(cases: dict[str, tuple[Parameters, LoadLike, float, str]], t_end: float, *,
               options: SolverOptions | None = None,
               profile_times: Sequence[float] | None = None,
               fields: Sequence[str] = DEFAULT_FIELDS, output_interval: float = 0.5,
               workers: int | None = None,
               progress: Callable[[int, int], None] | None = None,
               _plan_only: bool = False) -> xr.Dataset:
    """Run named single cases ``{label: (parameters, load, R0, model)}`` (a case may
    add its growth law and the law's parameters: ``(..., model, growth, parameters)``).

    Returns a Dataset like :func:`parameter_study` with the dim ``case`` (labels) instead
    of ``value``, and a ``model(case)`` variable.
    """
    options = options or SolverOptions()
    if options.N is None:  # one ξ grid for all cases: the finest of their schemes' defaults
        options = options.replace(N=max(resolve_options(options, c[3]).N
                                        for c in cases.values()))
    t, pts = _times(float(t_end), float(output_interval), profile_times)
    specs = [_point(c[0], c[1], c[2], t_end, c[3], options, t.tolist(), pts, fields,
                    *c[4:]) for c in cases.values()]

    def assemble(results):
        ds = _assemble("case", list(cases), specs, results,
                       {"t_end_day": float(t_end), "options": repr(options)})
        ds["model"] = ("case", np.array([c[3] for c in cases.values()], dtype=object))
        ds["R0"] = ("case", np.array([c[2] for c in cases.values()]), {"units": "um"})
        ds["config"] = ("case", np.array([f"{c[0].to_dict()} {c[1]!r}"
                                          for c in cases.values()], dtype=object))
        return ds

    plan = Plan(specs, assemble)
    return plan if _plan_only else plan.run(workers, progress)


def paper_study(name: str, model: str, case: str, quick: bool = False, *,
                values: Sequence[float] | None = None, options: SolverOptions | None = None,
                t_end: float = PAPER_T_END, workers: int | None = None,
                progress: Callable[[int, int], None] | None = None,
                _plan_only: bool = False) -> xr.Dataset:
    """The paper's study of parameter ``name`` for base ``case`` and ``model``.

    ``case`` is ``"free"``, ``"gel-0.7%"`` (Table 1) or ``"5000Pa"`` (Table 2); see
    :data:`PAPER_CASES` for R0. Values default to :data:`PAPER_SWEEPS` (``quick`` picks the
    short list) and the solver options to :func:`full_options` / :func:`quick_options`.
    Profiles are saved at T = ``t_end`` (100 days). ``K`` is only swept for the
    compressible model.
    """
    if values is None:
        if name not in PAPER_SWEEPS:
            raise ParameterError(f"no paper sweep for {name!r}; allowed: "
                                 f"{', '.join(PAPER_SWEEPS)} (or give 'values')")
        values = PAPER_SWEEPS[name][1 if quick else 0]
    if name == "K" and model != "compressible":
        raise ParameterError("'K' is swept only for model='compressible'")
    parameters, load, R0 = paper_base(case, model)
    options = options or (quick_options() if quick else full_options())
    plan = parameter_study(parameters, name, values, load, R0, t_end, model=model,
                           options=options, profile_times=(t_end,), output_interval=1.0,
                           _plan_only=True)
    inner = plan.assemble

    def assemble(results):
        ds = inner(results)
        ds.attrs.update({"case": case, "quick": int(bool(quick))})
        return ds

    plan = Plan(plan.specs, assemble)
    return plan if _plan_only else plan.run(workers, progress)
