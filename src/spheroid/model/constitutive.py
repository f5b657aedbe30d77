r"""Constitutive model: elastic stresses, energies, growth law and rearrangement.

Radially symmetric fields: :math:`\mathbf F_e = \mathrm{diag}(f_{er}, f_{e\theta}, f_{e\theta})`,
:math:`J_e = f_{er} f_{e\theta}^2`, :math:`I_1 = f_{er}^2 + 2 f_{e\theta}^2`. Stresses are in
units of the tumour shear modulus (μ = 1), nutrient in units of c₀ (c₀ = 1).

Every formula of the model lives here once; solvers, diagnostics, the equilibrium solver
and the tests all call these functions. They take floats or NumPy arrays and use only
arithmetic, so they also compile under Numba.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "fe_r_incompressible",
    "elastic_jacobian",
    "first_invariant",
    "strain_energy_incompressible",
    "strain_energy_compressible",
    "sigma_rr_incompressible",
    "sigma_tt_incompressible",
    "sigma_rr_compressible",
    "sigma_tt_compressible",
    "normal_stress_average",
    "chemical_energy",
    "chemical_energy_derivative",
    "chemical_energy_second_derivative",
    "growth_rate_incompressible",
    "growth_rate_compressible",
    "rearrangement_rates",
    "rearrangement_dissipation",
    "steady_nutrient",
    "gel_traction",
    "gel_traction_derivative",
]


def fe_r_incompressible(fe_theta):
    r"""Radial elastic stretch of an incompressible tissue, :math:`f_{er} = f_{e\theta}^{-2}` (J_e = 1)."""
    return 1.0 / (fe_theta * fe_theta)


def elastic_jacobian(fe_r, fe_theta):
    r"""Elastic volume ratio :math:`J_e = f_{er} f_{e\theta}^2` (density :math:`\rho = 1/J_e`)."""
    return fe_r * fe_theta * fe_theta


def first_invariant(fe_r, fe_theta):
    r""":math:`I_1 = \mathrm{tr}(\mathbf F_e\mathbf F_e^T) = f_{er}^2 + 2 f_{e\theta}^2`."""
    return fe_r * fe_r + 2.0 * fe_theta * fe_theta


def strain_energy_incompressible(fe_r, fe_theta):
    r"""Neo-Hookean strain energy with :math:`J_e = 1`: :math:`W = \tfrac12 (I_1 - 3)` [μ]."""
    return 0.5 * (first_invariant(fe_r, fe_theta) - 3.0)


def strain_energy_compressible(fe_r, fe_theta, K):
    r"""Compressible neo-Hookean energy (paper Eq. ``eq:W_elas``, d = 3) [μ], per unit
    reference volume:

    .. math:: W = \tfrac12(J_e^{-2/3} I_1 - 3) + \tfrac12 K (J_e - 1)^2
    """
    J = elastic_jacobian(fe_r, fe_theta)
    return 0.5 * (J ** (-2.0 / 3.0) * first_invariant(fe_r, fe_theta) - 3.0) + 0.5 * K * (J - 1.0) ** 2


def sigma_rr_incompressible(fe_r, p):
    r"""Radial Cauchy stress, incompressible: :math:`\sigma_{rr} = f_{er}^2 - p` [μ]."""
    return fe_r * fe_r - p


def sigma_tt_incompressible(fe_theta, p):
    r"""Hoop Cauchy stress, incompressible: :math:`\sigma_{\theta\theta} = f_{e\theta}^2 - p` [μ]."""
    return fe_theta * fe_theta - p


def sigma_rr_compressible(fe_r, fe_theta, K):
    r"""Radial Cauchy stress (paper Eq. ``eq:str_rr_rescale``) [μ]:

    .. math:: \sigma_{rr} = \tfrac23 J_e^{-5/3}(f_{er}^2 - f_{e\theta}^2) + K(J_e - 1)
    """
    J = elastic_jacobian(fe_r, fe_theta)
    return (2.0 / 3.0) * J ** (-5.0 / 3.0) * (fe_r * fe_r - fe_theta * fe_theta) + K * (J - 1.0)


def sigma_tt_compressible(fe_r, fe_theta, K):
    r"""Hoop Cauchy stress (paper Eq. ``eq:str_tt_rescale``) [μ]:

    .. math:: \sigma_{\theta\theta} = \tfrac13 J_e^{-5/3}(f_{e\theta}^2 - f_{er}^2) + K(J_e - 1)
    """
    J = elastic_jacobian(fe_r, fe_theta)
    return (1.0 / 3.0) * J ** (-5.0 / 3.0) * (fe_theta * fe_theta - fe_r * fe_r) + K * (J - 1.0)


def normal_stress_average(sigma_rr, sigma_tt):
    r"""Normal stress average :math:`\sigma_N = \mathrm{tr}\,\sigma/3 = (\sigma_{rr} + 2\sigma_{\theta\theta})/3`."""
    return (sigma_rr + 2.0 * sigma_tt) / 3.0


def chemical_energy(c, k):
    r"""Chemical energy density per unit mass, :math:`\mathcal E_c = k c^2 / 2`."""
    return 0.5 * k * c * c


def chemical_energy_derivative(c, k):
    r""":math:`\mathcal E_c'(c) = k c` (derivative of :func:`chemical_energy` in c)."""
    return k * c


def chemical_energy_second_derivative(c, k):
    r""":math:`\mathcal E_c''(c) = k` (returned with the shape of ``c``)."""
    return k + 0.0 * c


def growth_rate_incompressible(c, p, fe_r, fe_theta, eta, k):
    r"""Volumetric growth rate of the incompressible model (Remark of Sec. 3.4):

    .. math:: \gamma = \eta c\left(\tfrac12 k c^2 - (p - I_1/3 + W)\right)

    with :math:`\sigma_N = I_1/3 - p` [1/day].
    """
    I1 = first_invariant(fe_r, fe_theta)
    W = 0.5 * (I1 - 3.0)
    return eta * c * (0.5 * k * c * c - (p - I1 / 3.0 + W))


def growth_rate_compressible(c, fe_r, fe_theta, eta, k, K):
    r"""Volumetric growth rate of the compressible model (Sec. 3.4 summary):

    .. math:: \gamma = \eta c\left(\tfrac12 k \rho c^2 + K(J_e - 1) - J_e^{-1} W\right),
       \quad \rho = 1/J_e

    (:math:`\sigma_N = K(J_e - 1)`) [1/day].
    """
    J = elastic_jacobian(fe_r, fe_theta)
    W = strain_energy_compressible(fe_r, fe_theta, K)
    return eta * c * (0.5 * k * c * c / J + K * (J - 1.0) - W / J)


def rearrangement_rates(fe_r, fe_theta, beta):
    r"""Components of the deviatoric (rearrangement) growth rate, paper Eq. ``eq:gamma_D``:

    .. math:: \Gamma_{D,rr} = \tfrac23\beta(f_{er}^2 - f_{e\theta}^2), \quad
              \Gamma_{D,\theta\theta} = \tfrac13\beta(f_{e\theta}^2 - f_{er}^2)

    Returns ``(Gamma_D_rr, Gamma_D_tt)`` [1/day].
    """
    s = fe_r * fe_r - fe_theta * fe_theta
    return (2.0 / 3.0) * beta * s, -(1.0 / 3.0) * beta * s


def rearrangement_dissipation(sigma_rr, sigma_tt, fe_r, fe_theta, beta):
    r"""Local rearrangement dissipation :math:`\sigma_D:\Gamma_D` [μ/day] (≥ 0 for β ≥ 0).

    In radial symmetry :math:`\sigma_D:\Gamma_D = \sigma:\Gamma_D
    = \tfrac23\beta(\sigma_{rr}-\sigma_{\theta\theta})(f_{er}^2 - f_{e\theta}^2)`.
    """
    G_rr, G_tt = rearrangement_rates(fe_r, fe_theta, beta)
    return sigma_rr * G_rr + 2.0 * sigma_tt * G_tt


def steady_nutrient(r, R, gamma_c, D):
    r"""Quasi-steady nutrient with uptake only (η = 0 or equilibrium, Supplement E):

    .. math:: c(r) = \frac{R \sinh(r\sqrt{\gamma_c/D})}{r \sinh(R\sqrt{\gamma_c/D})},
              \qquad c(0) = \frac{R\sqrt{\gamma_c/D}}{\sinh(R\sqrt{\gamma_c/D})}

    Parameters
    ----------
    r : array_like
        Radius [µm], 0 ≤ r ≤ R.
    R : float
        Tumour radius [µm].
    """
    r = np.asarray(r, dtype=float)
    a = np.sqrt(gamma_c / D)
    x = a * r
    aR = a * R
    # c = (R/r) e^{a(r-R)} (1 - e^{-2ar}) / (1 - e^{-2aR}): no overflow for large aR.
    denom = -np.expm1(-2.0 * aR)
    small = x < 1e-6
    xs = np.where(small, 1.0, x)
    c_big = (aR / xs) * np.exp(xs - aR) * (-np.expm1(-2.0 * xs)) / denom
    c_small = 2.0 * aR * np.exp(-aR) / denom * (1.0 + x * x / 6.0)
    return np.where(small, c_small, c_big)


def gel_traction(R, c_H, R_ref):
    r"""Compressive traction of a neo-Hookean gel on the spheroid (paper Eq. ``chforceEQ``):

    .. math:: F_{ext}(R) = \frac{c_H}{2}\left(5 - \frac{R_{ref}(R_{ref}^3 + 4R^3)}{R^4}\right)

    zero at the gel's stress-free radius :math:`R = R_{ref}` [μ].
    """
    return 0.5 * c_H * (5.0 - R_ref * (R_ref**3 + 4.0 * R**3) / R**4)


def gel_traction_derivative(R, c_H, R_ref):
    r""":math:`dF_{ext}/dR = \tfrac{c_H}{2}\,(4R_{ref}^4/R^5 + 4R_{ref}/R^2)` [μ/µm]."""
    return 0.5 * c_H * (4.0 * R_ref**4 / R**5 + 4.0 * R_ref / R**2)


def capsule_traction(R, mu_c, R_c, h):
    r"""Compressive traction [μ] of an elastic capsule on a spheroid of radius R [µm]: a
    neo-Hookean (incompressible) spherical shell of shear modulus :math:`\mu_c` [μ],
    stress-free inner radius :math:`R_c` and thickness h [µm], in contact once
    :math:`R > R_c` and inflated to the inner radius R (Adkins & Rivlin 1952; the
    capsules of Alessandri et al. 2013):

    .. math:: F = \mu_c\,[f(\lambda_b) - f(\lambda_a)], \quad
              f(\lambda) = \frac{2}{\lambda} + \frac{1}{2\lambda^4},\quad
              \lambda_a = \frac{R}{R_c}, \quad \lambda_b = \frac{b}{R_c + h},\quad
              b^3 = R^3 + (R_c + h)^3 - R_c^3,

    0 for :math:`R \le R_c` (no contact)."""
    if R <= R_c:
        return 0.0
    B = R_c + h
    b = (R * R * R + B * B * B - R_c * R_c * R_c) ** (1.0 / 3.0)
    la = R / R_c
    lb = b / B
    return mu_c * ((2.0 / lb + 0.5 / lb**4) - (2.0 / la + 0.5 / la**4))


def capsule_traction_thin(R, mu_c, R_c, h):
    r"""Thin-shell limit (h ≪ R_c) of :func:`capsule_traction`:
    :math:`F = 2\mu_c\frac{h}{R_c}(\lambda^{-1} - \lambda^{-7})`, λ = R/R_c > 1."""
    if R <= R_c:
        return 0.0
    lam = R / R_c
    return 2.0 * mu_c * h / R_c * (1.0 / lam - 1.0 / lam**7)
