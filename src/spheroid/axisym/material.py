r"""Tensor form of the compressible neo-Hookean tissue for the axisymmetric solver.

Tensors are stored as arrays of shape ``(..., 3, 3)`` in the cylindrical basis
:math:`(e_r, e_z, e_\theta)`; in axisymmetry without torsion every tensor of the model is
block-diagonal: an (r, z) block and the hoop component :math:`(\theta\theta)`.

With :math:`\mathbf F = \mathbf F_e\mathbf F_g`, :math:`J_e = \det\mathbf F_e`,
:math:`I_1 = \operatorname{tr}(\mathbf F_e\mathbf F_e^T)` and the energy of paper Eq.
``eq:W_elas`` (d = 3, per unit volume of the grown state, shear modulus μ):

.. math::

   W &= \tfrac12\mu(J_e^{-2/3}I_1 - 3) + \tfrac12 K(J_e - 1)^2, \\
   \mathbf P_e &= \partial W/\partial\mathbf F_e
       = \mu J_e^{-2/3}\bigl(\mathbf F_e - \tfrac{I_1}{3}\mathbf F_e^{-T}\bigr)
         + K(J_e - 1)J_e\mathbf F_e^{-T}, \\
   \boldsymbol\sigma &= J_e^{-1}\mathbf P_e\mathbf F_e^T
       = \mu J_e^{-5/3}\bigl(\mathbf B_e - \tfrac{I_1}{3}\mathbf I\bigr) + K(J_e-1)\mathbf I
       \quad\text{(paper Eq. ``stress``)}, \\
   \mathbf P &= J_g\,\mathbf P_e\,\mathbf F_g^{-T}
       \quad\text{(first Piola stress on the initial configuration)}.

The radial formulas of :mod:`spheroid.model.constitutive` are the diagonal case of these; the
tests check that. The directional derivative :func:`piola_derivative` is the consistent
tangent of Newton's method (checked against finite differences in the tests).
"""

from __future__ import annotations

import numpy as np

__all__ = ["COMPONENTS", "det", "inv", "elastic_part", "first_invariant", "strain_energy",
           "piola_elastic", "piola", "block_components", "piola_point",
           "piola_components",
           "cofactor_components", "piola_incompressible", "cauchy",
           "piola_derivative", "tangent",
           "rearrangement_tensor", "principal_radial_state", "principal_frame_tensor",
           "growth_increment"]

#: order of the non-zero components of a block-diagonal axisymmetric tensor (row, col)
COMPONENTS = ((0, 0), (0, 1), (1, 0), (1, 1), (2, 2))


def _mm(A, B):
    return np.matmul(A, B)


def _tr(A):
    return A[..., 0, 0] + A[..., 1, 1] + A[..., 2, 2]


def det(A):
    """Determinant of block-diagonal tensors ``(..., 3, 3)``."""
    return (A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]) * A[..., 2, 2]


def inv(A):
    """Inverse of block-diagonal tensors ``(..., 3, 3)`` (closed form)."""
    d2 = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    out = np.zeros_like(A)
    out[..., 0, 0] = A[..., 1, 1] / d2
    out[..., 1, 1] = A[..., 0, 0] / d2
    out[..., 0, 1] = -A[..., 0, 1] / d2
    out[..., 1, 0] = -A[..., 1, 0] / d2
    out[..., 2, 2] = 1.0 / A[..., 2, 2]
    return out


def elastic_part(F, Fg):
    r""":math:`\mathbf F_e = \mathbf F\mathbf F_g^{-1}`."""
    return _mm(F, inv(Fg))


def first_invariant(Fe):
    r""":math:`I_1 = \operatorname{tr}(\mathbf F_e\mathbf F_e^T) = \mathbf F_e:\mathbf F_e`."""
    return (Fe * Fe).sum(axis=(-2, -1))


def strain_energy(Fe, mu, K):
    r"""Compressible neo-Hookean energy :math:`W` [μ] per unit grown volume (Eq. ``eq:W_elas``)."""
    J = det(Fe)
    return 0.5 * mu * (J ** (-2.0 / 3.0) * first_invariant(Fe) - 3.0) + 0.5 * K * (J - 1.0) ** 2


def piola_elastic(Fe, mu, K):
    r""":math:`\mathbf P_e = \partial W/\partial\mathbf F_e` [μ]."""
    J = det(Fe)
    I1 = first_invariant(Fe)
    FiT = np.swapaxes(inv(Fe), -1, -2)
    a = mu * J ** (-2.0 / 3.0)
    b = -a * I1 / 3.0 + K * (J - 1.0) * J
    return a[..., None, None] * Fe + b[..., None, None] * FiT


def piola(F, Fg, mu, K):
    r"""First Piola stress :math:`\mathbf P = J_g\mathbf P_e\mathbf F_g^{-T}` [μ]."""
    Fe = elastic_part(F, Fg)
    Jg = det(Fg)
    return Jg[..., None, None] * _mm(piola_elastic(Fe, mu, K), np.swapaxes(inv(Fg), -1, -2))


def block_components(A):
    """The five non-zero components of block tensors ``(..., 3, 3)`` as
    ``(..., 5)`` in the order of :data:`COMPONENTS`."""
    return np.stack([A[..., i, j] for i, j in COMPONENTS], axis=-1)


def piola_point(f00, f01, f10, f11, f22, g00, g01, g10, g11, g22, Jg, mu, K):
    r"""First Piola stress :math:`\mathbf P = J_g\mathbf P_e\mathbf F_g^{-T}` (as
    :func:`piola`) written out for the 2×2 block and the hoop entry: the components
    (:data:`COMPONENTS`) of F and of :math:`\mathbf F_g^{-1}`, det F_g, μ and K in;
    the five components of P out. Plain arithmetic: it runs on scalars or arrays
    (:func:`piola_components`)."""
    e00 = f00 * g00 + f01 * g10
    e01 = f00 * g01 + f01 * g11
    e10 = f10 * g00 + f11 * g10
    e11 = f10 * g01 + f11 * g11
    e22 = f22 * g22
    d2 = e00 * e11 - e01 * e10
    J = d2 * e22
    I1 = e00 * e00 + e01 * e01 + e10 * e10 + e11 * e11 + e22 * e22
    a = mu * J ** (-2.0 / 3.0)
    b = -a * I1 / 3.0 + K * (J - 1.0) * J
    bd = b / d2
    # P_e = a F_e + b F_e^{-T};  F_e^{-T} block = [[e11, -e10], [-e01, e00]] / d2
    p00 = a * e00 + bd * e11
    p01 = a * e01 - bd * e10
    p10 = a * e10 - bd * e01
    p11 = a * e11 + bd * e00
    p22 = a * e22 + b / e22
    # P = J_g P_e F_g^{-T}:  (P_e F_g^{-T})_ij = sum_k P_e,ik (F_g^{-1})_jk
    return (Jg * (p00 * g00 + p01 * g01), Jg * (p00 * g10 + p01 * g11),
            Jg * (p10 * g00 + p11 * g01), Jg * (p10 * g10 + p11 * g11), Jg * p22 * g22)


def piola_components(F5, Fgi5, Jg, mu, K):
    r"""First Piola stress (:func:`piola`) in components: ``F5``, ``Fgi5`` are F and
    :math:`\mathbf F_g^{-1}` as ``(..., 5)`` (:data:`COMPONENTS`), ``Jg`` = det F_g;
    returns ``(..., 5)``. NumPy evaluation of :func:`piola_point`."""
    return np.stack(piola_point(*(F5[..., i] for i in range(5)),
                                *(Fgi5[..., i] for i in range(5)), Jg, mu, K), axis=-1)


def cofactor_components(F5):
    r"""Cofactor :math:`\operatorname{cof}\mathbf F = \det\mathbf F\,\mathbf F^{-T} =
    \partial\det\mathbf F/\partial\mathbf F` of block tensors in components
    ``(..., 5)`` and its derivative ``(..., 5, 5)`` (row: component of cof F, column:
    component of F)."""
    f00, f01, f10, f11, f22 = (F5[..., i] for i in range(5))
    cof = np.stack([f22 * f11, -f22 * f10, -f22 * f01, f22 * f00,
                    f00 * f11 - f01 * f10], axis=-1)
    D = np.zeros(F5.shape + (5,))
    D[..., 0, 3], D[..., 0, 4] = f22, f11
    D[..., 1, 2], D[..., 1, 4] = -f22, -f10
    D[..., 2, 1], D[..., 2, 4] = -f22, -f01
    D[..., 3, 0], D[..., 3, 4] = f22, f00
    D[..., 4, 0], D[..., 4, 3] = f11, f00
    D[..., 4, 1], D[..., 4, 2] = -f10, -f01
    return cof, D


def piola_incompressible(F5, Fgi5, Jg, mu, p, with_tangent=False):
    r"""First Piola stress of the incompressible neo-Hookean tissue with pressure p
    (paper's incompressible model, :math:`\boldsymbol\sigma = \mu\mathbf B_e -
    p\mathbf I` at J_e = 1), from the energy :math:`J_g[\tfrac12\mu(I_1 - 3) -
    p(J_e - 1)]` per unit reference volume:

    .. math:: \mathbf P = J_g(\mu\mathbf F_e - pJ_e\mathbf F_e^{-T})\mathbf F_g^{-T}
              = \mu J_g\,\mathbf F\mathbf C_g^{-1} - p\operatorname{cof}\mathbf F,
              \qquad \mathbf C_g^{-1} = \mathbf F_g^{-1}\mathbf F_g^{-T}.

    Components ``(..., 5)`` as :func:`piola_components`; with ``with_tangent`` also
    :math:`\partial P_k/\partial F_l` at fixed p ``(..., 5, 5)`` and
    :math:`\operatorname{cof}\mathbf F` (= −∂P/∂p, and the derivative of the
    constraint :math:`\det\mathbf F - J_g = 0`)."""
    g00, g01, g10, g11, g22 = (Fgi5[..., i] for i in range(5))
    # C_g^{-1} = F_g^{-1} F_g^{-T}: (i, j) = sum_k Fgi_ik Fgi_jk
    c00 = g00 * g00 + g01 * g01
    c01 = g00 * g10 + g01 * g11
    c11 = g10 * g10 + g11 * g11
    c22 = g22 * g22
    f00, f01, f10, f11, f22 = (F5[..., i] for i in range(5))
    a = mu * Jg
    cof, D = cofactor_components(F5)
    P = np.stack([a * (f00 * c00 + f01 * c01), a * (f00 * c01 + f01 * c11),
                  a * (f10 * c00 + f11 * c01), a * (f10 * c01 + f11 * c11),
                  a * f22 * c22], axis=-1) - p[..., None] * cof
    if not with_tangent:
        return P
    A = -p[..., None, None] * D
    # d(F C_g^-1)_ij / dF_ik = (C_g^-1)_kj
    for row, (i, j) in enumerate(COMPONENTS[:4]):
        for col, (k, m) in enumerate(COMPONENTS[:4]):
            if k == i:
                A[..., row, col] += a * (c00, c01, c01, c11)[2 * m + j]
    A[..., 4, 4] += a * c22
    return P, A, cof


def mean_stress(J, K):
    r"""Mean normal stress :math:`\operatorname{tr}\boldsymbol\sigma/3 = K(J_e - 1)` [μ] of
    the neo-Hookean material (its deviatoric part :math:`\mu J_e^{-5/3}(\mathbf B_e -
    \tfrac{I_1}{3}\mathbf I)` is traceless): σ_N of the growth laws."""
    return K * (J - 1.0)


def _cauchy_coefficients(J, I1, mu, K):
    r"""The neo-Hookean Cauchy stress as :math:`\boldsymbol\sigma = a\,\mathbf B_e + s\,\mathbf I`:
    :math:`a = \mu J_e^{-5/3}`, :math:`s = -a I_1/3 + K(J_e - 1)` [μ]; its principal values
    are :math:`a\lambda_i + s` for the principal values :math:`\lambda_i` of
    :math:`\mathbf B_e`. Returns ``(a, s)``."""
    a = mu * J ** (-5.0 / 3.0)
    return a, -a * I1 / 3.0 + mean_stress(J, K)


def cauchy(Fe, mu, K):
    r"""Cauchy stress :math:`\boldsymbol\sigma = J_e^{-1}\mathbf P_e\mathbf F_e^T` [μ]
    (paper Eq. ``stress``)."""
    B = _mm(Fe, np.swapaxes(Fe, -1, -2))
    a, iso = _cauchy_coefficients(det(Fe), first_invariant(Fe), mu, K)
    out = a[..., None, None] * B
    for i in range(3):
        out[..., i, i] += iso
    return out


def _piola_elastic_derivative(Fe, H, mu, K):
    r"""Directional derivative :math:`d\mathbf P_e[\mathbf H]` of :func:`piola_elastic`."""
    J = det(Fe)
    I1 = first_invariant(Fe)
    Fi = inv(Fe)
    FiT = np.swapaxes(Fi, -1, -2)
    trFiH = _tr(_mm(Fi, H))              # dJ = J tr(Fe^-1 H)
    FH = (Fe * H).sum(axis=(-2, -1))   # dI1 = 2 Fe:H
    FiTHTFiT = _mm(_mm(FiT, np.swapaxes(H, -1, -2)), FiT)   # d(Fe^-T) = -Fe^-T H^T Fe^-T
    a = mu * J ** (-2.0 / 3.0)
    e = lambda s: s[..., None, None]  # noqa: E731
    return (e(-2.0 / 3.0 * a * trFiH) * (Fe - e(I1 / 3.0) * FiT)
            + e(a) * (H - e(2.0 / 3.0 * FH) * FiT + e(I1 / 3.0) * FiTHTFiT)
            + e(K * (2.0 * J - 1.0) * J * trFiH) * FiT
            - e(K * (J - 1.0) * J) * FiTHTFiT)


def piola_derivative(F, Fg, H, mu, K):
    r"""Directional derivative of :func:`piola` in F: :math:`d\mathbf P[\mathbf H] =
    J_g\,d\mathbf P_e[\mathbf H\mathbf F_g^{-1}]\,\mathbf F_g^{-T}` (F_g fixed)."""
    Fgi = inv(Fg)
    Fe = _mm(F, Fgi)
    Jg = det(Fg)
    dPe = _piola_elastic_derivative(Fe, _mm(H, Fgi), mu, K)
    return Jg[..., None, None] * _mm(dPe, np.swapaxes(Fgi, -1, -2))


def tangent(F, Fg, mu, K):
    r"""The 5×5 tangent :math:`A_{kl} = \partial P_k/\partial F_l` over :data:`COMPONENTS`,
    shape ``(..., 5, 5)`` (the five directional derivatives evaluated at once)."""
    shape = F.shape[:-2]
    H = np.zeros((5,) + shape + (3, 3))
    for m, (k, l) in enumerate(COMPONENTS):
        H[m, ..., k, l] = 1.0
    dP = piola_derivative(F, Fg, H, mu, K)          # (5, ..., 3, 3)
    A = np.empty(shape + (5, 5))
    for n, (i, j) in enumerate(COMPONENTS):
        A[..., n, :] = np.moveaxis(dP[..., i, j], 0, -1)
    return A


def rearrangement_tensor(Fe, beta):
    r"""Rearrangement rate of the growth tensor in the grown state,
    :math:`\tilde{\boldsymbol\Gamma}_D = \mathbf F_e^{-1}\boldsymbol\Gamma_D\mathbf F_e
    = \beta\bigl(\mathbf C_e - \tfrac13\operatorname{tr}\mathbf C_e\,\mathbf I\bigr)`,
    :math:`\mathbf C_e = \mathbf F_e^T\mathbf F_e` — the pull-back of paper Eq.
    ``eq:gamma_D`` :math:`\boldsymbol\Gamma_D = \beta(\mathbf B_e - \tfrac13 I_1\mathbf I)`
    [1/day] (see docs/axisymmetric.md)."""
    C = _mm(np.swapaxes(Fe, -1, -2), Fe)
    I1 = _tr(C)
    out = beta * C
    for i in range(3):
        out[..., i, i] -= beta * I1 / 3.0
    return out


def principal_radial_state(Fe, mu, K, p=None):
    r"""The radially symmetric state a growth law sees at a general axisymmetric point.

    The growth-law interface (:mod:`spheroid.model.growth.base`) is written for radial
    symmetry: a "radial" principal direction and a doubly repeated "hoop" one. In
    axisymmetry :math:`e_\theta` is a principal direction of :math:`\mathbf C_e`,
    :math:`\mathbf B_e` and σ, so the hoop values are exact:
    :math:`f_{e\theta} = F_{e,\theta\theta}`, :math:`\sigma_{\theta\theta}`. Of the
    two in-plane (r–z) principal values :math:`\lambda_{1,2}` of :math:`\mathbf C_e`
    (= those of :math:`\mathbf B_e`), the one that differs more from the hoop value
    :math:`\lambda_\theta = F_{e,\theta\theta}^2` plays the radial role: the other,
    the closer one, is the one merged with the hoop value into the repeated pair, which
    keeps the discarded anisotropy :math:`|\lambda_t - \lambda_\theta|` the smaller of
    the two. In radial symmetry the in-plane values are :math:`f_{er}^2` (along the
    position vector) and :math:`f_{e\theta}^2` (meridional tangent), so this returns the
    radial state exactly; it is local, frame-free and needs no centre.

    Parameters
    ----------
    Fe : ndarray (..., 3, 3)
        Elastic deformation gradient (block form, basis (e_r, e_z, e_θ)).
    mu, K : float or ndarray
        Shear and bulk moduli [μ].
    p : ndarray, optional
        The incompressible model's pressure [μ]: the stresses are then those of
        :math:`\sigma = \mu\mathbf B_e - p\mathbf I` (``K`` is not used; pass the
        isochoric :math:`\mathbf F_e`).

    Returns
    -------
    fe_r, fe_theta : ndarray
        :math:`\sqrt{\lambda_n}` (chosen in-plane principal elastic stretch) and the hoop
        stretch :math:`F_{e,\theta\theta}`.
    sigma_rr, sigma_tt : ndarray
        Principal Cauchy stresses [μ] along the chosen in-plane direction and the hoop:
        :math:`\mu J_e^{-5/3}(\lambda - I_1/3) + K(J_e - 1)` (σ is coaxial with
        :math:`\mathbf B_e`), with the true :math:`J_e` and :math:`I_1`.
    N : ndarray (2, ...)
        Unit in-plane principal direction of :math:`\mathbf C_e` (the grown-state
        frame, where :math:`\tilde{\boldsymbol\Gamma}` acts) belonging to
        :math:`\lambda_n`.
    """
    C = _mm(np.swapaxes(Fe, -1, -2), Fe)
    a = C[..., 0, 0]
    d = C[..., 1, 1]
    b = 0.5 * (C[..., 0, 1] + C[..., 1, 0])
    m = 0.5 * (a + d)
    delta = np.sqrt((0.5 * (a - d)) ** 2 + b * b)
    lam1, lam2 = m + delta, m - delta
    phi = 0.5 * np.arctan2(2.0 * b, a - d)          # direction of lam1
    lam_h = Fe[..., 2, 2] ** 2
    pick1 = np.abs(lam1 - lam_h) >= np.abs(lam2 - lam_h)
    lam_n = np.where(pick1, lam1, lam2)
    cs, sn = np.cos(phi), np.sin(phi)
    N = np.stack([np.where(pick1, cs, -sn), np.where(pick1, sn, cs)])
    if p is None:
        amp, iso = _cauchy_coefficients(det(Fe), lam1 + lam2 + lam_h, mu, K)
    else:                                  # incompressible: sigma = mu B_e - p I
        amp, iso = mu, -np.asarray(p, dtype=float)
    return (np.sqrt(lam_n), np.abs(Fe[..., 2, 2]), amp * lam_n + iso, amp * lam_h + iso, N)


def principal_frame_tensor(N, G_rr, G_tt):
    r"""The growth-state rate :math:`\tilde{\boldsymbol\Gamma}_D = \Gamma_{D,rr}\,
    \mathbf N\otimes\mathbf N + \Gamma_{D,\theta\theta}(\mathbf T\otimes\mathbf T
    + \mathbf e_\theta\otimes\mathbf e_\theta)` of a law's radial components
    [1/day], with N from :func:`principal_radial_state` and T ⊥ N in the (r, z) plane.

    Its trace is :math:`\Gamma_{D,rr} + 2\Gamma_{D,\theta\theta}` (zero for a law
    that obeys the interface); it is symmetric and coaxial with :math:`\mathbf C_e`, so
    its push-forward :math:`\mathbf F_e\tilde{\boldsymbol\Gamma}_D\mathbf F_e^{-1}` is
    the same combination of the principal directions of :math:`\mathbf B_e`.
    """
    G_rr = np.asarray(G_rr, dtype=float)
    G_tt = np.asarray(G_tt, dtype=float)
    shape = np.broadcast_shapes(N.shape[1:], G_rr.shape, G_tt.shape)
    out = np.zeros(shape + (3, 3))
    dG = G_rr - G_tt
    out[..., 0, 0] = G_tt + dG * N[0] * N[0]
    out[..., 1, 1] = G_tt + dG * N[1] * N[1]
    out[..., 0, 1] = dG * N[0] * N[1]
    out[..., 1, 0] = out[..., 0, 1]
    out[..., 2, 2] = G_tt
    return out


def growth_increment(G, dt):
    r"""Exact exponential :math:`\exp(\Delta t\,\tilde{\boldsymbol\Gamma})` of a symmetric
    block-diagonal growth velocity gradient (closed form of the 2×2 block), so that
    :math:`\mathbf F_g^{n+1} = \exp(\Delta t\tilde{\boldsymbol\Gamma}^n)\mathbf F_g^n` keeps
    :math:`\det\mathbf F_g^{n+1} = e^{\Delta t\gamma^n}\det\mathbf F_g^n` exactly."""
    S = dt * G
    a = S[..., 0, 0]
    d = S[..., 1, 1]
    b = 0.5 * (S[..., 0, 1] + S[..., 1, 0])
    m = 0.5 * (a + d)
    delta = np.sqrt((0.5 * (a - d)) ** 2 + b * b)
    em = np.exp(m)
    ch = np.cosh(delta)
    sh = np.where(delta > 1e-12, np.sinh(delta) / np.where(delta > 1e-12, delta, 1.0),
                  1.0 + delta * delta / 6.0)
    out = np.zeros_like(S)
    out[..., 0, 0] = em * (ch + sh * (a - m))
    out[..., 1, 1] = em * (ch + sh * (d - m))
    out[..., 0, 1] = em * sh * b
    out[..., 1, 0] = em * sh * b
    out[..., 2, 2] = np.exp(S[..., 2, 2])
    return out
