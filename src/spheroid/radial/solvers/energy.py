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
spatial discretisation error of the budget only (no time-step error: refining Δt alone
leaves it unchanged) and converges to 0 at second order under grid refinement.

**Influx.** :math:`\Phi_{in}` is the nutrient energy that the discrete boundary
condition :math:`c_N = 1` supplies (:func:`boundary_influx`): the finite-volume flux
through the last face plus the uptake and dilution of the boundary half-cell, whose c is
held fixed. It agrees with the continuum :math:`4\pi R^2 D\rho\,\mathcal E_c'\partial_r c`
to O(h²) where the nutrient is quasi-steady at the boundary and stays consistent with the
discrete dE/dt where it is not: at t = 0 and right after a load switch the continuum
rate Dc/Dt jumps at r = R (held at 0 on the boundary, the interior rate inside), and a
one-sided :math:`\partial_\xi c` there left an O(h) residual (N = 100, Table 1
compressible 1 % gel released at day 26: 1.9 % at t = 0, 1.2 % on the switch's T⁺ row;
now 1e-10 and 1.5e-5).

**At a load switch** (compressible model: the jump of :mod:`.solvers.quasistatic` or of
the damped scheme's :mod:`.solvers.compressible_elastic`) the
solution has two rows at the switch time T: T⁻ is budgeted under the old load, T⁺ under
the new one, and each row's dE/dt is the one-sided rate of its side. The jump between
them is not a rate: its energy change ``dE`` = E(T⁺) − E(T⁻) = ``W_load`` − ``D_jump``
(work of the new load minus the jump's dissipation, ≥ 0) is booked per switch in
``Solution.stats["switches"]``, so that E(t₂) − E(t₁) = ∫ dE/dt dt + Σ dE over the
switches in (t₁, t₂].

All integrals are over the current tumour :math:`B_t`, :math:`dV = 4\pi r^2 dr =
4\pi R^3\xi^2 d\xi`; energies in μ·µm³, rates in μ·µm³/day.

**Per growth law.** The identity above is kinematics: it holds for every growth law
(:mod:`spheroid.model.growth`) once γ and :math:`\Gamma_D` are the law's, and the residual
converges to 0 at second order for every law. What distinguishes a law the paper calls
*energy-dissipative* is the sign of its two growth terms, pointwise:

* the growth coupling density :math:`q = -\gamma\,B`, with the energy bracket
  :math:`B = \rho(\mathcal E_c'c - \mathcal E_c) + \sigma_N - J_e^{-1}W`, must be
  :math:`\le 0` (the law grows only where B > 0 and shrinks only where B < 0; the
  paper's law γ = ηcB gives :math:`q = -\eta c B^2`);
* the rearrangement density :math:`\sigma_D:\Gamma_D` must be :math:`\ge 0`.

:func:`energy_budget` reports, besides the terms of the identity, ``Q_generating`` =
:math:`\int\max(q, 0)\,dV` and ``D_rearrangement_negative`` =
:math:`\int\min(\sigma_D:\Gamma_D, 0)\,dV` — the parts of the budget where energy is
*created* by growth — and where they are largest (``xi_Q_generating``,
``xi_D_rearrangement_negative``, ξ = r/R; NaN where there is none). Both are 0 for a
dissipative law; a non-dissipative law shows here where its budget fails.
"""

from __future__ import annotations

import math

import numpy as np

from ...model import constitutive as cm
from .grid import d_xi, nutrient_boundary_flux, nutrient_operator_apply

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
    "energy_bracket",
    "dissipation_densities",
    "law_rates",
    "BUDGET_TERMS",
]

#: names of the diagnostics returned by :func:`energy_budget`
BUDGET_TERMS = ("E_w", "E_c", "E", "dE_dt", "Q", "D_rearrangement", "D_uptake",
                "D_diffusion", "influx", "external_work", "energy_residual",
                "energy_residual_rel", "Q_generating", "D_rearrangement_negative",
                "xi_Q_generating", "xi_D_rearrangement_negative")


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


def boundary_influx(xi, R, c, rho, k, D, *, gamma_c, gamma) -> float:
    r"""Energy influx of the nutrient through r = R [μ µm³/day]: the continuum
    :math:`\Phi_{in} = 4\pi R^2 D\rho\,\mathcal E_c'(c)\,\partial_r c\,|_{r=R}` as the
    discrete system has it,

    .. math::

       \Phi_{in}^h = 4\pi R^3\,\mathcal E_c'(c_N)\Bigl[\frac{D}{R^2}\,a_{N-1/2}
           (c_N - c_{N-1}) + \frac h2\,\rho_N(\gamma_c + \gamma_N)\,c_N\Bigr],

    the nutrient the Dirichlet condition :math:`c_N = 1` supplies: the finite-volume flux
    through the last face :math:`\xi_{N-1/2}` (:func:`.solvers.grid.nutrient_boundary_flux`)
    plus what the boundary half-cell (weight h/2 of the energy quadrature) takes up and
    dilutes while c_N is held fixed. For a smooth c it differs from the continuum flux by
    :math:`-4\pi R^3\tfrac h2\rho\,\mathcal E_c'\,Dc/Dt|_{\xi=1} + O(h^2)`, i.e. it is a
    second-order approximation of :math:`\Phi_{in}` wherever the nutrient is quasi-steady
    at the boundary (Dc/Dt = 0 there), and the one consistent with the discrete dE/dt
    where it is not: at t = 0 (c = 1 everywhere) and right after a load switch, where the
    continuum Dc/Dt jumps at r = R (0 on the boundary, the interior rate inside) and a
    one-sided :math:`\partial_\xi c` would leave an O(h) residual in the identity.

    Parameters
    ----------
    xi, c, rho : ndarray
        Grid, nutrient and density (ρ = 1/J_e; 1 for the incompressible model).
    R : float
        Radius [µm].
    k, D, gamma_c : float
        Chemical-energy coefficient [μ], diffusivity [µm²/day], uptake rate [1/day].
    gamma : float
        Growth rate γ at ξ = 1 [1/day] (the dilution of the boundary half-cell).
    """
    h = xi[1] - xi[0]
    flux = D / (R * R) * nutrient_boundary_flux(xi, rho, c)
    half_cell = 0.5 * h * rho[-1] * (gamma_c + gamma) * c[-1]
    return float(4.0 * math.pi * R**3 * cm.chemical_energy_derivative(c[-1], k)
                 * (flux + half_cell))


def energy_bracket(c, rho, sigma_N, W, J_e, k):
    r"""The bracket of the growth coupling (paper Eq. ``Q equation``) [μ]:
    :math:`B = \rho(\mathcal E_c'c - \mathcal E_c) + \sigma_N - J_e^{-1}W`."""
    chem = rho * (cm.chemical_energy_derivative(c, k) * c - cm.chemical_energy(c, k))
    return chem + sigma_N - W / J_e


def dissipation_densities(gamma, Gamma_D_rr, Gamma_D_tt, fields, k):
    r"""Local growth-coupling density :math:`q = -\gamma B` and rearrangement
    dissipation :math:`\sigma:\Gamma_D = \sigma_{rr}\Gamma_{D,rr} +
    2\sigma_{\theta\theta}\Gamma_{D,\theta\theta}` [μ/day].

    A dissipative law has q ≤ 0 and σ:Γ_D ≥ 0 everywhere. ``fields`` holds ``c``,
    ``rho``, ``sigma_N``, ``W``, ``J_e``, ``sigma_rr``, ``sigma_tt`` (as
    ``output_fields``).
    """
    B = energy_bracket(fields["c"], fields["rho"], fields["sigma_N"], fields["W"],
                       fields["J_e"], k)
    q = -gamma * B
    d_rearr = fields["sigma_rr"] * Gamma_D_rr + 2.0 * fields["sigma_tt"] * Gamma_D_tt
    return q, d_rearr


def _model_law(model):
    """(law, theta) of a semi-discretisation (the paper's law when it carries none)."""
    from ...model.growth import growth_law

    law = getattr(model, "law", None) or growth_law("paper")
    theta = getattr(model, "theta", None)
    if theta is None:
        theta = law.theta()
    return law, theta


def law_rates(law, theta, fields, xi, R, parameters):
    """(γ, Γ_D,rr, Γ_D,θθ) of ``law`` at the saved ``fields`` of a state."""
    from ...model.growth import tumour_array

    f = fields
    return law.rates(f["c"], f["J_e"], f["J_g"], f["fe_r"], f["fe_theta"], f["sigma_rr"],
                     f["sigma_tt"], f["p"], f["rho"], xi, R, tumour_array(parameters),
                     np.asarray(theta, dtype=float))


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
    """Discrete :math:`E = E_w + E_c` of state y (a model with a grid of its own gives
    it as ``discrete_energy``)."""
    if hasattr(model, "discrete_energy"):
        return model.discrete_energy(y)
    w, rho = _energy_densities(model, y)
    c = y[model.c_slice]
    R = float(y[-1])
    return sphere_integral(model.xi, R, w) + chemical_energy(model.xi, R, c, rho, model.p.k)


def semi_discrete_rate(model, y, load) -> np.ndarray:
    """dy/dt of the semi-discretisation: explicit part plus the implicit nutrient operator."""
    if hasattr(model, "semi_discrete_rate"):
        return model.semi_discrete_rate(y, load)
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
    law, theta = _model_law(model)
    _, G_rr, G_tt = law_rates(law, theta, f, xi, R, par)
    q, d_rearr = dissipation_densities(f["gamma"], G_rr, G_tt, f, par.k)
    out = {
        "E_w": elastic_energy(xi, R, f["W"], J),
        "E_c": chemical_energy(xi, R, c, rho, par.k),
        "Q": growth_coupling(xi, R, f["gamma"], c, rho, f["sigma_N"], f["W"], J, par.k),
        "D_rearrangement": sphere_integral(xi, R, d_rearr),
        "D_uptake": uptake_dissipation(xi, R, c, rho, par.k, par.gamma_c),
        "D_diffusion": diffusion_dissipation(xi, R, c, rho, par.k, par.D),
        "influx": boundary_influx(xi, R, c, rho, par.k, par.D, gamma_c=par.gamma_c,
                                  gamma=float(f["gamma"][-1])),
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
    # where growth creates energy (0 for a dissipative law): the budget's failure points
    q_pos = np.maximum(q, 0.0)
    d_neg = np.minimum(d_rearr, 0.0)
    out["Q_generating"] = sphere_integral(xi, R, q_pos)
    out["D_rearrangement_negative"] = sphere_integral(xi, R, d_neg)
    out["xi_Q_generating"] = float(xi[np.argmax(q_pos)]) if q_pos.max() > 0 else math.nan
    out["xi_D_rearrangement_negative"] = (float(xi[np.argmin(d_neg)]) if d_neg.min() < 0
                                          else math.nan)
    return out
