r"""The one time loop, shared by both models and by the compiled and the reference path.

:func:`advance` is the step policy, written once as plain Python over *kernels* that a
model supplies (:class:`LoopKernels`):

``rhs(ctx, y, slot, theta, dy) -> (vmax, ok)``
    explicit right-hand side of state ``y`` under the load (slot, θ) into ``dy`` (the
    load's slot of the compiled loop and its parameter values, see
    :mod:`.load_kernels`);
    returns max|ṽ| and False if it could not be evaluated (e.g. a singular velocity
    system);
``implicit_solve(ctx, y, theta_dt)``
    solve :math:`y - \theta\Delta t\,G(y) = y_{in}` for the implicit part G in place
    (today: nutrient diffusion and uptake, a linear tridiagonal solve);
``implicit_add(ctx, y_stage, w, out)``
    ``out += w · G(y_stage)``;
``constrain(ctx, y)``
    impose the algebraic conditions (centre, c(1) = 1) in place;
``breakdown(ctx, y, failed) -> (code, index)``
    the breakdown screen (code −1: fine; 0: ``failed``, the evaluation itself failed);
``step_bound(ctx, y) -> dt``
    a stability bound of the explicit terms [day] (inf if there is none);
``step_change(ctx, y_old, y_new) -> float``
    the largest relative change of R and of the elastic stretches over a step;
``step_error(ctx, y_a, y_b) -> float``
    the error-control measure between two solutions of one step (``rtol``): the largest
    relative difference of R and of the elastic stretches, and the largest absolute
    difference of the nutrient c (which is scaled to c(1) = 1);
``step(ctx, y, slot, theta, dt, K1, out, low) -> ok``
    a whole step of the model's own scheme (``scheme="ros2"``) from y into ``out``, and
    its embedded first-order solution into ``low`` (for the error control);
``switch(ctx, y, slot, theta) -> code``
    called at t = 0 and at every load switch before the first step under the new load
    (−1: fine); the hook for an instantaneous elastic response (default: nothing).

``ctx`` is opaque to the loop: a tuple of arrays for compiled kernels, an object for the
NumPy ones. :func:`loop_for` gives the loop for a kernel bundle: compiled by Numba with
the kernels bound into it (:func:`._jit.specialise`) when ``LoopKernels.compiled``, else
the same function run by Python with the NumPy kernels bound into it — the *same source*
either way, so the two paths agree to round-off. :func:`integrate` is the Python driver.

Step policy (per step, from state y at time t):

1. the step budget (``max_steps``);
2. ``rhs`` at y (K₁) and the bounds: CFL ``cfl·Δξ/max|ṽ|``, ``step_bound``, ``dt_max``;
3. a fixed ``dt`` is checked against ``2·step_bound`` (status ``cfl_violated``, stiff)
   and ``cfl_max`` (``cfl_violated``); the automatic step is the largest step ≤ the
   bounds that lands on the next output or switch time in equal parts;
4. one ARS(2,2,2) step (Ascher, Ruuth & Spiteri 1997; γ = 1 − 1/√2, δ = 1 − 1/(2γ))

   .. math::

      y^{(2)} &= (I - \gamma\Delta t\,G)^{-1}(y^n + \gamma\Delta t K_1), \quad
      K_2 = F(y^{(2)}),\\
      y^{n+1} &= (I - \gamma\Delta t\,G)^{-1}\bigl(y^n + \Delta t(\delta K_1
      + (1-\delta)K_2) + (1-\gamma)\Delta t\,G(y^{(2)})\bigr)

   or the paper's Euler step :math:`y^{n+1} = (I - \Delta t G)^{-1}(y^n + \Delta t K_1)`;
5. **step control**: the step is accepted only if the breakdown screen passes and
   ``step_change`` ≤ ``max_step_change``. Otherwise an automatic step is rejected and
   retried with a smaller one (×0.5, or ×0.8·bound/change, at least ×0.1); when no step
   above ``1e-12·max(1, t_end)`` day passes, the run ends with ``breakdown``. A fixed step
   that fails ends the run (``breakdown`` or ``cfl_violated``). After an accepted step
   whose change was below half the bound the reduction is relaxed (×2, up to none).
   So a step can never jump R through zero: R stays positive in every output.
   **Error control** (``rtol``, automatic steps of ``imex2`` and ``ros2``): the step is
   also computed by a first-order scheme from the same first stage (IMEX Euler; the
   model's embedded solution for its own scheme) and ``step_error`` between the two
   must be ≤ rtol; else it is retried with Δt·max(0.2, 0.9·(rtol/err)^½), and the next
   automatic step is at most Δt·min(2, 0.9·(rtol/err)^½), within the bounds of item 2
   (the stiffness bound relaxed to ``CONTROLLED_STIFF_FACTOR``/λ);
6. the trace (t, R) and, below ``vanish_fraction·R₀``, the status ``vanished`` with the
   crossing time interpolated in log R within the last step.
"""

from __future__ import annotations

import dataclasses
import math
import time as _time
import types
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from scipy.linalg import solve_banded

from ...core.status import RunStatus
from .grid import nutrient_matrix, nutrient_operator_apply
from .options import resolve_options

__all__ = ["integrate", "IntegrationResult", "LoopKernels", "Status", "advance", "loop_for",
           "REFERENCE_KERNELS", "relative_change", "step_error"]

_G = 1.0 - 1.0 / math.sqrt(2.0)  # ARS(2,2,2) gamma
_DELTA = 1.0 - 1.0 / (2.0 * _G)


class Status(IntEnum):
    """Outcome of the time loop; :attr:`label` is the status string of a Solution."""

    SUCCESS = 1
    VANISHED = 2
    BREAKDOWN = 3
    CFL = 4
    MAX_STEPS = 5
    TRACE_FULL = 6  # internal: the trace buffer is full, the driver grows it and resumes
    STIFF = 7
    STEP_CHANGE = 8
    HOST_SWITCH = 9  # internal: at a load switch the driver applies the model's response

    @property
    def label(self) -> str:
        return _LABELS[self]


_LABELS = {Status.SUCCESS: RunStatus.SUCCESS.value, Status.VANISHED: RunStatus.VANISHED.value,
           Status.BREAKDOWN: RunStatus.BREAKDOWN.value,
           Status.CFL: RunStatus.CFL_VIOLATED.value,
           Status.MAX_STEPS: RunStatus.MAX_STEPS.value, Status.TRACE_FULL: "running",
           Status.STIFF: RunStatus.STIFFNESS_VIOLATED.value,
           Status.STEP_CHANGE: RunStatus.STEP_CHANGE_VIOLATED.value,
           Status.HOST_SWITCH: "running"}


def _label(status: Status, info) -> str:
    """The public status (:class:`spheroid.RunStatus`) of a stop of the loop: a breakdown
    whose failed state is an evaluation the model could not make (screen code 0: its
    stage solve failed) or the model's response to a load (its ``switch`` hook, at t = 0
    or at a switch) is ``solve_failed``."""
    if status == Status.BREAKDOWN and (int(info[I_CODE]) == 0 or info[I_SWITCH] > 0.0):
        return RunStatus.SOLVE_FAILED.value
    return status.label

# plain integers for the loop (Numba and Python alike)
(_SUCCESS, _VANISHED, _BREAKDOWN, _CFL, _MAX_STEPS, _TRACE_FULL, _STIFF, _STEP_CHANGE,
 _HOST_SWITCH) = (int(s) for s in Status)
#: ``jumps`` of the loop: no response to a load (0), the ``switch`` kernel's response (1),
#: the driver's response at every switch at t > 0 (2: the loop pauses there; a model whose
#: response is not a compiled kernel, the damped compressible scheme)
JUMPS_NONE, JUMPS_KERNEL, JUMPS_DRIVER = 0, 1, 2
#: scheme codes of the loop: ARS(2,2,2), Euler, a whole step by the model (``step``)
SCHEME_ARS, SCHEME_EULER, SCHEME_OWN = 0, 1, 2
_SCHEME_CODES = {"imex2": SCHEME_ARS, "euler": SCHEME_EULER, "ros2": SCHEME_OWN}
#: breakdown codes the loop itself sets (a model's codes are >= 0)
CODE_STEP_CHANGE = -2
CODE_LOCAL_ERROR = -3
#: with error control (``rtol``) the automatic step may go up to 1.8x the stiffness bound
#: 1/lambda, inside the stability interval 2/lambda of the explicit terms
CONTROLLED_STIFF_FACTOR = 1.8

# info[] slots written by the loop on a stop
(I_T, I_DT, I_R, I_COURANT, I_VMAX, I_INDEX, I_CODE, I_DT_STIFF, I_T_VANISH,
 I_CHANGE, I_SWITCH) = range(11)
_N_INFO = 11
# state[] slots (read on entry, written on exit, so a run resumes after TRACE_FULL)
(S_T, S_KC, S_STEPS, S_TRACE, S_OUT, S_DT_MIN, S_DT_MAX, S_SHRINK, S_REJECTED,
 S_LOAD, S_DT_ACC) = range(11)


class IntegrationResult:
    """Raw result of :func:`integrate` (turned into a Solution by the caller)."""

    def __init__(self):
        self.t_out: list[float] = []
        self.y_out: list[np.ndarray] = []
        self.load_out: list = []
        self.trace_t: list[float] = []
        self.trace_R: list[float] = []
        self.status = "success"
        self.message = ""
        self.n_steps = 0
        self.n_rejected = 0
        self.t_vanished = math.nan
        self.dt_min = math.inf
        self.dt_max = 0.0
        self.wall_s = 0.0
        self.backend = "numpy"  # which kernels ran: "numpy" (reference) or "numba"


# ----------------------------------------------------------------- status messages
def message_success(t_end: float, n_steps: int) -> str:
    return f"reached t_end = {t_end:g} day in {n_steps} steps"


def message_max_steps(max_steps: int, t: float) -> str:
    return (f"the step budget max_steps={max_steps} ran out at t = {t:.6g} day; raise "
            "max_steps or dt_max")


def message_stiff(t: float, dt: float, dt_stiff: float, model_name: str) -> str:
    return (f"at t = {t:.6g} day the fixed time step dt = {dt:g} exceeds the stability "
            f"bound 2/lambda = {2.0 * dt_stiff:.3g} day of the stiff explicit terms of the "
            f"{model_name} model (lambda = {1.0 / dt_stiff:.3g} /day); use dt <= "
            f"{dt_stiff:.3g} or leave dt unset for the automatic step")


def message_cfl(t: float, dt: float, courant: float, cfl_max: float, vmax: float,
                xi_at: float, dt_suggested: float) -> str:
    return (f"at t = {t:.6g} day the fixed time step dt = {dt:g} gives Courant number "
            f"{courant:.3g} > cfl_max = {cfl_max:g} (max |v_tilde| = {vmax:.3g} /day at "
            f"xi = {xi_at:.3g}); use dt <= {dt_suggested:.3g} or leave dt unset for the "
            "automatic step")


def message_step_change(t: float, dt: float, change: float, bound: float) -> str:
    return (f"at t = {t:.6g} day the fixed time step dt = {dt:g} changes R or an elastic "
            f"stretch by {change:.3g} (relative) in one step, more than max_step_change = "
            f"{bound:g}; use a smaller dt or leave dt unset for the automatic step, which "
            "adapts to it")


def message_breakdown(t: float, what: str, xi_at: float, R: float, dt: float, N: int) -> str:
    return (f"breakdown at t = {t:.6g} day: {what} at xi = {xi_at:.3g} (R = {R:.4g} um, "
            f"dt = {dt:.3g} day, N = {N}); reduce dt (or dt_max / cfl) or refine N")


def message_switch_failed(t: float, what: str, R: float, N: int) -> str:
    when = "the load at t = 0" if t == 0.0 else f"the load switch t = {t:g} day"
    return (f"no elastic equilibrium of {when} near the current state ({what}; R = "
            f"{R:.4g} um, N = {N}): the load is more than the tissue can bear (e.g. a "
            "pressure near or above K); check the load and the parameters (units: "
            "stresses in units of mu)")


def message_no_step(t: float, what: str, xi_at: float, R: float, dt: float, N: int) -> str:
    return (f"breakdown at t = {t:.6g} day: no time step down to dt = {dt:.3g} day keeps "
            f"the solution admissible ({what} at xi = {xi_at:.3g}; R = {R:.4g} um, N = {N}); "
            "the state cannot be continued: check the load and the parameters (units: "
            "stresses in units of mu) or refine N")


def message_vanished(R: float, R_vanish: float, t: float) -> str:
    return (f"the tumour vanished: R fell below vanish_fraction * R0 = {R_vanish:.4g} um "
            f"at t = {t:.6g} day (R = {R:.4g} um at the end of that step)")


# ----------------------------------------------------------------------- the loop
def advance(ctx, y, state, info, checkpoints, is_out, seg_load, out_load, load_slot,
            load_theta, scheme, fixed_dt, dt_max, cfl, cfl_max, max_change, rtol, h, R_vanish,
            max_steps, trace_t, trace_R, y_out, out_load_idx, y_bad, jumps):
    """Advance ``y`` in place through ``checkpoints`` (see the module docstring).

    ``jumps`` (``JUMPS_*``): the model responds to a load at once (an instantaneous
    elastic response); at every switch at t > 0 the states before and after it are saved
    as two rows at the switch time (the old load's, then the new load's) and the trace
    gets the new R. With ``JUMPS_KERNEL`` the ``switch`` kernel computes the response; with
    ``JUMPS_DRIVER`` the loop saves the state before it and returns ``HOST_SWITCH``, the
    driver applies the model's response, saves the state after it and resumes.

    The kernels ``_loop_rhs``, ``_loop_implicit_solve``, ``_loop_implicit_add``,
    ``_loop_constrain``, ``_loop_breakdown``, ``_loop_step_bound``, ``_loop_step_change``
    and ``_loop_switch`` are global names bound by :func:`loop_for`. Returns a
    :class:`Status` code; ``info`` holds what the message needs, ``y_bad`` the state that
    failed the screen.
    """
    size = y.size
    t = state[S_T]
    kc = int(state[S_KC])
    n_steps = int(state[S_STEPS])
    n_trace = int(state[S_TRACE])
    n_out = int(state[S_OUT])
    dt_lo = state[S_DT_MIN]
    dt_hi = state[S_DT_MAX]
    shrink = state[S_SHRINK]
    n_rejected = int(state[S_REJECTED])
    last_load = int(state[S_LOAD])
    dt_acc = state[S_DT_ACC]
    controlled = rtol > 0.0 and fixed_dt <= 0.0 and scheme != SCHEME_EULER
    stiff_factor = CONTROLLED_STIFF_FACTOR if controlled else 1.0
    dt_floor = 1e-12 * max(1.0, checkpoints[checkpoints.size - 1])
    K1 = np.empty(size)
    K2 = np.empty(size)
    y2 = np.empty(size)
    y3 = np.empty(size)
    y4 = np.empty(size)
    status = _SUCCESS
    while kc < checkpoints.size:
        t_next = checkpoints[kc]
        li = seg_load[kc]
        slot = load_slot[li]
        lth = load_theta[li]
        tol_t = 1e-12 * max(1.0, t_next)
        if li != last_load and t < t_next - tol_t:  # t = 0 or a load switch
            save = jumps > 0 and last_load >= 0
            if save and n_trace >= trace_t.size:
                status = _TRACE_FULL
                break
            if save:
                y_out[n_out, :] = y
                out_load_idx[n_out] = last_load
                n_out += 1
            if jumps == 2 and last_load >= 0:  # JUMPS_DRIVER: the driver responds
                last_load = li
                status = _HOST_SWITCH
                break
            code = _loop_switch(ctx, y, slot, lth)
            if code >= 0:  # no response to the new load: the run stops at the switch
                info[I_T] = t
                info[I_DT] = 0.0
                info[I_R] = y[size - 1]
                info[I_INDEX] = 0
                info[I_CODE] = code
                info[I_SWITCH] = 1.0
                y_bad[:] = y
                status = _BREAKDOWN
                break
            if jumps > 0 and last_load < 0 and n_out == 1:  # the response at t = 0: row 0
                y_out[0, :] = y
                trace_R[0] = y[size - 1]
            last_load = li
            if save:
                y_out[n_out, :] = y
                out_load_idx[n_out] = li
                n_out += 1
                trace_t[n_trace] = t
                trace_R[n_trace] = y[size - 1]
                n_trace += 1
        while t < t_next - tol_t:
            if n_steps >= max_steps:
                status = _MAX_STEPS
                break
            if n_trace >= trace_t.size:
                status = _TRACE_FULL
                break
            vmax, ok = _loop_rhs(ctx, y, slot, lth, K1)
            if not ok:  # the accepted state itself cannot be evaluated
                info[I_T] = t
                info[I_DT] = 0.0
                info[I_R] = y[size - 1]
                info[I_INDEX] = 0
                info[I_CODE] = 0
                y_bad[:] = y
                status = _BREAKDOWN
                break
            dt_cfl = cfl * h / vmax if vmax > 0.0 else math.inf
            remaining = t_next - t
            dt_stiff = _loop_step_bound(ctx, y)
            if fixed_dt > 0.0:
                dt = min(fixed_dt, remaining)
                if dt > 2.0 * dt_stiff:
                    info[I_T] = t
                    info[I_DT_STIFF] = dt_stiff
                    status = _STIFF
                    break
                courant = vmax * dt / h
                if courant > cfl_max:
                    info[I_T] = t
                    info[I_DT] = fixed_dt
                    info[I_COURANT] = courant
                    info[I_VMAX] = vmax
                    status = _CFL
                    break
                if remaining - dt < 1e-9 * fixed_dt:
                    dt = remaining
            else:
                # (with error control the stiffness bound is relaxed: the control watches
                # the stiff terms too)
                dt_allowed = min(min(dt_max, dt_cfl), stiff_factor * dt_stiff) * shrink
                if controlled:
                    dt_allowed = min(dt_allowed, dt_acc)
                if dt_allowed * 1e12 >= remaining:
                    n_sub = max(1, math.ceil(remaining / dt_allowed - 1e-9))
                    dt = remaining / n_sub
                else:  # (also 0 or NaN) more sub-steps than an integer holds: the bound
                    dt = dt_allowed  # itself, below the floor, so the step ends the run
            # --- one step
            ok2 = True
            if scheme == SCHEME_OWN:  # a whole step by the model (e.g. linearly implicit)
                ok2 = _loop_step(ctx, y, slot, lth, dt, K1, y3, y4)
            elif scheme == SCHEME_EULER:
                _axpy(y3, y, dt, K1)
                _loop_constrain(ctx, y3)
                _loop_implicit_solve(ctx, y3, dt)
            else:
                gdt = _G * dt
                _axpy(y2, y, gdt, K1)
                _loop_constrain(ctx, y2)
                _loop_implicit_solve(ctx, y2, gdt)
                _, ok2 = _loop_rhs(ctx, y2, slot, lth, K2)
                _axpy2(y3, y, dt * _DELTA, K1, dt * (1.0 - _DELTA), K2)
                _loop_implicit_add(ctx, y2, (1.0 - _G) * dt, y3)
                _loop_constrain(ctx, y3)
                _loop_implicit_solve(ctx, y3, gdt)
            code, ibad = _loop_breakdown(ctx, y3, not ok2)
            change = 0.0
            if code < 0:
                change = _loop_step_change(ctx, y, y3)
                if not change <= max_change:  # also catches NaN
                    code = CODE_STEP_CHANGE
            if code == -1 and controlled:
                # error control: a first-order solution of the same step (IMEX Euler from
                # the first stage; a model's own scheme writes its embedded one into y4)
                # against the second-order one; their relative difference estimates the
                # first-order local error ~ C dt^2, kept <= rtol
                if scheme == SCHEME_ARS:
                    _axpy(y4, y, dt, K1)
                    _loop_constrain(ctx, y4)
                    _loop_implicit_solve(ctx, y4, dt)
                err = _loop_step_error(ctx, y4, y3) / rtol
                if not err <= 1.0:  # reject (also NaN) and retry with the controller's step
                    fac = 0.2
                    if err < math.inf:
                        fac = max(0.2, 0.9 / math.sqrt(err))
                    dt_acc = dt * fac
                    n_rejected += 1
                    if not dt_acc >= dt_floor:  # (also NaN)
                        info[I_T] = t + dt
                        info[I_DT] = dt
                        info[I_R] = y[size - 1]
                        info[I_INDEX] = ibad
                        info[I_CODE] = CODE_LOCAL_ERROR
                        info[I_CHANGE] = err * rtol
                        y_bad[:] = y3
                        status = _BREAKDOWN
                        break
                    continue
                dt_acc = dt * min(2.0, 0.9 / math.sqrt(err)) if err > 0.0 else 2.0 * dt
            if code != -1:
                if fixed_dt > 0.0 or not dt * 0.5 >= dt_floor:  # (also NaN)
                    info[I_T] = t + dt
                    info[I_DT] = dt
                    info[I_R] = y[size - 1]
                    info[I_INDEX] = ibad
                    info[I_CODE] = code
                    info[I_CHANGE] = change
                    y_bad[:] = y3
                    if fixed_dt > 0.0 and code == CODE_STEP_CHANGE:
                        status = _STEP_CHANGE
                    else:
                        status = _BREAKDOWN
                    break
                # automatic step: reject and retry with a smaller one
                factor = 0.5
                if code == CODE_STEP_CHANGE and change < math.inf:
                    factor = max(0.1, min(0.5, 0.8 * max_change / change))
                shrink *= factor
                n_rejected += 1
                continue
            R_old = y[size - 1]
            y[:] = y3
            if abs(t_next - (t + dt)) > tol_t:
                t_new = t + dt
            else:
                t_new = t_next
            n_steps += 1
            dt_lo = min(dt_lo, dt)
            dt_hi = max(dt_hi, dt)
            if change < 0.5 * max_change and shrink < 1.0:
                shrink = min(1.0, 2.0 * shrink)
            trace_t[n_trace] = t_new
            trace_R[n_trace] = y[size - 1]
            n_trace += 1
            R_new = y[size - 1]
            if R_new < R_vanish:
                y_out[n_out, :] = y
                out_load_idx[n_out] = li
                n_out += 1
                # crossing of R_vanish, interpolated in log R within the step
                frac = 1.0
                if R_new > 0.0 and R_old > R_new and R_old > R_vanish:
                    frac = math.log(R_old / R_vanish) / math.log(R_old / R_new)
                info[I_T] = t_new
                info[I_R] = R_new
                info[I_T_VANISH] = t + frac * (t_new - t)
                t = t_new
                status = _VANISHED
                break
            t = t_new
        if status != _SUCCESS:
            break
        if is_out[kc]:
            y_out[n_out, :] = y
            out_load_idx[n_out] = out_load[kc]
            n_out += 1
        kc += 1
    state[S_T] = t
    state[S_KC] = kc
    state[S_STEPS] = n_steps
    state[S_TRACE] = n_trace
    state[S_OUT] = n_out
    state[S_DT_MIN] = dt_lo
    state[S_DT_MAX] = dt_hi
    state[S_SHRINK] = shrink
    state[S_REJECTED] = n_rejected
    state[S_LOAD] = last_load
    state[S_DT_ACC] = dt_acc
    return status


# ------------------------------------------------ vector updates of the stages
# The loop's only array arithmetic, y + a x (+ b z), in the same order of operations both
# ways: NumPy ufuncs into the output array for the Python loop, element loops (bound by
# :func:`loop_for`) for the compiled one, so that neither allocates per step.
def _axpy_numpy(out, y, a, x):
    """out = y + a·x"""
    np.multiply(x, a, out)
    np.add(y, out, out)


def _axpy2_numpy(out, y, a, x, b, z):
    """out = (y + a·x) + b·z (z is overwritten)."""
    np.multiply(x, a, out)
    np.add(y, out, out)
    np.multiply(z, b, z)
    np.add(out, z, out)


def _axpy_loops(out, y, a, x):
    for j in range(out.size):
        out[j] = y[j] + a * x[j]


def _axpy2_loops(out, y, a, x, b, z):
    for j in range(out.size):
        out[j] = (y[j] + a * x[j]) + b * z[j]


_axpy = _axpy_numpy
_axpy2 = _axpy2_numpy


# -------------------------------------------------------------- kernel bundles
_KERNEL_NAMES = ("rhs", "implicit_solve", "implicit_add", "constrain", "breakdown",
                 "step_bound", "step_change", "step_error", "switch", "step")


@dataclass(frozen=True, eq=False)
class LoopKernels:
    """A model's kernels for :func:`advance` (signatures in the module docstring).

    ``compiled``: the kernels are Numba dispatchers and the loop is compiled with them;
    ``bindings``: further global names rebound in the whole compiled call tree (e.g.
    ``_rates``, the growth law's rates function); ``key``: identifies the bundle for the
    cache of loops (same key, same kernels).
    """

    rhs: Callable
    implicit_solve: Callable
    implicit_add: Callable
    constrain: Callable
    breakdown: Callable
    step_bound: Callable
    step_change: Callable
    step_error: Callable
    switch: Callable
    step: Callable
    compiled: bool
    key: tuple = ()
    bindings: tuple = ()

    def with_loads(self, bindings: tuple, key: tuple) -> LoopKernels:
        """These kernels with a run's further load plug-ins bound into the loop's load
        slots (:func:`.load_kernels.load_bindings`)."""
        if not bindings:
            return self
        return dataclasses.replace(self, key=self.key + (("loads",) + key,),
                                   bindings=self.bindings + bindings)


_LOOPS: dict = {}


def loop_for(kernels: LoopKernels) -> Callable:
    """:func:`advance` with the kernels bound: compiled if ``kernels.compiled``, else the
    same function as Python."""
    key = (kernels.compiled, kernels.key) if kernels.key else id(kernels)
    if key in _LOOPS:
        return _LOOPS[key]
    names = {f"_loop_{n}": getattr(kernels, n) for n in _KERNEL_NAMES}
    if kernels.compiled:
        import numba

        from ._jit import KERNEL_OPTIONS, specialise

        base = numba.njit(cache=True, **KERNEL_OPTIONS)(advance)
        vec = {"_axpy": numba.njit(inline="always", **KERNEL_OPTIONS)(_axpy_loops),
               "_axpy2": numba.njit(inline="always", **KERNEL_OPTIONS)(_axpy2_loops)}
        fn = specialise(base, {**names, **vec, **dict(kernels.bindings)})
    else:
        glb = dict(advance.__globals__)
        glb.update(names)
        fn = types.FunctionType(advance.__code__, glb, advance.__name__)
    if kernels.key:
        _LOOPS[key] = fn
    return fn


# ------------------------------------------------------------ reference kernels
class ReferenceContext:
    """``ctx`` of the NumPy kernels: the model and the loads by (slot, θ)."""

    def __init__(self, model, loads):
        self.model = model
        self.loads = loads  # (slot, tuple(theta)) -> load object

    def load(self, slot, theta):
        """The load object of the loop's (slot, θ)."""
        return self.loads[(int(slot), tuple(theta.tolist()))]


def _ref_rhs(ctx, y, slot, theta, dy):
    model = ctx.model
    dy_, e = model.rhs(y, ctx.load(slot, theta))
    dy[:] = dy_
    vt = np.abs(e["v_tilde"])
    ok = model._failure is None
    if not np.all(np.isfinite(vt)):
        return math.nan, ok
    return float(np.max(vt)), ok


def _ref_implicit_solve(ctx, y, theta_dt):
    """Solve (I − θΔt A) c = y[c] in place (A from y's R and ρ)."""
    model = ctx.model
    cs = model.c_slice
    rho, D_R2, uptake = model.nutrient_coefficients(y)
    ab = nutrient_matrix(model.xi, rho, D_R2, uptake, theta_dt)
    rhs = y[cs].copy()
    rhs[-1] = 1.0
    y[cs] = solve_banded((1, 1), ab, rhs, overwrite_ab=True, overwrite_b=True,
                         check_finite=False)


def _ref_implicit_add(ctx, y_stage, w, out):
    model = ctx.model
    rho, D_R2, uptake = model.nutrient_coefficients(y_stage)
    out[model.c_slice] += w * nutrient_operator_apply(model.xi, rho, D_R2, uptake,
                                                      y_stage[model.c_slice])


def _ref_constrain(ctx, y):
    ctx.model.constrain(y)


def _ref_breakdown(ctx, y, failed):
    if failed:
        return 0, ctx.model.N
    bad = ctx.model.check(y)
    if bad is None:
        return -1, 0
    return 1, bad[1]


def _ref_step_bound(ctx, y):
    return ctx.model.max_time_step(y)


def _ref_step_change(ctx, y_old, y_new):
    return ctx.model.step_change(y_old, y_new)


def _ref_step_error(ctx, y_a, y_b):
    return ctx.model.step_error(y_a, y_b)


def _ref_switch(ctx, y, slot, theta):
    return -1


def _ref_step(ctx, y, slot, theta, dt, K1, out, low):
    """A whole step by the model: ``scheme="ros2"`` (compressible, linearly implicit);
    ``low`` gets its embedded first-order solution (error control)."""
    from .compressible_stiff import ros2_step

    out[:], low[:] = ros2_step(ctx.model, y, ctx.load(slot, theta), dt, K1)
    return True


def no_own_step(ctx, y, slot, theta, dt, K1, out, low):
    """``step`` kernel of a bundle without a scheme of its own (never called)."""
    return False


#: the NumPy kernels: every model's readable methods (rhs, nutrient_coefficients,
#: constrain, check, max_time_step, step_change) driven by the same loop
REFERENCE_KERNELS = LoopKernels(
    rhs=_ref_rhs, implicit_solve=_ref_implicit_solve, implicit_add=_ref_implicit_add,
    constrain=_ref_constrain, breakdown=_ref_breakdown, step_bound=_ref_step_bound,
    step_change=_ref_step_change, step_error=_ref_step_error, switch=_ref_switch,
    step=_ref_step, compiled=False,
    key=("reference",))


def step_error(model, y_a: np.ndarray, y_b: np.ndarray) -> float:
    """The ``step_error`` measure of a model with ``step_change`` and ``c_slice``:
    max(relative difference of R and the stretches, max |c_a − c_b|) (inf for NaN)."""
    cs = model.c_slice
    with np.errstate(all="ignore"):
        dc = np.abs(y_a[cs] - y_b[cs])
    m = float(np.max(dc))
    m = m if math.isfinite(m) else math.inf
    return max(model.step_change(y_a, y_b), m)


def relative_change(old: np.ndarray, new: np.ndarray) -> float:
    """max |new/old − 1| (inf for a non-finite value): the ``step_change`` measure."""
    with np.errstate(all="ignore"):
        d = np.abs(new - old) / np.abs(old)
    m = float(np.max(d)) if d.size else 0.0
    return m if math.isfinite(m) else math.inf


# ---------------------------------------------------------------- the driver
def _loop_inputs(protocol, t_out):
    """Checkpoints (output and switch times) and the protocol's loads as arrays.

    Returns ``(checkpoints, out_set, loads, slot, theta, extra, seg_load, out_load,
    is_out)``: the loads' slots, parameter table and further plug-ins
    (:func:`load_slots`); per checkpoint k the load on [t_{k-1}, t_k) (``seg_load``), the
    load at t_k (``out_load``) and whether t_k is an output time (``is_out``).
    """
    t_out = np.asarray(t_out, dtype=float)
    t_end = float(t_out[-1])
    switches = [ts for ts in protocol.switch_times if 0.0 < ts < t_end]
    checkpoints = np.unique(np.concatenate([t_out, np.asarray(switches, dtype=float)]))
    out_set = set(t_out.tolist())
    loads = [ld for _, ld in protocol.steps]  # one entry per protocol step
    index = {id(ld): j for j, ld in enumerate(loads)}
    from .load_kernels import load_slots

    slot, theta, extra = load_slots(loads)
    # the load in force at each checkpoint, as Protocol.load_at (a step holds on
    # [t_start, next t_start)), for all checkpoints at once
    starts = np.array([t for t, _ in protocol.steps], dtype=float)
    code = np.array([index[id(ld)] for ld in loads], dtype=np.int64)
    step_at = np.maximum(np.searchsorted(starts, checkpoints, side="right") - 1, 0)
    out_load = code[step_at]
    seg_load = np.zeros(checkpoints.size, dtype=np.int64)
    seg_load[1:] = out_load[:-1]
    is_out = np.isin(checkpoints, t_out)
    return checkpoints, out_set, loads, slot, theta, extra, seg_load, out_load, is_out


#: steps of the first chunk of the loop between returns to Python, the wall time [s]
#: later chunks aim at, and their largest size (see :func:`integrate`)
_CHUNK_FIRST = 64
_CHUNK_SECONDS = 0.2
_CHUNK_MAX = 1 << 22


def integrate(model, y0: np.ndarray, protocol, t_out: np.ndarray, options,
              R0: float, progress: Callable[[float, float], None] | None = None
              ) -> IntegrationResult:
    """Advance ``y0`` from t = 0 through the output times ``t_out`` (t_out[0] = 0) with
    the model's kernels (``model.loop_kernels()``) in :func:`advance`.

    Stops early, with a status and message, when the tumour vanishes, a field breaks
    down, a fixed step violates a bound, or the step budget runs out.

    The loop returns to Python every few hundred milliseconds (it is given a trace
    buffer that ends a chunk of steps later; :func:`advance` resumes exactly where it
    stopped, so the result does not depend on the chunks): ``progress`` is called then,
    and a Ctrl-C stops a long run within about a second. ``progress`` is also called at
    the end.
    """
    res = IntegrationResult()
    wall0 = _time.perf_counter()
    options = resolve_options(options, getattr(model, "name", "incompressible"))  # dt_max
    t_end = float(np.asarray(t_out)[-1])
    (checkpoints, out_set, loads, slot, theta, extra, seg_load, out_load,
     is_out) = _loop_inputs(protocol, t_out)
    kernels = model.loop_kernels()
    res.backend = "numba" if kernels.compiled else "numpy"
    if kernels.compiled:
        if extra:  # the run's further plug-ins, compiled into the loop's load slots
            from .load_kernels import load_bindings

            kernels = kernels.with_loads(*load_bindings(extra))
        ctx = model.kernel_context()
    else:
        ctx = ReferenceContext(model, {(int(k), tuple(th.tolist())): ld for k, th, ld
                                       in zip(slot, theta, loads, strict=True)})
    y = np.array(y0, dtype=float)
    model.constrain(y)
    dt_guess = options.dt if options.dt is not None else min(options.dt_max,
                                                             model.max_time_step(y))
    jumps = JUMPS_KERNEL if getattr(model, "jumps", False) else JUMPS_NONE
    if getattr(model, "driver_switch", False) and options.switch_response == "elastic":
        jumps = JUMPS_DRIVER  # the model's response to a switch is a Python solve
    switch_set = set(float(ts) for ts in protocol.switch_times if 0.0 < ts < t_end)
    if jumps:  # the loop saves both sides of a switch itself
        for kc, tk in enumerate(checkpoints):
            if float(tk) in switch_set:
                is_out[kc] = False
    n_out_max = int(is_out[1:].sum()) + 2 + 2 * len(switch_set)
    y_out = np.empty((n_out_max, y.size))
    y_out[0] = y
    out_load_idx = np.zeros(n_out_max, dtype=np.int64)
    out_load_idx[0] = out_load[0]
    cap = min(int(1.2 * t_end / dt_guess) + checkpoints.size + 16, options.max_steps + 1)
    trace_t = np.empty(cap + 1)
    trace_R = np.empty(cap + 1)
    trace_t[0] = 0.0
    trace_R[0] = y[-1]
    state = np.array([0.0, 1.0, 0.0, 1.0, 1.0, math.inf, 0.0, 1.0, 0.0, -1.0,
                      options.dt_max])
    info = np.zeros(_N_INFO)
    y_bad = np.zeros(y.size)
    run = loop_for(kernels)
    fixed = options.dt if options.dt is not None else -1.0
    chunk = _CHUNK_FIRST
    driver_switches: list[dict] = []
    switch_failure = None
    while True:
        # a view of the trace that ends `chunk` steps on: the loop pauses there
        limit = min(trace_t.size, int(state[S_TRACE]) + chunk)
        tick = _time.perf_counter()
        status = run(ctx, y, state, info, checkpoints, is_out, seg_load, out_load, slot,
                     theta, _SCHEME_CODES[options.scheme], fixed, options.dt_max, options.cfl,
                     options.cfl_max, options.max_step_change,
                     options.rtol if options.rtol is not None else -1.0, 1.0 / model.N,
                     options.vanish_fraction * R0, options.max_steps, trace_t[:limit],
                     trace_R[:limit], y_out, out_load_idx, y_bad, jumps)
        if status == _HOST_SWITCH:  # the model's response to the switch at state[S_T]
            if int(state[S_TRACE]) >= trace_t.size:
                trace_t = np.concatenate([trace_t, np.empty(trace_t.size)])
                trace_R = np.concatenate([trace_R, np.empty(trace_R.size)])
            switch_failure = _driver_switch(model, y, loads[int(state[S_LOAD])], state,
                                            y_out, out_load_idx, trace_t, trace_R,
                                            driver_switches)
            if switch_failure is None:
                continue
            info[I_T], info[I_R], info[I_SWITCH] = state[S_T], y[-1], 1.0
            status = _BREAKDOWN
            break
        if status != _TRACE_FULL:
            break
        took = _time.perf_counter() - tick
        chunk = int(min(max(chunk * _CHUNK_SECONDS / max(took, 1e-6), 16), 4 * chunk,
                        _CHUNK_MAX))
        if progress is not None:
            progress(float(state[S_T]), t_end)
        if limit == trace_t.size:
            trace_t = np.concatenate([trace_t, np.empty(trace_t.size)])
            trace_R = np.concatenate([trace_R, np.empty(trace_R.size)])
    status = Status(status)
    t = float(state[S_T])
    n_trace, n_out = int(state[S_TRACE]), int(state[S_OUT])
    res.n_steps = int(state[S_STEPS])
    res.n_rejected = int(state[S_REJECTED])
    res.dt_min, res.dt_max = float(state[S_DT_MIN]), float(state[S_DT_MAX])
    res.trace_t = trace_t[:n_trace].tolist()
    res.trace_R = trace_R[:n_trace].tolist()
    saved = [float(tk) for tk in checkpoints[1:] if float(tk) in out_set
             or (jumps and float(tk) in switch_set)]
    res.t_out = [0.0]
    for tk in saved:
        res.t_out += [tk, tk] if jumps and tk in switch_set else [tk]
    if status == Status.VANISHED:  # the last saved state is the one at the vanishing step
        res.t_out = res.t_out[:n_out - 1] + [t]
        res.t_vanished = float(info[I_T_VANISH])
    else:
        res.t_out = res.t_out[:n_out]
    res.y_out = [y_out[j].copy() for j in range(n_out)]
    res.load_out = [loads[out_load_idx[j]] for j in range(n_out)]
    if jumps == JUMPS_KERNEL:
        res.switches = model.switch_records(res, ctx)
    elif jumps == JUMPS_DRIVER:
        res.switches = driver_switches
    res.status = _label(status, info)
    if switch_failure is not None:
        res.message = message_switch_failed(info[I_T], switch_failure, info[I_R], model.N)
    else:
        res.message = _message(status, info, model, options, R0, t, res.n_steps, y_bad, y,
                               loads[seg_load[min(int(state[S_KC]), seg_load.size - 1)]])
    if progress is not None:
        progress(t if status != Status.SUCCESS else t_end, t_end)
    res.wall_s = _time.perf_counter() - wall0
    if res.dt_min == math.inf:
        res.dt_min = 0.0
    return res


def _driver_switch(model, y, load, state, y_out, out_load_idx, trace_t, trace_R,
                   records) -> str | None:
    """The model's response to ``load`` at the switch where the loop paused
    (``JUMPS_DRIVER``): ``y`` is replaced in place by ``model.switch_response(y, load)``,
    the new state saved as the row after the switch and in the trace, and its record
    (t, R⁻, R⁺, Newton iterations, energy bookkeeping) appended to ``records``. Returns
    None, or what failed (the run then stops at the switch)."""
    from ...core.errors import SolverError

    t_switch = float(state[S_T])
    y_minus = y.copy()
    try:
        y_plus, rec = model.switch_response(y_minus, load)
    except SolverError as exc:
        return str(exc)
    y[:] = y_plus
    n_out, n_trace = int(state[S_OUT]), int(state[S_TRACE])
    y_out[n_out, :] = y
    out_load_idx[n_out] = int(state[S_LOAD])
    trace_t[n_trace] = t_switch
    trace_R[n_trace] = y[-1]
    state[S_OUT] = n_out + 1
    state[S_TRACE] = n_trace + 1
    records.append({"t": t_switch, "R_minus": float(y_minus[-1]), "R_plus": float(y[-1]),
                    **rec})
    return None


def _finish(res: IntegrationResult, wall0: float) -> IntegrationResult:
    """Set the wall time (and dt_min = 0 if no step was taken) of a result."""
    res.wall_s = _time.perf_counter() - wall0
    if res.dt_min == math.inf:
        res.dt_min = 0.0
    return res


def _message(status: Status, info, model, options, R0, t, n_steps, y_bad, y_now,
             load_now) -> str:
    """The one message of each status."""
    h = 1.0 / model.N
    if status == Status.SUCCESS:
        return message_success(float(t), n_steps)
    if status == Status.VANISHED:
        return message_vanished(info[I_R], options.vanish_fraction * R0, info[I_T_VANISH])
    if status == Status.MAX_STEPS:
        return message_max_steps(options.max_steps, t)
    if status == Status.CFL:  # where: from the readable rhs at the state the step left
        vmax = info[I_VMAX]
        _, e = model.rhs(y_now, load_now)
        i = int(np.argmax(np.abs(e["v_tilde"])))
        return message_cfl(info[I_T], options.dt, info[I_COURANT], options.cfl_max, vmax,
                           model.xi[i], options.cfl * h / vmax)
    if status == Status.STIFF:
        return message_stiff(info[I_T], options.dt, info[I_DT_STIFF], model.name)
    if status == Status.STEP_CHANGE:
        return message_step_change(info[I_T] - info[I_DT], info[I_DT], info[I_CHANGE],
                                   options.max_step_change)
    # breakdown: worded by the model's readable check on the failed state
    code = int(info[I_CODE])
    if code == CODE_LOCAL_ERROR:
        what, i = (f"the local error estimate {info[I_CHANGE]:.3g} exceeds rtol = "
                   f"{options.rtol:g} however small the step", model.N)
    elif code == CODE_STEP_CHANGE:
        what, i = (f"R or an elastic stretch changes by {info[I_CHANGE]:.3g} (relative) in "
                   f"one step, more than max_step_change = {options.max_step_change:g}",
                   model.N)
    else:
        what, i = model.describe_breakdown(y_bad, code == 0, int(info[I_INDEX]))
    if info[I_SWITCH] > 0.0:
        return message_switch_failed(info[I_T], what, info[I_R], model.N)
    if options.dt is None and info[I_DT] > 0.0:  # automatic steps down to the floor failed
        return message_no_step(info[I_T], what, model.xi[i], info[I_R], info[I_DT], model.N)
    return message_breakdown(info[I_T], what, model.xi[i], info[I_R], info[I_DT], model.N)


# The unbound names of :func:`advance` are the reference kernels: ``advance`` itself is the
# reference loop (``loop_for`` rebinds them for a compiled bundle).
_loop_rhs = _ref_rhs
_loop_implicit_solve = _ref_implicit_solve
_loop_implicit_add = _ref_implicit_add
_loop_constrain = _ref_constrain
_loop_breakdown = _ref_breakdown
_loop_step_bound = _ref_step_bound
_loop_step_change = _ref_step_change
_loop_step_error = _ref_step_error
_loop_switch = _ref_switch
_loop_step = _ref_step
