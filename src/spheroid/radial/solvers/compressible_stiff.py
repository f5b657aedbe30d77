r"""A linearly implicit step for the stiff compressible model (``scheme="ros2"``).

**Why.** The growth law couples γ to the volumetric stress, ∂γ/∂J_e ≈ ηcK, and the
default damping is β̃ = max(1/dt_max, ηK/2). An eigen-analysis of the semi-discrete
Jacobian (K = 10⁴, N = 40 and 100) shows one eigenvalue ≈ −ηK c J_e (an odd–even
volumetric mode, with a nutrient component through the dilution −γc, that the
central-difference force balance does not see) and, with the default β̃, N eigenvalues at
−β̃; every other eigenvalue lies above ≈ −32 /day. An explicit step must resolve them
(Δt ≲ 1/(ηK max c max J_e), 1.4·10⁻⁴ day at K = 10⁴).

**Scheme.** ROS2, the two-stage Rosenbrock W-method of Verwer, Spee, Blom & Hundsdorfer
(SIAM J. Sci. Comput. 20, 1999), applied to the whole semi-discrete system
:math:`y' = F(y)` (the model's explicit right-hand side plus the nutrient operator):

.. math::

   (I - \gamma\Delta t\,W)\,k_1 = F(y_n), \qquad
   (I - \gamma\Delta t\,W)\,k_2 = F(y_n + \Delta t\,k_1) - 2k_1, \qquad
   y_{n+1} = y_n + \tfrac32\Delta t\,k_1 + \tfrac12\Delta t\,k_2,

with :math:`\gamma = 1 + 1/\sqrt2`. It is **second order for any matrix W** (a
W-method) and L-stable for W = ∂F/∂y. Here W is the forward-difference Jacobian of F at
y_n (one evaluation of F per state component, refreshed every step: a Jacobian frozen
over ten steps keeps the order but raised the error at Δt = 0.05 day from 1e-4 to 4e-3 in
a test at K = 10⁴), factorised densely (the velocity solve couples all nodes). The
constraints (centre condition, c(1) = 1) are applied to the stage and the new state; the
Dirichlet row of the nutrient has F = 0, so c(1) stays 1.

The time step is then set by accuracy (dt_max, the CFL bound, or the error control
``rtol`` with the embedded first-order solution y_n + Δt·k₁), not by ηK: K = 10⁴ runs at
dt_max = 0.05 day. A retry from the same state (after a rejected step) keeps W, which is
still the exact Jacobian there, and only refactorises M. Cost per step: N·5 + 6
right-hand-side evaluations and one LU of size 5(N + 1) + 1. The compiled backend
(:mod:`.fast_compressible`, ``_k_ros2_step``) runs the same operations with its own LU
(partial pivoting) — about 1.2 ms per step at N = 25 — and the NumPy reference path this
module. Worth it for stiff tissue (roughly ηK ≳ 10³ /day), not for K ≈ 10.

**Why not an IMEX split.** An eigen-analysis of the semi-discrete Jacobian (K = 10⁴,
N = 25, free growth at t = 1 day) shows that the stiff directions are not local: with
β̃ = 1/dt_max = 20 /day (instead of the default ηK/2) the damped force balance has
*growing* modes (+29 /day), so β̃ must scale with ηK, and its N stiff eigenvalues −β̃ live
in the velocity solve, which couples all nodes. W-matrices built from local pieces (the
node-local growth Jacobian, the nutrient operator, the damping projection of the
velocity solve, their sum or an approximate factorisation) leave ROS2 unstable at
Δt = 0.05 (spectral radius 110–150 of the step's amplification matrix, against 1.02 with
the full W), and a W frozen over 5 (20) steps raises the error at Δt = 0.05 from 1e-4 to
1e-3 (2e-2). Hence the full finite-difference W every step.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lu_factor, lu_solve

from .grid import nutrient_operator_apply

__all__ = ["ros2_step", "full_rhs", "ROS2_GAMMA"]

#: γ of ROS2
ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


def full_rhs(model, y, load, K=None) -> np.ndarray:
    """F(y): the explicit right-hand side ``model.rhs`` plus the nutrient operator A c
    (diffusion and uptake), with 0 in the Dirichlet row c(1) = 1."""
    if K is None:
        K, _ = model.rhs(y, load)
    f = np.array(K, dtype=float)
    rho, D_R2, uptake = model.nutrient_coefficients(y)
    cs = model.c_slice
    f[cs] += nutrient_operator_apply(model.xi, rho, D_R2, uptake, y[cs])
    f[cs.stop - 1] = 0.0
    return f


def _jacobian(model, y, load, f0) -> np.ndarray:
    n = y.size
    J = np.empty((n, n))
    for j in range(n):
        e = 1e-7 * max(1.0, abs(y[j]))
        yy = y.copy()
        yy[j] += e
        J[:, j] = (full_rhs(model, yy, load) - f0) / e
    return J


def ros2_step(model, y, load, dt, K1=None) -> tuple[np.ndarray, np.ndarray]:
    """One ROS2 step of size ``dt`` (see the module docstring); ``K1`` = model.rhs(y).

    Returns ``(y_new, y_low)``: the second-order solution and the embedded first-order
    one, y_n + Δt·k₁ (constrained), whose difference estimates the local
    error (option ``rtol``)."""
    f0 = full_rhs(model, y, load, K1)
    with np.errstate(all="ignore"):
        cached = model._ros2_W
        if cached is not None and np.array_equal(cached[0], y):
            J = cached[1]  # a retry from the same state (smaller dt): W is still exact
        else:
            J = _jacobian(model, y, load, f0)
            model._ros2_W = (y.copy(), J)
        M = np.eye(y.size) - (ROS2_GAMMA * dt) * J
        if not np.all(np.isfinite(M)):
            return np.full_like(y, np.nan), np.full_like(y, np.nan)
        lu = lu_factor(M, check_finite=False)
        k1 = lu_solve(lu, f0, check_finite=False)
        y1 = y + dt * k1
        model.constrain(y1)
        f1 = full_rhs(model, y1, load)
        k2 = lu_solve(lu, f1 - 2.0 * k1, check_finite=False)
        y_new = y + (1.5 * dt) * k1 + (0.5 * dt) * k2
    model.constrain(y_new)
    return y_new, y1
