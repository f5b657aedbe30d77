r"""Equilibria of the compressible spheroid with β = 0, and the pressure threshold.

At an equilibrium of the compressible model with β = 0 the growth rate vanishes
everywhere (γ ≡ 0); then :math:`\nabla\mathbf v = 0`, v ≡ 0, and the fields are steady.
With the radial stretch ratio :math:`s = f_{er}/f_{e\theta}` (s = 1: isotropic), i.e.
:math:`f_{er} = J_e^{1/3}s^{2/3}`, :math:`f_{e\theta} = J_e^{1/3}s^{-1/3}`, the equations
on 0 ≤ r ≤ R are

.. math::

   \frac{d\sigma_{rr}}{dr} &= -\frac{2}{r}(\sigma_{rr} - \sigma_{\theta\theta}),
   \qquad \sigma_{rr}(R) = -F_{ext}(R)
   &&\text{(force balance)}\\
   \frac{1}{r^2}\frac{d}{dr}\Bigl(r^2\rho\frac{dc}{dr}\Bigr) &= \frac{\gamma_c}{D}\rho c,
   \qquad c(R) = 1,\ c'(0) = 0,\ \rho = 1/J_e
   &&\text{(quasi-steady nutrient)}\\
   \gamma = 0 \iff K(J_e^2 - 1) &= \bigl(\bar I_1(s) - 3\bigr) - k c^2,
   \qquad \bar I_1(s) = J_e^{-2/3}I_1 = s^{4/3} + 2s^{-2/3}
   &&\text{(zero growth)}

and :math:`f_{er} = f_{e\theta}` at r = 0. The third line is
:func:`spheroid.model.constitutive.growth_rate_compressible` = 0 multiplied by :math:`J_e/(\eta
c)` (:math:`W = \tfrac12(\bar I_1 - 3) + \tfrac12K(J_e - 1)^2`); it gives :math:`J_e` in
closed form, :func:`zero_growth_jacobian`. Unlike the incompressible case the nutrient
is *not* the sinh profile of :func:`~spheroid.model.constitutive.steady_nutrient`: the
density :math:`\rho = 1/J_e` weights the diffusion (as in the time solver).

**Shooting (outwards).** The state :math:`y = (\sigma_{rr}, c, m = \rho c'/r)` is
marched from the centre on :math:`r_j = jR/N` by Heun's method (explicit trapezoid,
second order; the first two intervals from the centre series, where the equations are
singular). At each stage the algebraic part — :math:`\sigma_{rr}(s; c) = \sigma_{rr}`
with :math:`J_e = J_e(s, c)` from zero growth — is solved for s by a safeguarded Newton
iteration on log s, using :func:`~spheroid.model.constitutive.sigma_rr_compressible` and
:func:`~spheroid.model.constitutive.sigma_tt_compressible`. At the centre s = 1 and
:math:`J_e(0) = \sqrt{1 - k c_0^2/K}`, :math:`\sigma_{rr}(0) = K(J_e(0) - 1)`. For a
trial R, the centre value :math:`c_0` is found by bisection so that c(R) = 1; the shot
gives the *load the tissue balances with zero growth*, :math:`P_{eq}(R) = -\sigma_{rr}(R)`.
The equilibrium radius solves :math:`P_{eq}(R) = F_{ext}(R)`: residual
:math:`P_{eq}(R) - F_{ext}(R) > 0` means the tissue at radius R would still grow.

**Threshold.** :math:`P_{eq}(R)` decreases with R (checked numerically,
:func:`pressure_threshold_numerical`); its supremum is the limit R → 0. For k < K the
limit state is uniform and isotropic (c ≡ 1, s = 1, :math:`J_e^2 = 1 - k/K`):

.. math::

   P^*(k, K) = K\Bigl(1 - \sqrt{1 - k/K}\Bigr)
   = \frac{k}{2} + \frac{k^2}{8K} + O(K^{-2}) \quad (k < K),

independent of γ_c, D and η, above k/2 and → k/2 (the incompressible threshold) as
K → ∞. For k ≥ K zero growth at c = 1 would need :math:`J_e^2 = 1 - k/K \le 0`: the
small equilibria have a crushed centre (:math:`c(0)^2 \to K/k`, :math:`J_e(0) \to 0`)
and :math:`P_{eq} \to K`, the largest hydrostatic pressure the neo-Hookean bulk term
:math:`K(J_e - 1) > -K` can bear; so :math:`P^* = K` (the formula's value at k = K).
A constant pressure below :math:`P^*` has one equilibrium, one at or above it none (the
tumour shrinks to zero). (For k > K the time-dependent model collapses, J_e → 0 at the
rim, before reaching these equilibria: see docs/equilibrium.md.)
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit as _njit

from ..model import constitutive as cm
from .solvers.fast import _jit_formula

__all__ = ["zero_growth_jacobian", "threshold_closed_form", "CompressibleShot",
           "shoot_compressible", "family_pressure", "pressure_threshold_numerical"]

# the stresses of constitutive.py, compiled (physics written once)
_sigma_rr = _jit_formula(cm.sigma_rr_compressible)
_sigma_tt = _jit_formula(cm.sigma_tt_compressible)

#: march status codes
_OK, _NO_JE, _FOLD = 0, 1, 2


def zero_growth_jacobian(s, c, k, K):
    r""":math:`J_e` on the zero-growth manifold, :math:`J_e = \sqrt{1 + (\bar I_1(s) - 3 -
    kc^2)/K}` with :math:`\bar I_1 = s^{4/3} + 2s^{-2/3}` (NaN where no J_e > 0 exists).

    From :func:`spheroid.model.constitutive.growth_rate_compressible` = 0 (β = 0 equilibria).
    """
    s = np.asarray(s, dtype=float)
    I = s ** (4.0 / 3.0) + 2.0 * s ** (-2.0 / 3.0)
    rad = 1.0 + (I - 3.0 - k * np.asarray(c) ** 2) / K
    return np.where(rad > 0.0, np.sqrt(np.where(rad > 0.0, rad, 1.0)), np.nan)


def threshold_closed_form(k: float, K: float) -> float:
    r"""Pressure threshold :math:`P^* = K(1 - \sqrt{\max(0, 1 - k/K)})` [μ].

    k < K: the load balanced by the uniform zero-growth state of a vanishing tumour;
    k ≥ K: K, the limit of equilibria with a crushed centre (module docstring).
    """
    if k >= K:
        return float(K)
    # K (1 - sqrt(1 - k/K)) = k / (1 + sqrt(1 - k/K)) without cancellation
    return k / (1.0 + math.sqrt(1.0 - k / K))


@_njit(cache=True)
def _stretches(u, c, k, K):
    """(fe_r, fe_theta, J_e) at log-ratio u = ln s on the zero-growth manifold; J<=0: none."""
    s13 = math.exp(u / 3.0)
    I = s13 ** 4 + 2.0 / (s13 * s13)
    rad = 1.0 + (I - 3.0 - k * c * c) / K
    if rad <= 0.0:
        return math.nan, math.nan, -1.0
    J = math.sqrt(rad)
    J13 = J ** (1.0 / 3.0)
    return J13 * s13 * s13, J13 / s13, J


@_njit(cache=True)
def _sigma_on_manifold(u, c, k, K):
    a, b, J = _stretches(u, c, k, K)
    if J <= 0.0:
        return math.nan
    return _sigma_rr(a, b, K)


@_njit(cache=True)
def _solve_u(S, c, k, K, u0):
    """ln s with sigma_rr(s; c) = S near u0 (Newton, FD slope, backtracking).

    Returns (u, code): code 0 ok, 1 no J_e > 0 near u0, 2 no root (S below the fold).
    The stresses carry a rounding error ~K eps (from K(J_e - 1)); the tolerance says so.
    """
    tol = 1e-13 * (1.0 + abs(S)) + 1e-14 * K
    u = u0
    f = _sigma_on_manifold(u, c, k, K) - S
    if not math.isfinite(f):
        return u, _NO_JE
    for _ in range(80):
        if abs(f) <= tol:
            return u, _OK
        d = 1e-5
        fp = _sigma_on_manifold(u + d, c, k, K)
        fm = _sigma_on_manifold(u - d, c, k, K)
        if not (math.isfinite(fp) and math.isfinite(fm)):
            return u, _NO_JE
        slope = (fp - fm) / (2.0 * d)
        if slope <= 0.0:
            # on (or beyond) the fold: sigma_rr has its minimum in s here
            return u, _FOLD
        step = -f / slope
        if step > 0.5:
            step = 0.5
        elif step < -0.5:
            step = -0.5
        lam = 1.0
        fn = f
        improved = False
        for _ in range(30):
            fn = _sigma_on_manifold(u + lam * step, c, k, K) - S
            if math.isfinite(fn) and abs(fn) < abs(f):
                improved = True
                break
            lam *= 0.5
        if not improved:
            return u, (_OK if abs(f) <= 100.0 * tol else _FOLD)
        u += lam * step
        f = fn
    return u, (_OK if abs(f) <= 100.0 * tol else _FOLD)


@_njit(cache=True)
def _rhs(r, S, c, m, u, k, K, gc_over_D):
    """(dS/dr, dc/dr, dm/dr, u, code) at radius r > 0 for state (S, c, m = ρc'/r)."""
    u, code = _solve_u(S, c, k, K, u)
    if code != _OK:
        return 0.0, 0.0, 0.0, u, code
    a, b, J = _stretches(u, c, k, K)
    rho = 1.0 / J
    dS = -2.0 * (_sigma_rr(a, b, K) - _sigma_tt(a, b, K)) / r
    dc = r * m / rho
    dm = (gc_over_D * rho * c - 3.0 * m) / r
    return dS, dc, dm, u, _OK


_N_SERIES = 2  # nodes set from the centre series (Heun is unstable for -3h/r < -2)


@_njit(cache=True)
def _march(R, N, c0, k, K, gc_over_D, S, C, M, U):
    """Heun march r_j = jR/N from the centre; fills S, C, M (= ρc'/r), U (= ln s);
    returns (code, j_break)."""
    h = R / N
    J0sq = 1.0 - k * c0 * c0 / K
    if J0sq <= 0.0:
        return _NO_JE, 0
    J0 = math.sqrt(J0sq)
    # centre series (the ODEs are singular at r = 0), to O(r^4):
    # c = c0 (1 + a r^2/6), m = a rho0 c0/3 (a = gamma_c/D), ln s = u2 r^2,
    # S = S0 + S2 r^2; the force balance gives S2 = -2 u2/J0 (sigma_rr - sigma_tt =
    # 2 u/J0 + O(u^2) at s = e^u) and sigma_rr(s; c) = S gives S2 = s_u u2 + s_c c2.
    S0 = -k * c0 * c0 / (1.0 + J0)  # = K (J0 - 1) without cancellation
    d = 1e-5
    s_u = (_sigma_on_manifold(d, c0, k, K) - _sigma_on_manifold(-d, c0, k, K)) / (2.0 * d)
    dc = 1e-6 * c0
    s_c = (_sigma_on_manifold(0.0, c0 + dc, k, K)
           - _sigma_on_manifold(0.0, c0 - dc, k, K)) / (2.0 * dc)
    if not (math.isfinite(s_u) and math.isfinite(s_c)):
        return _NO_JE, 0
    c2 = gc_over_D * c0 / 6.0
    u2 = -s_c * c2 / (s_u + 2.0 / J0)
    n0 = min(_N_SERIES, N)
    for j in range(n0 + 1):
        r2 = (j * h) ** 2
        S[j] = S0 - 2.0 * u2 / J0 * r2
        C[j] = c0 + c2 * r2
        M[j] = gc_over_D * c0 / J0 / 3.0
        U[j] = u2 * r2
    for j in range(n0, N):
        r = j * h
        d1S, d1c, d1m, u1, code = _rhs(r, S[j], C[j], M[j], U[j], k, K, gc_over_D)
        if code != _OK:
            return code, j
        U[j] = u1
        Sp = S[j] + h * d1S
        Cp = C[j] + h * d1c
        Mp = M[j] + h * d1m
        d2S, d2c, d2m, u2_, code = _rhs(r + h, Sp, Cp, Mp, u1, k, K, gc_over_D)
        if code != _OK:
            return code, j + 1
        S[j + 1] = S[j] + 0.5 * h * (d1S + d2S)
        C[j + 1] = C[j] + 0.5 * h * (d1c + d2c)
        M[j + 1] = M[j] + 0.5 * h * (d1m + d2m)
        U[j + 1] = u2_
    # the algebraic part at every node consistent with the final S, C
    for j in range(N + 1):
        u, code = _solve_u(S[j], C[j], k, K, U[j])
        if code != _OK:
            return code, j
        U[j] = u
    return _OK, -1


class CompressibleShot:
    """One outward shot at a trial radius R with the centre nutrient c0.

    Attributes: ``R`` [µm], ``c0``, ``code`` (0 ok, 1 no J_e > 0, 2 fold), ``j_break``,
    node arrays ``r`` [µm], ``sigma_rr`` [μ], ``c``, ``m`` = ρc'/r [µm⁻²], ``u`` = ln s.
    """

    __slots__ = ("R", "c0", "code", "j_break", "r", "sigma_rr", "c", "m", "u")

    def __init__(self, R, c0, code, j_break, r, S, C, M, U):
        self.R, self.c0, self.code, self.j_break = R, c0, code, j_break
        self.r, self.sigma_rr, self.c, self.m, self.u = r, S, C, M, U

    @property
    def ok(self) -> bool:
        return self.code == _OK

    @property
    def c_rim(self) -> float:
        return float(self.c[-1]) if self.ok else math.nan


def shoot_compressible(parameters, R: float, c0: float, N: int) -> CompressibleShot:
    """March the equilibrium equations from r = 0 (c = c0, s = 1) to r = R [µm]."""
    S = np.full(N + 1, np.nan)
    C = np.full(N + 1, np.nan)
    Q = np.full(N + 1, np.nan)
    U = np.full(N + 1, np.nan)
    code, jb = _march(float(R), int(N), float(c0), float(parameters.k), float(parameters.K),
                      float(parameters.gamma_c / parameters.D), S, C, Q, U)
    return CompressibleShot(float(R), float(c0), int(code), int(jb),
                            np.linspace(0.0, R, N + 1), S, C, Q, U)


def _c0_max(k: float, K: float) -> float:
    return min(1.0, math.sqrt(K / k)) * (1.0 - 1e-12)


def family_pressure(parameters, R: float, N: int, *, xtol: float = 1e-15
                    ) -> tuple[float, CompressibleShot | None]:
    r"""Load balanced with zero growth at radius R: :math:`P_{eq}(R) = -\sigma_{rr}(R)` [μ].

    Brent's method on the centre nutrient :math:`c_0` for c(R) = 1 (c(R) increases with
    c0; a shot that breaks down counts as c0 too large). Returns ``(P_eq, shot)``;
    ``(nan, None)`` when no c0 gives c(R) = 1 (for k ≥ K and R below the crushed-centre
    radius).
    """
    from scipy.optimize import brentq

    k, K = float(parameters.k), float(parameters.K)
    hi = _c0_max(k, K)
    top = shoot_compressible(parameters, R, hi, N)
    if top.ok and top.c_rim < 1.0:
        return math.nan, None  # even the most compressed admissible centre is too poor
    shots = {}

    def f(c0):
        sh = shoot_compressible(parameters, R, c0, N)
        shots[c0] = sh
        return sh.c_rim - 1.0 if sh.ok else 1.0

    # c(R) is nearly proportional to c0 (linear if rho were uniform): start the lower
    # bracket at hi / c(R; hi) and halve until c(R) < 1
    lo = hi / top.c_rim if top.ok and top.c_rim > 1.0 else hi
    lo = min(lo, hi) * 0.9
    while f(lo) >= 0.0 and lo > 1e-300:
        lo *= 0.5
    c0 = brentq(f, lo, hi, xtol=xtol * lo, rtol=1e-15, maxiter=400)
    sh = shots.get(c0) or shoot_compressible(parameters, R, c0, N)
    if not sh.ok:
        return math.nan, None
    return -float(sh.sigma_rr[-1]), sh


def pressure_threshold_numerical(parameters, N: int = 400, *, R_min: float = 1e-2,
                                 R_max: float = 2.0e4, n_scan: int = 40) -> float:
    r"""Largest :math:`P_{eq}(R)` over a logarithmic scan of R [μ] (a check of
    :func:`threshold_closed_form`: :math:`P_{eq}` decreases with R, so this is
    :math:`P_{eq}(R_{min})`, close to the R → 0 limit :math:`P^*`)."""
    Rs = np.geomspace(R_min, R_max, n_scan)
    P = np.array([family_pressure(parameters, R, N)[0] for R in Rs])
    return float(np.nanmax(P)) if np.isfinite(P).any() else math.nan


def _profiles(parameters, shot: CompressibleShot) -> dict[str, np.ndarray]:
    """Node profiles of a shot: stretches, J_e, ρ, stresses (from constitutive.py)."""
    k, K = float(parameters.k), float(parameters.K)
    s = np.exp(shot.u)
    J = zero_growth_jacobian(s, shot.c, k, K)
    fe_r = np.cbrt(J) * s ** (2.0 / 3.0)
    fe_theta = np.cbrt(J) * s ** (-1.0 / 3.0)
    srr = cm.sigma_rr_compressible(fe_r, fe_theta, K)
    stt = cm.sigma_tt_compressible(fe_r, fe_theta, K)
    return {"fe_r": fe_r, "fe_theta": fe_theta, "J_e": cm.elastic_jacobian(fe_r, fe_theta),
            "sigma_rr": srr, "sigma_tt": stt,
            "p": -cm.normal_stress_average(srr, stt)}


def solve_compressible(parameters, load, *, N: int, R_min: float, R_max: float,
                       rtol: float, threshold: float | None):
    """Root of P_eq(R) - F_ext(R) on [R_min, R_max] (see :func:`spheroid.equilibrium_radius`).

    Returns ``(status, message, R_eq or None, shot or None, (a, b) bracket or None)``.
    """
    from scipy.optimize import brentq

    def residual(R):
        P, _ = family_pressure(parameters, R, N)
        return P - load.traction(R)

    # expand geometrically from R_min until the residual turns negative (P_eq decreases
    # with R while a gel's traction increases)
    a = R_min
    ra = residual(a)
    factor = 1.5
    b, rb = a, ra
    while True:
        b = min(a * factor, R_max)
        rb = residual(b)
        if math.isfinite(ra) and ra > 0.0 and math.isfinite(rb) and rb <= 0.0:
            break
        if b >= R_max:
            if math.isfinite(rb) and rb > 0.0:
                return ("not-found", f"no equilibrium with R <= R_max = {R_max:g} µm (the "
                        "residual P_eq(R) - F_ext(R) stays positive: the tumour is still "
                        "growing); raise R_max", None, None, None)
            if not math.isfinite(rb) and not math.isfinite(ra):
                return ("failed", f"no zero-growth state with J_e > 0 for R in "
                        f"[{R_min:g}, {R_max:g}] µm", None, None, None)
            return ("shrinks", f"the residual P_eq(R) - F_ext(R) is negative for all R in "
                    f"[{R_min:g}, {R_max:g}] µm: the load exceeds what the tissue can "
                    "balance with zero growth, the tumour shrinks", None, None, None)
        a, ra = b, rb
    Rq = brentq(residual, a, b, xtol=1e-300, rtol=max(rtol, 4.5e-16), maxiter=200)
    P, shot = family_pressure(parameters, Rq, N)
    if shot is None:
        return ("failed", f"the shot at R = {Rq:g} µm broke down", None, None, None)
    return "equilibrium", "", float(Rq), shot, (float(a), float(b))


def collapse_message(parameters) -> str | None:
    r"""Why the compressible model collapses (J_e → 0 at the rim) when k ≥ K, else None.

    With zero growth, :math:`K(J_e^2 - 1) = (\bar I_1 - 3) - kc^2`; for an isotropic state
    :math:`J_e\gamma/(\eta c) = \tfrac12(kc^2 - K + KJ_e^2)`. Where :math:`kc^2 > K` (at
    the rim, c = 1, as soon as k > K) growth stays positive at any compression: the
    chemical drive :math:`\tfrac12 k\rho c^2` grows like :math:`1/J_e` while the bulk
    stress :math:`K(J_e - 1)` cannot exceed K in compression. Compression then feeds growth
    (d ln J_e/dt = ∇·v − γ) and J_e reaches 0 in finite time, at any resolution.
    """
    K, k = parameters.K, parameters.k
    if K is None or k < K:
        return None
    return (f"This is the model's own collapse, not a numerical failure: k = {k:g} >= "
            f"K = {K:g}, so where the nutrient is rich (k c^2 > K; at the rim c = 1) no "
            "compression stops growth (the chemical drive k rho c^2/2 grows like 1/J_e, the "
            "bulk stress K(J_e - 1) is bounded by K) and J_e -> 0 in finite time at any "
            f"N and dt. The compressible model needs K > k (here K > {k:g}); see "
            "docs/equilibrium.md")
