"""Many parameter sets of one model structure in one call: the solvers' batch entry.

A sweep chunk, a fit's population, an emcee half-ensemble or a profile grid runs the same
*model structure* — model, growth law, solver options, output times, saved fields —
for many *parameter sets* (tumour parameters, growth-law parameters, load values, R0,
end time). :class:`BatchContext` prepares the structure once and :meth:`BatchContext.run`
writes one parameter set's outcome into row ``j`` of arrays preallocated for the whole
batch (:class:`BatchOutputs`); :func:`simulate_batch` runs a sequence of them.

What is shared, per context (measured in ``benchmarks/sweep_throughput.py``, see
docs/sweeps.md): the growth law's lookup, the output grid, the compiled kernels (looked up
once instead of by the content digest of their source on every run), and — for the
incompressible model — the model object itself: grid, quadrature and nutrient stencil are
built once and only the parameter-dependent part (the tumour parameter array, the law's
θ, the parameters record) is set per row; the compressible model with quasi-static
mechanics (the default) likewise keeps one model object (its material grid) and takes
each row's parameters through its ``with_parameters``. No :class:`~spheroid.Solution` is
built: R and the summaries are read off the saved states, the saved fields only when
asked for. The damped compressible scheme (``mechanics="damped"``, whose set-up depends
on the parameters in more ways: the damping rate β̃, the elastic pre-load) builds its
model per row, as :func:`spheroid.simulate` does, and runs the same loop.

Every row runs the one time loop (:func:`.stepping.integrate`) on exactly the inputs a
lone :func:`spheroid.simulate` call would give it, so a parameter set gives the same bits
alone and inside a batch, in any position (tested). A row never raises: refused input is
status ``invalid``, an unexpected exception ``error`` (as :func:`spheroid.radial.runner.
run_point`), with the reason, and the next row runs. Conventions after the end of a run
(R = 0 after vanishing, NaN after a failure) are those of :mod:`spheroid.radial.runner`.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...core.errors import ConfigError, ParameterError
from ...model.growth import tumour_array
from ...model.loads import LoadLike, as_protocol
from ...model.parameters import Parameters
from .options import SolverOptions, resolve_options

__all__ = ["BatchContext", "BatchOutputs", "BatchPoint", "RowResult", "context_for",
           "simulate_batch", "simulate_on_context", "saved_index"]


@dataclass(frozen=True)
class BatchPoint:
    """One parameter set of a batch: what may differ between the rows of one structure.

    ``t_end`` (default: the context's last output time) cuts the row's output times to
    those ≤ ``t_end``; the run ends at the last of them.
    """

    parameters: Parameters
    load: LoadLike
    R0: float
    t_end: float | None = None
    growth_parameters: Mapping[str, float] | None = None


@dataclass
class BatchOutputs:
    """Arrays preallocated for ``n`` rows (one per parameter set) on ``m`` output times.

    ``R`` (n, m) [µm] on the context's times; ``R_last`` the last radius of the run's
    trace, ``R_max``/``R_min`` over the saved radii up to the time reached and that last
    radius, ``t_final`` [day] the time reached, ``n_steps`` (NaN for refused rows);
    ``status``/``message`` per row; ``fields`` (n, m, N+1) per asked-for field.
    """

    R: np.ndarray
    R_last: np.ndarray
    R_max: np.ndarray
    R_min: np.ndarray
    t_final: np.ndarray
    n_steps: np.ndarray
    status: list[str]
    message: list[str]
    fields: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def empty(cls, n: int, m: int, fields: Sequence[str] = (), n_xi: int = 0
              ) -> BatchOutputs:
        """NaN-filled outputs for ``n`` rows, ``m`` times (fields on ``n_xi`` points)."""
        def nan(*shape):
            return np.full(shape, np.nan)
        return cls(R=nan(n, m), R_last=nan(n), R_max=nan(n), R_min=nan(n),
                   t_final=nan(n), n_steps=nan(n), status=[""] * n, message=[""] * n,
                   fields={f: nan(n, m, n_xi) for f in fields})


def _swappable(disc) -> bool:
    """Whether a model object can be reused for other parameters: the incompressible
    models (their parameter-dependent state is exactly (p, tumour, theta); grid,
    quadrature and stencil depend on N only) and models with ``with_parameters`` (the
    quasi-static compressible one)."""
    from .incompressible import IncompressibleModel

    return isinstance(disc, IncompressibleModel) or hasattr(disc, "with_parameters")


def _refused_by_model(model: str, parameters: Parameters) -> bool:
    """Whether :func:`spheroid.radial.simulate.make_model` refuses ``parameters`` for
    ``model`` (K set for the incompressible model, missing for the compressible one): such
    a row goes through it, for its message."""
    return (parameters.K is None) == (model == "compressible")


class BatchContext:
    """The shared set-up of one model structure (see the module docstring).

    Parameters
    ----------
    model : {"incompressible", "compressible"}
    options : SolverOptions
    times : sequence of float
        Output times [day] of every row (non-decreasing, ≥ 0, the last > 0); a row with
        its own ``t_end`` gets those ≤ ``t_end``.
    growth : str or GrowthLaw
        The growth law of every row (its parameters may differ per row).
    fields : tuple of str
        Saved fields to keep per row on (time, ξ) (none: R and summaries only).
    """

    def __init__(self, model: str, options: SolverOptions, times: Sequence[float], *,
                 growth: Any = "paper", fields: tuple[str, ...] = ()):
        from ...model.growth import growth_law
        from ..simulate import MODELS

        if model not in MODELS:
            raise ParameterError(f"unknown model {model!r}; allowed: {', '.join(MODELS)}")
        if not isinstance(options, SolverOptions):
            raise ParameterError("'options' must be a spheroid.SolverOptions")
        t = np.asarray(times, dtype=float)
        if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or (t < 0).any() \
                or (np.diff(t) < 0).any() or t[-1] <= 0:
            raise ParameterError(f"'times' must be non-decreasing finite times >= 0 [day] "
                                 f"ending after 0, got {times!r}")
        self.model, self.options, self.times = model, resolve_options(options, model), t
        self.growth = growth
        self.law = growth_law(growth)
        self.law.require_model(model)
        self.fields = tuple(fields)
        self._template = None  # the model object of the first incompressible row
        self._kernels = None
        self._times_of: dict[float | None, tuple[np.ndarray, np.ndarray]] = {}

    def outputs(self, n: int) -> BatchOutputs:
        """Outputs preallocated for ``n`` rows of this context."""
        return BatchOutputs.empty(n, self.times.size, self.fields, self.options.N + 1)

    # ------------------------------------------------------------------ one row
    def _model_for(self, parameters: Parameters, theta: np.ndarray):
        """The model object of a row: the template with this row's parameters set (when
        the model allows it), else a fresh one (:func:`spheroid.radial.simulate.make_model`)."""
        from ..simulate import make_model

        tpl = self._template
        if tpl is None or _refused_by_model(self.model, parameters):
            disc = make_model(self.model, parameters, self.options, growth=self.law,
                              growth_parameters=dict(zip(self.law.parameter_names,
                                                         theta.tolist(), strict=True)))
            if tpl is None and _swappable(disc):
                self._template = disc
                if not hasattr(disc, "with_parameters"):
                    self._kernels = disc.loop_kernels()
            return disc
        if hasattr(tpl, "with_parameters"):  # its kernels follow the run's plug-in load
            return tpl.with_parameters(parameters, theta)
        disc = copy.copy(tpl)
        disc.p, disc.tumour, disc.theta = parameters, tumour_array(parameters), theta
        kernels = self._kernels
        disc.loop_kernels = lambda: kernels  # looked up once for the context
        return disc

    def run(self, point: BatchPoint, out: BatchOutputs, j: int) -> None:
        """Run ``point`` and write its outcome into row ``j`` of ``out``; never raises."""
        try:
            self._run(point, out, j)
        except (ParameterError, ConfigError) as exc:
            self._refused(out, j, "invalid", str(exc))
        except Exception as exc:  # noqa: BLE001 - one row must not stop the batch
            self._refused(out, j, "error", f"{type(exc).__name__}: {exc}")

    def _refused(self, out: BatchOutputs, j: int, status: str, message: str) -> None:
        out.R[j] = np.nan
        for a in (out.R_last, out.R_max, out.R_min, out.t_final, out.n_steps):
            a[j] = np.nan
        for f in out.fields.values():
            f[j] = np.nan
        out.status[j], out.message[j] = status, message

    def _row_times(self, t_end: float | None) -> tuple[np.ndarray, np.ndarray]:
        """(output times of a row ending at ``t_end``, the loop's save times), made once
        per distinct end time."""
        from ..simulate import _output_times

        if t_end not in self._times_of:
            grid = self.times
            end = grid[-1] if t_end is None else float(t_end)
            times = grid[grid <= end + 1e-9 * max(1.0, end)]
            if times.size == 0 or times[-1] <= 0:
                raise ParameterError(f"'t_end' = {t_end!r} leaves no output time > 0 of "
                                     f"{grid.tolist()}")
            self._times_of[t_end] = (times, _output_times(float(times[-1]), None, times))
        return self._times_of[t_end]

    def _checked(self, point: BatchPoint):
        times, t_out = self._row_times(point.t_end)
        if not isinstance(point.parameters, Parameters):
            raise ParameterError(f"'parameters' must be a spheroid.Parameters, got "
                                 f"{type(point.parameters).__name__}")
        return times, t_out, self.law.theta(point.growth_parameters)

    def _integrated(self, point: BatchPoint, t_out: np.ndarray, theta: np.ndarray):
        """(model object, loop result) of a row: :func:`spheroid.simulate`'s path, on the
        context's model object (and kernels) where the model allows it."""
        from .stepping import integrate

        R0 = point.R0
        if isinstance(R0, bool) or not isinstance(R0, (int, float)) \
                or not math.isfinite(R0) or R0 <= 0:
            raise ParameterError(f"'R0' (initial radius, um) must be a finite number > 0, "
                                 f"got {R0!r}")
        protocol = as_protocol(point.load).resolve(float(R0))
        disc = self._model_for(point.parameters, theta)
        y0 = disc.initial_state(float(R0), protocol.load_at(0.0))
        return disc, integrate(disc, y0, protocol, t_out, self.options, float(R0))

    def solution(self, point: BatchPoint):
        """The full :class:`~spheroid.Solution` of one parameter set on this context (the
        bits of :func:`spheroid.simulate`; raises on refused input as it does), for
        callers that need every saved field (observables)."""
        from ..simulate import _build_solution

        times, t_out, theta = self._checked(point)
        disc, res = self._integrated(point, t_out, theta)
        return _build_solution(disc, res, self.model, point.parameters, point.load,
                               self.options, float(point.R0))

    def simulate(self, point: BatchPoint) -> RowResult:
        """Simulate one parameter set on this context (raises on refused input, as
        :func:`spheroid.simulate` does)."""
        from ..simulate import _build_solution, _explained

        times, t_out, theta = self._checked(point)
        disc, res = self._integrated(point, t_out, theta)
        parameters = point.parameters
        fields = None
        if self.fields:
            fields = _build_solution(disc, res, self.model, parameters, point.load,
                                     self.options, float(point.R0)).fields
        return RowResult(times, res.status,
                         _explained(res, self.model, parameters, self.law.name),
                         np.asarray(res.t_out, dtype=float),
                         np.array([disc.radius(y) for y in res.y_out]),
                         np.asarray(res.trace_t), np.asarray(res.trace_R), res.n_steps,
                         fields)

    def _run(self, point: BatchPoint, out: BatchOutputs, j: int) -> None:
        r = self.simulate(point)
        times = r.times
        i, found = r.saved_index()
        row = out.R[j]
        row[:] = np.nan
        row[:times.size] = r.radius_on(times, i, found)
        for f, arr in out.fields.items():
            arr[j] = np.nan
            if r.fields is not None and f in r.fields:
                arr[j, :times.size][found] = np.asarray(r.fields[f])[i[found]]
        last = float(r.trace_R[-1]) if r.trace_R.size else math.nan
        reached = np.concatenate([row[:times.size][times <= r.t_final + 1e-9], [last]])
        reached = reached[np.isfinite(reached)]
        out.R_last[j] = last
        out.R_max[j] = reached.max() if reached.size else math.nan
        out.R_min[j] = reached.min() if reached.size else math.nan
        out.t_final[j] = r.t_final
        out.n_steps[j] = float(r.n_steps)
        out.status[j], out.message[j] = r.status, r.message


def saved_index(saved: np.ndarray, times: np.ndarray, tol: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Per requested time the index of the last saved time within ``tol`` of it (a
    switch time saved twice, before and after the jump, gives the later row: T+), and
    whether there is one. ``saved`` is non-decreasing."""
    if saved.size == 0:
        return np.zeros(times.shape, dtype=int), np.zeros(times.shape, dtype=bool)
    i = np.clip(np.searchsorted(saved, times + tol, side="right") - 1, 0, saved.size - 1)
    return i, np.abs(saved[i] - times) <= tol


@dataclass
class RowResult:
    """One parameter set's run: its output ``times``, the saved times ``t`` and radii
    ``R`` of the run (up to where it ended), the per-step trace, the saved ``fields`` (if
    asked for) on ``t``."""

    times: np.ndarray
    status: str
    message: str
    t: np.ndarray
    R: np.ndarray
    trace_t: np.ndarray
    trace_R: np.ndarray
    n_steps: int
    fields: Mapping[str, np.ndarray] | None = None

    @classmethod
    def from_solution(cls, times: np.ndarray, sol) -> RowResult:
        """The row of a whole :class:`~spheroid.Solution` ``sol`` sampled on ``times``."""
        return cls(times, sol.status, sol.message, np.asarray(sol.t, dtype=float),
                   np.asarray(sol.R), np.asarray(sol.trace_t), np.asarray(sol.trace_R),
                   int(sol.stats.get("n_steps", 0)), sol.fields)

    @property
    def t_final(self) -> float:
        """The time the run reached [day]."""
        return float(self.t[-1]) if self.t.size else 0.0

    def saved_index(self, times: np.ndarray | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
        """Per time of ``times`` (default the row's output times) the saved row holding
        it and whether there is one (a time saved twice, at a load switch, gives the later
        row)."""
        times = self.times if times is None else times
        if self.t.size == times.size and np.array_equal(self.t, times):  # all saved
            return np.arange(times.size), np.ones(times.size, dtype=bool)
        return saved_index(self.t, times, 1e-9 * max(1.0, float(self.times[-1])))

    def radius_on(self, times: np.ndarray, i: np.ndarray, found: np.ndarray) -> np.ndarray:
        """R on ``times`` (``(i, found)`` from :meth:`saved_index`): NaN where not
        reached, 0 after vanishing (the convention of :mod:`spheroid.radial.runner`)."""
        out = np.full(times.shape, np.nan)
        out[found] = self.R[i[found]]
        if self.status == "vanished":
            out[times > self.t_final + 1e-9 * max(1.0, float(self.times[-1]))] = 0.0
        return out


#: per process, the contexts of the latest structures run by :func:`context_for`
_CONTEXTS: dict[tuple, BatchContext] = {}
_CONTEXTS_MAX = 64


def context_for(model: str, options: SolverOptions, times: Sequence[float], *,
                growth: Any = "paper", fields: tuple[str, ...] = ()) -> BatchContext:
    """The process's :class:`BatchContext` of a structure, made on first use and reused
    by every later run of the same structure (the unit of work of fits, studies, designs
    and sensitivity runs, one point at a time, reaches the batch entry through here)."""
    key = (model, options, tuple(float(t) for t in times),
           growth if isinstance(growth, str) else id(growth), tuple(fields))
    ctx = _CONTEXTS.get(key)
    if ctx is None or ctx.growth is not growth and not isinstance(growth, str):
        if len(_CONTEXTS) >= _CONTEXTS_MAX:
            _CONTEXTS.pop(next(iter(_CONTEXTS)))
        ctx = _CONTEXTS[key] = BatchContext(model, options, times, growth=growth,
                                            fields=fields)
    return ctx


def iter_batch(context: BatchContext, points: Iterable[BatchPoint],
               out: BatchOutputs) -> Iterator[int]:
    """Run ``points`` into the rows 0, 1, … of ``out``, yielding each row's index as soon
    as it is written (an executor can send that row on at once)."""
    for j, point in enumerate(points):
        context.run(point, out, j)
        yield j


def simulate_batch(context: BatchContext, points: Sequence[BatchPoint],
                   out: BatchOutputs | None = None) -> BatchOutputs:
    """Run every parameter set of ``points`` on ``context``; returns the filled outputs
    (``out`` if given, preallocated for at least ``len(points)`` rows)."""
    out = context.outputs(len(points)) if out is None else out
    if out.R.shape[0] < len(points) or out.R.shape[1] != context.times.size:
        raise ParameterError(f"'out' holds {out.R.shape} (rows, times); the batch needs "
                             f"({len(points)}, {context.times.size})")
    for _ in iter_batch(context, points, out):
        pass
    return out


def simulate_on_context(parameters: Parameters, load: LoadLike, R0: float, t_end: float, *,
                        model: str | None = None, options: SolverOptions | None = None,
                        t_eval: Sequence[float] = (), growth: Any = "paper",
                        growth_parameters: Mapping[str, float] | None = None):
    """:func:`spheroid.simulate` with explicit save times ``t_eval``, run on the process's
    context of its structure (:func:`context_for`): the same Solution, bit for bit, for
    callers that simulate many parameter sets one at a time and need every saved field
    (designs, sensitivity runs). Arguments the context cannot take (no options, times
    beyond ``t_end``, ...) go to :func:`spheroid.simulate`, which refuses them as usual."""
    from ..simulate import MODELS, simulate

    model = model or getattr(parameters, "model", None)
    t = np.asarray(list(t_eval) + [t_end], dtype=float) if np.ndim(t_end) == 0 else None
    if t is None or not isinstance(options, SolverOptions) or model not in MODELS \
            or not np.all(np.isfinite(t)) or (t < 0).any() or float(t_end) <= 0 \
            or t.max() > float(t_end):
        return simulate(parameters, load, R0, t_end, model=model, options=options,
                        t_eval=t_eval, output_interval=None, growth=growth,
                        growth_parameters=growth_parameters)
    return context_for(model, options, np.unique(t), growth=growth).solution(
        BatchPoint(parameters, load, R0, None, growth_parameters))
