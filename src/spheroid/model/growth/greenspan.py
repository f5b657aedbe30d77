r"""A Greenspan-type law with apoptotic and necrotic sinks, ``law = "greenspan"``.

The class of laws the paper's Discussion contrasts with: Greenspan (1972), *Models for
the growth of a solid tumor by diffusion*, Stud. Appl. Math. 51, and its continuum
descendants (e.g. Byrne & Chaplain; Cristini, Lowengrub & Nie 2003): cells proliferate
in proportion to the nutrient, die at a constant apoptotic rate, and where the nutrient
falls below a threshold the tissue is necrotic and is lost at a further rate. Such laws
give a finite equilibrium size without any external load.

Form
----

.. math::

   \gamma = \lambda_M c - \lambda_A - \lambda_N\,H_\epsilon(c_N - c), \qquad
   H_\epsilon(x) = \tfrac12\bigl(1 + \tanh(x/\epsilon)\bigr) \quad [1/\text{day}],

with the mitosis rate :math:`\lambda_M`, the apoptosis rate :math:`\lambda_A`, the
necrotic volume-loss rate :math:`\lambda_N`, the necrotic threshold :math:`c_N` and the
width ε of the smoothed Heaviside (a sharp switch would make γ discontinuous in c; the
package's laws must be smooth arithmetic, and ε → 0 recovers the sharp core). This is
the generic form of the class, written by the package, not a formula copied from one
paper. Tissue rearrangement is the paper's (Eq. ``eq:gamma_D``) at the rate β of
``[parameters]``: Greenspan's tissue is a fluid, the limit β → ∞; β = 0 is a purely
elastic tissue.

Reduction to a spheroid and closed forms
----------------------------------------
γ is isotropic and local. Without mitosis and necrosis (:math:`\lambda_M = \lambda_N =
0`) it is the constant :math:`-\lambda_A`: :math:`V(t) = V_0 e^{-\lambda_A t}`; with
uniform nutrient c = 1 > c_N (and ε small) it is :math:`\lambda_M - \lambda_A`. Under
free growth the volume rate :math:`\int\gamma\,dV` turns negative once the mean of
:math:`\lambda_M c` over the spheroid (∝ L/R for R ≫ L) falls below the sinks, so there
is a finite free-growth equilibrium whenever :math:`\lambda_A > 0` or
:math:`\lambda_N > 0` — the property the paper's law does not have. η and k are not
read (reported as ignored). Not energy-dissipative in the sense of the paper.
"""

from __future__ import annotations

import numpy as np

from ..constitutive import rearrangement_rates
from .base import GrowthLaw, LawParameter, register_growth_law

__all__ = ["GREENSPAN", "greenspan_rates"]


def greenspan_rates(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi, R,
                    tumour, theta):
    r"""(γ, Γ_D,rr, Γ_D,θθ) [1/day]; theta = (lambda_M, lambda_A, lambda_N, c_N, eps_N).

    γ = λ_M c − λ_A − λ_N H_ε(c_N − c); Γ_D the paper's rearrangement at rate β.
    """
    lambda_M = theta[0]
    lambda_A = theta[1]
    lambda_N = theta[2]
    c_N = theta[3]
    eps_N = theta[4]
    beta = tumour[4]
    necrotic = 0.5 * (1.0 + np.tanh((c_N - c) / eps_N))
    gamma = lambda_M * c - lambda_A - lambda_N * necrotic
    G_rr, G_tt = rearrangement_rates(fe_r, fe_theta, beta)
    return gamma, G_rr, G_tt


GREENSPAN = register_growth_law(GrowthLaw(
    name="greenspan",
    rates=greenspan_rates,
    parameters=(
        LawParameter("lambda_M", "1/day", "mitosis rate at c = 1", 1.0, (0.0, 100.0),
                     "linear"),
        LawParameter("lambda_A", "1/day", "apoptosis rate", 0.1, (0.0, 100.0), "linear"),
        LawParameter("lambda_N", "1/day", "volume-loss rate of necrotic tissue", 0.5,
                     (0.0, 100.0), "linear"),
        LawParameter("c_N", "1", "nutrient level below which tissue is necrotic", 0.2,
                     (0.0, 1.0), "linear"),
        LawParameter("eps_N", "1", "width of the smoothed necrotic switch", 0.02,
                     (1e-4, 1.0), "log"),
    ),
    citation=("Greenspan (1972), Models for the growth of a solid tumor by diffusion, Stud. "
              "Appl. Math. 51:317-340, and its continuum descendants; the generic "
              "Greenspan-type form contrasted in Olaranont et al., Discussion"),
    dissipative=False,
    uses=("beta",),
    reads_nutrient=True,
    assumptions=("Generic form of the class (not one paper's formula): gamma = lambda_M c "
                 "- lambda_A - lambda_N H(c_N - c), H a tanh-smoothed Heaviside of width "
                 "eps_N; rearrangement as in the paper at rate beta."),
    description="Greenspan-type: mitosis lambda_M c minus apoptosis and a necrotic sink",
))
