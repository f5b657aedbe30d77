r"""Stress-inhibited nutrient-driven growth after Yan et al. (2021), ``law = "yan2021"``.

Yan, Ramirez-Guerrero, Lowengrub & Wu (2021), *Stress generation, relaxation and size
control in confined tumor growth* (the paper's reference ``yan2021stress``), the
predecessor of the paper's model: nutrient-driven proliferation, inhibited by
compressive stress through a Hill (Michaelis–Menten for n = 1) function, and apoptosis,
with stress relaxation. The paper says only that neither its relaxation nor its
mechanical feedback was energy dissipative; the source itself was not available, so the
form below is **assumed** from that description, not copied from the source.

Form (assumed)
--------------

.. math::

   \gamma = \frac{\lambda_p\,c}{1 + (s/s_0)^{n}} - \lambda_A, \qquad
   s = \max(-\sigma_N, 0) \quad [\mu],

the compressive part of the normal stress average :math:`\sigma_N =
(\sigma_{rr} + 2\sigma_{\theta\theta})/3`, with the proliferation rate
:math:`\lambda_p`, the half-inhibition stress :math:`s_0`, the Hill exponent n and the
apoptosis rate :math:`\lambda_A` [1/day]. Stress relaxation: Yan et al. relax the stress
with an adaptive reference map, which the paper (Discussion) relates to its own
rearrangement — both give Maxwell viscoelasticity when linearised. The package
therefore uses the paper's rearrangement :math:`\boldsymbol\Gamma_D` (Eq.
``eq:gamma_D``) at the rate β of ``[parameters]`` (0 switches it off).

What the paper says, and the exponent
-------------------------------------
The paper's introduction describes its authors' earlier model (this one and Wei et al.
2023) as nutrient-driven growth regulated by local compressive stress "through
Michaelis–Menten kinetics", i.e. the exponent n = 1; its Discussion lists the same
reference among "Hill-type forms" of mechanical regulation, which includes n = 1 (a
Michaelis–Menten function is the Hill function of exponent 1). Nothing in the paper
supports another exponent, so the **default is n = 1** (Michaelis–Menten). The source
could not be checked, so the exponent stays a law parameter (``n_hill`` in [1, 8]; fit
it, or set 2 for a steeper switch). Earlier versions of the package defaulted to n = 2
without a reason; the bundled growth-law comparisons (``compare-*-yan2021``) state
``n_hill = 2`` explicitly and keep their results.

Reduction to a spheroid and closed forms
----------------------------------------
γ is isotropic and local; with uniform nutrient (c = 1) and no stress it is the
constant :math:`\lambda_p - \lambda_A`, so :math:`V(t) = V_0 e^{(\lambda_p - \lambda_A)t}`;
with :math:`\lambda_p = 0`, :math:`V = V_0 e^{-\lambda_A t}` whatever the stress. Free
growth has a finite equilibrium when :math:`\lambda_A > 0` (the mean nutrient of a large
spheroid falls like L/R). η and k are not read (reported as ignored).

*Energy.* The rearrangement part dissipates (:math:`\sigma_D:\Gamma_D \ge 0`), but γ is
not a non-negative multiple of the energy bracket of Eq. ``Q equation``, so the law is
not energy-dissipative: the growth coupling Q is positive where the tumour grows against
a negative bracket (e.g. proliferating where elastic energy exceeds the chemical energy).
"""

from __future__ import annotations

import numpy as np

from ..constitutive import rearrangement_rates
from .base import GrowthLaw, LawParameter, register_growth_law

__all__ = ["YAN2021", "yan2021_rates"]


def yan2021_rates(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi, R,
                  tumour, theta):
    r"""(γ, Γ_D,rr, Γ_D,θθ) [1/day]; theta = (lambda_p, lambda_A, s0, n_hill).

    γ = λ_p c / (1 + (s/s₀)ⁿ) − λ_A with s = max(−σ_N, 0); Γ_D the paper's rearrangement
    at rate β (``tumour[4]``).
    """
    lambda_p = theta[0]
    lambda_A = theta[1]
    s0 = theta[2]
    n_hill = theta[3]
    beta = tumour[4]
    sigma_N = (sigma_rr + 2.0 * sigma_tt) / 3.0
    s = 0.5 * (np.abs(sigma_N) - sigma_N)  # max(-sigma_N, 0) without a branch
    gamma = lambda_p * c / (1.0 + (s / s0) ** n_hill) - lambda_A
    G_rr, G_tt = rearrangement_rates(fe_r, fe_theta, beta)
    return gamma, G_rr, G_tt


YAN2021 = register_growth_law(GrowthLaw(
    name="yan2021",
    rates=yan2021_rates,
    parameters=(
        LawParameter("lambda_p", "1/day", "proliferation rate at c = 1 without stress", 1.0,
                     (0.0, 100.0), "linear"),
        LawParameter("lambda_A", "1/day", "apoptosis rate", 0.2, (0.0, 100.0), "linear"),
        LawParameter("s0", "mu", "compressive stress that halves proliferation", 0.5,
                     (1e-6, 100.0), "log"),
        LawParameter("n_hill", "1", "Hill exponent of the stress inhibition (1: "
                     "Michaelis-Menten, as the paper describes the source)", 1.0, (1.0, 8.0),
                     "linear"),
    ),
    citation=("Yan, Ramirez-Guerrero, Lowengrub & Wu (2021), Stress generation, relaxation "
              "and size control in confined tumor growth (paper ref. yan2021stress); the "
              "form here is assumed from the paper's description (Sec. 3.3, Discussion)"),
    dissipative=False,
    uses=("beta",),
    reads_nutrient=True,
    assumptions=("The source was not available. Assumed: gamma = lambda_p c / (1 + "
                 "(s/s0)^n) - lambda_A with s = max(-sigma_N, 0); the adaptive-reference-map "
                 "relaxation of the source replaced by the paper's rearrangement at rate "
                 "beta (both linearise to Maxwell viscoelasticity). Exponent n = 1 "
                 "(Michaelis-Menten) by default, as the paper's introduction describes the "
                 "source; other exponents through the parameter n_hill."),
    description="nutrient-driven proliferation, Hill inhibition by compression, apoptosis",
))
