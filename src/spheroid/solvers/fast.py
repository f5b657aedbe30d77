r"""Compiled fast path of the incompressible model (``SolverOptions(backend="numba")``).

The same semi-discretisation as :class:`~spheroid.solvers.incompressible.IncompressibleModel`
and the same time stepping as :mod:`spheroid.solvers.stepping` (IMEX ARS(2,2,2) or the
paper's Euler scheme; steps landing on output and load-switch times; CFL-based automatic
step; statuses vanished / breakdown / cfl_violated / max_steps), but with the **whole time
loop** compiled by Numba over flat arrays, so that Python is entered once per simulation
instead of a few dozen times per step. The reference NumPy path stays the readable one;
``tests/test_fast.py`` checks that both agree to round-off.

What is compiled, per step of size Δt (ARS(2,2,2), γ = 1 − 1/√2, δ = 1 − 1/(2γ)):

.. math::

   K_1 &= F(y^n), \quad
   y^{(2)} = (I - \gamma\Delta t A)^{-1}\bigl(y^n + \gamma\Delta t K_1\bigr), \\
   K_2 &= F(y^{(2)}), \quad
   y^{n+1} = (I - \gamma\Delta t A)^{-1}\bigl(y^n + \Delta t(\delta K_1 + (1-\delta) K_2)
             + (1-\gamma)\Delta t\,A y^{(2)}\bigr),

with F the explicit right-hand side (stretches, growth stretches, R, nutrient advection and
dilution) and A the nutrient diffusion–uptake operator (a tridiagonal matrix, solved by the
Thomas algorithm; with ρ = 1 its stencil is constant and is assembled once).

The physics formulas are **not** re-written here: the kernels call the functions of
:mod:`spheroid.constitutive` (growth rate, rearrangement rates, gel traction, f_er),
compiled by :func:`_jit_formula`. Compilation is cached on disk (``cache=True``), so it is
paid once per installation, not once per process.
"""

from __future__ import annotations

import math
import time as _time

import numba
import numpy as np

from .. import constitutive as cm
from ..growth.paper import paper_rates
from ._jit import KERNEL_OPTIONS, specialise
from ._jit import jit_formula as _jit_formula
from .grid import _nutrient_stencil
from .incompressible import IncompressibleModel, saved_fields
from .stepping import (
    _DELTA,
    _G,
    IntegrationResult,
    _finish,
    message_breakdown,
    message_cfl,
    message_max_steps,
    message_success,
    message_vanished,
)

__all__ = ["FastIncompressibleModel", "LOAD_FREE", "LOAD_PRESSURE", "LOAD_GEL"]

#: load kind codes of the kernel
LOAD_FREE, LOAD_PRESSURE, LOAD_GEL = 0, 1, 2
_LOAD_CODES = {"free": LOAD_FREE, "pressure": LOAD_PRESSURE, "gel": LOAD_GEL}

# kernel status codes
_RUNNING, _SUCCESS, _VANISHED, _BREAKDOWN, _CFL, _MAX_STEPS, _TRACE_FULL = range(7)
_BREAKDOWN_WHAT = ("fe_theta is not finite", "c is not finite", "g_r is not finite",
                   "g_theta is not finite", "fe_theta <= 0", "R is not finite")


_fe_r = _jit_formula(cm.fe_r_incompressible)
_sigma_tt = _jit_formula(cm.sigma_tt_incompressible)
#: the growth law's rates; :func:`_law_kernels` rebinds it per law
_rates = _jit_formula(paper_rates)
_gel_traction = _jit_formula(cm.gel_traction)

# IEEE arithmetic, division by zero gives inf/nan (see _jit.KERNEL_OPTIONS)
_jit = numba.njit(cache=True, **KERNEL_OPTIONS)


@_jit
def _traction(kind, a, b, R):
    """F_ext(R) of load ``kind`` (free / pressure P_ext = a / gel c_H = a, R_ref = b)."""
    if kind == LOAD_PRESSURE:
        return a
    if kind == LOAD_GEL:
        return _gel_traction(R, a, b)
    return 0.0


@_jit
def _upwind2(f, vel, inv_h, i):
    """Second-order upwind ∂_ξ f at interior node i (see :func:`grid.upwind2`)."""
    n = f.size
    if vel > 0.0:
        fm2 = f[1] if i == 1 else f[i - 2]  # even ghost f_{-1} = f_1
        return (3.0 * f[i] - 4.0 * f[i - 1] + fm2) * (0.5 * inv_h)
    if i == n - 2:
        return (f[n - 1] - f[n - 2]) * inv_h
    return -(3.0 * f[i] - 4.0 * f[i + 1] + f[i + 2]) * (0.5 * inv_h)


@_jit
def _kinematics(y, n, xi, inv_xi, inv_xi3, w_left, w_right, h, tumour, theta, F_ext,
                fe_r, q, gamma, G_rr, G_tt, p, v, vt):
    """Pressure, growth rates and velocities of state y (as ``IncompressibleModel.evaluate``).

    Fills fe_r, q = v/(ξR), γ, Γ_D (G_rr, G_tt, from the growth law ``_rates``), p, v
    and ṽ; returns (Ṙ, max|ṽ|).
    """
    fe = y[0:n]
    c = y[n:2 * n]
    g_r = y[2 * n:3 * n]
    g_t = y[3 * n:4 * n]
    R = y[4 * n]
    g = q  # q holds the force-balance integrand first
    for i in range(n):
        fe_r[i] = _fe_r(fe[i])
        g[i] = 2.0 * (fe_r[i] * fe_r[i] - fe[i] * fe[i]) * inv_xi[i]
    # force balance, outward trapezoidal integral: sigma_rr = -F_ext + int_xi^1 g ds
    acc = 0.0
    p[n - 1] = fe_r[n - 1] * fe_r[n - 1] + F_ext
    for i in range(n - 2, -1, -1):
        acc += 0.5 * h * (g[i] + g[i + 1])
        p[i] = fe_r[i] * fe_r[i] - (-F_ext + acc)
    for i in range(n):
        s_rr = fe_r[i] * fe_r[i] - p[i]
        gamma[i], G_rr[i], G_tt[i] = _rates(
            c[i], 1.0, g_r[i] * g_t[i] * g_t[i], fe_r[i], fe[i], s_rr,
            _sigma_tt(fe[i], p[i]), p[i], 1.0, xi[i], R, tumour, theta)
    # velocity of the volume source: q = xi^-3 int_0^xi gamma s^2 ds, v = R xi q
    M = 0.0
    q[0] = gamma[0] / 3.0
    for i in range(1, n):
        M += w_left[i - 1] * gamma[i - 1] + w_right[i - 1] * gamma[i]
        q[i] = M * inv_xi3[i]
    R_dot = R * xi[n - 1] * q[n - 1]
    inv_R = 1.0 / R
    vmax = 0.0
    for i in range(n):
        v[i] = R * xi[i] * q[i]
        vt[i] = (v[i] - xi[i] * R_dot) * inv_R
        a = abs(vt[i])
        if a > vmax:
            vmax = a
    return R_dot, vmax


@_jit
def _rhs(y, n, xi, inv_xi, inv_xi3, w_left, w_right, h, tumour, theta, F_ext,
         dy, fe_r, g, gamma, G_rr, G_tt, vt, p, v):
    """Explicit right-hand side dy of state y (as ``IncompressibleModel.rhs``).

    Fills the work arrays fe_r, g (= q), gamma, G_rr, G_tt, vt (ṽ), p and v; returns
    max|ṽ|.
    """
    R_dot, vmax = _kinematics(y, n, xi, inv_xi, inv_xi3, w_left, w_right, h, tumour, theta,
                              F_ext, fe_r, g, gamma, G_rr, G_tt, p, v, vt)
    fe = y[0:n]
    c = y[n:2 * n]
    g_r = y[2 * n:3 * n]
    g_t = y[3 * n:4 * n]
    # transport of the stretches and the nutrient
    inv_h = 1.0 / h
    for i in range(n):
        s = gamma[i] * (1.0 / 3.0)
        if 0 < i < n - 1:
            vi = vt[i]
            a_fe = vi * _upwind2(fe, vi, inv_h, i)
            a_c = vi * _upwind2(c, vi, inv_h, i)
            a_gr = vi * _upwind2(g_r, vi, inv_h, i)
            a_gt = vi * _upwind2(g_t, vi, inv_h, i)
        else:
            a_fe = a_c = a_gr = a_gt = 0.0
        dy[i] = (g[i] - s - G_tt[i]) * fe[i] - a_fe
        dy[n + i] = -a_c - gamma[i] * c[i]
        dy[2 * n + i] = (s + G_rr[i]) * g_r[i] - a_gr
        dy[3 * n + i] = (s + G_tt[i]) * g_t[i] - a_gt
    dy[0] = 0.0  # centre: f_etheta = 1
    dy[2 * n - 1] = 0.0  # Dirichlet c = 1
    dy[4 * n] = R_dot
    return vmax


@_jit
def _nutrient_solve(y, n, lower, diag, upper, D, uptake, theta_dt, cp, dp):
    r"""Solve (I − θΔt A) c = y[c] in place, A with y's R.

    Rows :math:`a_i c_{i-1} + b_i c_i + e_i c_{i+1} = d_i` (i < N) and the Dirichlet row
    :math:`c_N = 1`. The matrix is strictly diagonally dominant, so elimination without
    pivoting is stable in either direction; it runs from **both ends at once** (a
    "twisted" Thomas algorithm): the two halves are independent chains of dependent
    divisions, which the processor overlaps, halving the latency of the solve.
    Forward rows i < k: :math:`c_i = \hat d_i - \hat e_i c_{i+1}`; backward rows i ≥ k:
    :math:`c_i = \check d_i - \check a_i c_{i-1}` (stored in the same ``cp``/``dp``).
    """
    R = y[4 * n]
    s = theta_dt * (D / (R * R))
    dd = 1.0 + theta_dt * uptake
    m = n - 1  # unknowns c_0 .. c_{N-1}
    kf = m // 2  # forward rows 0..kf-1, backward rows m-1..kf
    # first rows of both sweeps
    inv = 1.0 / (dd - s * diag[0])
    cp[0] = (-s * upper[0]) * inv
    dp[0] = y[n] * inv
    a = -s * lower[m - 1]
    inv = 1.0 / (dd - s * diag[m - 1])
    dp[m - 1] = (y[n + m - 1] + s * upper[m - 1] * 1.0) * inv  # c_N = 1 moved to the rhs
    cp[m - 1] = a * inv
    for j in range(1, kf):
        i = j  # forward row
        a = -s * lower[i]
        inv = 1.0 / (dd - s * diag[i] - a * cp[i - 1])
        cp[i] = (-s * upper[i]) * inv
        dp[i] = (y[n + i] - a * dp[i - 1]) * inv
        i = m - 1 - j  # backward row
        e = -s * upper[i]
        inv = 1.0 / (dd - s * diag[i] - e * cp[i + 1])
        cp[i] = (-s * lower[i]) * inv
        dp[i] = (y[n + i] - e * dp[i + 1]) * inv
    if m - kf > kf:  # odd count: one more backward row
        i = kf
        e = -s * upper[i]
        inv = 1.0 / (dd - s * diag[i] - e * cp[i + 1])
        cp[i] = (-s * lower[i]) * inv
        dp[i] = (y[n + i] - e * dp[i + 1]) * inv
    # meet: c_{k-1} = dp - cp c_k (forward), c_k = dp - cp c_{k-1} (backward)
    k = kf
    x_lo = (dp[k - 1] - cp[k - 1] * dp[k]) / (1.0 - cp[k - 1] * cp[k])
    y[n + k - 1] = x_lo
    y[n + k] = dp[k] - cp[k] * x_lo
    for j in range(1, m - k):  # back substitution, both halves interleaved
        i = k + j
        y[n + i] = dp[i] - cp[i] * y[n + i - 1]
        i = k - 1 - j
        if i >= 0:
            y[n + i] = dp[i] - cp[i] * y[n + i + 1]
    y[n + m] = 1.0


@_jit
def _nutrient_apply(y, n, lower, diag, upper, D, uptake, out):
    """out = A c with A of y's R (0 in the Dirichlet row)."""
    R = y[4 * n]
    D_R2 = D / (R * R)
    for i in range(n - 1):
        v = D_R2 * diag[i] * y[n + i] - uptake * y[n + i] + D_R2 * upper[i] * y[n + i + 1]
        if i > 0:
            v += D_R2 * lower[i] * y[n + i - 1]
        out[i] = v
    out[n - 1] = 0.0


@_jit
def _any_bad(y, n):
    """Quick screen for :func:`_check`: any non-finite value or f_eθ <= 0 (integer
    counts, so the loops vectorise)."""
    bad = 0
    for j in range(y.size):
        v = y[j]
        bad += (v - v) != 0.0  # inf - inf and nan - nan are nan
    for i in range(n):
        bad += y[i] <= 0.0
    return bad > 0


@_jit
def _check(y, n):
    """(code, index) of the first bad quantity as ``IncompressibleModel.check``; code −1 if fine."""
    for blk in range(4):
        for i in range(n):
            if not math.isfinite(y[blk * n + i]):
                return blk, i
    for i in range(n):
        if y[i] <= 0.0:
            return 4, i
    if not math.isfinite(y[4 * n]):
        return 5, n - 1
    return -1, 0


@_jit
def _run(y, state, info, xi, inv_xi, inv_xi3, w_left, w_right, lower, diag, upper,
         tumour, theta, D, uptake, checkpoints, is_out, seg_load, out_load,
         load_kind, load_a, load_b, euler, fixed_dt, dt_max, cfl, cfl_max, R_vanish,
         max_steps, trace_t, trace_R, y_out, out_load_idx):
    """The time loop of :func:`stepping.integrate`, compiled.

    ``state`` = [t, checkpoint index, n_steps, n_trace, n_out, dt_min, dt_max] is read on
    entry and written on exit, so that a run can resume after the trace buffer filled
    (status ``_TRACE_FULL``). ``y`` is advanced in place. On failure ``info`` holds
    [t, dt, R, courant, vmax, grid index, what].
    """
    n = xi.size
    h = 1.0 / (n - 1)
    size = y.size
    t = state[0]
    kc = int(state[1])
    n_steps = int(state[2])
    n_trace = int(state[3])
    n_out = int(state[4])
    dt_lo = state[5]
    dt_hi = state[6]
    K1 = np.empty(size)
    K2 = np.empty(size)
    y2 = np.empty(size)
    y3 = np.empty(size)
    G2 = np.empty(n)
    fe_r = np.empty(n)
    g = np.empty(n)
    gamma = np.empty(n)
    G_rr = np.empty(n)
    G_tt = np.empty(n)
    vt = np.empty(n)
    p = np.empty(n)
    v = np.empty(n)
    cp = np.empty(n)
    dp = np.empty(n)
    status = _SUCCESS
    while kc < checkpoints.size:
        t_next = checkpoints[kc]
        li = seg_load[kc]
        kind = load_kind[li]
        la = load_a[li]
        lb = load_b[li]
        tol_t = 1e-12 * max(1.0, t_next)
        while t < t_next - tol_t:
            if n_steps >= max_steps:
                status = _MAX_STEPS
                break
            if n_trace >= trace_t.size:
                status = _TRACE_FULL
                break
            F1 = _traction(kind, la, lb, y[size - 1])
            vmax = _rhs(y, n, xi, inv_xi, inv_xi3, w_left, w_right, h, tumour, theta, F1,
                        K1, fe_r, g, gamma, G_rr, G_tt, vt, p, v)
            dt_cfl = cfl * h / vmax if vmax > 0.0 else math.inf
            remaining = t_next - t
            if fixed_dt > 0.0:
                dt = min(fixed_dt, remaining)
                courant = vmax * dt / h
                if courant > cfl_max:
                    imax = 0
                    for i in range(n):
                        if abs(vt[i]) == vmax:
                            imax = i
                            break
                    info[0] = t
                    info[1] = fixed_dt
                    info[3] = courant
                    info[4] = vmax
                    info[5] = imax
                    status = _CFL
                    break
                if remaining - dt < 1e-9 * fixed_dt:
                    dt = remaining
            else:
                dt_allowed = min(dt_max, dt_cfl)
                n_sub = max(1, math.ceil(remaining / dt_allowed - 1e-9))
                dt = remaining / n_sub
            # --- one step (stepping.step)
            if euler:
                for j in range(size):
                    y3[j] = y[j] + dt * K1[j]
                y3[0] = 1.0
                y3[2 * n - 1] = 1.0
                _nutrient_solve(y3, n, lower, diag, upper, D, uptake, dt, cp, dp)
            else:
                gdt = _G * dt
                for j in range(size):
                    y2[j] = y[j] + gdt * K1[j]
                y2[0] = 1.0
                y2[2 * n - 1] = 1.0
                _nutrient_solve(y2, n, lower, diag, upper, D, uptake, gdt, cp, dp)
                F2 = _traction(kind, la, lb, y2[size - 1])
                _rhs(y2, n, xi, inv_xi, inv_xi3, w_left, w_right, h, tumour, theta, F2,
                     K2, fe_r, g, gamma, G_rr, G_tt, vt, p, v)
                _nutrient_apply(y2, n, lower, diag, upper, D, uptake, G2)
                for j in range(size):
                    y3[j] = y[j] + dt * (_DELTA * K1[j] + (1.0 - _DELTA) * K2[j])
                w = (1.0 - _G) * dt
                for i in range(n):
                    y3[n + i] += w * G2[i]
                y3[0] = 1.0
                y3[2 * n - 1] = 1.0
                _nutrient_solve(y3, n, lower, diag, upper, D, uptake, gdt, cp, dp)
            what, ibad = _check(y3, n) if _any_bad(y3, n) else (-1, 0)
            if what >= 0:
                info[0] = t + dt
                info[1] = dt
                info[2] = y[size - 1]
                info[5] = ibad
                info[6] = what
                status = _BREAKDOWN
                break
            for j in range(size):
                y[j] = y3[j]
            if abs(t_next - (t + dt)) > tol_t:
                t = t + dt
            else:
                t = t_next
            n_steps += 1
            dt_lo = min(dt_lo, dt)
            dt_hi = max(dt_hi, dt)
            trace_t[n_trace] = t
            trace_R[n_trace] = y[size - 1]
            n_trace += 1
            if y[size - 1] < R_vanish:
                for j in range(size):
                    y_out[n_out, j] = y[j]
                out_load_idx[n_out] = li
                n_out += 1
                info[0] = t
                info[2] = y[size - 1]
                status = _VANISHED
                break
        if status != _SUCCESS:
            break
        if is_out[kc]:
            for j in range(size):
                y_out[n_out, j] = y[j]
            out_load_idx[n_out] = out_load[kc]
            n_out += 1
        kc += 1
    state[0] = t
    state[1] = kc
    state[2] = n_steps
    state[3] = n_trace
    state[4] = n_out
    state[5] = dt_lo
    state[6] = dt_hi
    return status


@_jit
def _saved_kinematics(Y, n, xi, inv_xi, inv_xi3, w_left, w_right, h, tumour, theta, F_ext,
                      P, GAMMA, V):
    """p, γ and v of every saved state Y[j] under traction F_ext[j] (rows of P, GAMMA, V)."""
    fe_r = np.empty(n)
    q = np.empty(n)
    vt = np.empty(n)
    G_rr = np.empty(n)
    G_tt = np.empty(n)
    for j in range(Y.shape[0]):
        _kinematics(Y[j], n, xi, inv_xi, inv_xi3, w_left, w_right, h, tumour, theta,
                    F_ext[j], fe_r, q, GAMMA[j], G_rr, G_tt, P[j], V[j], vt)


_KERNELS: dict = {}


def _law_kernels(law):
    """(time loop, saved kinematics) compiled with ``_rates`` bound to ``law.rates``
    (once per law and process; cached on disk where the law's source allows, see
    :mod:`._jit`)."""
    key = (law.name, id(law.rates))
    if key not in _KERNELS:
        b = {"_rates": law.rates}
        _KERNELS[key] = (specialise(_run, b), specialise(_saved_kinematics, b))
    return _KERNELS[key]


# ------------------------------------------- Python side shared by the compiled loops
def _loop_inputs(protocol, t_out):
    """Checkpoints (output and switch times) and the protocol's loads as arrays.

    Returns ``(checkpoints, out_set, loads, kinds, la, lb, seg_load, out_load, is_out)``:
    per checkpoint k the load on [t_{k-1}, t_k) (``seg_load``), the load at t_k
    (``out_load``) and whether t_k is an output time (``is_out``).
    """
    t_out = np.asarray(t_out, dtype=float)
    t_end = float(t_out[-1])
    switches = [ts for ts in protocol.switch_times if 0.0 < ts < t_end]
    checkpoints = np.unique(np.concatenate([t_out, np.asarray(switches, dtype=float)]))
    out_set = set(t_out.tolist())
    loads = [ld for _, ld in protocol.steps]  # one entry per protocol step
    index = {id(ld): j for j, ld in enumerate(loads)}
    kinds = np.array([_LOAD_CODES[ld.kind] for ld in loads], dtype=np.int64)
    la = np.array([getattr(ld, "P_ext", getattr(ld, "c_H", 0.0)) for ld in loads])
    lb = np.array([ld.R_ref if ld.kind == "gel" else 0.0 for ld in loads])
    seg_load = np.zeros(checkpoints.size, dtype=np.int64)
    out_load = np.zeros(checkpoints.size, dtype=np.int64)
    is_out = np.zeros(checkpoints.size, dtype=np.bool_)
    for kc, tk in enumerate(checkpoints):
        if kc > 0:
            seg_load[kc] = index[id(protocol.load_at(float(checkpoints[kc - 1])))]
        out_load[kc] = index[id(protocol.load_at(float(tk)))]
        is_out[kc] = float(tk) in out_set
    return checkpoints, out_set, loads, kinds, la, lb, seg_load, out_load, is_out


def _loop_buffers(y, is_out, out_load, t_end, dt_guess, n_checkpoints, max_steps):
    """Output states, per-step trace (grown on demand) and the loop's resumable state."""
    n_out_max = int(is_out[1:].sum()) + 2
    y_out = np.empty((n_out_max, y.size))
    y_out[0] = y
    out_load_idx = np.zeros(n_out_max, dtype=np.int64)
    out_load_idx[0] = out_load[0]
    cap = min(int(1.2 * t_end / dt_guess) + n_checkpoints + 16, max_steps + 1)
    trace_t = np.empty(cap + 1)
    trace_R = np.empty(cap + 1)
    trace_t[0] = 0.0
    trace_R[0] = y[-1]
    # [t, checkpoint index, n_steps, n_trace, n_out, dt_min, dt_max]
    state = np.array([0.0, 1.0, 0.0, 1.0, 1.0, math.inf, 0.0])
    return y_out, out_load_idx, trace_t, trace_R, state


def _run_growing(run, trace_t, trace_R):
    """Call ``run(trace_t, trace_R)`` until it stops for a reason other than a full
    trace buffer, doubling the buffer each time; returns (status, trace_t, trace_R)."""
    while True:
        status = run(trace_t, trace_R)
        if status != _TRACE_FULL:
            return status, trace_t, trace_R
        trace_t = np.concatenate([trace_t, np.empty(trace_t.size)])
        trace_R = np.concatenate([trace_R, np.empty(trace_R.size)])


def _collect(res, status, state, trace_t, trace_R, checkpoints, out_set, y_out,
             out_load_idx, loads) -> float:
    """Fill the IntegrationResult from the compiled loop's buffers; returns the end time."""
    t = state[0]
    n_trace, n_out = int(state[3]), int(state[4])
    res.n_steps = int(state[2])
    res.dt_min, res.dt_max = float(state[5]), float(state[6])
    res.trace_t = trace_t[:n_trace].tolist()
    res.trace_R = trace_R[:n_trace].tolist()
    res.t_out = [0.0] + [float(tk) for tk in checkpoints[1:] if float(tk) in out_set]
    if status == _VANISHED:  # the last saved state is the one at the vanishing time
        res.t_out = res.t_out[:n_out - 1] + [float(t)]
    else:
        res.t_out = res.t_out[:n_out]
    res.y_out = [y_out[j].copy() for j in range(n_out)]
    res.load_out = [loads[out_load_idx[j]] for j in range(n_out)]
    return t


def _common_message(status, info, options, R0, t, n_steps, xi, h):
    """(status, message) of the outcomes both compiled loops share, else None."""
    if status == _SUCCESS:
        return "success", message_success(float(t), n_steps)
    if status == _VANISHED:
        return "vanished", message_vanished(info[2], options.vanish_fraction * R0, info[0])
    if status == _MAX_STEPS:
        return "max_steps", message_max_steps(options.max_steps, t)
    if status == _CFL:
        vmax, courant = info[4], info[3]
        return "cfl_violated", message_cfl(info[0], options.dt, courant, options.cfl_max,
                                           vmax, xi[int(info[5])], options.cfl * h / vmax)
    return None


class FastIncompressibleModel(IncompressibleModel):
    """The incompressible model with a compiled time loop (``backend="numba"``).

    Same state vector, initial state, output fields and checks as
    :class:`~spheroid.solvers.incompressible.IncompressibleModel` (which it extends); only
    :meth:`integrate` differs: it runs :func:`stepping.integrate`'s algorithm in one
    compiled call.
    """

    def __init__(self, parameters, N: int, law=None, theta=None):
        super().__init__(parameters, N, law, theta)
        self._lower, self._diag, self._upper = _nutrient_stencil(self.xi, self.ones, self.h)

    def integrate(self, y0, protocol, t_out, options, R0, progress=None) -> IntegrationResult:
        """Advance ``y0`` through the output times ``t_out``; see :func:`stepping.integrate`.

        ``progress`` (if given) is called once, at the end: the loop runs compiled.
        """
        res = IntegrationResult()
        res.backend = "numba"
        wall0 = _time.perf_counter()
        t_end = float(np.asarray(t_out)[-1])
        (checkpoints, out_set, loads, kinds, la, lb, seg_load, out_load,
         is_out) = _loop_inputs(protocol, t_out)
        y = np.array(y0, dtype=float)
        self.constrain(y)
        dt_guess = options.dt if options.dt is not None else options.dt_max
        y_out, out_load_idx, trace_t, trace_R, state = _loop_buffers(
            y, is_out, out_load, t_end, dt_guess, checkpoints.size, options.max_steps)
        info = np.zeros(7)
        q = self.quad
        par = self.p
        run_kernel = _law_kernels(self.law)[0]

        def run(trace_t, trace_R):
            return run_kernel(
                y, state, info, self.xi, self.inv_xi, q.inv_xi3, q.w_left, q.w_right,
                self._lower, self._diag, self._upper, self.tumour, self.theta, par.D,
                par.gamma_c, checkpoints, is_out, seg_load, out_load, kinds, la, lb,
                options.scheme == "euler", options.dt if options.dt is not None else -1.0,
                options.dt_max, options.cfl, options.cfl_max,
                options.vanish_fraction * R0, options.max_steps, trace_t, trace_R, y_out,
                out_load_idx)

        status, trace_t, trace_R = _run_growing(run, trace_t, trace_R)
        t = _collect(res, status, state, trace_t, trace_R, checkpoints, out_set, y_out,
                     out_load_idx, loads)
        res.status, res.message = self._message(status, info, options, R0, t, res.n_steps)
        if progress is not None:
            progress(t if status != _SUCCESS else t_end, t_end)
        return _finish(res, wall0)

    def output_fields_batch(self, y_out, load_out) -> dict[str, np.ndarray]:
        """The saved fields of all saved states at once, shape (n_t, N+1) each.

        Same values as :meth:`output_fields` per state (p, γ, v from the compiled
        kinematics, the rest from :func:`incompressible.saved_fields`), without a Python
        round trip per saved time.
        """
        n = self.N + 1
        Y = np.array(y_out, dtype=float).reshape(len(y_out), 4 * n + 1)
        F_ext = np.array([ld.traction(float(y[-1])) for y, ld in zip(Y, load_out,
                                                                      strict=True)])
        P, GAMMA, V = (np.empty((Y.shape[0], n)) for _ in range(3))
        q = self.quad
        _law_kernels(self.law)[1](Y, n, self.xi, self.inv_xi, q.inv_xi3, q.w_left,
                                  q.w_right, self.h, self.tumour, self.theta, F_ext, P,
                                  GAMMA, V)
        return saved_fields(Y[:, :n].copy(), Y[:, n:2 * n].copy(), Y[:, 2 * n:3 * n].copy(),
                            Y[:, 3 * n:4 * n].copy(), P, GAMMA, V)

    def _message(self, status, info, options, R0, t, n_steps):
        """Status and message exactly as :func:`stepping.integrate` words them."""
        common = _common_message(status, info, options, R0, t, n_steps, self.xi, self.h)
        if common is not None:
            return common
        return "breakdown", message_breakdown(info[0], _BREAKDOWN_WHAT[int(info[6])],
                                              self.xi[int(info[5])], info[2], info[1],
                                              self.N)
