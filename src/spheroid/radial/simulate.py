"""The one entry point for a simulation: :func:`simulate`."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..core.errors import ParameterError, SolverError
from ..model.growth import GrowthLaw, growth_law
from ..model.loads import LoadLike, as_protocol
from ..model.parameters import Parameters
from .solution import LazyFields, Solution
from .solvers.options import SolverOptions, resolve_options
from .solvers.stepping import integrate

__all__ = ["simulate", "MODELS", "make_model"]

MODELS = ("incompressible", "compressible")


def resolve_growth(growth: str | GrowthLaw, growth_parameters, model: str):
    """(law, theta) of ``growth`` for ``model``: the law looked up and checked against the
    model, its parameters validated (defaults for the omitted ones)."""
    if not isinstance(growth, (str, GrowthLaw)):
        raise ParameterError(f"'growth' must be a growth-law name or a GrowthLaw, got "
                             f"{type(growth).__name__}")
    law = growth_law(growth)
    if model in MODELS:
        law.require_model(model)
    return law, law.theta(growth_parameters)


def make_model(model: str, parameters: Parameters, options: SolverOptions, *,
               growth: str | GrowthLaw = "paper", growth_parameters=None):
    """The semi-discretisation object of ``model`` (``"incompressible"``/``"compressible"``)
    with the growth law ``growth`` (a registered name or a :class:`~spheroid.model.growth.
    GrowthLaw`) and its parameters ``growth_parameters`` (a mapping; defaults for the
    omitted ones)."""
    if model not in MODELS:
        raise ParameterError(f"unknown model {model!r}; allowed: {', '.join(MODELS)}")
    law, theta = resolve_growth(growth, growth_parameters, model)
    options = resolve_options(options, model)  # N and dt_max of the scheme that runs
    if model != "compressible" and options.scheme == "ros2":
        raise ParameterError("option scheme='ros2' (linearly implicit, for stiff tissue) "
                             "is for the compressible model; use 'imex2' or 'euler' for "
                             f"model {model!r}")
    if model == "incompressible":
        if parameters.K is not None:
            raise ParameterError(
                f"parameter 'K' (bulk modulus) = {parameters.K} is only used by the "
                "compressible model; remove it or choose model='compressible'")
        if options.backend in ("numba", "auto"):
            from .solvers.fast import FastIncompressibleModel
            return FastIncompressibleModel(parameters, options.N, law, theta)
        from .solvers.incompressible import IncompressibleModel
        return IncompressibleModel(parameters, options.N, law, theta)
    if model == "compressible":
        if parameters.K is None:
            raise ParameterError("the compressible model needs the bulk modulus 'K' (> 0, "
                                 "in units of mu); give K or choose model='incompressible'")
        if options.mechanics == "quasistatic":  # compiled kernels only
            from .solvers.quasistatic import QuasiStaticCompressibleModel
            return QuasiStaticCompressibleModel(parameters, options.N, options, law, theta)
        if options.backend in ("numba", "auto"):
            from .solvers.fast_compressible import FastCompressibleModel
            return FastCompressibleModel(parameters, options.N, options, law, theta)
        from .solvers.compressible import CompressibleModel
        return CompressibleModel(parameters, options.N, options, law, theta)


def _output_times(t_end: float, output_interval: float | None,
                  t_eval: Sequence[float] | None) -> np.ndarray:
    if isinstance(t_end, bool) or not isinstance(t_end, (int, float)) \
            or not math.isfinite(t_end) or t_end <= 0:
        raise ParameterError(f"'t_end' must be a finite number of days > 0, got {t_end!r}")
    if t_eval is not None:
        t = np.asarray(t_eval, dtype=float)
        if t.ndim != 1 or not np.all(np.isfinite(t)) or (t < 0).any() or (t > t_end).any():
            raise ParameterError(f"'t_eval' must be finite times in [0, t_end={t_end}]")
        return np.unique(np.concatenate([[0.0], t, [float(t_end)]]))
    if output_interval is None:
        output_interval = t_end
    if isinstance(output_interval, bool) or not isinstance(output_interval, (int, float)) \
            or not math.isfinite(output_interval) or output_interval <= 0:
        raise ParameterError(f"'output_interval' must be a number of days > 0, "
                             f"got {output_interval!r}")
    n = int(math.floor(t_end / output_interval + 1e-9))
    t = output_interval * np.arange(n + 1)
    if t_end - t[-1] > 1e-9 * t_end:
        t = np.append(t, t_end)
    else:
        t[-1] = t_end
    return t


def simulate(parameters: Parameters, load: LoadLike, R0: float, t_end: float, *,
             model: str | None = None, options: SolverOptions | None = None,
             output_interval: float | None = 1.0, t_eval: Sequence[float] | None = None,
             progress: Callable[[float, float], None] | None = None,
             raise_on_failure: bool = False, growth: str | GrowthLaw = "paper",
             growth_parameters=None) -> Solution:
    """Simulate the growth of a spheroid.

    Parameters
    ----------
    parameters : Parameters
        Tumour parameters (``K`` set for the compressible model).
    load : Free, Pressure, Gel or Protocol
        Boundary load; a :class:`~spheroid.Gel` without ``R_ref`` is stress-free at R0.
    R0 : float
        Initial radius [µm], > 0.
    t_end : float
        End time [day], > 0.
    model : {"incompressible", "compressible"}, optional
        Defaults to ``parameters.model`` (compressible when ``K`` is set).
    options : SolverOptions, optional
        Grid, time step and scheme.
    output_interval : float, optional
        Interval [day] of the saved fields (t = 0 and t_end are always saved).
    t_eval : sequence of float, optional
        Explicit save times instead of ``output_interval``.
    progress : callable(t, t_end), optional
        Called now and then with the current time.
    raise_on_failure : bool
        Raise :class:`~spheroid.SolverError` instead of returning a failed Solution.
    growth : str or GrowthLaw
        The growth law giving γ and Γ_D (:func:`spheroid.model.growth.growth_laws` lists the
        registered ones); default the paper's.
    growth_parameters : mapping, optional
        The law's own parameters (its defaults for the omitted ones).

    Returns
    -------
    Solution
        With ``status`` ``"success"`` or ``"vanished"`` (legitimate outcomes) or a
        failure status whose message says when, where and what to change.
    """
    if not isinstance(parameters, Parameters):
        raise ParameterError(f"'parameters' must be a spheroid.Parameters, got "
                             f"{type(parameters).__name__}")
    if isinstance(R0, bool) or not isinstance(R0, (int, float)) or not math.isfinite(R0) \
            or R0 <= 0:
        raise ParameterError(f"'R0' (initial radius, um) must be a finite number > 0, "
                             f"got {R0!r}")
    options = options or SolverOptions()
    if not isinstance(options, SolverOptions):
        raise ParameterError("'options' must be a spheroid.SolverOptions")
    model = model or parameters.model
    if model in MODELS:  # (an unknown model is refused by make_model)
        options = resolve_options(options, model)  # the Solution carries the values used
    t_out = _output_times(t_end, output_interval, t_eval)
    protocol = as_protocol(load).resolve(float(R0))
    disc = make_model(model, parameters, options, growth=growth,
                      growth_parameters=growth_parameters)
    y0 = disc.initial_state(float(R0), protocol.load_at(0.0))

    res = integrate(disc, y0, protocol, t_out, options, float(R0), progress)
    sol = _build_solution(disc, res, model, parameters, load, options, float(R0))
    if raise_on_failure and not sol.ok:
        raise SolverError(f"{sol.status}: {sol.message}")
    return sol


def _build_solution(disc, res, model, parameters, load, options, R0) -> Solution:
    def compute_fields():
        if hasattr(disc, "output_fields_batch") and res.y_out:  # all saved times at once
            return disc.output_fields_batch(res.y_out, res.load_out)
        outs = [disc.output_fields(y, ld) for y, ld in zip(res.y_out, res.load_out,
                                                            strict=True)]
        names = list(outs[0]) if outs else []
        return {n: np.array([o[n] for o in outs]) for n in names}

    fields = LazyFields(compute_fields)  # computed when first read, not per run
    diagnostics = {}
    if options.diagnostics and hasattr(disc, "output_diagnostics"):
        diags = [disc.output_diagnostics(y, ld) for y, ld in
                 zip(res.y_out, res.load_out, strict=True)]
        if diags:
            diagnostics = {n: np.array([d[n] for d in diags]) for n in diags[0]}
    return Solution(
        t=np.array(res.t_out), xi=disc.xi.copy(),
        R=np.array([disc.radius(y) for y in res.y_out]),
        fields=fields, status=res.status,
        message=_explained(res, model, parameters, disc.law.name),
        model=model,
        parameters=parameters, load=load, options=options, R0=R0,
        trace_t=np.array(res.trace_t), trace_R=np.array(res.trace_R),
        diagnostics=diagnostics,
        growth=disc.law.name,
        growth_parameters=dict(zip(disc.law.parameter_names, disc.theta.tolist(), strict=True)),
        stats={"n_steps": res.n_steps, "n_rejected": res.n_rejected, "dt_min": res.dt_min,
               "dt_max": res.dt_max, "wall_s": res.wall_s, "backend": res.backend,
               "t_vanished": res.t_vanished,
               "switches": list(getattr(res, "switches", []))},
    )


def _explained(res, model: str, parameters: Parameters, law: str) -> str:
    """The loop's message, plus the physical reason when a compressible run of the paper's
    growth law collapses (k >= K,
    :func:`spheroid.radial.equilibrium_compressible.collapse_message`)."""
    if res.status not in ("breakdown", "solve_failed") or model != "compressible" \
            or law != "paper":
        return res.message
    from .equilibrium_compressible import collapse_message

    why = collapse_message(parameters)
    return res.message if why is None else f"{res.message}. {why}"
