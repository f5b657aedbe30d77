"""Equilibria of the compressible model with beta = 0, and its pressure threshold.

Verification: zero growth holds exactly on the zero-growth manifold (an identity with
constitutive.growth_rate_compressible); the force balance and the nutrient equation hold
at the observed second order of the Heun march; R_eq converges at second order; the
threshold has the closed form K(1 - sqrt(1 - k/K)) = the R -> 0 limit of the shooting and
tends to k/2 as K -> infinity; K -> infinity recovers the incompressible R_eq; and (slow)
long-time simulations, Richardson-extrapolated in N, agree with the shooting.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import spheroid as sp
from spheroid.model import constitutive as cm
from spheroid.radial.equilibrium import admits_equilibrium, equilibrium_radius, pressure_threshold
from spheroid.radial.equilibrium_compressible import (
    family_pressure,
    pressure_threshold_numerical,
    zero_growth_jacobian,
)

# the data point: Table 1 compressible tumour (beta = 0 already)
C1 = sp.parameter_set("table1-compressible").parameters
assert C1.K == 10.0 and C1.k == 2.5 and C1.beta == 0.0


def _order(Ns, errs):
    return -np.polyfit(np.log(Ns), np.log(errs), 1)[0]


def test_zero_growth_manifold_is_gamma_zero():
    rng = np.random.default_rng(3)
    s = np.exp(rng.uniform(-0.7, 0.7, 200))
    c = rng.uniform(0.0, 1.0, 200)
    for k, K in ((2.5, 10.0), (3.5, 30.0), (3.5, 3.0), (1.0, 1e4)):
        J = zero_growth_jacobian(s, c, k, K)
        ok = np.isfinite(J)
        assert ok.sum() > 100
        fe_r = np.cbrt(J[ok]) * s[ok] ** (2 / 3)
        fe_t = np.cbrt(J[ok]) * s[ok] ** (-1 / 3)
        assert np.allclose(cm.elastic_jacobian(fe_r, fe_t), J[ok], rtol=1e-14)
        g = cm.growth_rate_compressible(c[ok], fe_r, fe_t, 1.0, k, K)
        assert np.abs(g).max() < 1e-12 * max(1.0, K)


@pytest.mark.parametrize("load", [sp.Gel(0.87), sp.Pressure(1.3)], ids=["gel", "pressure"])
def test_equilibrium_satisfies_zero_growth_force_balance_and_nutrient_at_second_order(load):
    Ns = (100, 200, 400, 800)
    fb, nut, R = [], [], []
    for N in Ns:
        res = equilibrium_radius(C1, load, 100.0, N=N)
        assert res.ok and res.model == "compressible", res.message
        assert np.abs(res.gamma).max() < 1e-12                     # gamma = 0 at every node
        assert abs(res.sigma_rr[-1] + res.F_ext) < 1e-9            # traction condition
        assert abs(res.c[-1] - 1.0) < 1e-12                        # c(R) = 1
        assert abs(res.fe_r[0] - res.fe_theta[0]) < 1e-12          # isotropic centre
        r, srr, stt, c, J = res.r, res.sigma_rr, res.sigma_tt, res.c, res.J_e
        h = r[1] - r[0]
        # central differences of d sigma_rr/dr + (2/r)(sigma_rr - sigma_tt) inside
        f = (srr[2:] - srr[:-2]) / (2 * h) + 2 * (srr[1:-1] - stt[1:-1]) / r[1:-1]
        # away from the centre: within O(h) of r = 0 (a regular singular point) Heun's
        # pointwise error is O(h), which does not reach R_eq (second order below)
        away = r[1:-1] >= 0.25 * r[-1]
        fb.append(np.abs(f[away]).max())
        # (1/r^2)(r^2 rho c')' - (gamma_c/D) rho c, rho = 1/J: conservative differences
        rho = 1.0 / J
        rf = 0.5 * (r[1:] + r[:-1])
        flux = rf**2 * 0.5 * (rho[1:] + rho[:-1]) * np.diff(c) / h
        lap = np.diff(flux) / h / r[1:-1] ** 2
        g = lap - C1.gamma_c / C1.D * rho[1:-1] * c[1:-1]
        nut.append(np.abs(g[away]).max() / (C1.gamma_c / C1.D))
        R.append(res.R_eq)
    assert 1.8 < _order(Ns, fb) < 2.3, fb
    assert 1.8 < _order(Ns, nut) < 2.3, nut
    dR = np.abs(np.diff(R))
    assert 1.8 < _order(Ns[1:], dR) < 2.2, R


def test_threshold_closed_form_is_the_small_tumour_limit_and_tends_to_k_half():
    # the data point: K = 10, k = 2.5 equilibrates above k/2 = 1.25
    P_star = pressure_threshold(2.5, 10.0)
    assert P_star == pytest.approx(10.0 * (1.0 - math.sqrt(0.75)), rel=1e-15)
    assert P_star > 1.25
    # the shooting's P_eq(R) decreases with R; its sup (R -> 0) is the closed form
    Rs = np.geomspace(0.01, 3000.0, 12)
    P = [family_pressure(C1, R, 200)[0] for R in Rs]
    assert all(np.diff(P) < 0)
    assert pressure_threshold_numerical(C1, 200, n_scan=10) == pytest.approx(P_star, rel=1e-6)
    # k >= K: crushed-centre limit, P* = K
    soft = C1.replace(K=2.0)
    assert pressure_threshold(2.5, 2.0) == 2.0
    assert pressure_threshold_numerical(soft, 200, n_scan=10) == pytest.approx(2.0, rel=1e-3)
    # K -> infinity: P* -> k/2 with P* - k/2 ~ k^2/(8K)
    for k in (0.5, 2.5, 7.0):
        Ks = np.array([1e2, 1e3, 1e4, 1e5, 1e6]) * k
        gap = np.array([pressure_threshold(k, K) - k / 2 for K in Ks])
        assert np.all(gap > 0) and np.all(np.diff(gap) < 0)
        assert np.allclose(gap * Ks, k * k / 8, rtol=0.02)
        assert gap[-1] < 1e-6 * k
    assert pressure_threshold(2.5) == 1.25


def test_below_threshold_an_equilibrium_above_none():
    P_star = pressure_threshold(C1.k, C1.K)
    R = [equilibrium_radius(C1, sp.Pressure(P_star * (1 - d)), N=400).R_eq
         for d in (1e-1, 1e-2, 1e-3)]
    assert all(r is not None for r in R) and R[0] > R[1] > R[2]   # R_eq -> 0 at P*
    assert R[2] < 10.0
    for d in (1e-3, 5e-2):   # above: the shooting itself finds none
        res = equilibrium_radius(C1, sp.Pressure(P_star * (1 + d)), N=200,
                                 check_threshold=False)
        assert res.status == "shrinks" and res.R_eq is None
    res = equilibrium_radius(C1, sp.Pressure(1.36), N=200)
    assert res.status == "shrinks" and res.threshold_P_ext == pytest.approx(P_star)
    assert "threshold" in res.to_dict()["message"] or "P*" in res.message
    # admits_equilibrium answers with the compressible rule, not k/2
    assert admits_equilibrium(C1, sp.Pressure(1.3))[0]
    assert not admits_equilibrium(C1.replace(K=None), sp.Pressure(1.3))[0]
    assert not admits_equilibrium(C1, sp.Pressure(1.34))[0]


def test_large_K_recovers_the_incompressible_equilibrium():
    inc = C1.replace(K=None)
    for load in (sp.Gel(0.87), sp.Pressure(1.0)):
        R_inc = equilibrium_radius(inc, load, 100.0, N=2000).R_eq
        gaps = []
        for K in (1e3, 1e4):
            R_c = equilibrium_radius(C1.replace(K=K), load, 100.0, N=1000).R_eq
            gaps.append(R_c - R_inc)
        assert gaps[0] > 0 and gaps[1] > 0
        assert gaps[1] / gaps[0] == pytest.approx(0.1, abs=0.01)   # ~ 1/K
        assert abs(gaps[1]) / R_inc < 2e-4


def test_to_dict_and_profile_table():
    res = equilibrium_radius(C1, sp.Pressure(1.0), N=200)
    d = res.to_dict()
    assert d["status"] == "equilibrium" and d["model"] == "compressible"
    assert d["threshold_P_ext"] == pytest.approx(pressure_threshold(2.5, 10.0))
    assert "J_e" in res.profile_table() and len(res.profile_table()["J_e"]) == 201
    assert np.all(res.J_e < 1.0)   # compressed everywhere under a pressure
    with pytest.raises(sp.ParameterError, match="beta = 0"):
        equilibrium_radius(C1.replace(beta=0.1), sp.Pressure(1.0))


def _richardson(load, T, R0=100.0):
    out = []
    for N in (50, 100):
        sol = sp.simulate(C1, load, R0, T, model="compressible",
                          options=sp.SolverOptions(N=N), output_interval=T / 4)
        assert sol.status == "success", sol.message
        # at equilibrium: R constant over the last quarter
        out.append(sol.R[-1])
        assert abs(sol.R[-1] - sol.R[-2]) < 2e-5 * sol.R[-1]
    return out[1] + (out[1] - out[0]) / 3.0


@pytest.mark.slow
@pytest.mark.parametrize("load,T", [(sp.Gel(0.87), 200.0), (sp.Gel(0.34), 400.0),
                                    (sp.Pressure(1.0), 600.0), (sp.Pressure(1.3), 800.0)],
                         ids=["gel-1%", "gel-0.7%", "P1.0", "P1.3-above-k/2"])
def test_long_time_simulations_agree_with_the_shooting(load, T):
    R_sim = _richardson(load, T)
    R1 = equilibrium_radius(C1, load, 100.0, N=1000).R_eq
    R2 = equilibrium_radius(C1, load, 100.0, N=2000).R_eq
    R_shoot = R2 + (R2 - R1) / 3.0
    assert abs(R_sim / R_shoot - 1.0) < 1e-4, (R_sim, R_shoot)


@pytest.mark.slow
def test_above_the_threshold_the_tumour_shrinks_to_zero():
    P_star = pressure_threshold(C1.k, C1.K)
    sol = sp.simulate(C1, sp.Pressure(P_star * 1.015), 100.0, 3000.0, model="compressible",
                      options=sp.SolverOptions(N=50), output_interval=100.0)
    assert sol.status == "vanished", sol.message
    sol = sp.simulate(C1, sp.Pressure(P_star * 0.985), 100.0, 3000.0, model="compressible",
                      options=sp.SolverOptions(N=50), output_interval=250.0)
    R_eq = equilibrium_radius(C1, sp.Pressure(P_star * 0.985), N=1000).R_eq
    assert sol.status == "success" and abs(sol.R[-1] / R_eq - 1) < 1e-2


@pytest.mark.parametrize("mechanics, status", [("quasistatic", "solve_failed"),
                                                ("damped", "breakdown")])
def test_soft_tissue_collapse_is_physical_and_reported(mechanics, status):
    """k > K: J_e -> 0 at the rim at a time that converges under refinement (a property of
    the model, not of the grid), reported with the physical reason; K > k runs. The
    quasi-static default stops where its equilibrium solve finds no force balance
    (``solve_failed``), the damped scheme where a stretch leaves the admissible set."""
    ps = sp.parameter_set("table2-compressible")          # k = 3.5
    load = ps.load("5000Pa")
    times = []
    for N, dt_max in ((50, 0.05), (100, 0.025), (200, 0.0125)):
        sol = sp.simulate(ps.parameters.replace(K=3.0), load, 100.0, 6.0,
                          options=sp.SolverOptions(N=N, dt_max=dt_max, mechanics=mechanics),
                          output_interval=0.5)
        assert sol.status == status
        assert "model's own collapse" in sol.message and "K > 3.5" in sol.message
        times.append(float(sol.message.split("t = ")[1].split(" day")[0]))
    assert all(2.9 < t < 3.2 for t in times)
    assert abs(times[2] - times[1]) < abs(times[1] - times[0]) + 0.02   # converging
    ok = sp.simulate(ps.parameters.replace(K=3.6), load, 100.0, 10.0,
                     options=sp.SolverOptions(N=50, mechanics=mechanics), output_interval=1.0)
    assert ok.status == "success" and np.nanmin(ok.fields["J_e"]) > 0.2
    from spheroid.radial.equilibrium_compressible import collapse_message
    assert collapse_message(ps.parameters.replace(K=3.6)) is None
    assert collapse_message(ps.parameters) is None                       # K = 30


@pytest.mark.slow
@pytest.mark.parametrize("load", [sp.Free(), sp.Gel(0.34), sp.Pressure(0.65)],
                         ids=["free", "gel", "pressure"])
def test_collapse_boundary_is_K_equals_k(load):
    """Table 1 tumour (k = 2.5): collapse for K < k under any load, none for K > k."""
    for K, collapses in ((2.4, True), (2.6, False)):
        sol = sp.simulate(C1.replace(K=K), load, 100.0, 60.0,
                          options=sp.SolverOptions(N=50), output_interval=5.0)
        assert (sol.status == "breakdown") == collapses, (K, sol.message)


def test_check_equilibrium_case_refuses_what_the_method_does_not_cover():
    from spheroid.radial.equilibrium import check_equilibrium_case

    check_equilibrium_case("compressible", C1, sp.Pressure(1.0), None)
    for args, match in [(("compressible", C1.replace(beta=0.1), sp.Pressure(1.0), None),
                         "beta = 0"),
                        (("incompressible", C1, sp.Pressure(1.0), None), "bulk modulus"),
                        (("compressible", C1, sp.Free(), None), "free growth"),
                        (("compressible", C1, sp.Gel(0.3), None), "R0"),
                        (("compressible", C1, sp.Protocol.release(sp.Gel(0.3), 5.0), 50.0),
                         "protocol")]:
        with pytest.raises(sp.ParameterError, match=match):
            check_equilibrium_case(*args)
    with pytest.raises(sp.ParameterError, match="paper's growth law"):
        check_equilibrium_case("compressible", C1, sp.Pressure(1.0), None, growth="greenspan")
