r"""Anisotropic proliferation and apoptosis of Araujo & McElwain (2004), ``law = "araujo2004"``.

Araujo & McElwain (2004), *A linear-elastic model of anisotropic tumour growth* (the
paper's reference ``araujo2004linear``), as quoted in the paper's Eq. ``eq:Arajo_gamma``:

.. math::

   \boldsymbol\Gamma = q\,\mathrm{diag}(\eta_r, \eta_\theta, \eta_\theta)
                     - h\,\mathrm{diag}(\zeta_r, \zeta_\theta, \zeta_\theta),
   \qquad \eta_r + 2\eta_\theta = 1, \quad \zeta_r + 2\zeta_\theta = 1,

with q the proliferation and h the apoptosis rate, set by the nutrient, and the
*strain multipliers* η, ζ prescribed functions of the stress anisotropy
:math:`\sigma_{rr} - \sigma_{\theta\theta}`.

Reduction to a spheroid (and what is assumed)
---------------------------------------------
The paper fixes the structure above but not q, h or the multiplier functions, and the
source was not available; the package **assumes** (the simplest forms with the stated
properties, not the source's):

.. math::

   q = q_0\,c, \qquad h = h_0, \\
   \eta_r = \tfrac13\bigl(1 + 2a_\eta\tau\bigr),\ \eta_\theta = \tfrac13(1 - a_\eta\tau),
   \qquad
   \zeta_r = \tfrac13\bigl(1 - 2a_\zeta\tau\bigr),\ \zeta_\theta = \tfrac13(1 + a_\zeta\tau),
   \qquad \tau = \tanh\frac{\sigma_{rr} - \sigma_{\theta\theta}}{\sigma_{ref}},

so proliferation is aligned with, and apoptosis against, the less compressed direction
(with :math:`0 \le a \le 1/2` every multiplier lies in [0, 1] and they sum to 1). Then

.. math::

   \gamma = \operatorname{tr}\boldsymbol\Gamma = q - h = q_0 c - h_0, \qquad
   \Gamma_{D,rr} = \tfrac23\,(a_\eta q + a_\zeta h)\,\tau, \qquad
   \Gamma_{D,\theta\theta} = -\tfrac12\Gamma_{D,rr} .

*Energy.* The rearrangement dissipation :math:`\sigma_D:\Gamma_D = (\sigma_{rr} -
\sigma_{\theta\theta})\Gamma_{D,rr} = \tfrac23(a_\eta q + a_\zeta h)(\sigma_{rr} -
\sigma_{\theta\theta})\tau \ge 0` with these multipliers, but the volumetric rate
:math:`q - h` is not tied to the energy bracket of Eq. ``Q equation``, so the law is not
energy-dissipative in the sense of the paper (the growth coupling Q can be positive).

*Closed forms.* With uniform nutrient (c = 1) and a stress-free start the growth is
isotropic and stays so: :math:`V(t) = V_0 e^{(q_0 - h_0)t}`. Free growth has a finite
equilibrium when :math:`h_0 > 0`: the mean of :math:`q_0 c` over a large spheroid falls
like the diffusion length over R, so the volume stops growing where it equals
:math:`h_0`. η, k and β are not read (reported as ignored).
"""

from __future__ import annotations

import numpy as np

from .base import GrowthLaw, LawParameter, register_growth_law

__all__ = ["ARAUJO2004", "araujo2004_rates"]


def araujo2004_rates(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi, R,
                     tumour, theta):
    r"""(γ, Γ_D,rr, Γ_D,θθ) of the Araujo–McElwain form [1/day].

    theta = (q0, h0, a_eta, a_zeta, sigma_ref): γ = q − h with q = q₀c, h = h₀, and
    Γ_D,rr = (2/3)(a_η q + a_ζ h) tanh((σ_rr − σ_θθ)/σ_ref), Γ_D,θθ = −Γ_D,rr/2.
    """
    q0 = theta[0]
    h0 = theta[1]
    a_eta = theta[2]
    a_zeta = theta[3]
    sigma_ref = theta[4]
    q = q0 * c
    h = h0 + 0.0 * c
    tau = np.tanh((sigma_rr - sigma_tt) / sigma_ref)
    # Gamma = q diag(eta_r, eta_t, eta_t) - h diag(zeta_r, zeta_t, zeta_t) with the
    # multipliers of the module docstring; its trace and deviatoric part, written out
    # (exactly isotropic when sigma_rr = sigma_tt):
    gamma = q - h
    G_rr = (2.0 / 3.0) * (a_eta * q + a_zeta * h) * tau
    return gamma, G_rr, -0.5 * G_rr


ARAUJO2004 = register_growth_law(GrowthLaw(
    name="araujo2004",
    rates=araujo2004_rates,
    parameters=(
        LawParameter("q0", "1/day", "proliferation rate at c = 1 (q = q0 c)", 1.0,
                     (0.0, 100.0), "linear"),
        LawParameter("h0", "1/day", "apoptosis rate (h = h0)", 0.3, (0.0, 100.0), "linear"),
        LawParameter("a_eta", "1", "anisotropy of proliferation, 0..1/2 (0: isotropic)",
                     0.25, (0.0, 0.5), "linear"),
        LawParameter("a_zeta", "1", "anisotropy of apoptosis, 0..1/2 (0: isotropic)", 0.25,
                     (0.0, 0.5), "linear"),
        LawParameter("sigma_ref", "mu", "stress-anisotropy scale of the multipliers", 0.2,
                     (1e-6, 100.0), "log"),
    ),
    citation=("Araujo & McElwain (2004), A linear-elastic model of anisotropic tumour "
              "growth (paper ref. araujo2004linear); structure of Gamma as in Olaranont "
              "et al., Eq. eq:Arajo_gamma"),
    dissipative=False,
    uses=(),
    reads_nutrient=True,
    assumptions=("The source was not available and the paper does not fix q, h or the "
                 "multipliers. Assumed: q = q0 c, h = h0, multipliers "
                 "eta_r = (1 + 2 a_eta tau)/3, zeta_r = (1 - 2 a_zeta tau)/3 with "
                 "tau = tanh((sigma_rr - sigma_tt)/sigma_ref)."),
    description="proliferation q = q0 c minus apoptosis h0, anisotropic by sigma_rr - sigma_tt",
))
