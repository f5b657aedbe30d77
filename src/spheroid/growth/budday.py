r"""Stretch-driven isotropic growth of Budday et al. (2015), ``law = "budday2015"``.

Budday et al. (2015), *Size and curvature regulate pattern selection in the mammalian
brain* (the paper's reference ``budday2015size``): the white-matter core grows
isotropically, driven by the elastic stretch the growing cortex imposes on it. As
quoted in the paper's Sec. 3.3:

.. math::

   \mathbf F_g = J_g^{1/3}\mathbf I, \qquad \frac{dJ_g}{dt} = G_w\,(J_e - 1),

with :math:`G_w` [1/day] the axon elongation rate.

Reduction to a spheroid
-----------------------
Isotropic growth, so :math:`\boldsymbol\Gamma_D = 0`; with :math:`dJ_g/dt = \gamma J_g`
(paper Eq. ``eq:Jg_evol``) the volumetric rate is

.. math:: \gamma = G_w\,\frac{J_e - 1}{J_g} \quad [1/\text{day}].

The paper notes that its own law reduces to this one when the chemical and elastic
energies balance, with :math:`G_w = K\eta J_g`.

*Compressible model only.* The law is driven by the elastic volume change
:math:`J_e - 1`, which the incompressible model fixes to 0: there the law would be
:math:`\gamma \equiv 0` whatever the load, so it is refused for
``model = "incompressible"``.

*What it predicts.* A spheroid has no growing cortex: a stress-free spheroid has
:math:`J_e = 1` and does not grow (free growth gives :math:`R(t) = R_0`; the law cannot
describe a free-growth curve). Under a constant pressure P the compressed tissue is
uniform, :math:`K(J_e - 1) = -P`, so :math:`dJ_g/dt = -G_w P/K` and

.. math:: R(t) = R(0)\,\bigl(1 - G_w P t / K\bigr)^{1/3},

a tumour that shrinks to zero at :math:`t = K/(G_w P)`; a gel (which only compresses a
tumour that grows) has no effect on a tumour that does not grow. The law does not read
the nutrient, η, k or β (reported as ignored). It is not energy-dissipative in the sense
of the paper.
"""

from __future__ import annotations

from .base import GrowthLaw, LawParameter, register_growth_law

__all__ = ["BUDDAY2015", "budday2015_rates"]


def budday2015_rates(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi, R,
                     tumour, theta):
    r"""(γ, Γ_D,rr, Γ_D,θθ) = (G_w (J_e − 1)/J_g, 0, 0) [1/day]; theta = (G_w,)."""
    G_w = theta[0]
    gamma = G_w * (J_e - 1.0) / J_g
    zero = 0.0 * gamma
    return gamma, zero, zero


BUDDAY2015 = register_growth_law(GrowthLaw(
    name="budday2015",
    rates=budday2015_rates,
    parameters=(
        LawParameter("G_w", "1/day", "axon elongation rate: dJ_g/dt = G_w (J_e - 1)", 1.0,
                     (0.0, 1000.0), "linear"),
    ),
    citation=("Budday et al. (2015), Size and curvature regulate pattern selection in the "
              "mammalian brain (paper ref. budday2015size); form as quoted in Olaranont "
              "et al., Sec. 3.3"),
    dissipative=False,
    models=("compressible",),
    uses=(),
    reads_nutrient=False,
    refusal=("it is driven by the elastic volume change J_e - 1, which the incompressible "
             "model fixes to 0 (the law would give gamma = 0 under every load); use "
             "model = \"compressible\" with a bulk modulus K"),
    assumptions=("The source was not available; the form is the paper's quotation "
                 "dJ_g/dt = G_w (J_e - 1) for every J_e (no threshold or one-sided "
                 "switch is added)."),
    description="isotropic stretch-driven growth dJ_g/dt = G_w (J_e - 1)",
))
