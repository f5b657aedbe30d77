r"""The incompressible radially symmetric model (paper, Remarks of Secs. 3.4, 4.1, 4.2).

Unknowns on ξ = r/R ∈ [0, 1]: the hoop elastic stretch :math:`f_{e\theta}` (with
:math:`f_{er} = f_{e\theta}^{-2}`, :math:`J_e = 1`), the nutrient c, the growth stretches
:math:`g_r, g_\theta` and the radius R. With :math:`\tilde v = (v - \xi\dot R)/R`:

.. math::

   \partial_t f_{e\theta} + \tilde v\,\partial_\xi f_{e\theta}
      &= \Bigl(\frac{v}{\xi R} - \frac{\gamma}{3}
         - \frac{\beta}{3}(f_{e\theta}^2 - f_{er}^2)\Bigr) f_{e\theta}, \\
   v &= \frac{R}{\xi^2}\int_0^\xi \gamma s^2\,ds \quad (\nabla\cdot v = \gamma), \\
   \partial_\xi p &= \partial_\xi(f_{er}^2) + \frac{2}{\xi}(f_{er}^2 - f_{e\theta}^2),
      \qquad p(1) = f_{er}(1)^2 + F_{ext}(R), \\
   \gamma &= \eta c\bigl(\tfrac12 k c^2 - (p - I_1/3 + W)\bigr), \qquad \dot R = v(1), \\
   \partial_t c + \tilde v\,\partial_\xi c &= -(\gamma_c + \gamma) c
      + \frac{D}{R^2}\,\frac{1}{\xi^2}\partial_\xi(\xi^2\partial_\xi c),
      \quad c(1) = 1,\ \partial_\xi c(0) = 0.

The force balance is integrated exactly once per evaluation,
:math:`\sigma_{rr}(\xi) = -F_{ext} + \int_\xi^1 \tfrac{2}{s}(f_{er}^2 - f_{e\theta}^2)\,ds`,
:math:`p = f_{er}^2 - \sigma_{rr}`: p depends on the current stretches and R only, so the
paper's iteration between v and p (Step 2 of its Remark) converges in one pass and is
not needed. The centre condition :math:`f_{e\theta}(0) = 1` is imposed.
"""

from __future__ import annotations

import math

import numpy as np

from ...model import constitutive as cm
from ...model.growth import growth_law, tumour_array
from .grid import SphereIntegrals, make_grid, upwind2
from .stepping import REFERENCE_KERNELS, LoopKernels, relative_change, step_error

__all__ = ["IncompressibleModel"]


class IncompressibleModel:
    """Semi-discretisation of the incompressible model on a flat state vector.

    The state ``y`` is ``[fe_theta (N+1), c (N+1), g_r (N+1), g_theta (N+1), R]``.
    γ and Γ_D come from the growth law ``law`` (default: the paper's) with its parameter
    array ``theta`` (:meth:`spheroid.model.growth.GrowthLaw.theta`).
    """

    name = "incompressible"

    def __init__(self, parameters, N: int, law=None, theta=None):
        self.law = growth_law(law if law is not None else "paper")
        self.law.require_model(self.name)
        self.theta = self.law.theta() if theta is None else np.asarray(theta, dtype=float)
        self.tumour = tumour_array(parameters)
        self.p = parameters
        self.N = N
        self.xi = make_grid(N)
        self.h = 1.0 / N
        self.quad = SphereIntegrals(self.xi)
        n = N + 1
        self.slices = {
            "fe_theta": slice(0, n),
            "c": slice(n, 2 * n),
            "g_r": slice(2 * n, 3 * n),
            "g_theta": slice(3 * n, 4 * n),
            "R": slice(4 * n, 4 * n + 1),
        }
        self.size = 4 * n + 1
        self.c_slice = self.slices["c"]
        self.inv_xi = np.zeros(n)
        self.inv_xi[1:] = 1.0 / self.xi[1:]
        self.ones = np.ones(n)
        self._failure = None  # (the incompressible evaluation cannot fail)

    # ------------------------------------------------------ time-loop interface
    def loop_kernels(self) -> LoopKernels:
        """The kernels of the time loop: the readable NumPy methods of this class."""
        return REFERENCE_KERNELS

    def max_time_step(self, y: np.ndarray, e: dict | None = None) -> float:
        """No stability bound of stiff explicit terms beyond the CFL bound [day]."""
        return math.inf

    def step_change(self, y_old: np.ndarray, y_new: np.ndarray) -> float:
        """Largest relative change of R and f_eθ over a step (the step-control measure)."""
        fe = self.slices["fe_theta"]
        return max(relative_change(y_old[fe], y_new[fe]),
                   relative_change(y_old[-1:], y_new[-1:]))

    def step_error(self, y_a: np.ndarray, y_b: np.ndarray) -> float:
        """Error-control measure between two solutions of a step (option ``rtol``):
        :func:`.stepping.step_error`."""
        return step_error(self, y_a, y_b)

    def describe_breakdown(self, y_bad, evaluation_failed: bool, index: int):
        """(what, grid index) of a state that failed the breakdown screen."""
        return self.check(y_bad) or ("unknown failure", index)

    # ------------------------------------------------------------------ state
    def initial_state(self, R0: float, load) -> np.ndarray:
        """Stress-free tissue (f_e = I), c = 1, F_g = I, R = R0 (paper Eq. ``eq:bc``)."""
        y = np.ones(self.size)
        y[self.slices["R"]] = R0
        return y

    def radius(self, y: np.ndarray) -> float:
        return float(y[-1])

    def constrain(self, y: np.ndarray) -> None:
        """Impose f_eθ(0) = 1 and c(1) = 1 in place."""
        y[self.slices["fe_theta"].start] = 1.0
        y[self.c_slice.stop - 1] = 1.0

    # ------------------------------------------------------------- kinematics
    def evaluate(self, y: np.ndarray, load) -> dict[str, np.ndarray | float]:
        """Pressure, stresses, growth rate and velocities of state ``y`` under ``load``."""
        s = self.slices
        fe_theta = y[s["fe_theta"]]
        c = y[s["c"]]
        R = y[-1]
        fe_r = cm.fe_r_incompressible(fe_theta)
        F_ext = load.traction(R)
        # force balance: sigma_rr(xi) = -F_ext + int_xi^1 (2/s)(fe_r^2 - fe_theta^2) ds
        g = 2.0 * (fe_r * fe_r - fe_theta * fe_theta) * self.inv_xi
        sigma_rr = -F_ext + self.quad.outward(g)
        p = fe_r * fe_r - sigma_rr
        g_r = y[s["g_r"]]
        g_t = y[s["g_theta"]]
        one = self.ones
        gamma, G_rr, G_tt = self.law.rates(
            c, one, g_r * g_t * g_t, fe_r, fe_theta, sigma_rr,
            cm.sigma_tt_incompressible(fe_theta, p), p, one, self.xi, R, self.tumour,
            self.theta)
        q = self.quad.velocity_factor(gamma)  # v / (xi R)
        v = R * self.xi * q
        R_dot = v[-1]
        v_tilde = (v - self.xi * R_dot) / R
        return {"fe_r": fe_r, "fe_theta": fe_theta, "c": c, "R": R, "F_ext": F_ext,
                "sigma_rr": sigma_rr, "p": p, "gamma": gamma, "G_rr": G_rr, "G_tt": G_tt,
                "q": q, "v": v, "R_dot": R_dot, "v_tilde": v_tilde}

    def rhs(self, y: np.ndarray, load) -> tuple[np.ndarray, dict]:
        """Explicit part of dy/dt (everything but nutrient diffusion and uptake)."""
        s = self.slices
        e = self.evaluate(y, load)
        fe_theta, gamma, vt = e["fe_theta"], e["gamma"], e["v_tilde"]
        G_rr, G_tt = e["G_rr"], e["G_tt"]
        dy = np.empty_like(y)
        d_fe = (e["q"] - gamma / 3.0 - G_tt) * fe_theta - vt * upwind2(fe_theta, vt, self.h)
        d_fe[0] = 0.0  # centre: f_etheta = 1
        dy[s["fe_theta"]] = d_fe
        c = e["c"]
        d_c = -vt * upwind2(c, vt, self.h) - gamma * c
        d_c[-1] = 0.0  # Dirichlet c = 1
        dy[s["c"]] = d_c
        g_r = y[s["g_r"]]
        g_t = y[s["g_theta"]]
        dy[s["g_r"]] = (gamma / 3.0 + G_rr) * g_r - vt * upwind2(g_r, vt, self.h)
        dy[s["g_theta"]] = (gamma / 3.0 + G_tt) * g_t - vt * upwind2(g_t, vt, self.h)
        dy[-1] = e["R_dot"]
        return dy, e

    def nutrient_coefficients(self, y: np.ndarray):
        """(ρ, D/R², γ_c) of the implicit nutrient operator (ρ = 1 here)."""
        R = y[-1]
        return self.ones, self.p.D / (R * R), self.p.gamma_c

    # ---------------------------------------------------------------- checks
    def check(self, y: np.ndarray) -> tuple[str, int] | None:
        """First bad quantity as ``(name, grid index)``, or None."""
        s = self.slices
        for name in ("fe_theta", "c", "g_r", "g_theta"):
            arr = y[s[name]]
            bad = ~np.isfinite(arr)
            if bad.any():
                return f"{name} is not finite", int(np.argmax(bad))
        fe = y[s["fe_theta"]]
        if (fe <= 0).any():
            return "fe_theta <= 0", int(np.argmax(fe <= 0))
        if not np.isfinite(y[-1]):
            return "R is not finite", self.N
        return None

    # ---------------------------------------------------------------- output
    def output_fields(self, y: np.ndarray, load) -> dict[str, np.ndarray]:
        """All saved fields of state ``y``."""
        e = self.evaluate(y, load)
        s = self.slices
        return saved_fields(e["fe_theta"].copy(), e["c"].copy(), y[s["g_r"]].copy(),
                            y[s["g_theta"]].copy(), e["p"], e["gamma"], e["v"])

    def output_diagnostics(self, y: np.ndarray, load) -> dict[str, float]:
        """Energy budget of state ``y`` (:func:`spheroid.radial.solvers.energy.energy_budget`)."""
        from .energy import energy_budget

        return energy_budget(self, y, load)


def saved_fields(fe_theta, c, g_r, g_theta, p, gamma, v) -> dict[str, np.ndarray]:
    """The saved fields from the primary ones (arrays of any shape, e.g. (n_t, N+1))."""
    fe_r = cm.fe_r_incompressible(fe_theta)
    sigma_rr = cm.sigma_rr_incompressible(fe_r, p)
    sigma_tt = cm.sigma_tt_incompressible(fe_theta, p)
    return {
        "fe_r": fe_r,
        "fe_theta": fe_theta,
        "J_e": cm.elastic_jacobian(fe_r, fe_theta),
        "rho": 1.0 / cm.elastic_jacobian(fe_r, fe_theta),
        "sigma_rr": sigma_rr,
        "sigma_tt": sigma_tt,
        "sigma_N": cm.normal_stress_average(sigma_rr, sigma_tt),
        "p": p,
        "gamma": gamma,
        "v": v,
        "c": c,
        "W": cm.strain_energy_incompressible(fe_r, fe_theta),
        "g_r": g_r,
        "g_theta": g_theta,
        "J_g": g_r * g_theta * g_theta,
    }
