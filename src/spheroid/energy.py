r"""The energy budget of the chemomechanical model (paper Secs. 3.1–3.2).

Total energy :math:`E = E_w + E_c` (paper Eq. ``total energy``) with

.. math:: E_w = \int_{B_t} J_e^{-1} W\,dV, \qquad
          E_c = \int_{B_t} \rho\,\mathcal E_c(c)\,dV, \quad \mathcal E_c = \tfrac k2 c^2 .

Its rate (paper Eqs. ``eq:Ewdynamic``, ``time deriv E``, ``Q equation``), with
:math:`\nabla\cdot\sigma = 0` and :math:`\sigma_{rr}(R) = -F_{ext}`, is

.. math::

   \frac{dE}{dt} = Q - \mathcal D_{rearr} - \mathcal D_{uptake} - \mathcal D_{diff}
                   + \Phi_{in} + P_{ext},

.. math::

   Q &= -\int\gamma\bigl(\rho(\mathcal E_c' c - \mathcal E_c) + \sigma_N - J_e^{-1}W\bigr)dV,
   \qquad \mathcal D_{rearr} = \int \sigma_D:\Gamma_D\,dV, \\
   \mathcal D_{uptake} &= \int \rho\,\gamma_c\,\mathcal E_c' c\,dV, \qquad
   \mathcal D_{diff} = \int D\rho\,\mathcal E_c''\,|\nabla c|^2\,dV, \\
   \Phi_{in} &= 4\pi R^2\,D\rho\,\mathcal E_c'(c)\,\partial_r c\,\big|_{r=R}, \qquad
   P_{ext} = \int\sigma:\nabla v\,dV = 4\pi R^2 \sigma_{rr}(R) v(R) = -4\pi R^2 F_{ext} v(R).

(The paper's Eq. ``time deriv E`` prints the diffusion term as
:math:`\rho\,D\rho\,\mathcal E_c''|\nabla c|^2`; integrating
:math:`\mathcal E_c'\nabla\cdot(D\rho\nabla c)` by parts gives :math:`D\rho\,\mathcal E_c''
|\nabla c|^2`, which is used here. Both agree for the incompressible model, ρ = 1.)

The same formulas hold for the incompressible model with :math:`J_e = \rho = 1`,
:math:`W = (I_1 - 3)/2` and :math:`\sigma_N = I_1/3 - p`.

**dE/dt** is the directional derivative of the *discrete* energy functional
(trapezoidal quadrature in ξ of the nodal values) along the semi-discrete right-hand
side (explicit part plus the implicit nutrient operator), evaluated by a central
difference in the direction of dy/dt. The identity residual therefore measures the
spatial discretisation error of the budget only (no time-step error) and converges
to 0 under grid refinement.

All integrals are over the current tumour :math:`B_t`, :math:`dV = 4\pi r^2 dr =
4\pi R^3\xi^2 d\xi`; energies in μ·µm³, rates in μ·µm³/day.
"""

from __future__ import annotations

import math

import numpy as np

from . import constitutive as cm
from .solvers.grid import d_xi, nutrient_operator_apply

__all__ = [
    "sphere_integral",
    "elastic_energy",
    "chemical_energy",
    "rearrangement_dissipation",
    "uptake_dissipation",
    "diffusion_dissipation",
    "growth_coupling",
    "boundary_influx",
    "external_work",
    "energy_rate",
    "energy_budget",
    "BUDGET_TERMS",
]

#: names of the diagnostics returned by :func:`energy_budget`
BUDGET_TERMS = ("E_w", "E_c", "E", "dE_dt", "Q", "D_rearrangement", "D_uptake",
                "D_diffusion", "influx", "external_work", "energy_residual",
                "energy_residual_rel")


def sphere_integral(xi: np.ndarray, R: float, f: np.ndarray) -> float:
    r""":math:`\int_{B_t} f\,dV = 4\pi R^3\int_0^1 f\xi^2 d\xi` (trapezoidal rule)."""
    g = f * xi * xi
    h = xi[1] - xi[0]
    return float(4.0 * math.pi * R**3 * h * (np.sum(g) - 0.5 * (g[0] + g[-1])))


def elastic_energy(xi, R, W, J_e) -> float:
    r""":math:`E_w = \int J_e^{-1}W\,dV` [μ µm³]; W per reference volume."""
    return sphere_integral(xi, R, W / J_e)


def chemical_energy(xi, R, c, rho, k) -> float:
    r""":math:`E_c = \int \rho\,\mathcal E_c(c)\,dV`, :math:`\mathcal E_c = kc^2/2` [μ µm³]."""
    return sphere_integral(xi, R, rho * cm.chemical_energy(c, k))


def rearrangement_dissipation(xi, R, sigma_rr, sigma_tt, fe_r, fe_theta, beta) -> float:
    r""":math:`\mathcal D_{rearr} = \int\sigma_D:\Gamma_D\,dV` (≥ 0 for β ≥ 0) [μ µm³/day]."""
    return sphere_integral(xi, R, cm.rearrangement_dissipation(sigma_rr, sigma_tt, fe_r,
                                                                fe_theta, beta))


def uptake_dissipation(xi, R, c, rho, k, gamma_c) -> float:
    r""":math:`\mathcal D_{uptake} = \int\rho\gamma_c\mathcal E_c'(c)c\,dV` [μ µm³/day]."""
    return sphere_integral(xi, R, rho * gamma_c * cm.chemical_energy_derivative(c, k) * c)


def diffusion_dissipation(xi, R, c, rho, k, D) -> float:
    r""":math:`\mathcal D_{diff} = \int D\rho\,\mathcal E_c''|\nabla c|^2 dV`,
    :math:`\nabla c = R^{-1}\partial_\xi c` [μ µm³/day]."""
    dc = d_xi(c, xi[1] - xi[0]) / R
    return sphere_integral(xi, R, D * rho * cm.chemical_energy_second_derivative(c, k) * dc * dc)


def growth_coupling(xi, R, gamma, c, rho, sigma_N, W, J_e, k) -> float:
    r""":math:`Q = -\int\gamma(\rho(\mathcal E_c'c - \mathcal E_c) + \sigma_N - J_e^{-1}W)dV`
    (paper Eq. ``Q equation``) [μ µm³/day]."""
    chem = rho * (cm.chemical_energy_derivative(c, k) * c - cm.chemical_energy(c, k))
    return -sphere_integral(xi, R, gamma * (chem + sigma_N - W / J_e))


def boundary_influx(xi, R, c, rho, k, D) -> float:
    r""":math:`\Phi_{in} = 4\pi R^2 D\rho\,\mathcal E_c'(c)\,\partial_r c` at r = R
    (one-sided second-order ∂ξc) [μ µm³/day]."""
    dc = d_xi(c, xi[1] - xi[0])[-1] / R
    return float(4.0 * math.pi * R * R * D * rho[-1] * cm.chemical_energy_derivative(c[-1], k) * dc)


def external_work(R, F_ext, v_R) -> float:
    r"""Power of the boundary traction, :math:`P_{ext} = 4\pi R^2\sigma_{rr}(R)v(R) =
    -4\pi R^2 F_{ext}v(R)` (compressive F_ext does negative work on a growing tumour)."""
    return float(-4.0 * math.pi * R * R * F_ext * v_R)


# ------------------------------------------------------------- model adapters
def _stretches(model, y):
    s = model.slices
    fe_t = y[s["fe_theta"]]
    if "fe_r" in s:
        return y[s["fe_r"]], fe_t
    return cm.fe_r_incompressible(fe_t), fe_t


def _energy_densities(model, y):
    """(W/J_e, ρ) of state y."""
    fe_r, fe_t = _stretches(model, y)
    if model.name == "compressible":
        J = cm.elastic_jacobian(fe_r, fe_t)
        return cm.strain_energy_compressible(fe_r, fe_t, model.p.K) / J, 1.0 / J
    return cm.strain_energy_incompressible(fe_r, fe_t), np.ones_like(fe_t)


def total_energy(model, y) -> float:
    """Discrete :math:`E = E_w + E_c` of state y."""
    w, rho = _energy_densities(model, y)
    c = y[model.c_slice]
    R = float(y[-1])
    return sphere_integral(model.xi, R, w) + chemical_energy(model.xi, R, c, rho, model.p.k)


def semi_discrete_rate(model, y, load) -> np.ndarray:
    """dy/dt of the semi-discretisation: explicit part plus the implicit nutrient operator."""
    dy, _ = model.rhs(y, load)
    rho, D_R2, uptake = model.nutrient_coefficients(y)
    dy = dy.copy()
    dy[model.c_slice] += nutrient_operator_apply(model.xi, rho, D_R2, uptake, y[model.c_slice])
    return dy


def energy_rate(model, y, load, eps: float = 1e-6) -> float:
    r"""dE/dt: directional derivative of the discrete E along the semi-discrete dy/dt,
    :math:`(E(y + \epsilon\dot y) - E(y - \epsilon\dot y))/(2\epsilon)`, ε in days."""
    dy = semi_discrete_rate(model, y, load)
    return (total_energy(model, y + eps * dy) - total_energy(model, y - eps * dy)) / (2.0 * eps)


def energy_budget(model, y, load) -> dict[str, float]:
    """All terms of the energy identity at state ``y`` under ``load``.

    Returns a dict with :data:`BUDGET_TERMS`: ``energy_residual`` =
    dE/dt − (Q − D_rearrangement − D_uptake − D_diffusion + influx + external_work) and
    ``energy_residual_rel`` = that divided by the largest term of the identity.
    """
    f = model.output_fields(y, load)
    par = model.p
    xi = model.xi
    R = float(y[-1])
    c, rho, J = f["c"], f["rho"], f["J_e"]
    out = {
        "E_w": elastic_energy(xi, R, f["W"], J),
        "E_c": chemical_energy(xi, R, c, rho, par.k),
        "Q": growth_coupling(xi, R, f["gamma"], c, rho, f["sigma_N"], f["W"], J, par.k),
        "D_rearrangement": rearrangement_dissipation(xi, R, f["sigma_rr"], f["sigma_tt"],
                                                     f["fe_r"], f["fe_theta"], par.beta),
        "D_uptake": uptake_dissipation(xi, R, c, rho, par.k, par.gamma_c),
        "D_diffusion": diffusion_dissipation(xi, R, c, rho, par.k, par.D),
        "influx": boundary_influx(xi, R, c, rho, par.k, par.D),
        "external_work": external_work(R, load.traction(R), float(f["v"][-1])),
    }
    out["E"] = out["E_w"] + out["E_c"]
    out["dE_dt"] = energy_rate(model, y, load)
    rhs_terms = [out["Q"], -out["D_rearrangement"], -out["D_uptake"], -out["D_diffusion"],
                 out["influx"], out["external_work"]]
    res = out["dE_dt"] - sum(rhs_terms)
    scale = max([abs(x) for x in rhs_terms] + [abs(out["dE_dt"])])
    out["energy_residual"] = res
    out["energy_residual_rel"] = res / scale if scale > 0 else 0.0
    return out
