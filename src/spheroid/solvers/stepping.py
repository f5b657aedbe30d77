r"""Time stepping shared by both models.

A model supplies the explicit right-hand side ``rhs(y, load)``, the coefficients of its
implicit nutrient operator :math:`A c = \frac{D}{R^2}\frac{1}{\rho\xi^2}\partial_\xi(\xi^2
\rho\,\partial_\xi c) - \gamma_c c`, constraints, checks and output fields. Two
integrators advance the flat state vector:

``imex2``
    ARS(2,2,2) (Ascher, Ruuth & Spiteri 1997): a two-stage IMEX Runge–Kutta scheme,
    second order, explicit for the stretches, R and the nutrient's advection and
    dilution (−ṽ ∂c − γc), L-stable implicit for diffusion and uptake.
``euler``
    The paper's first-order scheme: forward Euler for the explicit part, backward
    Euler for the implicit part.

Steps land exactly on every output time and every load switch of the protocol.
"""

from __future__ import annotations

import math
import time as _time
from collections.abc import Callable

import numpy as np
from scipy.linalg import solve_banded

from .grid import nutrient_matrix, nutrient_operator_apply

__all__ = ["integrate", "IntegrationResult"]

_G = 1.0 - 1.0 / math.sqrt(2.0)  # ARS(2,2,2) gamma
_DELTA = 1.0 - 1.0 / (2.0 * _G)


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
        self.dt_min = math.inf
        self.dt_max = 0.0
        self.wall_s = 0.0
        self.backend = "numpy"  # which time loop ran: "numpy" (this one) or "numba"


# ----------------------------------------------------------------- status messages
# Worded once here; the compiled loops (fast.py, fast_compressible.py) use them too, so
# every time loop reports a failure in the same words.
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


def message_breakdown(t: float, what: str, xi_at: float, R: float, dt: float, N: int) -> str:
    return (f"breakdown at t = {t:.6g} day: {what} at xi = {xi_at:.3g} (R = {R:.4g} um, "
            f"dt = {dt:.3g} day, N = {N}); reduce dt (or dt_max / cfl) or refine N")


def message_vanished(R: float, R_vanish: float, t: float) -> str:
    return (f"the tumour vanished: R = {R:.4g} um fell below vanish_fraction * R0 = "
            f"{R_vanish:.4g} um at t = {t:.6g} day")


def _implicit_solve(model, y_stage: np.ndarray, theta_dt: float) -> None:
    """Solve (I - θΔt A) c = y_stage[c] in place (A from the stage's R and ρ)."""
    cs = model.c_slice
    rho, D_R2, uptake = model.nutrient_coefficients(y_stage)
    ab = nutrient_matrix(model.xi, rho, D_R2, uptake, theta_dt)
    rhs = y_stage[cs].copy()
    rhs[-1] = 1.0
    y_stage[cs] = solve_banded((1, 1), ab, rhs, overwrite_ab=True, overwrite_b=True,
                               check_finite=False)


def _implicit_apply(model, y_stage: np.ndarray) -> np.ndarray:
    rho, D_R2, uptake = model.nutrient_coefficients(y_stage)
    return nutrient_operator_apply(model.xi, rho, D_R2, uptake, y_stage[model.c_slice])


def step(model, y: np.ndarray, load, dt: float, scheme: str,
         K1: np.ndarray | None = None) -> np.ndarray:
    """One time step of size ``dt``; ``K1`` is the explicit right-hand side at ``y`` if
    already evaluated."""
    if K1 is None:
        K1, _ = model.rhs(y, load)
    if scheme == "ros2":  # stiff compressible model (linearly implicit W-method)
        from .compressible_stiff import ros2_step
        return ros2_step(model, y, load, dt, K1)
    if scheme == "euler":
        y1 = y + dt * K1
        model.constrain(y1)
        _implicit_solve(model, y1, dt)
        return y1
    # ARS(2,2,2)
    y2 = y + (_G * dt) * K1
    model.constrain(y2)
    _implicit_solve(model, y2, _G * dt)
    K2, _ = model.rhs(y2, load)
    G2 = _implicit_apply(model, y2)
    y3 = y + dt * (_DELTA * K1 + (1.0 - _DELTA) * K2)
    y3[model.c_slice] += ((1.0 - _G) * dt) * G2
    model.constrain(y3)
    _implicit_solve(model, y3, _G * dt)
    return y3


def integrate(model, y0: np.ndarray, protocol, t_out: np.ndarray, options,
              R0: float, progress: Callable[[float, float], None] | None = None
              ) -> IntegrationResult:
    """Advance ``y0`` from t = 0 through the output times ``t_out`` (t_out[0] = 0).

    Stops early, with a status and message, when the tumour vanishes, a field breaks
    down, a fixed step violates the CFL bound, or the step budget runs out.
    """
    res = IntegrationResult()
    wall0 = _time.perf_counter()
    t_end = float(t_out[-1])
    switches = [ts for ts in protocol.switch_times if 0.0 < ts < t_end]
    checkpoints = np.unique(np.concatenate([t_out, np.asarray(switches, dtype=float)]))
    out_set = set(np.asarray(t_out, dtype=float).tolist())
    h = 1.0 / model.N
    R_vanish = options.vanish_fraction * R0
    y = y0.copy()
    model.constrain(y)
    t = 0.0
    res.trace_t.append(0.0)
    res.trace_R.append(model.radius(y))
    res.t_out.append(0.0)
    res.y_out.append(y.copy())
    res.load_out.append(protocol.load_at(0.0))
    fixed_dt = options.dt
    next_report = 0.0

    for t_next in checkpoints[1:]:
        load = protocol.load_at(t)  # the load holds on [t, t_next)
        while t < t_next - 1e-12 * max(1.0, t_next):
            if res.n_steps >= options.max_steps:
                res.status = "max_steps"
                res.message = message_max_steps(options.max_steps, t)
                return _finish(res, wall0)
            # step size: CFL bound from the rescaled velocity at the current state
            K1, e1 = model.rhs(y, load)
            vt = e1["v_tilde"]
            vmax = float(np.max(np.abs(vt)))
            dt_cfl = options.cfl * h / vmax if vmax > 0 else math.inf
            remaining = t_next - t
            if fixed_dt is not None:
                dt = min(fixed_dt, remaining)
                courant = vmax * dt / h
                if hasattr(model, "max_time_step"):
                    dt_stiff = model.max_time_step(y, e1)
                    if dt > 2.0 * dt_stiff:
                        res.status = "cfl_violated"
                        res.message = message_stiff(t, fixed_dt, dt_stiff, model.name)
                        return _finish(res, wall0)
                if courant > options.cfl_max:
                    i = int(np.argmax(np.abs(vt)))
                    res.status = "cfl_violated"
                    res.message = message_cfl(t, fixed_dt, courant, options.cfl_max, vmax,
                                              model.xi[i], options.cfl * h / vmax)
                    return _finish(res, wall0)
            else:
                dt_allowed = min(options.dt_max, dt_cfl)
                # optional stability bound of the model's stiff explicit terms
                if hasattr(model, "max_time_step"):
                    dt_allowed = min(dt_allowed, model.max_time_step(y, e1))
                n_sub = max(1, math.ceil(remaining / dt_allowed - 1e-9))
                dt = remaining / n_sub
            # fixed steps: avoid a sliver at the end of an interval
            if fixed_dt is not None and remaining - dt < 1e-9 * fixed_dt:
                dt = remaining
            y_new = step(model, y, load, dt, options.scheme, K1)
            bad = model.check(y_new)
            if bad is not None:
                what, i = bad
                res.status = "breakdown"
                res.message = message_breakdown(t + dt, what, model.xi[i], model.radius(y), dt,
                                                model.N)
                return _finish(res, wall0)
            y = y_new
            t = t + dt if abs(t_next - (t + dt)) > 1e-12 * max(1.0, t_next) else float(t_next)
            res.n_steps += 1
            res.dt_min = min(res.dt_min, dt)
            res.dt_max = max(res.dt_max, dt)
            R_now = model.radius(y)
            res.trace_t.append(t)
            res.trace_R.append(R_now)
            if R_now < R_vanish:
                res.status = "vanished"
                res.message = message_vanished(R_now, R_vanish, t)
                res.t_out.append(t)
                res.y_out.append(y.copy())
                res.load_out.append(load)
                return _finish(res, wall0)
            if progress is not None and t >= next_report:
                progress(t, t_end)
                next_report = t + t_end / 100.0
        if float(t_next) in out_set:
            res.t_out.append(float(t_next))
            res.y_out.append(y.copy())
            res.load_out.append(protocol.load_at(float(t_next)))
    res.message = message_success(t_end, res.n_steps)
    if progress is not None:
        progress(t_end, t_end)
    return _finish(res, wall0)


def _finish(res: IntegrationResult, wall0: float) -> IntegrationResult:
    res.wall_s = _time.perf_counter() - wall0
    if res.dt_min == math.inf:
        res.dt_min = 0.0
    return res
