"""Tensor form of the tissue model used by the axisymmetric solver: identities against the
radial formulas of spheroid.model.constitutive, and derivatives against finite differences."""

import numpy as np
import pytest
from scipy.linalg import expm

pytest.importorskip("skfem")

from spheroid.axisym import material as mat  # noqa: E402
from spheroid.axisym.solver import equivalent_radial_stretches  # noqa: E402
from spheroid.model import constitutive as cm  # noqa: E402

K = 10.0


def _block(rng, n, scale=0.2):
    """Random block-diagonal (rz + θθ) tensors near I, shape (n, 3, 3)."""
    A = np.zeros((n, 3, 3))
    A[:, :2, :2] = np.eye(2) + scale * rng.standard_normal((n, 2, 2))
    A[:, 2, 2] = 1.0 + scale * rng.standard_normal(n)
    return A


def test_cauchy_energy_and_growth_rate_reduce_to_the_radial_formulas():
    rng = np.random.default_rng(0)
    fr = 1 + 0.3 * rng.random(20) - 0.15
    ft = 1 + 0.3 * rng.random(20) - 0.15
    Fe = np.zeros((20, 3, 3))
    Fe[:, 0, 0] = fr          # rr: along the radius of the sphere at this point
    Fe[:, 1, 1] = ft          # zz: the second tangential direction of the sphere
    Fe[:, 2, 2] = ft          # θθ
    s = mat.cauchy(Fe, 1.0, K)
    np.testing.assert_allclose(s[:, 0, 0], cm.sigma_rr_compressible(fr, ft, K), rtol=1e-13)
    np.testing.assert_allclose(s[:, 2, 2], cm.sigma_tt_compressible(fr, ft, K), rtol=1e-13)
    np.testing.assert_allclose(s[:, 1, 1], cm.sigma_tt_compressible(fr, ft, K), rtol=1e-13)
    np.testing.assert_allclose(mat.strain_energy(Fe, 1.0, K),
                               cm.strain_energy_compressible(fr, ft, K), rtol=1e-13)
    # equivalent radial stretches recover the true ones (both orderings)
    er, et = equivalent_radial_stretches(mat.det(Fe), mat.first_invariant(Fe), ft * ft)
    np.testing.assert_allclose(er, fr, rtol=1e-7)
    np.testing.assert_allclose(et, ft, rtol=1e-7)


def test_equivalent_stretches_keep_the_invariants_of_a_general_state():
    rng = np.random.default_rng(1)
    Fe = _block(rng, 200)
    J, I1 = mat.det(Fe), mat.first_invariant(Fe)
    er, et = equivalent_radial_stretches(J, I1, Fe[:, 2, 2] ** 2)
    np.testing.assert_allclose(cm.elastic_jacobian(er, et), J, rtol=1e-12)
    np.testing.assert_allclose(cm.first_invariant(er, et), I1, rtol=1e-9)


def test_piola_is_the_derivative_of_the_energy_and_cauchy_its_push_forward():
    rng = np.random.default_rng(2)
    Fe = _block(rng, 5)
    P = mat.piola_elastic(Fe, 1.0, K)
    eps = 1e-6
    for i, j in mat.COMPONENTS:
        dF = np.zeros((3, 3))
        dF[i, j] = eps
        fd = (mat.strain_energy(Fe + dF, 1.0, K) - mat.strain_energy(Fe - dF, 1.0, K)) / (2 * eps)
        np.testing.assert_allclose(P[:, i, j], fd, rtol=1e-7, atol=1e-8)
    s = mat.cauchy(Fe, 1.0, K)
    np.testing.assert_allclose(s, P @ np.swapaxes(Fe, 1, 2) / mat.det(Fe)[:, None, None],
                               atol=1e-12)


def test_tangent_matches_finite_differences_of_the_piola_stress():
    rng = np.random.default_rng(3)
    F = _block(rng, 6)
    Fg = _block(rng, 6, 0.1)
    mu, Kb = np.full(6, 0.8), np.full(6, 25.0)
    A = mat.tangent(F, Fg, mu, Kb)
    eps = 1e-6
    for m, (k, l) in enumerate(mat.COMPONENTS):
        dF = np.zeros((3, 3))
        dF[k, l] = eps
        dP = (mat.piola(F + dF, Fg, mu, Kb) - mat.piola(F - dF, Fg, mu, Kb)) / (2 * eps)
        for n, (i, j) in enumerate(mat.COMPONENTS):
            np.testing.assert_allclose(A[:, n, m], dP[:, i, j], rtol=1e-6, atol=1e-6)


def test_rearrangement_tensor_reduces_to_the_radial_rates_and_is_traceless():
    fr = np.array([0.9, 1.1, 1.0])
    ft = np.array([1.05, 0.97, 1.0])
    Fe = np.zeros((3, 3, 3))
    Fe[:, 0, 0], Fe[:, 1, 1], Fe[:, 2, 2] = fr, ft, ft
    G = mat.rearrangement_tensor(Fe, 0.3)
    G_rr, G_tt = cm.rearrangement_rates(fr, ft, 0.3)
    np.testing.assert_allclose(G[:, 0, 0], G_rr, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(G[:, 2, 2], G_tt, rtol=1e-13, atol=1e-15)
    rng = np.random.default_rng(4)
    Fe = _block(rng, 10)
    G = mat.rearrangement_tensor(Fe, 0.3)
    np.testing.assert_allclose(np.trace(G, axis1=1, axis2=2), 0.0, atol=1e-14)
    # push-forward F_e G F_e^-1 is the paper's Eulerian Gamma_D = beta dev(B_e)
    Be = Fe @ np.swapaxes(Fe, 1, 2)
    dev = 0.3 * (Be - np.trace(Be, axis1=1, axis2=2)[:, None, None] / 3 * np.eye(3))
    np.testing.assert_allclose(Fe @ G @ np.linalg.inv(Fe), dev, atol=1e-13)


def test_growth_increment_is_the_matrix_exponential():
    rng = np.random.default_rng(5)
    G = np.zeros((8, 3, 3))
    S = rng.standard_normal((8, 2, 2))
    G[:, :2, :2] = S + np.swapaxes(S, 1, 2)
    G[:, 2, 2] = rng.standard_normal(8)
    G[0] = np.diag([0.3, 0.3, 0.3])     # isotropic: the δ → 0 branch
    E = mat.growth_increment(G, 0.1)
    for i in range(8):
        np.testing.assert_allclose(E[i], expm(0.1 * G[i]), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(mat.det(E), np.exp(0.1 * np.trace(G, axis1=1, axis2=2)),
                               rtol=1e-12)


def test_component_piola_is_the_tensor_piola():
    """The written-out 2x2-block Piola stress of the Newton residual equals
    J_g P_e(F F_g^-1) F_g^-T computed with 3x3 tensors."""
    rng = np.random.default_rng(3)
    F, Fg = _block(rng, 50), _block(rng, 50, 0.1)
    mu = 1.0 + rng.random(50)
    P = mat.piola(F, Fg, mu, K)
    Fgi = mat.inv(Fg)
    P5 = mat.piola_components(mat.block_components(F), mat.block_components(Fgi),
                              mat.det(Fg), mu, K)
    np.testing.assert_allclose(P5, mat.block_components(P), rtol=1e-12, atol=1e-12)


def test_sparsity_pattern_assembles_and_solves_like_scipy():
    """Element matrices summed on the precomputed CSR structure equal SciPy's COO sum,
    with excluded (negative) dofs dropped; the banded Cholesky solve equals spsolve."""
    import scipy.sparse as sp

    from spheroid.axisym.solver import SparsityPattern

    rng = np.random.default_rng(4)
    n, ne, nl = 30, 40, 4
    dofs = np.stack([(np.arange(nl) * 7 + e) % n for e in range(ne)], axis=1)  # all used
    X = rng.standard_normal((ne, nl, nl))
    Ke = X @ X.transpose(0, 2, 1) + 0.1 * np.eye(nl)
    rows = np.broadcast_to(dofs.T[:, :, None], Ke.shape).ravel()
    cols = np.broadcast_to(dofs.T[:, None, :], Ke.shape).ravel()
    ref = sp.coo_matrix((Ke.ravel(), (rows, cols)), shape=(n, n)).toarray()
    np.testing.assert_allclose(SparsityPattern(dofs, n).assemble(Ke).toarray(), ref,
                               atol=1e-13)
    index = np.full(n, -1)
    keep = np.arange(0, n, 2)
    index[keep] = np.arange(keep.size)
    pat = SparsityPattern(index[dofs], keep.size).symmetric_band()
    sub = ref[np.ix_(keep, keep)]
    np.testing.assert_allclose(pat.assemble(Ke).toarray(), sub, atol=1e-13)
    b = rng.standard_normal(keep.size)
    np.testing.assert_allclose(pat.solve_spd(Ke, b), np.linalg.solve(sub, b), rtol=1e-9)
