r"""Compiled fast path of the incompressible model (``SolverOptions(backend="numba")``).

The same semi-discretisation as
:class:`~spheroid.radial.solvers.incompressible.IncompressibleModel`,
as compiled **kernels** of the one time loop :func:`spheroid.radial.solvers.stepping.advance`
(explicit right-hand side, implicit nutrient solve and apply, constraints, breakdown
screen, step bound and step-change measure; :meth:`FastIncompressibleModel.loop_kernels`).
The loop is compiled with these kernels bound into it, so Python is entered once per
simulation; the reference path runs the same loop as Python over the NumPy methods, and
``tests/test_fast.py`` checks that both agree to round-off.

Per step the loop evaluates (ARS(2,2,2), γ = 1 − 1/√2, δ = 1 − 1/(2γ)):

.. math::

   K_1 &= F(y^n), \quad
   y^{(2)} = (I - \gamma\Delta t A)^{-1}\bigl(y^n + \gamma\Delta t K_1\bigr), \\
   K_2 &= F(y^{(2)}), \quad
   y^{n+1} = (I - \gamma\Delta t A)^{-1}\bigl(y^n + \Delta t(\delta K_1 + (1-\delta) K_2)
             + (1-\gamma)\Delta t\,A y^{(2)}\bigr),

with F the explicit right-hand side (stretches, growth stretches, R, nutrient advection and
dilution) and A the nutrient diffusion–uptake operator (a tridiagonal matrix, solved by a
twisted Thomas algorithm; with ρ = 1 its stencil is constant and is assembled once).

The physics formulas are **not** re-written here: the kernels call the functions of
:mod:`spheroid.model.constitutive` and the growth law's ``rates`` (``_rates``, rebound per law),
compiled by :func:`spheroid.radial.solvers._jit.specialise`, which also keys the on-disk cache on
their source, so that compilation is paid once per installation and law.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ...model import constitutive as cm
from ...model.growth.paper import paper_rates
from ._jit import KERNEL_OPTIONS, content_key, specialise
from ._jit import borrowed as _b
from ._jit import jit_formula as _jit_formula
from .grid import _nutrient_stencil, upwind2_at, upwind2_inside
from .incompressible import IncompressibleModel, saved_fields
from .load_kernels import load_traction
from .stepping import LoopKernels, no_own_step

__all__ = ["FastIncompressibleModel"]

_fe_r = _jit_formula(cm.fe_r_incompressible)
_sigma_tt = _jit_formula(cm.sigma_tt_incompressible)
#: the growth law's rates; :func:`_law_kernels` rebinds it per law
_rates = _jit_formula(paper_rates)
#: the upwind stencil of both models' kernels (0 at the ends), and its interior part
_upwind2 = _jit_formula(upwind2_at)
_upwind2_inside = _jit_formula(upwind2_inside)

# IEEE arithmetic, division by zero gives inf/nan (see _jit.KERNEL_OPTIONS)
_jit = numba.njit(cache=True, **KERNEL_OPTIONS)
# the kernels of the time loop are inlined into it: they only unpack ``ctx`` and call the
# compiled pieces, and inlining spares the reference counting of ctx's arrays per call
_jit_kernel = numba.njit(cache=True, inline="always", **KERNEL_OPTIONS)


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
            a_fe = vi * _upwind2_inside(fe, vi, inv_h, i)
            a_c = vi * _upwind2_inside(c, vi, inv_h, i)
            a_gr = vi * _upwind2_inside(g_r, vi, inv_h, i)
            a_gt = vi * _upwind2_inside(g_t, vi, inv_h, i)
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


# ---------------------------------------------- the kernels of the one time loop
# ctx = (xi, inv_xi, inv_xi3, w_left, w_right, lower, diag, upper, tumour, theta, D,
#        uptake, then 11 work arrays: fe_r, q, gamma, G_rr, G_tt, vt, p, v, cp, dp, A c)
_NW = 11


@_jit_kernel
def _k_rhs(ctx, y, slot, load_theta, dy):
    """``rhs`` kernel of :func:`stepping.advance`: (max|ṽ|, True). The arrays of ``ctx``
    are :func:`~._jit.borrowed` (no reference counting per call)."""
    xi = _b(ctx[0])
    n = xi.size
    F_ext = load_traction(slot, load_theta, y[4 * n], 0.0)
    vmax = _rhs(_b(y), n, xi, _b(ctx[1]), _b(ctx[2]), _b(ctx[3]), _b(ctx[4]), 1.0 / (n - 1),
                ctx[8], ctx[9], F_ext, _b(dy), _b(ctx[12]), _b(ctx[13]), _b(ctx[14]),
                _b(ctx[15]), _b(ctx[16]), _b(ctx[17]), _b(ctx[18]), _b(ctx[19]))
    return vmax, True


@_jit_kernel
def _k_implicit_solve(ctx, y, theta_dt):
    _nutrient_solve(_b(y), ctx[0].size, _b(ctx[5]), _b(ctx[6]), _b(ctx[7]), ctx[10],
                    ctx[11], theta_dt, _b(ctx[20]), _b(ctx[21]))


@_jit_kernel
def _k_implicit_add(ctx, y_stage, w, out):
    n = ctx[0].size
    Ac = _b(ctx[22])
    _nutrient_apply(_b(y_stage), n, _b(ctx[5]), _b(ctx[6]), _b(ctx[7]), ctx[10], ctx[11],
                    Ac)
    for i in range(n):
        out[n + i] += w * Ac[i]


@_jit_kernel
def _k_constrain(ctx, y):
    n = ctx[0].size
    y[0] = 1.0  # f_etheta(0) = 1
    y[2 * n - 1] = 1.0  # c(1) = 1


@_jit_kernel
def _k_breakdown(ctx, y, failed):
    """Breakdown screen: (code, index), code −1 if fine (codes ≥ 1: :func:`_check` + 1)."""
    n = ctx[0].size
    if not _any_bad(y, n):
        return -1, 0
    what, i = _check(y, n)
    if what < 0:
        return -1, 0
    return what + 1, i


@_jit_kernel
def _k_step_bound(ctx, y):
    return math.inf


@_jit_kernel
def max_relative_change(y_old, y_new, n_stretch, i_R):
    """Largest relative change |Δy|/|y| of the elastic stretches ``y[:n_stretch]`` and of
    R = ``y[i_R]`` over one step (a NaN counts as ∞): the step-control measure of both
    models' compiled kernels."""
    m = 0.0
    for i in range(n_stretch):
        m = _worse(m, abs(y_new[i] - y_old[i]) / abs(y_old[i]))
    return _worse(m, abs(y_new[i_R] - y_old[i_R]) / abs(y_old[i_R]))


@_jit
def _worse(m, d):
    """max(m, d) with a NaN d counted as ∞."""
    if d <= m:
        return m
    return d if d == d else math.inf


@_jit_kernel
def _k_step_change(ctx, y_old, y_new):
    """max relative change of f_eθ and R (as ``IncompressibleModel.step_change``)."""
    n = ctx[0].size
    return max_relative_change(y_old, y_new, n, 4 * n)


@_jit_kernel
def max_step_error(y_a, y_b, n_stretch, c0, n, i_R):
    """``step_error`` of both models' compiled kernels (as :func:`.stepping.step_error`):
    max of :func:`max_relative_change` and max |Δc| over ``y[c0:c0 + n]``."""
    m = max_relative_change(y_a, y_b, n_stretch, i_R)
    for i in range(c0, c0 + n):
        m = _worse(m, abs(y_a[i] - y_b[i]))
    return m


@_jit_kernel
def _k_step_error(ctx, y_a, y_b):
    n = ctx[0].size
    return max_step_error(y_a, y_b, n, n, n, 4 * n)


@_jit_kernel
def _k_switch(ctx, y, slot, theta):
    return -1


_k_no_step = _jit_kernel(no_own_step)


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
    """(loop kernels, saved kinematics) compiled with ``_rates`` bound to ``law.rates``
    (once per law and process; cached on disk where the law's source allows, see
    :mod:`._jit`)."""
    key = (law.name, content_key(law.rates))
    if key not in _KERNELS:
        b = {"_rates": law.rates}
        kernels = LoopKernels(
            rhs=_k_rhs, implicit_solve=_k_implicit_solve, implicit_add=_k_implicit_add,
            constrain=_k_constrain, breakdown=_k_breakdown, step_bound=_k_step_bound,
            step_change=_k_step_change, step_error=_k_step_error, switch=_k_switch,
            step=_k_no_step, compiled=True,
            key=("incompressible",) + key, bindings=tuple(b.items()))
        _KERNELS[key] = (kernels, specialise(_saved_kinematics, b))
    return _KERNELS[key]


class FastIncompressibleModel(IncompressibleModel):
    """The incompressible model with a compiled time loop (``backend="numba"``).

    Same state vector, initial state, output fields and checks as
    :class:`~spheroid.radial.solvers.incompressible.IncompressibleModel` (which it extends); only
    :meth:`loop_kernels` differs: the one time loop runs compiled with this module's
    kernels, in one call.
    """

    def __init__(self, parameters, N: int, law=None, theta=None):
        super().__init__(parameters, N, law, theta)
        self._lower, self._diag, self._upper = _nutrient_stencil(self.xi, self.ones, self.h)

    def loop_kernels(self) -> LoopKernels:
        """The compiled kernels (with this model's growth law) for the one time loop."""
        return _law_kernels(self.law)[0]

    def kernel_context(self) -> tuple:
        """``ctx`` of the compiled kernels: grid, quadrature, stencil, parameters, work."""
        q = self.quad
        wk = tuple(np.empty(self.N + 1) for _ in range(_NW))  # separate arrays: no views
        return (self.xi, self.inv_xi, q.inv_xi3, q.w_left, q.w_right, self._lower,
                self._diag, self._upper, tuple(self.tumour.tolist()),
                tuple(self.theta.tolist()), float(self.p.D),
                float(self.p.gamma_c)) + wk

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
                                  q.w_right, self.h, tuple(self.tumour.tolist()),
                                  tuple(self.theta.tolist()), F_ext, P,
                                  GAMMA, V)
        return saved_fields(Y[:, :n].copy(), Y[:, n:2 * n].copy(), Y[:, 2 * n:3 * n].copy(),
                            Y[:, 3 * n:4 * n].copy(), P, GAMMA, V)
