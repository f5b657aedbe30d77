r"""Quasi-static mechanics for the compressible model (``SolverOptions(mechanics=
"quasistatic")``).

The compressible model is quasi-static: :math:`\nabla\cdot\sigma = 0` and
:math:`\sigma_{rr}(R) = -F_{ext}(R)` hold at every instant, so the mechanical state is a
*function* of the growth state. This formulation solves that force balance at every
stage of the time step (Newton's method on the discrete elastic energy, warm-started,
tridiagonal), so the only evolving state is the growth stretches :math:`g_r, g_\theta`
and the nutrient c. There is no artificial damping (no β̃) and no velocity equation:
the velocity is the sensitivity of the equilibrium, :math:`H\,\dot r = -\partial_g G\,
\dot g`.

**Coordinates: material.** Nodes carry fixed material labels :math:`X_i = i/N`
(:math:`X = r_{ref}/R_0`, the position in the stress-free initial sphere); cells
:math:`e = [X_e, X_{e+1}]` carry the growth stretches. Because the grid moves with the
tissue, the growth stretches and the nutrient are not advected (no upwinding, no CFL
bound), and the growth tensor is known as a function of the material point — which the
elastic problem needs: :math:`F = F_e F_g` with :math:`F = \mathrm{diag}(\partial r/
\partial X, r/X)/R_0`. (On the Eulerian ξ grid of the damped scheme the growth tensor
lives at spatial points, and an equilibrium solve would have to remap every field at
every stage.) The price is resolution: cells follow the material, so the rim, where
the tissue grows, is resolved by the cells that started there. The saved fields are
interpolated to the uniform ξ grid of the Solution.

**Discrete energy.** Per cell, with :math:`s = r/R_0`, :math:`\Delta s_e = s_{e+1} -
s_e`, :math:`\bar s_e = (s_e + s_{e+1})/2`, :math:`\bar X_e` and :math:`\Delta X_e`:

.. math::

   f_{er} = \frac{\Delta s_e}{\Delta X_e\,g_r}, \quad
   f_{e\theta} = \frac{\bar s_e}{\bar X_e\,g_\theta}, \quad
   E_h = \sum_e W(f_{er}, f_{e\theta})\,J_g\,\bar X_e^2\Delta X_e

(midpoint quadrature: :math:`J_eJ_g\bar X^2\Delta X = \bar s^2\Delta s`), and the
discrete force balance is :math:`G = \partial(E_h + \Pi)/\partial s = 0` at the nodes
1..N, i.e. with the cell forces :math:`A_e = \sigma_{rr}\bar s_e^2`,
:math:`B_e = \sigma_{\theta\theta}\bar s_e\Delta s_e`

.. math::

   G_i = -(A_i - A_{i-1}) + B_{i-1} + B_i \;(i < N), \qquad
   G_N = A_{N-1} + B_{N-1} + F_{ext}(R)\,a_N,

the finite-volume form of :math:`-r^2(\partial_r\sigma_{rr} + 2(\sigma_{rr}-
\sigma_{\theta\theta})/r)` and of the traction condition, where
:math:`a_N = \bar s(\bar s + \Delta s)` of the last cell is the derivative of the
discrete volume :math:`\sum_e\bar s_e^2\Delta s_e` with respect to :math:`s_N`. (On
uniform labels a uniform compression under a pressure is then the exact discrete
equilibrium, J = 1 − P/K as in the damped model's pre-load; on graded labels it is
within O(h²).) The stresses are :mod:`spheroid.model.constitutive`'s, their gradients the
generated :func:`._compressible_coefficients.stress_gradients`, both evaluated with
one fractional power per cell (:func:`stresses_one_power`; tested equal); the Jacobian
:math:`\partial G/\partial s` is tridiagonal (the Hessian of :math:`E_h`, plus the
load's row) and is solved by the Thomas algorithm. (A variant with exact shell volumes,
:math:`f_{e\theta} = \sqrt{Q_s/Q_X}/g_\theta` with the mean squares Q, makes the
hydrostatic state exact on any grid but was 2–6× less accurate in R(t) on graded
grids, so the midpoint form is kept.)

**Grid.** The labels are graded towards the rim, :math:`X_i = 1 - (1 - i/N)^q` with
q = :data:`GRADING`: the boundary layer of the nutrient and the growing rim are
resolved by the cells that end up there (at N = 50, Table 1 compressible free growth
over 30 days, the error of R falls from 7e-4 with uniform labels to 7e-5).

**Time stepping.** The one loop :func:`.stepping.advance` (ARS(2,2,2) or Euler, step
control, error control ``rtol``) runs the kernels of this module. ``constrain`` — the
algebraic conditions, applied to every stage — is the equilibrium solve, warm-started
from the stage's positions (which the explicit part predicts with the velocity); the
``switch`` hook solves it for the new load at t = 0 and at every load switch, which is
the instantaneous elastic response (growth and nutrient frozen at the material points);
the post-switch state is saved as a second row at the switch time. The nutrient
diffusion–uptake (finite volumes on the current mesh, masses :math:`J_g Q_X\Delta X`)
is implicit, the dilution :math:`-\bar\gamma c` explicit.

**Stiffness.** :math:`\partial\gamma/\partial J_e \approx \eta c K` as before, but
:math:`J_e` now responds to the growth through the elastic solve, :math:`\delta J_e =
O(\delta J_g / K)` at large K: the mechanics Jacobian's eigenvalues stay O(η) whatever
K, so the step is set by accuracy.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ...core.errors import ParameterError
from ...model import constitutive as cm
from ...model.growth import growth_law, tumour_array
from ...model.growth.paper import paper_rates
from ._jit import borrowed as _b
from ._jit import content_key
from .fast import _jit, _jit_formula, _jit_kernel, _worse
from .grid import make_grid, tridiag_solve
from .load_kernels import (
    MAX_LOAD_PARAMETERS,
    load_bindings,
    load_slope,
    load_slots,
    load_traction,
)
from .stepping import LoopKernels, no_own_step

__all__ = ["QuasiStaticCompressibleModel", "equilibrium_residual", "mechanics_jacobian"]

_first_invariant = _jit_formula(cm.first_invariant)
_normal_stress_average = _jit_formula(cm.normal_stress_average)
_jacobian = _jit_formula(cm.elastic_jacobian)
#: the growth law's rates; rebound per law
_rates = _jit_formula(paper_rates)


def inverse_cube_root(J):
    r""":math:`J^{-1/3}` for J > 0 near 1 (an elastic volume ratio) without a library power:
    the Taylor polynomial about 1 to third order, then one to three Newton steps
    :math:`x \leftarrow x(4 - Jx^3)/3` (relative error −2ε² per step; as many as
    :math:`|J - 1|` needs for round-off). ``J ** (-1/3)`` for :math:`|J - 1| > 0.3` (and
    NaN). Within a few ulp of the power (tested)."""
    d = J - 1.0
    a = abs(d)
    if not a <= 0.3:
        return J ** (-1.0 / 3.0)
    x = 1.0 + d * (-1.0 / 3.0 + d * (2.0 / 9.0 + d * (-14.0 / 81.0)))
    x = x * (4.0 - J * x * x * x) * (1.0 / 3.0)
    if a > 0.01:  # Taylor error (35/243) d^4 above ~1e-9
        x = x * (4.0 - J * x * x * x) * (1.0 / 3.0)
    if a > 0.07:  # above ~3e-6
        x = x * (4.0 - J * x * x * x) * (1.0 / 3.0)
    return x


def stresses_one_power(fe_r, fe_theta, K):
    r"""(σ_rr, σ_θθ, q, D) of :func:`spheroid.model.constitutive.sigma_rr_compressible`
    and :func:`~spheroid.model.constitutive.sigma_tt_compressible` (the same expressions
    in the same order of operations) with their one fractional power
    :math:`q = J_e^{-5/3} = (J_e^{-1/3})^5` computed once, by :func:`inverse_cube_root`
    (equal to the library power to round-off: tested), and :math:`D = f_{er}^2 -
    f_{e\theta}^2`, for :func:`stress_gradients_one_power`."""
    J = fe_r * fe_theta * fe_theta
    x = inverse_cube_root(J)
    x2 = x * x
    q = x2 * x2 * x
    D = fe_r * fe_r - fe_theta * fe_theta
    KJ = K * (J - 1.0)
    return ((2.0 / 3.0) * q * D + KJ,
            (1.0 / 3.0) * q * (fe_theta * fe_theta - fe_r * fe_r) + KJ, q, D)


def stress_gradients_one_power(fe_r, fe_theta, K, q, D):
    r"""∂(σ_rr, σ_θθ)/∂(f_er, f_eθ) (the generated
    :func:`._compressible_coefficients.stress_gradients`, in its order) from the power
    q and D of :func:`stresses_one_power`, with no further fractional power: with
    :math:`\partial_{f_{er}}(qD) = q(2f_{er} - \tfrac53 D/f_{er})` and
    :math:`\partial_{f_{e\theta}}(qD) = -q(2f_{e\theta} + \tfrac{10}3 D/f_{e\theta})`
    (as :math:`\partial\ln J_e = d\ln f_{er} + 2\,d\ln f_{e\theta}`), σ_rr =
    ⅔qD + K(J_e − 1) and σ_θθ = −⅓qD + K(J_e − 1)."""
    u = q * (2.0 * fe_r - (5.0 / 3.0) * D / fe_r)
    w = -q * (2.0 * fe_theta + (10.0 / 3.0) * D / fe_theta)
    k_r = K * fe_theta * fe_theta
    k_t = 2.0 * K * fe_r * fe_theta
    return ((2.0 / 3.0) * u + k_r, (2.0 / 3.0) * w + k_t, -(1.0 / 3.0) * u + k_r,
            -(1.0 / 3.0) * w + k_t)


_stresses = _jit_formula(stresses_one_power)
_stress_gradients = _jit_formula(stress_gradients_one_power)

#: Newton: iteration budget and the relative step size that ends it (after a step of
#: relative size d the error is O(d^2): 1e-10 leaves it at round-off)
NEWTON_MAX_ITER = 50
NEWTON_STEP_TOL = 1e-10
#: after a Newton step of relative size <= CHORD_START the next steps reuse its Jacobian
#: (chord steps, residual only) while they contract at least tenfold
CHORD_START = 1e-3
#: grading of the material grid towards the rim: X_i = 1 - (1 - i/N)^GRADING
GRADING = 3.0

# breakdown codes of this model's screen
CODE_FAILED, CODE_NOT_FINITE, CODE_GROWTH, CODE_NEWTON, CODE_FOLD, CODE_RADIUS = range(6)
_WHAT = {
    CODE_FAILED: "the mechanics (velocity) solve failed",
    CODE_NOT_FINITE: "the nutrient c is not finite",
    CODE_GROWTH: "a growth stretch is not finite or <= 0",
    CODE_NEWTON: "the equilibrium solve (Newton on the discrete force balance) did not "
                 "converge",
    CODE_FOLD: "the mesh folded (an elastic stretch <= 0)",
    CODE_RADIUS: "R is not finite or <= 0",
}


#: size of the load record ``load`` = [slot, θ...] of the kernels (the load's slot of the
#: compiled loop and its parameters, :mod:`.load_kernels`)
N_LOAD_SLOTS = 1 + MAX_LOAD_PARAMETERS


@_jit
def _traction2(load, R):
    """(F_ext(R), F_ext'(R)) of the load record ``load`` = [slot, θ...]."""
    slot = int(load[0])
    theta = load[1:]
    return load_traction(slot, theta, R, 0.0), load_slope(slot, theta, R, 0.0)


# ---------------------------------------------------------------- layout
# y = [g_r, g_theta, c (N cells each), r_1..r_N (N nodes, um)]; R = y[-1]
#: the one tridiagonal solve (:func:`.grid.tridiag_solve`): equilibrium, velocity, nutrient
_tridiag_solve = _jit(tridiag_solve)


@_jit
def _label_factors(y, dX, Xb, ir, it):
    """The cells' ∂f_er/∂Δs = 1/(ΔX g_r) into ``ir`` and f_eθ/s̄ = 1/(X̄ g_θ) into ``it``
    (fixed while the growth is: computed once per solve, not per evaluation)."""
    N = dX.size
    for e in range(N):
        ir[e] = 1.0 / (dX[e] * y[e])
        it[e] = 1.0 / (Xb[e] * y[N + e])


@_jit
def _cell_stretches(s, ir, it, e):
    """(Δs, s̄, f_er, f_eθ) of cell e; ``s`` holds s_1..s_N (s_0 = 0), ``ir``, ``it``
    the cells' :func:`_label_factors`."""
    sl = s[e - 1] if e > 0 else 0.0
    sr = s[e]
    ds = sr - sl
    sb = 0.5 * (sl + sr)
    return ds, sb, ds * ir[e], sb * it[e]


@_jit
def _balance(s, ir, it, K, load, R0, G, lo, di, up, grad, jac):
    """Discrete force balance G (nodes 1..N into G[0..N-1], units of μ) at positions s
    (cells' :func:`_label_factors` ``ir``, ``it``) and, if ``jac``, its tridiagonal
    Jacobian ∂G/∂s (lo, di, up) and the cells' stress gradients (rows of ``grad``).
    Returns False if a stretch is <= 0 or a value is not finite."""
    N = ir.size
    for k in range(N):
        G[k] = 0.0
        if jac:
            lo[k] = 0.0
            di[k] = 0.0
            up[k] = 0.0
    ok = True
    for e in range(N):
        ds, sb, fr, ft = _cell_stretches(s, ir, it, e)
        if not (fr > 0.0 and ft > 0.0):
            ok = False
        srr, stt, q, D = _stresses(fr, ft, K)
        A = srr * sb * sb
        B = stt * ds * sb
        # node e (unknown e - 1, absent for e = 0) and node e + 1 (unknown e)
        if e > 0:
            G[e - 1] += -A + B
        G[e] += A + B
        if jac:
            a_rr, a_rt, a_tr, a_tt = _stress_gradients(fr, ft, K, q, D)
            grad[0, e] = a_rr
            grad[1, e] = a_rt
            grad[2, e] = a_tr
            grad[3, e] = a_tt
            dfr = ir[e]
            dft = 0.5 * it[e]
            # derivatives with respect to the right (R) and left (L) node
            dsrr_R = a_rr * dfr + a_rt * dft
            dsrr_L = -a_rr * dfr + a_rt * dft
            dstt_R = a_tr * dfr + a_tt * dft
            dstt_L = -a_tr * dfr + a_tt * dft
            dA_R = dsrr_R * sb * sb + srr * sb
            dA_L = dsrr_L * sb * sb + srr * sb
            dB_R = dstt_R * ds * sb + stt * sb + 0.5 * stt * ds
            dB_L = dstt_L * ds * sb - stt * sb + 0.5 * stt * ds
            di[e] += dA_R + dB_R
            if e > 0:
                lo[e] += dA_L + dB_L
                up[e - 1] += -dA_R + dB_R
                di[e - 1] += -dA_L + dB_L
    # the load on the boundary node: F_ext(R) times the discrete boundary area a_N
    S = s[N - 1]
    a = s[N - 2]
    area = 0.25 * (3.0 * S * S + 2.0 * a * S - a * a)
    F, dF = _traction2(load, R0 * S)
    G[N - 1] += F * area
    if jac:
        di[N - 1] += dF * R0 * area + F * 0.5 * (3.0 * S + a)
        lo[N - 1] += F * 0.5 * (S - a)
    for k in range(N):
        if not math.isfinite(G[k]):
            ok = False
    return ok


@_jit
def _equilibrium(y, dX, Xb, K, load, R0, wk):
    """Solve the discrete force balance for the positions r_1..r_N of ``y`` (in place,
    warm start: the positions in ``y``), growth frozen. Newton with backtracking that
    keeps every stretch positive; near the solution, chord steps with the last Jacobian
    (:data:`CHORD_START`). Returns the number of iterations, or −1 (then the positions are
    NaN). Leaves the last Jacobian and the stress gradients in ``wk`` (rows 2–4, 13–16)."""
    N = dX.size
    r = y[3 * N:4 * N]
    s = wk[0, :N]
    G = wk[1, :N]
    lo = wk[2, :N]
    di = wk[3, :N]
    up = wk[4, :N]
    dx = wk[5, :N]
    cp = wk[6, :N]
    dp = wk[7, :N]
    st = wk[8, :N]
    grad = wk[13:17, :N]
    ir = wk[24, :N]
    it_ = wk[25, :N]
    _label_factors(y, dX, Xb, ir, it_)
    inv_R0 = 1.0 / R0
    for k in range(N):
        s[k] = r[k] * inv_R0
    it = 0
    converged = False
    fresh = True  # a new Jacobian this pass (else the last one: a chord step)
    last = math.inf
    while it < NEWTON_MAX_ITER:
        ok = _balance(s, ir, it_, K, load, R0, G, lo, di, up, grad, fresh)
        if not ok:
            break
        for k in range(N):
            G[k] = -G[k]
        if not _tridiag_solve(lo, di, up, G, dx, cp, dp, N):
            break
        step = 1.0
        dmax = 0.0
        for k in range(N):
            dmax = max(dmax, abs(dx[k]))
        if not math.isfinite(dmax):
            break
        admissible = False
        for _ in range(60):  # backtrack until the mesh does not fold
            good = True
            prev = 0.0
            for k in range(N):
                st[k] = s[k] + step * dx[k]
                if not st[k] > prev:
                    good = False
                prev = st[k]
            if good:
                admissible = True
                break
            step *= 0.5
        if not admissible:
            break
        for k in range(N):
            s[k] = st[k]
        it += 1
        d = step * dmax
        if d <= NEWTON_STEP_TOL * s[N - 1]:
            converged = True
            break
        # near the solution the Jacobian is kept while the steps contract tenfold
        fresh = not (d <= CHORD_START * s[N - 1]) if fresh else not (d <= 0.1 * last)
        last = d
    if not converged:
        for k in range(N):
            r[k] = math.nan
        return -1
    for k in range(N):
        r[k] = R0 * s[k]
    return it


@_jit
def _cell_rates(y, ir, it, K, tumour, theta, R0, wk):
    """Per cell: growth rates (γ, Γ_D,rr, Γ_D,θθ) into wk rows 9..11 from the state's
    positions, growth stretches (their :func:`_label_factors` ``ir``, ``it``) and
    cell-averaged nutrient; J_e into row 12."""
    N = ir.size
    g_r = y[0:N]
    g_t = y[N:2 * N]
    c = y[2 * N:3 * N]
    s = wk[0, :N]
    r = y[3 * N:4 * N]
    for k in range(N):
        s[k] = r[k] / R0
    R = r[N - 1]
    S = s[N - 1]
    for e in range(N):
        ds, sb, fr, ft = _cell_stretches(s, ir, it, e)
        srr, stt, _, _ = _stresses(fr, ft, K)
        J = _jacobian(fr, ft)
        p = _first_invariant(fr, ft) / 3.0 - _normal_stress_average(srr, stt)
        wk[9, e], wk[10, e], wk[11, e] = _rates(c[e], J, g_r[e] * g_t[e] * g_t[e], fr, ft,
                                                srr, stt, p, 1.0 / J, sb / S, R, tumour,
                                                theta)
        wk[12, e] = J


@_jit
def _rhs(y, dX, Xb, Vm, K, tumour, theta, load, R0, dy, wk, reuse):
    """Explicit right-hand side: growth of the stretches, dilution of c, and the
    velocity of the equilibrium (H ṙ = −∂G/∂g ġ). False if the velocity solve fails.

    ``reuse``: H and the stress gradients are the ones the last equilibrium solve left in
    ``wk`` (at a nearby state: in the loop the velocity only predicts the next stage's
    positions, which the stage's equilibrium solve then corrects)."""
    N = dX.size
    g_r = y[0:N]
    g_t = y[N:2 * N]
    c = y[2 * N:3 * N]
    ir = wk[24, :N]
    it = wk[25, :N]
    _label_factors(y, dX, Xb, ir, it)
    _cell_rates(y, ir, it, K, tumour, theta, R0, wk)
    gam = wk[9]
    for e in range(N):
        dy[e] = (gam[e] / 3.0 + wk[10, e]) * g_r[e]
        dy[N + e] = (gam[e] / 3.0 + wk[11, e]) * g_t[e]
    # dilution -gamma c of the cell-centred nutrient
    for e in range(N):
        dy[2 * N + e] = -gam[e] * c[e]
    # velocity: -dG/dg . gdot, then the tridiagonal solve with H = dG/ds
    s = wk[0, :N]
    G = wk[1, :N]
    lo = wk[2, :N]
    di = wk[3, :N]
    up = wk[4, :N]
    vel = wk[5, :N]
    cp = wk[6, :N]
    dp = wk[7, :N]
    rhs = wk[8, :N]
    grad = wk[13:17, :N]
    ok = True
    if not reuse:
        ok = _balance(s, ir, it, K, load, R0, G, lo, di, up, grad, True)
    for k in range(N):
        rhs[k] = 0.0
    for e in range(N):
        ds, sb, fr, ft = _cell_stretches(s, ir, it, e)
        a_rr = grad[0, e]
        a_rt = grad[1, e]
        a_tr = grad[2, e]
        a_tt = grad[3, e]
        # (ġ_r/g_r and ġ_θ/g_θ: the rates above)
        d_fr = -fr * (gam[e] / 3.0 + wk[10, e])
        d_ft = -ft * (gam[e] / 3.0 + wk[11, e])
        dA = (a_rr * d_fr + a_rt * d_ft) * sb * sb
        dB = (a_tr * d_fr + a_tt * d_ft) * ds * sb
        if e > 0:
            rhs[e - 1] -= -dA + dB
        rhs[e] -= dA + dB
    if ok:
        ok = _tridiag_solve(lo, di, up, rhs, vel, cp, dp, N)
    for k in range(N):
        dy[3 * N + k] = R0 * vel[k] if ok else math.nan
    return ok


@_jit
def _nutrient_stencil(y, dX, Xb, Vm, D, gamma_c, R0, lo, di, up):
    r"""Cell-centred finite-volume diffusion–uptake operator on the current mesh,
    :math:`(Ac)_e = \frac{D}{R_0^2 m_e}\bigl(k_{e+1}(c_{e+1} - c_e) - k_e(c_e - c_{e-1})
    \bigr) - \gamma_c c_e` with the masses :math:`m_e = J_g\bar X_e^2\Delta X_e`
    (mass is material: it moves with the cell) and the face conductances
    :math:`k = s_f^2\bar\rho/\Delta\bar s` (ρ = 1/J_e averaged over the two cells);
    at the boundary face the flux :math:`s_N^2\rho_{N-1}\partial_s c` with the gradient
    of the quadratic through the last two cell values and c(R) = 1 (second order).
    Returns the coefficient of the boundary value (the source of row N−1)."""
    N = dX.size
    g_r = y[0:N]
    g_t = y[N:2 * N]
    r = y[3 * N:4 * N]
    scale = D / (R0 * R0)
    prev_rho = 0.0
    prev_sb = 0.0
    prev_m = 0.0
    sr = 0.0
    sb = 0.0
    sb2 = 0.0
    rho = 0.0
    for e in range(N):
        sl = r[e - 1] / R0 if e > 0 else 0.0
        sr = r[e] / R0
        ds = sr - sl
        sb = 0.5 * (sl + sr)
        m_e = g_r[e] * g_t[e] * g_t[e] * Vm[e]
        rho = m_e / (sb * sb * ds)  # 1/J_e: mass over the current volume
        lo[e] = 0.0
        up[e] = 0.0
        if e > 0:  # the face at s_e between cells e - 1 and e
            k = sl * sl * 0.5 * (prev_rho + rho) / (sb - prev_sb)
            lo[e] = scale * k / m_e
            up[e - 1] = scale * k / prev_m
        sb2 = prev_sb
        prev_rho = rho
        prev_sb = sb
        prev_m = m_e
    for e in range(N):
        di[e] = -(lo[e] + up[e]) - gamma_c
    # boundary face: the gradient at s_N of the quadratic through the last two cell
    # values and c(R) = 1 (second order), coefficients a0 (of 1), a1 (c_{N-1}), a2
    d1 = sr - sb
    d2 = sr - sb2
    k_b = scale * sr * sr * rho / prev_m
    a0 = 1.0 / d1 + 1.0 / d2
    a1 = -d2 / (d1 * (d2 - d1))
    a2 = d1 / (d2 * (d2 - d1))
    di[N - 1] += k_b * a1
    lo[N - 1] += k_b * a2
    return k_b * a0


@_jit
def _nutrient_solve(y, dX, Xb, Vm, D, gamma_c, R0, theta_dt, wk):
    """(I − θΔt A) c = y[c] in place (A affine: the boundary value c(R) = 1)."""
    N = dX.size
    lo = wk[17, :N]
    di = wk[18, :N]
    up = wk[19, :N]
    x = wk[20, :N]
    cp = wk[21, :N]
    dp = wk[22, :N]
    rhs = wk[23, :N]
    src = _nutrient_stencil(y, dX, Xb, Vm, D, gamma_c, R0, lo, di, up)
    c0 = 2 * N
    for i in range(N):
        lo[i] = -theta_dt * lo[i]
        up[i] = -theta_dt * up[i]
        di[i] = 1.0 - theta_dt * di[i]
        rhs[i] = y[c0 + i]
    rhs[N - 1] += theta_dt * src
    if _tridiag_solve(lo, di, up, rhs, x, cp, dp, N):
        for i in range(N):
            y[c0 + i] = x[i]
    else:
        for i in range(N):
            y[c0 + i] = math.nan


@_jit
def _nutrient_apply(y, dX, Xb, Vm, D, gamma_c, R0, out, w, wk):
    """out[c] += w · A c (A affine, with the boundary source)."""
    N = dX.size
    lo = wk[17, :N]
    di = wk[18, :N]
    up = wk[19, :N]
    src = _nutrient_stencil(y, dX, Xb, Vm, D, gamma_c, R0, lo, di, up)
    c0 = 2 * N
    for i in range(N):
        v = di[i] * y[c0 + i]
        if i < N - 1:
            v += up[i] * y[c0 + i + 1]
        if i > 0:
            v += lo[i] * y[c0 + i - 1]
        if i == N - 1:
            v += src
        out[c0 + i] += w * v


@_jit
def _screen(y, dX, Xb, failed):
    """(code, node) of the first bad quantity; −1 if the state is admissible."""
    N = dX.size
    if failed:
        return CODE_FAILED, N
    for i in range(N):
        if not math.isfinite(y[2 * N + i]):
            return CODE_NOT_FINITE, i
    for e in range(2 * N):
        if not (y[e] > 0.0 and math.isfinite(y[e])):
            return CODE_GROWTH, e % N
    prev = 0.0
    for k in range(N):
        rk = y[3 * N + k]
        if not math.isfinite(rk):
            return CODE_NEWTON, k + 1
        if not rk > prev:
            return CODE_FOLD, k + 1
        prev = rk
    return -1, 0


@_jit
def _change(y_old, y_new, N, with_c):
    """max relative change of the growth stretches and the positions (and max |Δc|)."""
    m = 0.0
    for j in range(2 * N):
        m = _worse(m, abs(y_new[j] - y_old[j]) / abs(y_old[j]))
    for j in range(3 * N, 4 * N):
        m = _worse(m, abs(y_new[j] - y_old[j]) / abs(y_old[j]))
    if with_c:
        for j in range(2 * N, 3 * N):
            m = _worse(m, abs(y_new[j] - y_old[j]))
    return m


# ---------------------------------------------- the kernels of the one time loop
class Context(NamedTuple):
    """``ctx`` of the kernels (a named tuple: Numba reads it by field)."""

    dX: np.ndarray        #: label widths of the cells
    Xb: np.ndarray        #: label midpoints of the cells
    Vm: np.ndarray        #: reference volumes X̄²ΔX of the cells (over 4π R0³)
    tumour: tuple         #: the tumour parameters (growth.TUMOUR_FIELDS)
    theta: tuple          #: the growth law's parameters
    K: float              #: bulk modulus [μ]
    D: float              #: nutrient diffusivity [µm²/day]
    gamma_c: float        #: nutrient uptake [1/day]
    R0: float             #: radius of the stress-free initial sphere [µm]
    load: np.ndarray      #: record [slot, θ...] of the load in force (switch hook)
    wk: np.ndarray        #: work rows (_NW, N)
    meta: np.ndarray      #: [unused, switch solves, Newton iterations of each...]




@_jit_kernel
def _k_rhs(ctx, y, slot, load_theta, dy):
    ok = _rhs(_b(y), _b(ctx.dX), _b(ctx.Xb), _b(ctx.Vm), ctx.K, ctx.tumour, ctx.theta,
              _b(ctx.load), ctx.R0, _b(dy), _b(ctx.wk), True)
    return 0.0, ok


@_jit_kernel
def _k_implicit_solve(ctx, y, theta_dt):
    _nutrient_solve(_b(y), _b(ctx.dX), _b(ctx.Xb), _b(ctx.Vm), ctx.D, ctx.gamma_c, ctx.R0,
                    theta_dt, _b(ctx.wk))


@_jit_kernel
def _k_implicit_add(ctx, y_stage, w, out):
    _nutrient_apply(_b(y_stage), _b(ctx.dX), _b(ctx.Xb), _b(ctx.Vm), ctx.D, ctx.gamma_c,
                    ctx.R0, _b(out), w, _b(ctx.wk))


@_jit_kernel
def _k_constrain(ctx, y):
    """The algebraic conditions of a stage: c_N = 1 and the force balance (Newton)."""
    _equilibrium(_b(y), _b(ctx.dX), _b(ctx.Xb), ctx.K, _b(ctx.load), ctx.R0, _b(ctx.wk))


@_jit_kernel
def _k_breakdown(ctx, y, failed):
    return _screen(y, ctx.dX, ctx.Xb, failed)


@_jit_kernel
def _k_step_bound(ctx, y):
    """No stability bound of the explicit part (no advection; K adds no stiffness)."""
    return math.inf


@_jit_kernel
def _k_step_change(ctx, y_old, y_new):
    return _change(y_old, y_new, ctx.dX.size, False)


@_jit_kernel
def _k_step_error(ctx, y_a, y_b):
    return _change(y_a, y_b, ctx.dX.size, True)


@_jit_kernel
def _k_switch(ctx, y, slot, load_theta):
    """The instantaneous elastic response to the load (slot, θ): the equilibrium of
    the new load with growth and nutrient frozen. −1 if it converged."""
    load = ctx.load
    meta = ctx.meta
    load[0] = slot
    for j in range(1, load.size):
        load[j] = load_theta[j - 1] if j - 1 < load_theta.size else 0.0
    it = _equilibrium(_b(y), _b(ctx.dX), _b(ctx.Xb), ctx.K, _b(load), ctx.R0, _b(ctx.wk))
    j = int(meta[1])
    if 2 + j < meta.size:
        meta[2 + j] = it
    meta[1] += 1.0
    return -1 if it >= 0 else CODE_NEWTON


_k_no_step = _jit_kernel(no_own_step)
_KERNELS: dict = {}
#: rows of the work array: s, G, H (lo, di, up), step, Thomas (2), trial / rhs, the
#: cells' rates and J_e (9-12), stress gradients (13-16), the nutrient's solve (17-23),
#: the cells' label factors (24-25)
_NW = 26
#: switches whose Newton iterations are recorded per run
_MAX_SWITCHES = 256


def _law_kernels(law) -> LoopKernels:
    """The kernels with the growth law's rates bound (compiled per law; the on-disk cache
    is keyed on their sources; a run's loads are bound into the loop by
    :func:`.stepping.integrate`)."""
    key = (law.name, content_key(law.rates))
    if key not in _KERNELS:
        _KERNELS[key] = LoopKernels(
            rhs=_k_rhs, implicit_solve=_k_implicit_solve, implicit_add=_k_implicit_add,
            constrain=_k_constrain, breakdown=_k_breakdown, step_bound=_k_step_bound,
            step_change=_k_step_change, step_error=_k_step_error, switch=_k_switch,
            step=_k_no_step, compiled=True, key=("quasistatic",) + key,
            bindings=(("_rates", law.rates),))
    return _KERNELS[key]


def _load_record(load) -> tuple[np.ndarray, dict]:
    """The kernels' load record [slot, θ...] of a load object, and the bindings that
    compile its plug-in into a kernel when it is not a shipped one."""
    slot, table, extra = load_slots([load])
    rec = np.zeros(N_LOAD_SLOTS)
    rec[0] = slot[0]
    rec[1:1 + table.shape[1]] = table[0]
    return rec, dict(load_bindings(extra)[0])


class QuasiStaticCompressibleModel:
    """The compressible model with quasi-static mechanics on a material grid (see the
    module docstring). Same parameters, growth laws and saved fields as
    :class:`~.compressible.CompressibleModel`; the saved fields are interpolated to the
    uniform ξ grid ``xi``.

    The state ``y`` is ``[g_r, g_theta, c (N cells each), r_1..r_N (µm)]``.
    """

    name = "compressible"
    jumps = True  #: the switch hook changes the state: the loop saves both sides
    reference_kernels = False  #: compiled kernels only (plug-in loads compiled in)

    def __init__(self, parameters, N: int, options, law=None, theta=None,
                 grading: float | None = None):
        if parameters.K is None:
            raise ParameterError("the compressible model needs the bulk modulus 'K'")
        if options.scheme == "ros2":
            raise ParameterError(
                "option scheme='ros2' is the linearly implicit step of the damped scheme "
                "(mechanics='damped'); quasi-static mechanics has no stiff explicit terms: "
                "use 'imex2' (default) or 'euler'")
        if options.velocity != "discrete":
            raise ParameterError(
                f"option velocity={options.velocity!r} chooses the velocity solve of the "
                "damped scheme; quasi-static mechanics has none (use mechanics='damped')")
        for name, default in (("beta_tilde", None), ("centre", "symmetry"),
                              ("switch_response", "elastic")):
            if getattr(options, name) != default:
                raise ParameterError(
                    f"option {name}={getattr(options, name)!r} belongs to the paper's damped "
                    "scheme; quasi-static mechanics (the default) holds the force balance "
                    "exactly at every stage and responds elastically to every load: leave "
                    f"{name} unset or choose mechanics='damped'")
        self.law = growth_law(law if law is not None else "paper")
        self.law.require_model(self.name)
        self.theta = self.law.theta() if theta is None else np.asarray(theta, dtype=float)
        self.tumour = tumour_array(parameters)
        self.p = parameters
        self.N = N
        self.h = 1.0 / N
        self.xi = make_grid(N)  # the output grid
        u = np.linspace(0.0, 1.0, N + 1)
        X = 1.0 - (1.0 - u) ** (GRADING if grading is None else float(grading))
        self.X = X
        self.dX = np.diff(X)
        self.Xb = 0.5 * (X[1:] + X[:-1])
        self.Vm = self.Xb**2 * self.dX
        self.slices = {"g_r": slice(0, N), "g_theta": slice(N, 2 * N),
                       "c": slice(2 * N, 3 * N), "r": slice(3 * N, 4 * N)}
        self.c_slice = self.slices["c"]
        self.size = 4 * N
        self.R0 = None
        self.last_context = None

    # ------------------------------------------------------------------ state
    def initial_state(self, R0: float, load) -> np.ndarray:
        """Stress-free sphere of radius R0, F_g = I, c = 1; the loop's switch hook then
        applies the load at t = 0 (the pre-load). A load that would compress the tissue
        to J_e <= 0 is refused as in the damped model (its uniform pre-load)."""
        from .compressible import CompressibleModel

        CompressibleModel.preload_jacobian(self, float(R0), load)
        self.R0 = float(R0)
        y = np.ones(self.size)
        y[self.slices["r"]] = R0 * self.X[1:]
        return y

    def constrain(self, y: np.ndarray) -> None:
        """Nothing to impose before the loop (its switch hook solves the mechanics)."""

    def radius(self, y: np.ndarray) -> float:
        return float(y[-1])

    def max_time_step(self, y: np.ndarray) -> float:
        return math.inf

    def loop_kernels(self) -> LoopKernels:
        return _law_kernels(self.law)

    def kernel_context(self) -> tuple:
        if self.R0 is None:
            raise ParameterError("call initial_state(R0, load) before the time loop")
        ctx = Context(self.dX, self.Xb, self.Vm, tuple(self.tumour.tolist()),
                      tuple(self.theta.tolist()), float(self.p.K), float(self.p.D),
                      float(self.p.gamma_c), float(self.R0), np.zeros(N_LOAD_SLOTS),
                      np.zeros((_NW, self.N)), np.zeros(2 + _MAX_SWITCHES))
        self.last_context = ctx
        return ctx

    def describe_breakdown(self, y_bad, evaluation_failed: bool, index: int):
        if evaluation_failed:
            return _WHAT[CODE_FAILED], min(index, self.N)
        code, i = _screen(np.asarray(y_bad, dtype=float), self.dX, self.Xb, False)
        if code < 0:
            return "unknown failure", min(index, self.N)
        return _WHAT[code], min(i, self.N)

    def with_parameters(self, parameters, theta) -> QuasiStaticCompressibleModel:
        """This model (same N, options, growth law and material grid, shared) for the
        tumour ``parameters`` and growth-law parameters ``theta`` of another run, with no
        run state (R0, bound loads, kernel context): what ``__init__`` would build for
        them, without rebuilding the grid. The solvers' batch entry
        (:mod:`.batch`) runs its rows on it; keep it in step with ``__init__``."""
        import copy

        if parameters.K is None:
            raise ParameterError("the compressible model needs the bulk modulus 'K'")
        disc = copy.copy(self)
        disc.p, disc.tumour = parameters, tumour_array(parameters)
        disc.theta = np.asarray(theta, dtype=float)
        disc.R0, disc.last_context = None, None
        for name in ("_plugin", "_plugin_table"):  # set by bind_loads for one run
            disc.__dict__.pop(name, None)
        return disc

    # ------------------------------------------------------- equilibrium tools
    def _record(self, load) -> np.ndarray:
        """The load record of ``load`` for a direct call of the compiled functions."""
        return _load_record(load)[0]

    def _fn(self, func, load):
        """``func`` compiled with the growth law's rates and the plug-in of ``load`` bound
        (as in the kernels), or ``func`` itself for the paper's law and a shipped load."""
        bindings = _load_record(load)[1]
        if self.law.rates is not paper_rates:
            bindings["_rates"] = self.law.rates
        if not bindings:
            return func
        from ._jit import specialise

        return specialise(func, bindings)

    def _context_for(self, R0):
        if self.R0 is None:
            self.R0 = float(R0)
        return self.kernel_context()

    def equilibrate(self, y: np.ndarray, load) -> tuple[np.ndarray, int]:
        """The equilibrium of ``load`` for the growth state of ``y`` (a copy), and the
        Newton iterations (−1: not converged)."""
        y = np.array(y, dtype=float)
        wk = np.zeros((_NW, self.N))
        it = self._fn(_equilibrium, load)(y, self.dX, self.Xb, float(self.p.K),
                                          self._record(load), self.R0, wk)
        return y, int(it)

    def residual(self, y: np.ndarray, load, jac: bool = False):
        """The discrete force balance G(s) (nodes 1..N, μ) of state ``y`` under ``load``,
        and with ``jac`` its tridiagonal Jacobian as a dense matrix."""
        N = self.N
        rec = self._record(load)
        s = np.asarray(y[self.slices["r"]], dtype=float) / self.R0
        G, lo, di, up, ir, it = (np.zeros(N) for _ in range(6))
        _label_factors(np.asarray(y, dtype=float), self.dX, self.Xb, ir, it)
        self._fn(_balance, load)(s, ir, it, float(self.p.K), rec, self.R0, G, lo, di, up,
                                 np.zeros((4, N)), jac)
        if not jac:
            return G
        H = np.diag(di) + np.diag(lo[1:], -1) + np.diag(up[:-1], 1)
        return G, H

    def rhs(self, y: np.ndarray, load) -> tuple[np.ndarray, bool]:
        """Explicit right-hand side (growth, dilution, the equilibrium's velocity)."""
        rec = self._record(load)
        dy = np.zeros(self.size)
        wk = np.zeros((_NW, self.N))
        ok = self._fn(_rhs, load)(np.asarray(y, dtype=float), self.dX, self.Xb, self.Vm,
                                  float(self.p.K),
                  tuple(self.tumour.tolist()), tuple(self.theta.tolist()), rec,
                  self.R0, dy, wk, False)
        return dy, bool(ok)

    # ---------------------------------------------------------------- output
    def cell_fields(self, y: np.ndarray, load=None) -> dict[str, np.ndarray]:
        """Fields at the cell centres (with their ξ = r̄/R as ``xi``): one row of
        :meth:`cell_fields_batch`."""
        return {k: v[0] for k, v in self.cell_fields_batch([y]).items()}

    def cell_fields_batch(self, y_out) -> dict[str, np.ndarray]:
        """:meth:`cell_fields` of several states at once, shape (n_t, N) each: the
        pointwise formulas and the growth law run once on all of them."""
        s = self.slices
        N = self.N
        Y = np.asarray(y_out, dtype=float).reshape(-1, self.size)
        T = Y.shape[0]
        r = np.concatenate([np.zeros((T, 1)), Y[:, s["r"]]], axis=1)
        g_r, g_t, c = Y[:, s["g_r"]], Y[:, s["g_theta"]], Y[:, s["c"]]
        R = r[:, -1:]
        ds = np.diff(r, axis=1) / self.R0
        sb = 0.5 * (r[:, 1:] + r[:, :-1]) / self.R0
        fe_r = ds / (self.dX * g_r)
        fe_t = sb / (self.Xb * g_t)
        K = self.p.K
        s_rr = cm.sigma_rr_compressible(fe_r, fe_t, K)
        s_tt = cm.sigma_tt_compressible(fe_r, fe_t, K)
        J = cm.elastic_jacobian(fe_r, fe_t)
        sigma_N = cm.normal_stress_average(s_rr, s_tt)
        p = cm.first_invariant(fe_r, fe_t) / 3.0 - sigma_N
        xi_c = sb * self.R0 / R
        J_g = g_r * g_t * g_t
        rates = self.law.rates(c.ravel(), J.ravel(), J_g.ravel(), fe_r.ravel(),
                               fe_t.ravel(), s_rr.ravel(), s_tt.ravel(), p.ravel(),
                               (1.0 / J).ravel(), xi_c.ravel(), np.repeat(R[:, 0], N),
                               self.tumour, self.theta)
        gamma = np.broadcast_to(np.asarray(rates[0], dtype=float),
                                (T * N,)).reshape(T, N).copy()
        return {"xi": xi_c, "fe_r": fe_r, "fe_theta": fe_t, "J_e": J, "rho": 1.0 / J,
                "sigma_rr": s_rr, "sigma_tt": s_tt, "sigma_N": sigma_N, "p": p,
                "gamma": gamma, "W": cm.strain_energy_compressible(fe_r, fe_t, K),
                "g_r": g_r.copy(), "g_theta": g_t.copy(), "J_g": J_g}

    def output_fields(self, y: np.ndarray, load) -> dict[str, np.ndarray]:
        """The saved fields on the uniform ξ grid: one row of :meth:`output_fields_batch`."""
        return {k: v[0] for k, v in self.output_fields_batch([y], [load]).items()}

    def output_fields_batch(self, y_out, load_out) -> dict[str, np.ndarray]:
        """The saved fields of all saved states on the uniform ξ grid, shape (n_t, N+1):
        cell values interpolated linearly in ξ (even extension at the centre, linear
        extrapolation to ξ = 1; c to its boundary value 1), the nodal velocity v at its
        nodes' ξ (the equilibrium's velocity, solved per saved state)."""
        cf = self.cell_fields_batch(y_out)
        XC = cf.pop("xi")
        xi = self.xi
        T = XC.shape[0]
        out = {name: np.empty((T, xi.size)) for name in list(cf) + ["c", "v"]}
        for j, (y, ld) in enumerate(zip(y_out, load_out, strict=True)):
            y = np.asarray(y, dtype=float)
            xc = XC[j]
            ext = np.concatenate([[-xc[0]], xc, [1.0]])
            w_end = (1.0 - xc[-1]) / (xc[-1] - xc[-2])
            for name, val in cf.items():
                v = val[j]
                out[name][j] = np.interp(xi, ext, np.concatenate(
                    [[v[0]], v, [v[-1] + (v[-1] - v[-2]) * w_end]]))
            c = y[self.c_slice]
            out["c"][j] = np.interp(xi, ext, np.concatenate([[c[0]], c, [1.0]]))
            r = np.concatenate([[0.0], y[self.slices["r"]]])
            dy, ok = self.rhs(y, ld)
            vel = np.concatenate([[0.0], dy[self.slices["r"]]]) if ok else \
                np.full(r.size, np.nan)
            out["v"][j] = np.interp(xi, r / r[-1], vel)
        return out

    def discrete_energy_parts(self, y: np.ndarray) -> tuple[float, float]:
        """(E_w, E_c) [μ·µm³] of the material grid: Σ_e W J_g dV_ref and Σ_e ½kc² J_g
        dV_ref (the chemical energy of a cell: its mass J_g dV_ref times ½kc²)."""
        cf = self.cell_fields(y)
        c = y[self.c_slice]
        vol = 4.0 * math.pi * self.R0**3 * cf["J_g"] * self.Vm
        return float(np.sum(cf["W"] * vol)), float(np.sum(0.5 * self.p.k * c * c * vol))

    def discrete_energy(self, y: np.ndarray) -> float:
        """E = E_w + E_c of :meth:`discrete_energy_parts`."""
        return sum(self.discrete_energy_parts(y))

    def semi_discrete_rate(self, y: np.ndarray, load) -> np.ndarray:
        """dy/dt of the semi-discretisation: the explicit part (with the equilibrium's
        velocity) plus the implicit nutrient operator."""
        dy, _ = self.rhs(y, load)
        _nutrient_apply(np.asarray(y, dtype=float), self.dX, self.Xb, self.Vm,
                        float(self.p.D), float(self.p.gamma_c), self.R0, dy, 1.0,
                        np.zeros((_NW, self.N)))
        return dy

    def output_diagnostics(self, y: np.ndarray, load) -> dict[str, float]:
        """The energy budget (:func:`spheroid.radial.solvers.energy.energy_budget`: dE/dt of this
        grid's discrete energy along the semi-discrete rate; the terms of the identity
        from the saved fields on the ξ grid, so the residual measures the discretisation
        and interpolation error) and the force-balance errors of the discrete
        equilibrium: ``force_residual`` = max over
        the interior nodes of |G_i|/(s_i² Δs)·S ≈ R|∇·σ| [μ], ``traction_error`` =
        |G_N|/a_N = |σ_rr(R) + F_ext| in the discrete sense [μ]."""
        from .energy import energy_budget

        out = energy_budget(self, y, load)
        # E of the discrete energy whose rate dE_dt is (not the saved fields' quadrature)
        out["E_w"], out["E_c"] = self.discrete_energy_parts(y)
        out["E"] = out["E_w"] + out["E_c"]
        G = self.residual(y, load)
        s = np.concatenate([[0.0], y[self.slices["r"]] / self.R0])
        ds = 0.5 * (s[2:] - s[:-2])
        S = s[-1]
        force = float(np.max(np.abs(G[:-1]) / (s[1:-1] ** 2 * ds))) * S
        a = s[-2]
        area = 0.25 * (3.0 * S * S + 2.0 * a * S - a * a)
        out["force_residual"] = force
        out["traction_error"] = float(abs(G[-1]) / area)
        return out

    def switch_records(self, res, ctx) -> list[dict]:
        """Per load switch at t > 0 (the two saved rows at its time): ``t``,
        ``R_minus``, ``R_plus``, ``newton_iterations`` and the energy bookkeeping
        ``dE``, ``W_load``, ``D_jump`` (:meth:`jump_energy`)."""
        meta = ctx.meta
        recs = []
        t = res.t_out
        j_switch = 1  # solve 0 is the one at t = 0
        for j in range(1, len(t)):
            if t[j] == t[j - 1] and j < len(res.y_out):
                y_m, y_p = res.y_out[j - 1], res.y_out[j]
                rec = {"t": float(t[j]), "R_minus": float(y_m[-1]), "R_plus": float(y_p[-1]),
                       "newton_iterations": int(meta[2 + j_switch])
                       if 2 + j_switch < meta.size else -1}
                rec.update(self.jump_energy(y_m, y_p, res.load_out[j]))
                recs.append(rec)
                j_switch += 1
        return recs

    def jump_energy(self, y_minus, y_plus, load_plus) -> dict[str, float]:
        r"""``dE`` = E⁺ − E⁻ (discrete elastic energy; the chemical energy does not
        change: c and the masses are frozen), ``W_load`` =
        :math:`-\int_{R^-}^{R^+}F_{ext}^+ 4\pi s^2 ds`, ``D_jump`` = W_load − dE."""
        from scipy.integrate import quad

        dE = self.elastic_energy(y_plus) - self.elastic_energy(y_minus)
        Rm, Rp = float(y_minus[-1]), float(y_plus[-1])
        W, _ = quad(lambda s: -load_plus.traction(s) * 4.0 * math.pi * s * s, Rm, Rp,
                    epsabs=0.0, epsrel=1e-12)
        return {"dE": dE, "W_load": W, "D_jump": W - dE}

    def elastic_energy(self, y: np.ndarray) -> float:
        """E_w = Σ W J_g dV_ref [μ·µm³] of the discrete energy."""
        return self.discrete_energy_parts(y)[0]


def equilibrium_residual(model, y, load):
    """Convenience: :meth:`QuasiStaticCompressibleModel.residual`."""
    return model.residual(y, load)


def mechanics_jacobian(model, y, load, eps: float = 1e-7) -> np.ndarray:
    r"""Jacobian of the reduced growth dynamics d(g_r, g_θ)/dt with respect to the growth
    stretches at state ``y`` (nutrient frozen), the mechanics re-solved for every
    perturbation: the spectrum that sets the step [1/day]. Central differences."""
    N = model.N
    m = 2 * N
    Jm = np.empty((m, m))
    for j in range(m):
        cols = []
        for sgn in (1.0, -1.0):
            yp = np.array(y, dtype=float)
            d = eps * max(1.0, abs(yp[j]))
            yp[j] += sgn * d
            yp, it = model.equilibrate(yp, load)
            if it < 0:
                raise RuntimeError("equilibrium did not converge")
            dy, ok = model.rhs(yp, load)
            cols.append(dy[:m])
        Jm[:, j] = (cols[0] - cols[1]) / (2.0 * d)
    return Jm
