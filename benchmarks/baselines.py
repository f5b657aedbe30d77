r"""Baseline: a method-of-lines solve with :func:`scipy.integrate.solve_ivp` (BDF).

The same discretised equations as the package's solvers: the explicit right-hand side is
:meth:`IncompressibleModel.rhs` itself, and nutrient diffusion and uptake are added with
:func:`spheroid.radial.solvers.grid.nutrient_operator_apply`, so the ODE system is

.. math:: \dot u = F(u) + A(R)\,c, \qquad u = [f_{e\theta}(\xi_0..\xi_N),\ c(\xi_0..\xi_N),\ R],

integrated in one piece (no splitting) by variable-order, variable-step BDF with a dense
finite-difference Jacobian (the force balance and the velocity integral couple all grid
points, so the Jacobian is dense). The growth stretches g_r, g_θ are left out of the
state: nothing else depends on them, so R(t) is the same. The centre value
f_eθ(ξ_0) = 1 and the Dirichlet value c(ξ_N) = 1 have zero derivative and stay exact.
A load protocol is integrated segment by segment.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from spheroid.model.loads import as_protocol
from spheroid.radial.solvers.grid import nutrient_operator_apply
from spheroid.radial.solvers.incompressible import IncompressibleModel


def bdf_radius(parameters, load, R0, t_end, N, rtol, t_out=None):
    """R at the daily output times (or ``t_out``) and the solver statistics."""
    model = IncompressibleModel(parameters, N)
    protocol = as_protocol(load).resolve(float(R0))
    n = N + 1
    t_out = np.arange(0.0, t_end + 1e-9, 1.0) if t_out is None else np.asarray(t_out)
    y_full = model.initial_state(R0, protocol.load_at(0.0))
    u = np.concatenate([y_full[:2 * n], y_full[-1:]])
    ones = model.ones
    D, uptake = parameters.D, parameters.gamma_c
    stats = {"nfev": 0, "njev": 0, "nlu": 0}

    def make_rhs(ld):
        def f(t, u):
            y_full[:2 * n] = u[:2 * n]
            y_full[-1] = u[-1]
            dy, _ = model.rhs(y_full, ld)
            R = u[-1]
            du = np.empty_like(u)
            du[:n] = dy[:n]
            du[n:2 * n] = dy[n:2 * n] + nutrient_operator_apply(
                model.xi, ones, D / (R * R), uptake, u[n:2 * n])
            du[-1] = dy[-1]
            return du
        return f

    bounds = [0.0] + [ts for ts in protocol.switch_times if 0 < ts < t_end] + [t_end]
    R_out = np.full(t_out.size, np.nan)
    R_out[0] = R0
    atol = np.full(u.size, rtol * 1e-2)
    status = "success"
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        sel = (t_out > a) & (t_out <= b)
        t_eval = np.union1d(t_out[sel], [b])  # always end on the segment boundary
        sol = solve_ivp(make_rhs(protocol.load_at(a)), (a, b), u, method="BDF", rtol=rtol,
                        atol=atol, t_eval=t_eval)
        for key in stats:
            stats[key] += int(getattr(sol, key))
        if not sol.success:
            status = sol.message
            break
        R_out[sel] = sol.y[-1][np.searchsorted(t_eval, t_out[sel])]
        u = sol.y[:, -1].copy()
    return R_out, status, stats
