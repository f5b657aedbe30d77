r"""Stretch-driven isotropic growth of Budday et al. (2015), ``law = "budday2015"``.

Budday et al. (2015), *Size and curvature regulate pattern selection in the mammalian
brain* (the paper's reference ``budday2015size``): the white-matter core grows
isotropically, driven by the elastic stretch the growing cortex imposes on it. As
quoted in the paper's Sec. 3.3:

.. math::

   \mathbf F_g = J_g^{1/3}\mathbf I, \qquad \frac{dJ_g}{dt} = G_w\,(J_e - 1),

with :math:`G_w` [1/day] the axon elongation rate.

The critical-stretch variant
----------------------------
Stretch-driven growth in the brain models of Budday and co-workers is usually written
with a critical value below which nothing grows (growth is switched on by excess
stretch, "activated by an excess elastic stretch" in the paper's words), while the
paper's quotation, used by default, is symmetric: :math:`G_w(J_e - 1)` grows under
tension and shrinks under compression. The source could not be checked, so both are
offered through two law parameters instead of a silent choice:

.. math::

   \frac{dJ_g}{dt} = G_w\,g(J_e - J_{crit}), \qquad
   g(x) = x + s\,\max(-x, 0),

with the critical volume ratio :math:`J_{crit}` (``J_crit``, default 1) and the switch
``one_sided`` = s (0, default: the paper's symmetric form; 1: no growth, and no
shrinkage, below :math:`J_{crit}`, the thresholded form). Defaults reproduce the paper's
quotation exactly.

Reduction to a spheroid
-----------------------
Isotropic growth, so :math:`\boldsymbol\Gamma_D = 0`; with :math:`dJ_g/dt = \gamma J_g`
(paper Eq. ``eq:Jg_evol``) the volumetric rate is

.. math:: \gamma = G_w\,\frac{g(J_e - J_{crit})}{J_g} \quad [1/\text{day}]

(below with the defaults, :math:`g(J_e - 1) = J_e - 1`).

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

import numpy as np

from .base import GrowthLaw, LawParameter, register_growth_law

__all__ = ["BUDDAY2015", "budday2015_rates"]


def budday2015_rates(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi, R,
                     tumour, theta):
    r"""(γ, Γ_D,rr, Γ_D,θθ) = (G_w g(J_e − J_crit)/J_g, 0, 0) [1/day];
    theta = (G_w, J_crit, one_sided); g(x) = x + s max(−x, 0)."""
    G_w = theta[0]
    J_crit = theta[1]
    one_sided = theta[2]
    x = J_e - J_crit
    gamma = G_w * (x + one_sided * 0.5 * (np.abs(x) - x)) / J_g
    zero = 0.0 * gamma
    return gamma, zero, zero


BUDDAY2015 = register_growth_law(GrowthLaw(
    name="budday2015",
    rates=budday2015_rates,
    parameters=(
        LawParameter("G_w", "1/day", "axon elongation rate: dJ_g/dt = G_w (J_e - 1)", 1.0,
                     (0.0, 1000.0), "linear"),
        LawParameter("J_crit", "1", "critical elastic volume ratio of the stretch drive "
                     "(1: the paper's quotation)", 1.0, (0.5, 2.0), "linear"),
        LawParameter("one_sided", "1", "0: symmetric G_w (J_e - J_crit) (the paper's "
                     "quotation); 1: no growth below J_crit (critical-stretch threshold)",
                     0.0, (0.0, 1.0), "linear"),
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
    assumptions=("The source was not available; by default the form is the paper's "
                 "quotation dJ_g/dt = G_w (J_e - 1) for every J_e. The critical-stretch "
                 "form usual in Budday et al.'s brain models is offered through J_crit "
                 "and one_sided = 1 (no growth below J_crit)."),
    description="isotropic stretch-driven growth dJ_g/dt = G_w (J_e - 1)",
))
