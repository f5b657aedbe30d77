r"""Stress-dependent isotropic growth of Garcia et al. (2017), ``law = "garcia2017"``.

Garcia et al. (2017), *Contraction and stress-dependent growth shape the forebrain of the
early chicken embryo* (the paper's reference ``garcia2017contraction``), as quoted in the
paper's Sec. 3.3 (the source itself was not available to the package authors):

.. math::

   \frac{d\mathbf F_g}{dt} = \boldsymbol\Gamma\mathbf F_g, \qquad
   \boldsymbol\Gamma = (g_0 + g_\sigma\bar\sigma)\,\mathbf I .

Reduction to a spheroid
-----------------------
The growth velocity gradient is isotropic, so the rearrangement vanishes,
:math:`\boldsymbol\Gamma_D = 0`, and the volumetric rate is its trace,

.. math:: \gamma = \operatorname{tr}\boldsymbol\Gamma = 3\,(g_0 + g_\sigma\bar\sigma)
   \quad [1/\text{day}].

*The factor 3.* The paper's text writes :math:`\gamma := g_0 + g_\sigma\bar\sigma`, which
drops the factor 3 of the trace (its own Eq. ``eq:Gamma_decomp`` defines
:math:`\gamma = \operatorname{tr}\tilde{\boldsymbol\Gamma}`). This package uses the
trace, so that :math:`\mathbf F_g` grows as Garcia et al. prescribe: each stretch grows
at the rate :math:`g_0 + g_\sigma\bar\sigma`, and free growth from a stress-free
spheroid is :math:`R(t) = R_0 e^{g_0 t}` (volume :math:`V_0 e^{3 g_0 t}`).

*The stress* :math:`\bar\sigma`. Garcia et al. use the average in-plane stress of the
neural-tube wall (a shell), non-dimensionalised. The spheroid analogue of "in-plane" is
the tangential (hoop) direction of the spherical shells r = const, so
:math:`\bar\sigma = \sigma_{\theta\theta}` [μ] (the mean of the two equal in-plane
principal stresses). Tension (σ̄ > 0) speeds growth, compression slows it and can
reverse it.

Free growth keeps the spheroid stress-free (uniform isotropic growth), so R grows
exponentially forever: there is no finite free-growth equilibrium. The law does not read
the nutrient, η, k or β (they are reported as ignored); it is not energy-dissipative in
the sense of the paper (γ is not a non-negative multiple of the energy bracket of
Eq. ``Q equation``; the paper notes that the energy change was not considered).
"""

from __future__ import annotations

from .base import GrowthLaw, LawParameter, register_growth_law

__all__ = ["GARCIA2017", "garcia2017_rates"]


def garcia2017_rates(c, J_e, J_g, fe_r, fe_theta, sigma_rr, sigma_tt, p, rho, xi, R,
                     tumour, theta):
    r"""(γ, Γ_D,rr, Γ_D,θθ) = (3(g₀ + g_σ σ_θθ), 0, 0) [1/day]; theta = (g0, g_sigma)."""
    g0 = theta[0]
    g_sigma = theta[1]
    gamma = 3.0 * (g0 + g_sigma * sigma_tt)
    zero = 0.0 * gamma
    return gamma, zero, zero


GARCIA2017 = register_growth_law(GrowthLaw(
    name="garcia2017",
    rates=garcia2017_rates,
    parameters=(
        LawParameter("g0", "1/day", "baseline growth rate of each stretch (gamma = 3 g0 "
                     "without stress)", 0.05, (0.0, 10.0), "linear"),
        LawParameter("g_sigma", "1/(day*mu)", "stress sensitivity of the growth rate "
                     "(sigma_bar = hoop stress sigma_tt)", 0.5, (0.0, 100.0), "linear"),
    ),
    citation=("Garcia et al. (2017), Contraction and stress-dependent growth shape the "
              "forebrain of the early chicken embryo (paper ref. garcia2017contraction); "
              "form as quoted in Olaranont et al., Sec. 3.3"),
    dissipative=False,
    uses=(),
    reads_nutrient=False,
    assumptions=("The source was not available; the form is the paper's quotation, with "
                 "gamma = tr Gamma = 3 (g0 + g_sigma sigma_bar) (the paper's text drops the "
                 "factor 3). sigma_bar, the in-plane wall stress of a shell in the source, "
                 "is taken as the hoop stress sigma_tt of the spheroid."),
    description="isotropic growth Gamma = (g0 + g_sigma sigma_bar) I, sigma_bar = sigma_tt",
))
