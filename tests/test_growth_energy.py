"""The energy budget per growth law, pointwise: the paper's (dissipative) law never creates
energy; each non-dissipative law does in an admissible state, which the budget shows."""

from __future__ import annotations

import numpy as np
import pytest

import spheroid as sp
from spheroid.model import constitutive as cm
from spheroid.model.growth import SHIPPED_LAWS, growth_law, tumour_array
from spheroid.radial.solvers import energy


def _fields(rng, n, K=None):
    """Admissible saved fields (as output_fields) of a random state."""
    fe_t = rng.uniform(0.7, 1.3, n)
    if K is None:
        fe_r = cm.fe_r_incompressible(fe_t)
        p = rng.uniform(-1.0, 2.0, n)
        srr, stt = cm.sigma_rr_incompressible(fe_r, p), cm.sigma_tt_incompressible(fe_t, p)
        W = cm.strain_energy_incompressible(fe_r, fe_t)
    else:
        fe_r = rng.uniform(0.7, 1.3, n)
        srr, stt = cm.sigma_rr_compressible(fe_r, fe_t, K), cm.sigma_tt_compressible(fe_r, fe_t, K)
        W = cm.strain_energy_compressible(fe_r, fe_t, K)
        p = cm.first_invariant(fe_r, fe_t) / 3.0 - cm.normal_stress_average(srr, stt)
    J = cm.elastic_jacobian(fe_r, fe_t)
    return {"c": rng.uniform(0.0, 1.0, n), "fe_r": fe_r, "fe_theta": fe_t, "J_e": J,
            "rho": 1.0 / J, "sigma_rr": srr, "sigma_tt": stt, "p": p, "W": W,
            "sigma_N": cm.normal_stress_average(srr, stt), "J_g": rng.uniform(0.5, 4.0, n)}


def _densities(name, K, seed=3, n=4000, **params):
    rng = np.random.default_rng(seed)
    kw = dict(eta=0.8, k=2.5, gamma_c=0.8, D=4225.0, beta=0.2)
    par = sp.Parameters(**kw, K=K)
    f = _fields(rng, n, K)
    law = growth_law(name)
    xi = np.linspace(0.0, 1.0, n)
    gamma, G_rr, G_tt = energy.law_rates(law, law.theta(params), f, xi, 100.0, par)
    assert np.shape(gamma) == (n,)
    return energy.dissipation_densities(gamma, G_rr, G_tt, f, par.k)


@pytest.mark.parametrize("K", [None, 10.0])
def test_paper_law_never_creates_energy(K):
    q, d = _densities("paper", K)
    assert np.all(q <= 1e-13 * np.max(np.abs(q)))  # q = -eta c B^2
    assert np.all(d >= 0.0) and d.max() > 0.0


@pytest.mark.parametrize("name, K", [(n, K) for n in SHIPPED_LAWS if n != "paper"
                                     for K in ((None, 10.0) if n != "budday2015" else (10.0,))])
def test_non_dissipative_laws_create_energy_somewhere(name, K):
    """Every shipped law declared non-dissipative has admissible states with q > 0 (it
    grows against a negative energy bracket, or shrinks against a positive one)."""
    assert not growth_law(name).dissipative
    q, d = _densities(name, K)
    assert q.max() > 1e-3, (name, q.max())
    # their rearrangement parts (where any) still dissipate
    assert np.all(d >= -1e-15)


def test_bracket_is_the_paper_growth_rate_over_eta_c():
    rng = np.random.default_rng(1)
    for K in (None, 10.0):
        f = _fields(rng, 50, K)
        B = energy.energy_bracket(f["c"], f["rho"], f["sigma_N"], f["W"], f["J_e"], 2.5)
        if K is None:
            g = cm.growth_rate_incompressible(f["c"], f["p"], f["fe_r"], f["fe_theta"], 0.8, 2.5)
        else:
            g = cm.growth_rate_compressible(f["c"], f["fe_r"], f["fe_theta"], 0.8, 2.5, K)
        np.testing.assert_allclose(g, 0.8 * f["c"] * B, rtol=1e-12, atol=1e-13)
        assert tumour_array(sp.Parameters(eta=0.8, k=2.5, gamma_c=1.0, D=1.0, K=K)).shape == (6,)
