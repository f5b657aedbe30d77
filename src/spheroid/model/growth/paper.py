r"""The paper's growth law (Olaranont, Wei, Lowengrub & Wu, Sec. 3.4), the default.

.. math::

   \gamma = \eta c\left(\tfrac12 k\rho c^2 + \sigma_N - J_e^{-1}W\right),\qquad
   \boldsymbol\Gamma_D = \beta\,\boldsymbol\sigma_D\text{-aligned rearrangement
   (Eq. eq:gamma_D)}

with the incompressible form :math:`\gamma = \eta c(\tfrac12 k c^2 - (p - I_1/3 + W))`.
Both are the formulas of :mod:`spheroid.model.constitutive`, called here, not re-written.
"""

from __future__ import annotations

import math

from ..constitutive import (
    growth_rate_compressible,
    growth_rate_incompressible,
    rearrangement_rates,
)
from .base import GrowthLaw, register_growth_law

__all__ = ["PAPER", "paper_rates"]


def paper_rates(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi, R, tumour,
                theta):
    """(γ, Γ_D,rr, Γ_D,θθ) of the paper's law; K = NaN selects the incompressible form."""
    eta = tumour[0]
    k = tumour[1]
    beta = tumour[4]
    K = tumour[5]
    if math.isnan(K):
        gamma = growth_rate_incompressible(c, p, fe_r, fe_theta, eta, k)
    else:
        gamma = growth_rate_compressible(c, fe_r, fe_theta, eta, k, K)
    G_rr, G_tt = rearrangement_rates(fe_r, fe_theta, beta)
    return gamma, G_rr, G_tt


PAPER = register_growth_law(GrowthLaw(
    name="paper",
    rates=paper_rates,
    parameters=(),
    citation=("Olaranont, Wei, Lowengrub & Wu, Chemomechanical regulation of growing "
              "tissues from a thermodynamically-consistent framework and its application "
              "to tumor spheroid growth, Sec. 3.4 (gamma) and Eq. eq:gamma_D (Gamma_D)"),
    dissipative=True,
    uses=("eta", "k", "beta", "K"),
    description="energy-derived volumetric growth with rearrangement at rate beta",
))
