"""A rough wall-time estimate of one simulation, from its grid and its length, so that a
command can warn before it starts something that takes hours.

The step of the time loop is bounded by ``dt_max`` and by the advection CFL bound
``cfl·Δξ/max|ṽ|`` with Δξ = 1/N; on the bundled parameter sets the CFL bound is about
:data:`CFL_STEP_TIMES_N`/N day. Each step costs about ``PER_POINT_S·N`` seconds on the
compiled path (measured: 1.2–1.3e-7 s per grid point and step for N = 1000–16000, the
incompressible model, on a loaded 2-core machine), so for large N the cost grows like
N²·t_end. The quasi-static compressible scheme has no CFL bound: its steps are
``t_end/dt_max`` at most (fewer with ``rtol``), each costing about
:data:`PER_POINT_QUASISTATIC_S`·N (several Newton solves per step). The estimate is meant
for orders of magnitude (the speed of the tumour sets the true CFL bound); the progress
lines then report the measured rate. ``N`` and ``dt_max`` left unset are those of the
scheme that runs (:func:`.options.resolve_options`).
"""

from __future__ import annotations

from .options import resolve_options, scheme_of

__all__ = ["estimate_seconds", "cost_warning", "fit_cost_warning", "WARN_SECONDS"]

#: dt·N of the CFL-bound step [day] observed on the bundled parameter sets (15-23 in
#: the first days, larger later as the growth slows)
CFL_STEP_TIMES_N = 50.0
#: seconds per grid point and step (compiled loop); the NumPy loop adds a fixed cost
PER_POINT_S = 1.5e-7
#: the same for a quasi-static compressible step
PER_POINT_QUASISTATIC_S = 1.0e-6
PER_STEP_NUMPY_S = 1e-3
#: estimated seconds above which :func:`cost_warning` warns
WARN_SECONDS = 60.0


def estimate_seconds(options, t_end: float, *, compiled: bool = True,
                     model: str = "incompressible") -> float:
    """Rough wall time [s] of a run of ``t_end`` days of ``model`` with ``options`` (see
    module)."""
    options = resolve_options(options, model)
    N = int(options.N)
    quasistatic = scheme_of(model, options) == "quasistatic"
    if options.dt is not None:
        steps = t_end / options.dt
    elif quasistatic:
        steps = t_end / options.dt_max
    else:
        steps = t_end / min(options.dt_max, CFL_STEP_TIMES_N / N)
    if quasistatic:
        return steps * PER_POINT_QUASISTATIC_S * N
    per_step = PER_POINT_S * N + (0.0 if compiled else PER_STEP_NUMPY_S)
    return steps * per_step


def _duration(s: float) -> str:
    if s < 120:
        return f"{s:.0f} s"
    if s < 7200:
        return f"{s / 60:.0f} min"
    return f"{s / 3600:.1f} h"


def cost_warning(options, t_end: float, model: str = "incompressible") -> str | None:
    """A warning text when :func:`estimate_seconds` exceeds :data:`WARN_SECONDS`."""
    est = estimate_seconds(options, t_end, compiled=options.backend != "numpy", model=model)
    if est < WARN_SECONDS:
        return None
    options = resolve_options(options, model)
    return (f"this run may take roughly {_duration(est)} (N = {options.N} grid intervals, "
            f"t_end = {t_end:g} day: the step is bounded by the CFL limit ~ 1/N, so the cost "
            f"grows like N^2; the default N = 100 needs well under a second per 30 days); "
            "progress is shown as it runs, Ctrl-C stops it")


def fit_cost_warning(config) -> str | None:
    """A warning when one simulation of a fit configuration (its longest curve) would
    take longer than a few seconds: a search runs hundreds of them."""
    t_end = max(float(t.t_sim[-1]) for st in config.stages for t in st.targets)
    est = estimate_seconds(config.options, t_end, compiled=config.options.backend != "numpy",
                           model=config.model)
    if est < 5.0:
        return None
    N = resolve_options(config.options, config.model).N
    return (f"each simulation of this fit may take roughly {_duration(est)} ([solver] N = "
            f"{N}, curves up to {t_end:g} day; the cost grows like N^2), and "
            "a search runs hundreds: consider a coarser [solver]; Ctrl-C stops it and a "
            "rerun resumes")
