r"""Compiled fast path of the compressible model (``SolverOptions(backend="numba")``).

The same semi-discretisation as :class:`~spheroid.radial.solvers.compressible.CompressibleModel`
(velocity option ``"discrete"``: v makes the discrete force residual and the traction
error decay as :math:`\dot f = -\tilde\beta f`) and the same time stepping as
:mod:`spheroid.radial.solvers.stepping` (IMEX ARS(2,2,2) or Euler, steps landing on output and
load-switch times, automatic step :math:`\min(\Delta t_{max}, \mathrm{CFL}, 1/\max(\lambda,
\tilde\beta))`, step control): its kernels are compiled into the one time loop
:func:`spheroid.radial.solvers.stepping.advance`, as in :mod:`spheroid.radial.solvers.fast`.

What is compiled per right-hand side evaluation:

* the stresses, their gradients :math:`\partial(\sigma_{rr},\sigma_{\theta\theta})/
  \partial(f_{er},f_{e\theta})` (the generated :func:`._compressible_coefficients.
  stress_gradients`), the growth and rearrangement rates — all called from
  :mod:`spheroid.model.constitutive` / the generated module through
  :func:`spheroid.radial.solvers.fast._jit_formula`, never re-typed;
* the pentadiagonal-plus-one-column velocity matrix, assembled entry by entry exactly as
  :meth:`CompressibleModel._velocity_discrete` assembles its COO lists, and solved by a
  banded LU with partial pivoting (as LAPACK's ``gbsv``) for the matrix and the v_N
  column at once, then Sherman–Morrison; the upwind direction is iterated to consistency
  (at most 3 passes) with the direction carried over from the previous evaluation;
* the density-weighted nutrient operator (stencil of :func:`grid._nutrient_stencil`
  rebuilt from ρ = 1/J_e per solve) and its tridiagonal solve (:func:`grid.tridiag_solve`,
  the Thomas algorithm; the matrix is strictly diagonally dominant).

``velocity="paper"`` has no compiled kernels and runs the reference kernels.
``tests/test_fast_compressible.py`` checks that both paths agree to round-off.
"""

from __future__ import annotations

import math

import numpy as np

from ...model import constitutive as cm
from ...model.growth.paper import paper_rates
from . import _compressible_coefficients as cc
from ._jit import borrowed as _b
from ._jit import content_key
from .compressible import CompressibleModel
from .compressible_stiff import ROS2_GAMMA
from .fast import (
    _jit,
    _jit_formula,
    _jit_kernel,
    _upwind2,
    max_relative_change,
    max_step_error,
)
from .grid import tridiag_solve
from .load_kernels import load_slope, load_traction
from .stepping import LoopKernels, no_own_step

__all__ = ["FastCompressibleModel"]

_FIELDS = ("fe_r", "fe_theta", "c", "g_r", "g_theta")

_sigma_rr = _jit_formula(cm.sigma_rr_compressible)
_sigma_tt = _jit_formula(cm.sigma_tt_compressible)
_first_invariant = _jit_formula(cm.first_invariant)
_normal_stress_average = _jit_formula(cm.normal_stress_average)
#: the growth law's rates; :func:`_law_kernels` rebinds it per law
_rates = _jit_formula(paper_rates)
_jacobian = _jit_formula(cm.elastic_jacobian)
_stress_gradients = _jit_formula(cc.stress_gradients)
_tridiag_solve = _jit_formula(tridiag_solve)


@_jit
def _band_solve2(ab, b, N):
    """Solve A X = b (two right-hand sides, ``b`` of shape (N, 2)) in place.

    A is pentadiagonal (kl = ku = 2) in LAPACK ``gbsv`` storage
    ``ab[4 + i - j, j] = A[i, j]`` with two extra rows for the fill-in of partial
    pivoting. Returns False for an exactly singular pivot (like ``solve_banded``)."""
    kl = 2
    KU = 4
    for k in range(N):
        # pivot: largest |A[r, k]|, r = k..k+kl
        p = k
        amax = abs(ab[KU, k])
        for r in range(k + 1, min(k + kl, N - 1) + 1):
            a = abs(ab[KU + r - k, k])
            if a > amax:
                amax = a
                p = r
        if ab[KU + p - k, k] == 0.0:
            return False
        jmax = min(k + KU, N - 1)
        if p != k:
            for j in range(k, jmax + 1):
                t = ab[KU + k - j, j]
                ab[KU + k - j, j] = ab[KU + p - j, j]
                ab[KU + p - j, j] = t
            for m in range(2):
                t = b[k, m]
                b[k, m] = b[p, m]
                b[p, m] = t
        inv = 1.0 / ab[KU, k]
        for r in range(k + 1, min(k + kl, N - 1) + 1):
            lr = ab[KU + r - k, k] * inv
            if lr != 0.0:
                for j in range(k + 1, jmax + 1):
                    ab[KU + r - j, j] -= lr * ab[KU + k - j, j]
                b[r, 0] -= lr * b[k, 0]
                b[r, 1] -= lr * b[k, 1]
    for i in range(N - 1, -1, -1):
        s0 = b[i, 0]
        s1 = b[i, 1]
        for j in range(i + 1, min(i + KU, N - 1) + 1):
            s0 -= ab[KU + i - j, j] * b[j, 0]
            s1 -= ab[KU + i - j, j] * b[j, 1]
        b[i, 0] = s0 / ab[KU, i]
        b[i, 1] = s1 / ab[KU, i]
    return True


@_jit
def _velocity(fe_r, fe_t, gamma, G_rr, G_tt, R, F_ext, dF_ext, xi, inv_xi, h, K, bt,
              paper_centre, pos, v, Pr, Pt, Qr, Qt, gs, hs, Ur, Ut, r0, ab, bb):
    """Velocity of the discrete damped force balance (``_velocity_discrete``) into ``v``.

    ``pos`` (upwind directions, ṽ > 0) is read and updated. Returns False if the
    system is singular (v is then NaN and ``pos`` is left alone)."""
    n = xi.size
    N = n - 1
    inv_2h = 0.5 / h
    for i in range(n):
        a_rr, a_rt, a_tr, a_tt = _stress_gradients(fe_r[i], fe_t[i], K)
        Pr[i] = a_rr
        Pt[i] = a_rt
        Qr[i] = a_tr
        Qt[i] = a_tt
        sr = (-gamma[i] / 3.0 - G_rr[i]) * fe_r[i]
        st = (-gamma[i] / 3.0 - G_tt[i]) * fe_t[i]
        if i == 0:
            if paper_centre:
                sr = st = 0.0
            else:
                sr = st = -gamma[0] / 3.0 * (0.5 * (fe_r[0] + fe_t[0]))
        gs[i] = Pr[i] * sr + Pt[i] * st
        hs[i] = (Pr[i] - Qr[i]) * sr + (Pt[i] - Qt[i]) * st
    c2 = 1.0 / (2.0 * h * R)
    f0 = 0.5 * (fe_r[0] + fe_t[0])
    cen = f0 / (6.0 * h * R)
    w = inv_xi  # times 2 below
    # the v-independent right-hand side (force and traction residuals): r0 (pass-independent)
    for i in range(1, N):
        srr_m = _sigma_rr(fe_r[i - 1], fe_t[i - 1], K)
        srr_p = _sigma_rr(fe_r[i + 1], fe_t[i + 1], K)
        f_res = (srr_p - srr_m) * inv_2h + 2.0 * (
            _sigma_rr(fe_r[i], fe_t[i], K) - _sigma_tt(fe_r[i], fe_t[i], K)) * inv_xi[i]
        r0[i - 1] = -((gs[i + 1] - gs[i - 1]) * inv_2h + 2.0 * w[i] * hs[i]) - bt * f_res
    r0[N - 1] = -gs[N] - bt * (_sigma_rr(fe_r[N], fe_t[N], K) + F_ext)
    ok = True
    for _ in range(3):
        for i in range(n):
            sgn = 1.0 if pos[i] else -1.0
            Ur[i] = _upwind2(fe_r, sgn, 1.0 / h, i)
            Ut[i] = _upwind2(fe_t, sgn, 1.0 / h, i)
        ab[:, :] = 0.0
        for m in range(1, N):
            w2 = 2.0 * w[m]
            # d fe_r/dt from v' = D v
            if m >= 2:
                _add_w(ab, N, inv_2h, w2, Pr, Pt, Qr, Qt, m, m - 1, -fe_r[m] * c2, False)
            _add_w(ab, N, inv_2h, w2, Pr, Pt, Qr, Qt, m, m + 1, fe_r[m] * c2, False)
        for k, cf in ((N, 3.0), (N - 1, -4.0), (N - 2, 1.0)):
            _add_w(ab, N, inv_2h, 0.0, Pr, Pt, Qr, Qt, N, k, fe_r[N] * c2 * cf, False)
        for m in range(1, n):  # d fe_theta/dt from v/(xi R)
            _add_w(ab, N, inv_2h, 2.0 * w[m], Pr, Pt, Qr, Qt, m, m, fe_t[m] * inv_xi[m] / R,
                   True)
        if not paper_centre:
            for is_t in (False, True):
                _add_w(ab, N, inv_2h, 0.0, Pr, Pt, Qr, Qt, 0, 1, cen * 8.0, is_t)
                _add_w(ab, N, inv_2h, 0.0, Pr, Pt, Qr, Qt, 0, 2, cen * -1.0, is_t)
        for m in range(1, N):  # advection -U v_tilde: diagonal part
            _add_w(ab, N, inv_2h, 2.0 * w[m], Pr, Pt, Qr, Qt, m, m, -Ur[m] / R, False)
            _add_w(ab, N, inv_2h, 2.0 * w[m], Pr, Pt, Qr, Qt, m, m, -Ut[m] / R, True)
        ab[4, N - 1] += dF_ext
        # right-hand sides: column 0 the residual terms, column 1 the v_N column
        for i in range(1, N):
            gm = Pr[i - 1] * Ur[i - 1] * xi[i - 1] / R + Pt[i - 1] * Ut[i - 1] * xi[i - 1] / R
            gp = Pr[i + 1] * Ur[i + 1] * xi[i + 1] / R + Pt[i + 1] * Ut[i + 1] * xi[i + 1] / R
            hc = ((Pr[i] - Qr[i]) * (Ur[i] * xi[i] / R)
                  + (Pt[i] - Qt[i]) * (Ut[i] * xi[i] / R))
            bb[i - 1, 1] = (gp - gm) * inv_2h + 2.0 * w[i] * hc
        bb[N - 1, 1] = 0.0
        for i in range(N):
            bb[i, 0] = r0[i]
        if not _band_solve2(ab, bb, N):
            ok = False
            break
        denom = 1.0 + bb[N - 1, 1]
        if not math.isfinite(denom) or abs(denom) < 1e-14:
            ok = False
            break
        a = bb[N - 1, 0] / denom
        v[0] = 0.0
        for i in range(N):
            v[i + 1] = bb[i, 0] - bb[i, 1] * a
        same = True
        vN = v[N]
        for i in range(n):
            p = (v[i] - xi[i] * vN) / R > 0.0
            if p != pos[i]:
                same = False
            pos[i] = p  # the reference keeps the last pass's directions
        if same:
            break
    if not ok:
        for i in range(n):
            v[i] = math.nan
    return ok


@_jit
def _add_w(ab, N, inv_2h, w2, Pr, Pt, Qr, Qt, m, nn, val, is_t):
    """:func:`_add` with the weight 2/ξ_m of the equation-m term given as ``w2``."""
    if is_t:
        g_val = Pt[m] * val
        h_val = (Pt[m] - Qt[m]) * val
    else:
        g_val = Pr[m] * val
        h_val = (Pr[m] - Qr[m]) * val
    col = nn - 1
    if 2 <= m <= N:  # equation m-1 (row m-2): +(G_m)/(2h)
        ab[4 + (m - 2) - col, col] += g_val * inv_2h
    if m <= N - 2:  # equation m+1 (row m): -(G_m)/(2h)
        ab[4 + m - col, col] += -g_val * inv_2h
    if 1 <= m <= N - 1:  # equation m (row m-1): (2/xi_m) H_m
        ab[4 + (m - 1) - col, col] += w2 * h_val
    if m == N:  # traction row
        ab[4 + (N - 1) - col, col] += g_val


# rows of the work array ``wk`` (shape (_NW, n)) of the kernels
(_GAMMA, _V, _VT, _PR, _PT, _QR, _QT, _GS, _HS, _UR, _UT, _DV, _RHO, _LO, _DI, _UP,
 _CP, _DP, _R0, _GRR, _GTT) = range(21)
_NW = 21


@_jit
def _rhs(y, n, xi, inv_xi, h, tumour, theta, K, bt, paper_centre, slot, load_theta,
         dy, wk, pos, ab, bb):
    """Explicit right-hand side dy of state y (as ``CompressibleModel.rhs``).

    Returns (max|ṽ|, ok); ok is False when the velocity system was singular or its
    solution not finite (then dy is NaN, as in the reference)."""
    N = n - 1
    fe_r = y[0:n]
    fe_t = y[n:2 * n]
    c = y[2 * n:3 * n]
    g_r = y[3 * n:4 * n]
    g_t = y[4 * n:5 * n]
    R = y[5 * n]
    gamma = wk[_GAMMA]
    v = wk[_V]
    vt = wk[_VT]
    dv = wk[_DV]
    F_ext = load_traction(slot, load_theta, R, 0.0)
    dF_ext = load_slope(slot, load_theta, R, 0.0)
    G_rr = wk[_GRR]
    G_tt = wk[_GTT]
    for i in range(n):
        s_rr = _sigma_rr(fe_r[i], fe_t[i], K)
        s_tt = _sigma_tt(fe_r[i], fe_t[i], K)
        J = _jacobian(fe_r[i], fe_t[i])
        p = _first_invariant(fe_r[i], fe_t[i]) / 3.0 - _normal_stress_average(s_rr, s_tt)
        gamma[i], G_rr[i], G_tt[i] = _rates(c[i], J, g_r[i] * g_t[i] * g_t[i], fe_r[i],
                                            fe_t[i], s_rr, s_tt, p, 1.0 / J, xi[i], R,
                                            tumour, theta)
    _velocity(fe_r, fe_t, gamma, G_rr, G_tt, R, F_ext, dF_ext, xi, inv_xi, h, K, bt,
              paper_centre, pos, v, wk[_PR], wk[_PT], wk[_QR], wk[_QT], wk[_GS], wk[_HS], wk[_UR],
              wk[_UT], wk[_R0], ab, bb)
    ok = True
    for i in range(n):
        if not math.isfinite(v[i]):
            ok = False
    if not ok:
        for i in range(n):
            v[i] = math.nan
    for i in range(1, N):
        dv[i] = (v[i + 1] - v[i - 1]) / (2.0 * h)
    dv[0] = (8.0 * v[1] - v[2]) / (6.0 * h)
    dv[N] = (3.0 * v[N] - 4.0 * v[N - 1] + v[N - 2]) / (2.0 * h)
    R_dot = v[N]
    inv_h = 1.0 / h
    vmax = 0.0
    for i in range(n):
        vt[i] = (v[i] - xi[i] * R_dot) / R
        a = abs(vt[i])
        if a > vmax or a != a:
            vmax = a if a == a else math.nan
    for i in range(n):
        vi = vt[i]
        s = gamma[i] / 3.0
        q = v[i] * inv_xi[i] / R if i > 0 else dv[0] / R
        dy[i] = (dv[i] / R - s - G_rr[i]) * fe_r[i] - vi * _upwind2(fe_r, vi, inv_h, i)
        dy[n + i] = (q - s - G_tt[i]) * fe_t[i] - vi * _upwind2(fe_t, vi, inv_h, i)
        dy[2 * n + i] = -vi * _upwind2(c, vi, inv_h, i) - gamma[i] * c[i]
        dy[3 * n + i] = (s + G_rr[i]) * g_r[i] - vi * _upwind2(g_r, vi, inv_h, i)
        dy[4 * n + i] = (s + G_tt[i]) * g_t[i] - vi * _upwind2(g_t, vi, inv_h, i)
    if paper_centre:
        dy[0] = dy[n] = 0.0
    else:  # isotropic centre: v/(xi R) = v'/R and Gamma_D = 0 there
        dy[0] = dy[n] = (dv[0] / R - gamma[0] / 3.0) * 0.5 * (fe_r[0] + fe_t[0])
    dy[3 * n - 1] = 0.0
    dy[5 * n] = R_dot
    return vmax, ok


@_jit
def _constrain(y, n, paper_centre):
    """Centre condition and c(1) = 1 (``CompressibleModel.constrain``)."""
    if paper_centre:
        y[0] = y[n] = 1.0
    else:
        m = 0.5 * (y[0] + y[n])
        y[0] = y[n] = m
    y[3 * n - 1] = 1.0


@_jit
def _stencil(y, n, face2, volume, h, wk):
    """Density-weighted nutrient stencil (``grid._nutrient_stencil``) of ρ = 1/J_e(y)."""
    rho = wk[_RHO]
    lo = wk[_LO]
    di = wk[_DI]
    up = wk[_UP]
    for i in range(n):
        rho[i] = 1.0 / _jacobian(y[i], y[n + i])
    lo[0] = 0.0
    lo[n - 1] = 0.0
    di[n - 1] = 0.0
    up[n - 1] = 0.0
    for i in range(n - 1):
        denom = rho[i] * volume[i]
        up[i] = face2[i] * 0.5 * (rho[i] + rho[i + 1]) / h / denom
        if i > 0:
            lo[i] = face2[i - 1] * 0.5 * (rho[i - 1] + rho[i]) / h / denom
    for i in range(n - 1):
        di[i] = -(lo[i] + up[i])


@_jit
def _nutrient_solve(y, n, face2, volume, h, D, uptake, theta_dt, wk):
    """Solve (I − θΔt A) c = y[c] in place (A from y's R and ρ); Dirichlet c_N = 1."""
    _stencil(y, n, face2, volume, h, wk)
    lo = wk[_LO]
    di = wk[_DI]
    up = wk[_UP]
    cp = wk[_CP]
    dp = wk[_DP]
    R = y[5 * n]
    s = theta_dt * (D / (R * R))
    c0 = 2 * n
    m = n - 1  # unknowns c_0..c_{N-1}; c_N = 1
    # the rows of I - theta dt A in place of the stencil (rebuilt by every _stencil)
    for i in range(m):
        lo[i] = -s * lo[i] if i > 0 else 0.0
        di[i] = 1.0 - s * di[i] + theta_dt * uptake
        up[i] = -s * up[i]
    y[c0 + m - 1] -= up[m - 1] * 1.0  # c_N = 1 moved to the right-hand side
    up[m - 1] = 0.0
    c = y[c0:c0 + m]
    if not _tridiag_solve(lo, di, up, c, c, cp, dp, m):
        for i in range(m):  # a zero or non-finite pivot: for the breakdown screen
            c[i] = math.nan
    y[c0 + m] = 1.0


@_jit
def _nutrient_apply(y, n, face2, volume, h, D, uptake, out, wk):
    """out = A c with A of y's R and ρ (0 in the Dirichlet row)."""
    _stencil(y, n, face2, volume, h, wk)
    lo = wk[_LO]
    di = wk[_DI]
    up = wk[_UP]
    R = y[5 * n]
    D_R2 = D / (R * R)
    c0 = 2 * n
    for i in range(n - 1):
        val = D_R2 * di[i] * y[c0 + i] - uptake * y[c0 + i] + D_R2 * up[i] * y[c0 + i + 1]
        if i > 0:
            val += D_R2 * lo[i] * y[c0 + i - 1]
        out[i] = val
    out[n - 1] = 0.0


@_jit
def _stiff_step(y, n, eta, K, bt):
    """1/max(λ, β̃), λ = ηK max c max J_e (``CompressibleModel.max_time_step``)."""
    cmax = -math.inf
    Jmax = -math.inf
    for i in range(n):
        cmax = max(cmax, y[2 * n + i])
        Jmax = max(Jmax, _jacobian(y[i], y[n + i]))
    lam = eta * K * max(cmax, 1e-12) * Jmax
    return 1.0 / max(lam, bt)


@_jit
def _check(y, n, failed):
    """(code, index) of the first bad quantity as ``CompressibleModel.check``; −1 if fine.

    Codes: 0 the velocity system failed, 1..5 field 0..4 not finite, 6/7 f_er/f_eθ <= 0,
    8 R not finite or <= 0."""
    if failed:
        return 0, n - 1
    for blk in range(5):
        for i in range(n):
            if not math.isfinite(y[blk * n + i]):
                return 1 + blk, i
    for blk in range(2):
        for i in range(n):
            if y[blk * n + i] <= 0.0:
                return 6 + blk, i
    R = y[5 * n]
    if not math.isfinite(R) or R <= 0.0:
        return 8, n - 1
    return -1, 0


# ---------------------------------------------- the kernels of the one time loop
# ctx = (xi, inv_xi, face2, volume, tumour, theta, K, D, uptake, bt, paper_centre, pos,
#        wk, ab, bb, Ac, Jw, Rw); Jw, Rw: the matrix and vectors of the ROS2 step (empty
#        unless scheme="ros2")


@_jit_kernel
def _k_rhs(ctx, y, slot, load_theta, dy):
    """``rhs`` kernel of :func:`stepping.advance`: (max|ṽ|, ok). The arrays are passed
    :func:`~._jit.borrowed` (no reference counting per call)."""
    (xi, inv_xi, face2, volume, tumour, theta, K, D, uptake, bt, paper_centre, pos, wk, ab,
     bb, Ac, Jw, Rw) = ctx
    n = xi.size
    vmax, ok = _rhs(_b(y), n, _b(xi), _b(inv_xi), 1.0 / (n - 1), tumour, theta, K, bt,
                    paper_centre, slot, load_theta, _b(dy), _b(wk), _b(pos), _b(ab),
                    _b(bb))
    return vmax, ok


@_jit_kernel
def _k_implicit_solve(ctx, y, theta_dt):
    (xi, inv_xi, face2, volume, tumour, theta, K, D, uptake, bt, paper_centre, pos, wk, ab,
     bb, Ac, Jw, Rw) = ctx
    n = xi.size
    _nutrient_solve(_b(y), n, _b(face2), _b(volume), 1.0 / (n - 1), D, uptake, theta_dt,
                    _b(wk))


@_jit_kernel
def _k_implicit_add(ctx, y_stage, w, out):
    (xi, inv_xi, face2, volume, tumour, theta, K, D, uptake, bt, paper_centre, pos, wk, ab,
     bb, Ac, Jw, Rw) = ctx
    n = xi.size
    Ac = _b(Ac)
    _nutrient_apply(_b(y_stage), n, _b(face2), _b(volume), 1.0 / (n - 1), D, uptake, Ac,
                    _b(wk))
    for i in range(n):
        out[2 * n + i] += w * Ac[i]


@_jit_kernel
def _k_constrain(ctx, y):
    _constrain(y, ctx[0].size, ctx[10])


@_jit_kernel
def _k_breakdown(ctx, y, failed):
    """Breakdown screen (codes of :func:`_check`; 0: the evaluation failed)."""
    return _check(y, ctx[0].size, failed)


@_jit_kernel
def _k_step_bound(ctx, y):
    return _stiff_step(y, ctx[0].size, ctx[4][0], ctx[6], ctx[9])


@_jit_kernel
def _k_step_change(ctx, y_old, y_new):
    """max relative change of f_er, f_eθ and R (as ``CompressibleModel.step_change``)."""
    n = ctx[0].size
    return max_relative_change(y_old, y_new, 2 * n, 5 * n)


@_jit_kernel
def _k_step_error(ctx, y_a, y_b):
    """``step_error``: relative f_er, f_eθ, R and absolute c (``stepping.step_error``)."""
    n = ctx[0].size
    return max_step_error(y_a, y_b, 2 * n, 2 * n, n, 5 * n)


@_jit
def _full_rhs(ctx, y, slot, load_theta, dy):
    """F(y) of the ROS2 step: the explicit right-hand side plus the nutrient operator
    A c, 0 in the Dirichlet row (``compressible_stiff.full_rhs``); ok as ``_rhs``."""
    (xi, inv_xi, face2, volume, tumour, theta, K, D, uptake, bt, paper_centre, pos, wk, ab,
     bb, Ac, Jw, Rw) = ctx
    n = xi.size
    h = 1.0 / (n - 1)
    _, ok = _rhs(_b(y), n, _b(xi), _b(inv_xi), h, tumour, theta, K, bt, paper_centre, slot,
                 load_theta, _b(dy), _b(wk), _b(pos), _b(ab), _b(bb))
    _add_nutrient(ctx, y, dy)
    return ok


@_jit
def _add_nutrient(ctx, y, dy):
    """dy[c] += A c (A of y's R and ρ), then 0 in the Dirichlet row."""
    (xi, inv_xi, face2, volume, tumour, theta, K, D, uptake, bt, paper_centre, pos, wk, ab,
     bb, Ac, Jw, Rw) = ctx
    n = xi.size
    Ac = _b(Ac)
    _nutrient_apply(_b(y), n, _b(face2), _b(volume), 1.0 / (n - 1), D, uptake, Ac, _b(wk))
    for i in range(n):
        dy[2 * n + i] += Ac[i]
    dy[3 * n - 1] = 0.0


@_jit
def _lu_factor(A, piv):
    """LU factorisation with partial pivoting of the square ``A`` in place (as LAPACK
    ``getrf``: unit lower L below the diagonal, U on and above); False if singular."""
    m = A.shape[0]
    for k in range(m):
        p = k
        amax = abs(A[k, k])
        for r in range(k + 1, m):
            if abs(A[r, k]) > amax:
                amax = abs(A[r, k])
                p = r
        piv[k] = p
        if amax == 0.0 or not math.isfinite(amax):
            return False
        if p != k:
            for j in range(m):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
        inv = 1.0 / A[k, k]
        for r in range(k + 1, m):
            lr = A[r, k] * inv
            A[r, k] = lr
            if lr != 0.0:
                for j in range(k + 1, m):
                    A[r, j] -= lr * A[k, j]
    return True


@_jit
def _lu_solve(A, piv, b):
    """Solve with the factors of :func:`_lu_factor`, ``b`` in place."""
    m = A.shape[0]
    for k in range(m):
        p = piv[k]
        if p != k:
            t = b[k]
            b[k] = b[p]
            b[p] = t
    for i in range(m):
        s = b[i]
        for j in range(i):
            s -= A[i, j] * b[j]
        b[i] = s
    for i in range(m - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, m):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]


@_jit_kernel
def _k_ros2_step(ctx, y, slot, load_theta, dt, K1, out, low):
    """One ROS2 step (``compressible_stiff.ros2_step``, the same operations in the same
    order): the forward-difference Jacobian W of F at y (kept only for a retry from the
    same state), M = I − γΔt W factorised, two solves with M, the new state into ``out``
    and the embedded first-order one into ``low``."""
    Jw = ctx[16]
    Rw = ctx[17]
    n = ctx[0].size
    m = y.size
    W = Jw[0]
    M = Jw[1]
    f0 = Rw[0]
    f1 = Rw[1]
    k1 = Rw[2]
    yy = Rw[3]
    df = Rw[4]
    yW = Rw[5]
    meta = Rw[6]  # meta[0] > 0: W holds the Jacobian at yW
    piv = Rw[7].view(np.int64)
    for i in range(m):
        f0[i] = K1[i]
    _add_nutrient(ctx, y, f0)
    same = meta[0] > 0.0
    for i in range(m):
        if yW[i] != y[i]:
            same = False
    if not same:
        for j in range(m):
            for i in range(m):
                yy[i] = y[i]
            e = 1e-7 * max(1.0, abs(y[j]))
            yy[j] += e
            _full_rhs(ctx, yy, slot, load_theta, df)
            for i in range(m):
                W[i, j] = (df[i] - f0[i]) / e
        for i in range(m):
            yW[i] = y[i]
        meta[0] = 1.0
    gdt = ROS2_GAMMA * dt
    for i in range(m):
        for j in range(m):
            M[i, j] = -gdt * W[i, j]
        M[i, i] += 1.0
    if not _lu_factor(M, piv):
        for i in range(m):
            out[i] = math.nan
            low[i] = math.nan
        return True
    for i in range(m):
        k1[i] = f0[i]
    _lu_solve(M, piv, k1)
    for i in range(m):
        low[i] = y[i] + dt * k1[i]
    _constrain(low, n, ctx[10])
    _full_rhs(ctx, low, slot, load_theta, f1)
    for i in range(m):
        f1[i] -= 2.0 * k1[i]
    _lu_solve(M, piv, f1)
    for i in range(m):
        out[i] = y[i] + (1.5 * dt) * k1[i] + (0.5 * dt) * f1[i]
    _constrain(out, n, ctx[10])
    return True


@_jit_kernel
def _k_no_bound(ctx, y):
    """``step_bound`` of the linearly implicit ROS2 step: none."""
    return math.inf


@_jit_kernel
def _k_switch(ctx, y, slot, load_theta):
    return -1


_k_no_step = _jit_kernel(no_own_step)


class FastCompressibleModel(CompressibleModel):
    """The compressible model with a compiled time loop (``backend="numba"``).

    Same state vector, initial state (including the elastic pre-load), output fields,
    diagnostics and checks as :class:`~spheroid.radial.solvers.compressible.CompressibleModel`
    (which it extends); only :meth:`loop_kernels` differs: for ``velocity="discrete"``
    the one time loop runs compiled with this module's kernels, in one call
    (``velocity="paper"`` runs the reference kernels; ``scheme="ros2"`` runs the compiled
    ROS2 step, ``_k_ros2_step``).
    """

    def __init__(self, parameters, N: int, options, law=None, theta=None):
        super().__init__(parameters, N, options, law, theta)
        xi, h = self.xi, self.h
        face = xi[:-1] + 0.5 * h
        lo_face = np.concatenate([[0.0], face])
        hi_face = np.concatenate([face, [1.0]])
        self._face2 = face**2
        self._volume = (hi_face**3 - lo_face**3) / 3.0
        self._work = None

    def _velocity_discrete(self, fe_r, fe_t, gamma, G_rr, G_tt, R, F_ext,
                           dF_ext) -> np.ndarray:
        """The discrete velocity solve of the reference, compiled (same algorithm and
        upwind-direction state). Used by :meth:`evaluate`, hence by the saved fields and
        the diagnostics; the time loop calls the kernel directly."""
        n = self.N + 1
        if self._work is None:
            self._work = (np.empty((_NW, n)), np.empty((7, n - 1)), np.empty((n - 1, 2)))
        wk, ab, bb = self._work
        v = np.empty(n)
        _velocity(np.ascontiguousarray(fe_r, dtype=float),
                  np.ascontiguousarray(fe_t, dtype=float),
                  np.ascontiguousarray(gamma, dtype=float),
                  np.ascontiguousarray(G_rr, dtype=float),
                  np.ascontiguousarray(G_tt, dtype=float), float(R), float(F_ext),
                  float(dF_ext), self.xi, self.inv_xi, self.h, self.p.K,
                  self.beta_tilde, self.centre == "paper", self._vt_positive, v, wk[_PR],
                  wk[_PT], wk[_QR], wk[_QT], wk[_GS], wk[_HS], wk[_UR], wk[_UT], wk[_R0],
                  ab, bb)
        return v

    def loop_kernels(self) -> LoopKernels:
        """The compiled kernels (with this model's growth law) for the one time loop;
        ``velocity="paper"`` has none and runs the reference
        kernels."""
        if self.velocity != "discrete":
            return super().loop_kernels()
        return _law_kernels(self.law, self.scheme == "ros2")

    def kernel_context(self) -> tuple:
        """``ctx`` of the compiled kernels. The upwind directions ``pos`` are this
        model's own array, so the run carries them on."""
        n = self.N + 1
        m = self.size if self.scheme == "ros2" else 0
        par = self.p
        return (self.xi, self.inv_xi, self._face2, self._volume,
                tuple(self.tumour.tolist()), tuple(self.theta.tolist()),
                float(par.K), float(par.D), float(par.gamma_c), float(self.beta_tilde),
                self.centre == "paper", self._vt_positive, np.empty((_NW, n)),
                np.empty((7, n - 1)), np.empty((n - 1, 2)), np.empty(n),
                np.empty((2, m, m)), _ros2_work(m))


_KERNELS: dict = {}


def _ros2_work(m: int) -> np.ndarray:
    """Vectors of the compiled ROS2 step (rows: f0, f1, k1, y + e, F(y + e), the state
    of W, meta (meta[0] > 0: W is valid; starts invalid), pivots)."""
    return np.zeros((8, max(m, 1)))


def _law_kernels(law, ros2=False):
    """The loop kernels with ``_rates`` bound to ``law.rates`` (compiled once per law,
    scheme and process; cached on disk where the law's source allows, see :mod:`._jit`);
    ``ros2``: the whole step is the compiled ROS2 step, with no stiffness bound."""
    key = (law.name, content_key(law.rates), ros2)
    if key not in _KERNELS:
        _KERNELS[key] = LoopKernels(
            rhs=_k_rhs, implicit_solve=_k_implicit_solve, implicit_add=_k_implicit_add,
            constrain=_k_constrain, breakdown=_k_breakdown,
            step_bound=_k_no_bound if ros2 else _k_step_bound,
            step_change=_k_step_change, step_error=_k_step_error, switch=_k_switch,
            step=_k_ros2_step if ros2 else _k_no_step, compiled=True,
            key=("compressible",) + key, bindings=(("_rates", law.rates),))
    return _KERNELS[key]
