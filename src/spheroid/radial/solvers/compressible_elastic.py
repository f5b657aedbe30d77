r"""Instantaneous elastic response of the compressible model at a load switch.

The model is quasi-static: the force balance :math:`\nabla\cdot\sigma = 0` with
:math:`\sigma_{rr}(R) = -F_{ext}(R)` holds at every instant. When the load changes at a
time T (a gel removed, a pressure applied) the tissue therefore jumps at once to the
elastic equilibrium of the new load, with the growth tensor frozen: every material point
keeps its growth stretches :math:`g_r, g_\theta` and its nutrient c, the elastic
stretches change and R moves. :func:`elastic_equilibrium` computes that jump. The one
time loop (:func:`.stepping.integrate`) pauses at every switch and applies it
(:meth:`.compressible.CompressibleModel.switch_response`).

**The jump.** Let :math:`\psi(\xi)` be the *old* rescaled position of the material that
sits at the new rescaled position ξ after the jump (ψ(0) = 0, ψ(1) = 1, the boundary
stays the boundary) and R⁺ the new radius. The increment of the deformation from the old
to the new configuration is :math:`\mathrm{diag}(dr^+/dr,\ r^+/r)` with
:math:`r^+ = \xi R^+`, :math:`r = \psi R^-`, so with :math:`F_g` frozen

.. math::

   f_{er}^+(\xi) = f_{er}^-(\psi)\,\frac{R^+}{R^-\,\psi'(\xi)}, \qquad
   f_{e\theta}^+(\xi) = f_{e\theta}^-(\psi)\,\frac{\xi R^+}{\psi R^-}, \qquad
   (g_r, g_\theta, c)^+(\xi) = (g_r, g_\theta, c)^-(\psi),

and at the centre both stretch ratios are :math:`R^+/(R^-\psi'(0))`. The old fields are
evaluated at ψ by cubic splines (even about ξ = 0; interpolation error O(h⁴)). The
unknowns :math:`\psi_1, \dots, \psi_{N-1}, R^+` on the model's uniform grid solve the
model's *own discrete* force balance,
:meth:`~spheroid.radial.solvers.compressible.CompressibleModel.force_residual` = 0 at
i = 1..N−1, and the traction condition :math:`\sigma_{rr,N} + F_{ext}(R^+) = 0`, by
Newton's method (Jacobian by finite differences in five column groups, the residual of
row i depending on ψ_{i−2..i+2} and R⁺ only; backtracking on the residual norm). ψ' is
the grid's second-order difference (:func:`.grid.d_xi`; at ξ = 0,
:math:`(8\psi_1 - \psi_2)/(6h)`, exact for odd cubics). Because the post-jump state
satisfies the discrete balance to the Newton tolerance, the damped velocity equation has
nothing left to relax: the jump is exact up to the O(h²) spatial error of the scheme and
the R(t) error after a switch is that of the time integrator (no 1/β̃ lag).

**Energy across a jump.** With F_g frozen the new state is a stationary point (a
minimum for this convex neo-Hookean energy) of :math:`E_w + \Pi`, where
:math:`\Pi(R) = \int_{R_{ref}}^{R} F_{ext}(s)\,4\pi s^2\,ds` is the potential of the new
load; hence the work of the new load during the jump,
:math:`W_{load} = -\int_{R^-}^{R^+} F_{ext}^+(s)\,4\pi s^2\,ds`, bounds the change of
the total energy: :math:`E^+ - E^- = W_{load} - D_{jump}` with :math:`D_{jump} \ge 0`
the energy the instantaneous (physically: fast viscous) relaxation dissipates.
:func:`jump_energy` returns these three numbers; they are stored per switch in
``Solution.stats["switches"]``.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import quad
from scipy.interpolate import CubicSpline

from ...core.errors import SolverError
from .grid import d_xi, solve_band_plus_column

__all__ = ["elastic_equilibrium", "jump_energy"]

_FIELDS = ("fe_r", "fe_theta", "c", "g_r", "g_theta")


def _splines(model, y):
    s = model.slices
    return {nm: CubicSpline(model.xi, y[s[nm]], bc_type=((1, 0.0), "not-a-knot"))
            for nm in _FIELDS}


def _mapped_state(model, y_old, sp, psi_in, R_new):
    """State on the uniform grid for the inverse map ψ (interior values) and R⁺."""
    N, h, xi = model.N, model.h, model.xi
    R_old = float(y_old[-1])
    psi = np.empty(N + 1)
    psi[0] = 0.0
    psi[1:N] = psi_in
    psi[N] = 1.0
    dpsi = d_xi(psi, h)
    dpsi[0] = (8.0 * psi[1] - psi[2]) / (6.0 * h)
    scale = R_new / R_old
    lam_r = scale / dpsi
    lam_t = np.empty(N + 1)
    lam_t[1:] = scale * xi[1:] / psi[1:]
    lam_t[0] = lam_r[0]
    s = model.slices
    y = np.empty_like(y_old)
    y[s["fe_r"]] = sp["fe_r"](psi) * lam_r
    y[s["fe_theta"]] = sp["fe_theta"](psi) * lam_t
    for nm in ("c", "g_r", "g_theta"):
        y[s[nm]] = sp[nm](psi)
    y[-1] = R_new
    model.constrain(y)
    return y


def _residual(model, y, load):
    s = model.slices
    fe_r, fe_t = y[s["fe_r"]], y[s["fe_theta"]]
    N = model.N
    out = np.empty(N)
    with np.errstate(all="ignore"):
        out[:N - 1] = model.force_residual(fe_r, fe_t)[1:N]
        s_rr, _ = model.stresses(fe_r[-1:], fe_t[-1:])
        out[N - 1] = s_rr[0] + load.traction(float(y[-1]))
    return out


def elastic_equilibrium(model, y, load, *, tol: float | None = None, max_iter: int = 40):
    r"""The instantaneous elastic response of state ``y`` to ``load``, growth frozen.

    Parameters
    ----------
    model : CompressibleModel
        The semi-discretisation (grid, stresses, discrete force residual).
    y : ndarray
        State before the jump (flat vector of the model).
    load : Free, Pressure or Gel
        The load after the jump (resolved: a gel has its ``R_ref``).
    tol : float, optional
        Newton stops when max |residual| ≤ tol [μ] (force balance and traction);
        default 1e-12·N·(1 + K), a few hundred times the round-off of the residual
        (whose central difference divides by h).
    max_iter : int
        Newton iteration budget.

    Returns
    -------
    y_new : ndarray
        The state after the jump on the same grid; R = ``y_new[-1]`` [µm].
    info : dict
        ``iterations``, ``residual`` (max |force residual|, |traction error|) [μ].

    Raises
    ------
    SolverError
        When Newton does not converge or the map folds (ψ not increasing, a stretch ≤ 0).
    """
    N = model.N
    if tol is None:
        tol = 1e-12 * N * (1.0 + model.p.K)
    sp = _splines(model, y)
    R_old = float(y[-1])
    u = np.concatenate([model.xi[1:N].copy(), [R_old]])
    scale_u = np.concatenate([np.ones(N - 1), [R_old]])

    def F(u):
        return _residual(model, _mapped_state(model, y, sp, u[:N - 1], u[N - 1]), load)

    r = F(u)
    norm = float(np.max(np.abs(r)))
    it = 0
    while norm > tol:
        if it >= max_iter:
            raise SolverError(
                f"the elastic response to the load switch did not converge in {max_iter} "
                f"Newton iterations (force residual {norm:.3g} mu, R = {R_old:.6g} um, "
                f"N = {N}); the load change may exceed what the tissue can bear")
        J = _fd_jacobian(F, u, r, scale_u, N)
        du = _solve_jacobian(J, -r)
        if du is None or not np.all(np.isfinite(du)):
            raise SolverError("singular Jacobian in the elastic response to the load "
                              f"switch (R = {R_old:.6g} um, N = {N})")
        step = 1.0
        while True:
            u_try = u + step * du
            psi = np.concatenate([[0.0], u_try[:N - 1], [1.0]])
            ok = np.all(np.diff(psi) > 0.0) and u_try[-1] > 0.0
            if ok:
                r_try = F(u_try)
                n_try = float(np.max(np.abs(r_try)))
                if np.isfinite(n_try) and n_try < norm * (1.0 - 1e-4 * step) + 1e-14:
                    break
            step *= 0.5
            if step < 1e-6:
                raise SolverError(
                    f"the elastic response to the load switch stalled (force residual "
                    f"{norm:.3g} mu, R = {R_old:.6g} um, N = {N}): no elastic equilibrium "
                    "of the new load near the current state")
        u, r, norm = u_try, r_try, n_try
        it += 1
    y_new = _mapped_state(model, y, sp, u[:N - 1], u[N - 1])
    bad = model.check(y_new)
    if bad is not None:
        raise SolverError(f"the elastic response to the load switch is not admissible: "
                          f"{bad[0]} at grid index {bad[1]}")
    return y_new, {"iterations": it, "residual": norm}


def _solve_jacobian(J, rhs):
    """Solve J x = rhs for J pentadiagonal plus a full last column (banded solve and
    Sherman–Morrison, :func:`.grid.solve_band_plus_column`)."""
    n = J.shape[0]
    ab = np.zeros((5, n))
    for d in range(-2, 3):
        diag = np.diagonal(J, d)
        if d >= 0:
            ab[2 - d, d:] = diag
        else:
            ab[2 - d, :n + d] = diag
    col = J[:, -1].copy()
    col[max(0, n - 3):] = 0.0  # the band part of the last column is in ab
    return solve_band_plus_column(ab, col, rhs)


def _fd_jacobian(F, u, r, scale_u, N):
    """Jacobian of F at u by forward differences, columns ψ_k grouped by k mod 5 (row i
    of F depends on ψ_{i-2..i+2} and R⁺ only) and the R⁺ column alone."""
    n = u.size
    J = np.zeros((n, n))
    eps = 1e-7 * scale_u
    rows = np.arange(n)
    for g in range(5):
        cols = np.arange(g, N - 1, 5)
        if cols.size == 0:
            continue
        du = np.zeros(n)
        du[cols] = eps[cols]
        d = (F(u + du) - r)
        # row i belongs to the column of its group within distance 2
        owner = cols[np.clip(np.searchsorted(cols, rows - 2), 0, cols.size - 1)]
        near = np.abs(owner - rows) <= 2
        J[rows[near], owner[near]] = d[near] / eps[owner[near]]
    du = np.zeros(n)
    du[-1] = eps[-1]
    J[:, -1] = (F(u + du) - r) / eps[-1]
    return J


def jump_energy(model, y_minus, y_plus, load_plus) -> dict[str, float]:
    r"""Energy bookkeeping of a jump: ``dE`` = E⁺ − E⁻, ``W_load`` = work of the new load
    :math:`-\int_{R^-}^{R^+}F_{ext}^+(s)4\pi s^2 ds`, ``D_jump`` = W_load − dE (≥ 0), in
    μ·µm³ (E = E_w + E_c of :mod:`spheroid.radial.solvers.energy`)."""
    from .energy import total_energy

    E_m = total_energy(model, y_minus)
    E_p = total_energy(model, y_plus)
    Rm, Rp = float(y_minus[-1]), float(y_plus[-1])
    W, _ = quad(lambda s: -load_plus.traction(s) * 4.0 * math.pi * s * s, Rm, Rp,
                epsabs=0.0, epsrel=1e-12)
    return {"dE": E_p - E_m, "W_load": W, "D_jump": W - (E_p - E_m)}
