r"""One simulation, sampled on given times: the unit of work of sweeps, studies, fits and
inference.

:func:`run_point` runs one :class:`~spheroid.io.config.RunConfig` and returns a
:class:`PointResult` holding R at the requested times and the requested profiles. It never
raises: bad input becomes status ``"invalid"``, an unexpected exception ``"error"``.

Convention for runs that end early (the one convention every consumer uses)
--------------------------------------------------------------------------
``vanished``
    The tumour shrank below ``vanish_fraction · R0``: a legitimate outcome.
    ``R`` is the simulated radius up to the vanishing time and **0.0 at every requested
    time after it**; profiles after it are NaN (there is no tissue).
every other status of :class:`spheroid.RunStatus` (``breakdown``, ``solve_failed``, ...)
    A failure: ``R`` is **NaN at every requested time after the failure time** (for
    ``invalid`` and ``error``, at every time), and the message says why.

At a load switch
----------------
The compressible model jumps elastically at a load switch (R(T⁻) ≠ R(T⁺); the Solution
saves the switch time twice). A requested time equal to a switch time gets **R(T⁺)**,
the radius after the jump (R is taken right-continuous, like the load, which holds on
[T, next switch)), and so do profiles there.

Consumers: sweeps and studies store R = 0 after vanishing and NaN after a failure, as
returned; fits treat a vanished or failed point as objective = ∞
(:func:`spheroid.calibration.problem.evaluate_point`); inference treats it as
log-likelihood = −∞. :attr:`PointResult.ok` is True for ``success`` and ``vanished``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import ConfigError, ParameterError
from ..core.status import OK_STATUSES, RunStatus
from ..model.growth import GrowthLaw
from ..model.parameters import Parameters
from .solvers.options import SolverOptions, resolve_options

__all__ = ["PointResult", "run_point", "POINT_STATUSES", "varying_names"]

#: status -> meaning of a :class:`PointResult`
POINT_STATUSES = {s.value: s.meaning for s in RunStatus
                  if s not in (RunStatus.PENDING, RunStatus.CRASHED)}


@dataclass(frozen=True, eq=False)
class PointResult:
    """The outcome of :func:`run_point` (convention in the module docstring).

    Attributes
    ----------
    status, message : str
        One of :data:`POINT_STATUSES`, and what happened.
    t : ndarray
        The requested times [day] (``spec.times``).
    R : ndarray
        R at ``t`` [µm]: 0.0 after vanishing, NaN after a failure.
    profiles : dict[str, ndarray of shape (len(profile_times), N+1)]
        NaN where not reached.
    n_steps : int
    wall_s : float
        Wall time of the point [s].
    t_final : float
        The time the run reached [day] (the vanishing or failure time, or t_end).
    trace_t, trace_R : ndarray
        Time and radius after every step (empty for ``invalid``/``error``).
    """

    status: str
    message: str
    t: np.ndarray
    R: np.ndarray
    profiles: dict[str, np.ndarray]
    n_steps: int
    wall_s: float
    t_final: float = math.nan
    trace_t: np.ndarray = field(default_factory=lambda: np.empty(0))
    trace_R: np.ndarray = field(default_factory=lambda: np.empty(0))
    #: the Solution, when ``run_point(..., keep_solution=True)`` (else None)
    solution: object = None

    @property
    def ok(self) -> bool:
        """True for the legitimate outcomes ``success`` and ``vanished``."""
        return self.status in OK_STATUSES

    def radius_at(self, times) -> np.ndarray:
        """R at arbitrary times by linear interpolation of the per-step trace, with the
        convention of the module (0 after vanishing, NaN after a failure)."""
        times = np.asarray(times, dtype=float)
        if self.trace_t.size == 0:
            return np.full(times.shape, np.nan)
        out = np.interp(times, self.trace_t, self.trace_R)
        late = times > self.trace_t[-1] + 1e-12
        return np.where(late, 0.0 if self.status == "vanished" else np.nan, out)


def _check_times(name: str, values) -> np.ndarray:
    t = np.asarray(values, dtype=float)
    if t.ndim != 1 or not np.all(np.isfinite(t)) or (t < 0).any():
        raise ParameterError(f"'{name}' must be a sequence of finite times >= 0 [day], "
                             f"got {values!r}")
    return t


def run_point(spec, keep_solution: bool = False) -> PointResult:
    """Simulate the :class:`~spheroid.io.config.RunConfig` ``spec`` and sample it on its
    :attr:`~spheroid.io.config.RunConfig.sample_times`; never raises.

    See the module docstring for the convention after vanishing or a failure.
    ``keep_solution`` keeps the whole Solution (its saved times are the sample and
    profile times), e.g. to evaluate observables.
    """
    from .simulate import simulate
    from .solvers.batch import BatchPoint, RowResult, context_for

    wall0 = time.perf_counter()
    try:
        times = _check_times("times", spec.sample_times)
    except (ParameterError, TypeError, ValueError) as exc:
        return PointResult("invalid", str(exc), np.asarray([], dtype=float), np.empty(0), {},
                           0, time.perf_counter() - wall0)
    n_xi = resolve_options(spec.options, spec.model).N + 1 \
        if isinstance(spec.options, SolverOptions) else 0
    R = np.full(times.size, np.nan)
    profiles = {f: np.full((len(spec.profile_times), n_xi), np.nan) for f in spec.fields}
    try:
        if times.size == 0 or times.max() <= 0:
            raise ParameterError(f"'times' must contain a time > 0 [day], got {spec.times!r}")
        ptimes = _check_times("profile_times", spec.profile_times)
        t_end = float(spec.t_end)
        if times.max() > t_end * (1 + 1e-12):
            raise ParameterError(f"sample times {times.tolist()} must lie in [0, t_end = "
                                 f"{t_end:g}]")
        if (ptimes > t_end).any():
            raise ParameterError(f"profile times {ptimes.tolist()} must lie in "
                                 f"[0, max(times) = {t_end:g}]")
        t_eval = np.unique(np.concatenate([times, ptimes]))
        if keep_solution or not isinstance(spec.options, SolverOptions):
            if isinstance(spec.options, SolverOptions):  # the Solution, on the context
                sol = context_for(spec.model, spec.options, t_eval, growth=spec.growth
                                  ).solution(BatchPoint(spec.parameters, spec.load,
                                                        spec.R0, None,
                                                        spec.growth_parameters))
            else:
                sol = simulate(spec.parameters, spec.load, spec.R0, t_end,
                               model=spec.model, options=spec.options, t_eval=t_eval,
                               output_interval=None, growth=spec.growth,
                               growth_parameters=spec.growth_parameters)
            row = RowResult.from_solution(t_eval, sol)
        else:  # the process's prepared context of this structure (solvers.batch)
            sol = None
            row = context_for(spec.model, spec.options, t_eval, growth=spec.growth,
                              fields=tuple(spec.fields)).simulate(BatchPoint(
                                  spec.parameters, spec.load, spec.R0, None,
                                  spec.growth_parameters))
    except (ParameterError, ConfigError) as exc:
        return PointResult("invalid", str(exc), times, R, profiles, 0,
                           time.perf_counter() - wall0)
    except Exception as exc:  # noqa: BLE001 - one point must not stop a sweep or a fit
        return PointResult("error", f"{type(exc).__name__}: {exc}", times, R, profiles, 0,
                           time.perf_counter() - wall0)
    R = row.radius_on(times, *row.saved_index(times))
    if spec.fields:
        i, found = row.saved_index(ptimes)
        for f in spec.fields:
            if f in row.fields:
                profiles[f][found] = np.asarray(row.fields[f])[i[found]]
    return PointResult(row.status, row.message, times, R, profiles, row.n_steps,
                       time.perf_counter() - wall0, t_final=row.t_final,
                       trace_t=row.trace_t, trace_R=row.trace_R,
                       solution=sol if keep_solution else None)


def varying_names(growth: str | GrowthLaw | None = None) -> dict[str, tuple[str, ...]]:
    """What a sweep or a fit can vary, derived from the definitions (not typed again).

    Returns ``{"parameters": …, "load": …, "growth": …}``: the fields of
    :class:`~spheroid.Parameters` (with ``L`` = √D as an alternative to ``D``), the
    numeric fields of the load classes and ``release_time``, and the parameters of the
    growth law ``growth`` (none if not given).
    """
    from dataclasses import fields as dc_fields

    from ..model.growth import growth_law
    from ..model.loads import Gel, Pressure

    pars = [f.name for f in dc_fields(Parameters)]
    if "D" in pars and "L" not in pars:
        pars.insert(pars.index("D") + 1, "L")
    load = []
    for cls in (Gel, Pressure):
        for f in dc_fields(cls):
            if f.name not in load and f.name != "kind":
                load.append(f.name)
    load.append("release_time")
    law = () if growth is None else growth_law(growth).parameter_names
    return {"parameters": tuple(pars), "load": tuple(load), "growth": tuple(law)}
