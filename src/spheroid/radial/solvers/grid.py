r"""Discretisation on the rescaled radius :math:`\xi = r/R(t) \in [0, 1]`.

Uniform grid :math:`\xi_i = i/N`, :math:`i = 0, \dots, N`. All fields are even functions
of ξ about the centre, which the operators use for ghost values at ξ = 0.

The operators are second-order accurate and work on flat NumPy arrays:

* :func:`upwind2` — second-order upwind derivative for the advection terms
  :math:`\tilde v\,\partial_\xi f` (paper Sec. 4.2, Step 2);
* :class:`SphereIntegrals` — the velocity of a volume source,
  :math:`v(\xi) = R\,\xi^{-2}\int_0^\xi \gamma s^2\,ds`, integrating the piecewise-linear
  interpolant of γ exactly, and the outward integral
  :math:`\int_\xi^1 g(s)\,ds` (trapezoidal rule);
* :func:`nutrient_matrix` — the implicit diffusion–uptake operator of Step 4 with the
  density weighting :math:`\rho`, in banded form for :func:`scipy.linalg.solve_banded`.

The compiled kernels' operators are here too, as plain-arithmetic functions on one node
or one system (compiled into the kernels by :func:`._jit.jit_formula`, as the formulas
of :mod:`spheroid.model.constitutive` are): :func:`upwind2_at` (the upwind stencil of
both models' compiled kernels) and :func:`tridiag_solve` (the Thomas algorithm of the
quasi-static equilibrium, velocity and nutrient solves and of the damped scheme's
nutrient solve). The NumPy functions above are the readable reference path's.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_banded

__all__ = ["make_grid", "d_xi", "upwind2", "upwind2_at", "upwind2_inside", "tridiag_solve",
           "solve_band_plus_column", "SphereIntegrals",
           "nutrient_matrix",
           "nutrient_operator_apply", "nutrient_face_coefficients", "nutrient_boundary_flux"]


def make_grid(N: int) -> np.ndarray:
    """The grid ξ_i = i/N, i = 0..N."""
    return np.linspace(0.0, 1.0, N + 1)


def d_xi(f: np.ndarray, h: float) -> np.ndarray:
    """Second-order ∂ξ of an even field: central inside, 0 at ξ = 0, one-sided at ξ = 1."""
    d = np.empty_like(f)
    d[1:-1] = (f[2:] - f[:-2]) / (2.0 * h)
    d[0] = 0.0
    d[-1] = (3.0 * f[-1] - 4.0 * f[-2] + f[-3]) / (2.0 * h)
    return d


def upwind2(f: np.ndarray, vel: np.ndarray, h: float) -> np.ndarray:
    r"""Second-order upwind approximation of :math:`\partial_\xi f` for advection by ``vel``.

    For ``vel > 0``: :math:`(3f_i - 4f_{i-1} + f_{i-2})/(2h)`, with the even ghost value
    :math:`f_{-1} = f_1` at the centre; for ``vel < 0``:
    :math:`-(3f_i - 4f_{i+1} + f_{i+2})/(2h)`, first order at :math:`i = N-1` where no
    second neighbour exists. The end points get 0: the rescaled velocity
    :math:`\tilde v` vanishes at ξ = 0 and ξ = 1, so no inflow boundary value is needed.
    """
    n = f.size
    d = np.zeros(n)
    # backward (vel > 0) differences for i = 1..n-2
    fm2 = np.empty(n - 2)
    fm2[0] = f[1]  # ghost f_{-1} = f_1 (even symmetry)
    fm2[1:] = f[0 : n - 3]
    back = (3.0 * f[1 : n - 1] - 4.0 * f[0 : n - 2] + fm2) / (2.0 * h)
    # forward (vel < 0) differences for i = 1..n-2; first order at i = n-2
    fwd = np.empty(n - 2)
    fwd[:-1] = -(3.0 * f[1 : n - 2] - 4.0 * f[2 : n - 1] + f[3:n]) / (2.0 * h)
    fwd[-1] = (f[n - 1] - f[n - 2]) / h
    v = vel[1 : n - 1]
    d[1 : n - 1] = np.where(v > 0.0, back, fwd)
    return d


def upwind2_at(f, vel, inv_h, i):
    """:func:`upwind2` at one node i (``inv_h`` = 1/h, ``vel`` the advecting velocity or
    its sign): 0 at the ends. The upwind stencil of the compiled kernels of both
    models."""
    if i == 0 or i == f.size - 1:
        return 0.0
    return upwind2_inside(f, vel, inv_h, i)


def upwind2_inside(f, vel, inv_h, i):
    """:func:`upwind2_at` at an interior node 0 < i < N (for a caller that treats the
    ends itself)."""
    n = f.size
    if vel > 0.0:
        fm2 = f[1] if i == 1 else f[i - 2]  # even ghost f_{-1} = f_1
        return (3.0 * f[i] - 4.0 * f[i - 1] + fm2) * (0.5 * inv_h)
    if i == n - 2:
        return (f[n - 1] - f[n - 2]) * inv_h
    return -(3.0 * f[i] - 4.0 * f[i + 1] + f[i + 2]) * (0.5 * inv_h)


def tridiag_solve(lo, di, up, rhs, x, cp, dp, m):
    """Solve the tridiagonal system lo[i] x[i-1] + di[i] x[i] + up[i] x[i+1] = rhs[i],
    i < m, by the Thomas algorithm into ``x`` (``x`` may be ``rhs`` itself; ``cp``, ``dp``
    work); False for a zero or non-finite pivot. No pivoting: for the diagonally dominant
    matrices of the nutrient operator and the stable branch of the force balance."""
    b = di[0]
    if b == 0.0 or not math.isfinite(b):
        return False
    cp[0] = up[0] / b
    dp[0] = rhs[0] / b
    for i in range(1, m):
        b = di[i] - lo[i] * cp[i - 1]
        if b == 0.0 or not math.isfinite(b):
            return False
        cp[i] = up[i] / b
        dp[i] = (rhs[i] - lo[i] * dp[i - 1]) / b
    x[m - 1] = dp[m - 1]
    for i in range(m - 2, -1, -1):
        x[i] = dp[i] - cp[i] * x[i + 1]
    return True


class SphereIntegrals:
    r"""Precomputed quadrature weights on the ξ grid.

    ``velocity_factor(gamma)`` returns :math:`q_i = \xi_i^{-3}\int_0^{\xi_i}\gamma s^2 ds`
    (so that :math:`v = R\,\xi q` and :math:`v/(\xi R) = q`), with :math:`q_0 = \gamma_0/3`;
    γ is interpolated linearly between nodes and the cell integrals are exact for it.
    """

    def __init__(self, xi: np.ndarray):
        self.xi = xi
        a, b = xi[:-1], xi[1:]
        h = b - a
        # exact integral of the linear interpolant times s^2 over [a, b]:
        #   w_left * gamma_a + w_right * gamma_b
        m3 = (b**3 - a**3) / 3.0
        w_right = ((b**4 - a**4) / 4.0 - a * m3) / h
        self.w_left = m3 - w_right
        self.w_right = w_right
        self.inv_xi3 = np.zeros_like(xi)
        self.inv_xi3[1:] = 1.0 / xi[1:] ** 3
        self.h = xi[1] - xi[0]

    def moment(self, gamma: np.ndarray) -> np.ndarray:
        r""":math:`M_i = \int_0^{\xi_i} \gamma s^2\,ds` (with :math:`M_0 = 0`)."""
        M = np.zeros_like(gamma)
        np.cumsum(self.w_left * gamma[:-1] + self.w_right * gamma[1:], out=M[1:])
        return M

    def velocity_factor(self, gamma: np.ndarray) -> np.ndarray:
        r""":math:`q = \xi^{-3}\int_0^\xi \gamma s^2 ds`; :math:`q_0 = \gamma_0/3`."""
        q = self.moment(gamma) * self.inv_xi3
        q[0] = gamma[0] / 3.0
        return q

    def outward(self, g: np.ndarray) -> np.ndarray:
        r""":math:`\int_{\xi_i}^1 g(s)\,ds` by the trapezoidal rule (0 at i = N)."""
        cell = 0.5 * self.h * (g[:-1] + g[1:])
        out = np.zeros_like(g)
        out[:-1] = np.cumsum(cell[::-1])[::-1]
        return out


def nutrient_matrix(xi: np.ndarray, rho: np.ndarray, D_over_R2: float, uptake: float,
                    dt_theta: float) -> np.ndarray:
    r"""Banded matrix of :math:`I - \theta\Delta t\,A` with the nutrient operator

    .. math:: A c = \frac{D}{R^2}\,\frac{1}{\rho\,\xi^2}\,\partial_\xi(\xi^2\rho\,\partial_\xi c)
              - \gamma_c c

    discretised conservatively as in the paper's Step 4 (finite volumes around each node,
    the centre cell :math:`[0, \Delta\xi/2]` carrying :math:`\partial_\xi c = 0`; see
    :func:`_nutrient_stencil`) with the Dirichlet row :math:`c_N = 1`.

    Returns the ``(3, N+1)`` array ``ab`` for ``solve_banded((1, 1), ab, rhs)``; the right
    hand side must hold 1 in its last entry.
    """
    n = xi.size
    h = xi[1] - xi[0]
    lower, diag, upper = _nutrient_stencil(xi, rho, h)
    ab = np.zeros((3, n))
    s = dt_theta * D_over_R2
    ab[0, 1:] = -s * upper[:-1]
    ab[1, :] = 1.0 - s * diag + dt_theta * uptake
    ab[2, :-1] = -s * lower[1:]
    # Dirichlet c_N = 1
    ab[1, -1] = 1.0
    ab[2, -2] = 0.0
    return ab


def _nutrient_stencil(xi: np.ndarray, rho: np.ndarray, h: float):
    """Coefficients (lower, diag, upper) of (1/(rho xi^2)) d/dxi (xi^2 rho dc/dxi).

    Finite volumes [xi_{i-1/2}, xi_{i+1/2}] (the centre cell is [0, h/2]):
    face areas xi_{i+1/2}^2, face densities (rho_i + rho_{i+1})/2, cell volumes
    (xi_{i+1/2}^3 - xi_{i-1/2}^3)/3. This is exact for quadratic c; the paper's face
    average (xi_i^2 rho_i + xi_{i+1}^2 rho_{i+1})/2 differs by O(h^2) but has an O(1)
    truncation error next to the centre, which lowers the observed order.
    """
    n = xi.size
    face = xi[:-1] + 0.5 * h  # xi_{i+1/2}
    flux = nutrient_face_coefficients(xi, rho, h)  # coefficient of (c_{i+1} - c_i)
    lo_face = np.concatenate([[0.0], face])  # xi_{i-1/2}, 0 for the centre cell
    hi_face = np.concatenate([face, [1.0]])
    volume = (hi_face**3 - lo_face**3) / 3.0
    lower = np.zeros(n)
    diag = np.zeros(n)
    upper = np.zeros(n)
    denom = rho[:-1] * volume[:-1]
    upper[:-1] = flux / denom
    lower[1:-1] = flux[:-1] / denom[1:]
    diag[:-1] = -(lower[:-1] + upper[:-1])
    return lower, diag, upper


def nutrient_face_coefficients(xi: np.ndarray, rho: np.ndarray, h: float) -> np.ndarray:
    r"""Face coefficients :math:`a_{i+1/2} = \xi_{i+1/2}^2\,\tfrac12(\rho_i + \rho_{i+1})/h`
    of the finite-volume diffusion stencil (:func:`nutrient_matrix`): the rescaled
    diffusive flux through face :math:`\xi_{i+1/2}` is :math:`a_{i+1/2}(c_{i+1} - c_i)`."""
    face = xi[:-1] + 0.5 * h
    return face**2 * 0.5 * (rho[:-1] + rho[1:]) / h


def nutrient_boundary_flux(xi: np.ndarray, rho: np.ndarray, c: np.ndarray) -> float:
    r"""The scheme's rescaled diffusive flux into the interior through the last face,
    :math:`a_{N-1/2}(c_N - c_{N-1}) \approx \xi^2\rho\,\partial_\xi c` at
    :math:`\xi_{N-1/2} = 1 - h/2` (the stencil of :func:`nutrient_matrix`)."""
    h = xi[1] - xi[0]
    a = nutrient_face_coefficients(xi[-2:], rho[-2:], h)
    return float(a[0] * (c[-1] - c[-2]))


def nutrient_operator_apply(xi: np.ndarray, rho: np.ndarray, D_over_R2: float, uptake: float,
                            c: np.ndarray) -> np.ndarray:
    """Apply the nutrient operator A (see :func:`nutrient_matrix`) to c; 0 in the last row."""
    h = xi[1] - xi[0]
    lower, diag, upper = _nutrient_stencil(xi, rho, h)
    out = D_over_R2 * diag * c - uptake * c
    out[1:] += D_over_R2 * lower[1:] * c[:-1]
    out[:-1] += D_over_R2 * upper[:-1] * c[1:]
    out[-1] = 0.0
    return out


def solve_band_plus_column(ab: np.ndarray, col: np.ndarray, rhs: np.ndarray):
    """Solve (B + col e_last^T) x = rhs, B pentadiagonal in ``solve_banded((2, 2))``
    storage, by two banded solves and Sherman–Morrison. None if singular."""
    try:
        xz = solve_banded((2, 2), ab, np.column_stack([rhs, col]), check_finite=False)
    except (np.linalg.LinAlgError, ValueError):
        return None
    x, z = xz[:, 0], xz[:, 1]
    denom = 1.0 + z[-1]
    if not np.isfinite(denom) or abs(denom) < 1e-14:
        return None
    return x - z * (x[-1] / denom)
