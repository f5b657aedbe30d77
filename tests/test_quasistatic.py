"""Quasi-static mechanics of the compressible model (``mechanics="quasistatic"``).

Verification: the stage solve satisfies the discrete force balance to round-off and its
Jacobian is the derivative of the residual (its fused stress evaluation is the
constitutive one); a uniform compression under a pressure is
the exact discrete equilibrium (the closed form of the pre-load); the growth dynamics'
Jacobian has a spectrum bounded independently of K; K -> infinity converges at first
order in 1/K on a fixed grid, to the incompressible solution; R(t) converges at second
order in N to the damped scheme's converged solution; across a load switch the jump is
saved on both sides and dissipates.
"""

from __future__ import annotations

import numpy as np
import pytest

import spheroid as sp
from spheroid import SolverOptions
from spheroid.model.loads import Free, Gel, Pressure, Protocol
from spheroid.radial.solvers.quasistatic import QuasiStaticCompressibleModel, mechanics_jacobian

T1 = sp.parameter_set("table1-compressible")
P = T1.parameters
#: the quasi-static scheme with steps of at most 0.05 day and no error control (as the
#: verification below was designed; the scheme's own defaults are tested at the end)
QS = SolverOptions(mechanics="quasistatic", dt_max=0.05)


def _grown_state(K, N=40, R0=80.0):
    """A smooth, non-uniformly grown state (growth stretches and nutrient) on the grid."""
    m = QuasiStaticCompressibleModel(P.replace(K=K), N, QS.replace(N=N))
    y = m.initial_state(R0, Free())
    Xc = m.Xb
    y[m.slices["g_r"]] = 1.0 + 0.3 * Xc**2
    y[m.slices["g_theta"]] = 1.0 + 0.2 * Xc**2
    y[m.slices["c"]] = 0.5 + 0.5 * m.Xb**2
    return m, y


@pytest.mark.parametrize("K", [10.0, 1e4])
@pytest.mark.parametrize("load", [Free(), Pressure(0.5), Gel(0.6, 70.0)],
                         ids=["free", "pressure", "gel"])
def test_stage_solve_satisfies_the_discrete_force_balance_to_round_off(K, load):
    m, y = _grown_state(K)
    ye, it = m.equilibrate(y, load)
    assert it >= 1
    G, H = m.residual(ye, load, jac=True)
    # round-off of G: the positions' round-off (eps s, s <= S) times the Jacobian
    eps = np.finfo(float).eps
    S = ye[-1] / m.R0
    assert np.max(np.abs(G)) < 10.0 * eps * S * np.max(np.abs(H)), np.max(np.abs(G))
    # the Newton Jacobian is the derivative of the residual (central differences)
    s = m.slices["r"]
    Hfd = np.empty_like(H)
    r = np.concatenate([[0.0], ye[s]])
    for j in range(m.N):
        d = 1e-5 * np.min(np.diff(r)[max(0, j - 1):j + 2])
        yp, ym = ye.copy(), ye.copy()
        yp[s.start + j] += d
        ym[s.start + j] -= d
        Hfd[:, j] = (m.residual(yp, load) - m.residual(ym, load)) / (2 * d / m.R0)
    assert np.max(np.abs(H - Hfd)) < 1e-6 * np.max(np.abs(H))


def test_one_power_stresses_are_the_constitutive_stresses_and_their_gradients():
    """The stage solve's fused evaluation (one cube root per cell, by Newton steps near
    J = 1) gives the constitutive stresses and the generated (SymPy) gradients to
    round-off."""
    from spheroid.model import constitutive as cm
    from spheroid.radial.solvers import _compressible_coefficients as cc
    from spheroid.radial.solvers.quasistatic import (
        inverse_cube_root,
        stress_gradients_one_power,
        stresses_one_power,
    )

    J = np.concatenate([1.0 + np.geomspace(1e-12, 0.6, 400), 1.0 - np.geomspace(1e-12, 0.6, 400),
                        [1e-3, 1.0, 7.0]])
    got = np.array([inverse_cube_root(j) for j in J])
    assert np.max(np.abs(got / J ** (-1 / 3) - 1.0)) < 4 * np.finfo(float).eps
    rng = np.random.default_rng(3)
    fr, ft = rng.uniform(0.3, 2.5, (2, 2000))
    fr = np.concatenate([fr, 1.0 + rng.uniform(-1e-3, 1e-3, 500)])  # J near 1 (large K)
    ft = np.concatenate([ft, 1.0 + rng.uniform(-1e-3, 1e-3, 500)])
    for K in (0.5, 10.0, 1e4):
        srr, stt, q, D = (np.array(v) for v in zip(*[stresses_one_power(a, b, K)
                                                     for a, b in zip(fr, ft, strict=True)],
                                                   strict=True))
        ref_rr = cm.sigma_rr_compressible(fr, ft, K)
        ref_tt = cm.sigma_tt_compressible(fr, ft, K)
        scale = np.abs(ref_rr) + np.abs(ref_tt) + np.abs(D) * fr ** (-5 / 3) * ft ** (-10 / 3)
        assert np.max(np.abs(srr - ref_rr) / scale) < 1e-14
        assert np.max(np.abs(stt - ref_tt) / scale) < 1e-14
        got = stress_gradients_one_power(fr, ft, K, q, D)
        ref = cc.stress_gradients(fr, ft, K)
        scale = np.max(np.abs(ref), axis=0)
        for g, r in zip(got, ref, strict=True):
            assert np.max(np.abs(g - r) / scale) < 1e-13


def test_uniform_compression_is_the_exact_preload():
    """F_g = I under a pressure: J = 1 - P/K, R = J^(1/3) R0, as the damped model's
    closed-form pre-load; and a simulation's first row is that state."""
    K, Pext, R0 = 10.0, 0.4, 80.0
    m = QuasiStaticCompressibleModel(P.replace(K=K), 30, QS.replace(N=30), grading=1.0)
    y = m.initial_state(R0, Pressure(Pext))
    ye, _ = m.equilibrate(y, Pressure(Pext))
    J = 1.0 - Pext / K
    assert ye[-1] == pytest.approx(R0 * J ** (1 / 3), rel=1e-12)
    assert np.allclose(m.cell_fields(ye, Pressure(Pext))["J_e"], J, rtol=1e-12, atol=0)
    # on the default graded labels: within O(h^2), and the run's first row is that state
    sol = sp.simulate(P.replace(K=K), Pressure(Pext), R0, 1.0, options=QS.replace(N=30))
    assert sol.R[0] == pytest.approx(R0 * J ** (1 / 3), rel=1e-4)
    m = QuasiStaticCompressibleModel(P.replace(K=K), 30, QS.replace(N=30))
    assert sol.R[0] == m.equilibrate(m.initial_state(R0, Free()), Pressure(Pext))[0][-1]


@pytest.mark.parametrize("K", [30.0, 1e3, 1e4])
def test_mechanics_jacobian_spectrum_is_bounded_independently_of_K(K):
    """The growth dynamics with the mechanics solved: eigenvalues within a K-independent
    disc (a few /day), where the damped scheme's explicit part has eta*K."""
    N = 16
    sol = sp.simulate(P.replace(K=K), Free(), 75.0, 5.0, options=QS.replace(N=N),
                      output_interval=None)
    assert sol.ok
    m = QuasiStaticCompressibleModel(P.replace(K=K), N, QS.replace(N=N))
    m.initial_state(75.0, Free())
    # the final state of the run (re-run to get the state vector)
    from spheroid.radial.solvers.stepping import integrate
    y0 = m.initial_state(75.0, Free())
    res = integrate(m, y0, sp.model.loads.as_protocol(Free()), np.array([0.0, 5.0]),
                    QS.replace(N=N), 75.0)
    lam = np.linalg.eigvals(mechanics_jacobian(m, res.y_out[-1], Free()))
    assert np.max(np.abs(lam)) < 5.0, np.max(np.abs(lam))
    assert np.max(lam.real) < 1.0


def test_large_K_converges_at_first_order_in_one_over_K():
    """On a fixed grid R_K(T) - R_inf ~ C/K: successive gaps shrink tenfold per decade of
    K, and the limit agrees with the incompressible model within the discretisation
    error of the two grids."""
    N, T = 40, 6.0
    R = [sp.simulate(P.replace(K=K), Free(), 75.0, T, options=QS.replace(N=N),
                     output_interval=None).R[-1] for K in (1e2, 1e3, 1e4, 1e5)]
    gaps = np.abs(np.diff(R))
    ratios = gaps[:-1] / gaps[1:]
    assert np.all((ratios > 8.0) & (ratios < 12.5)), (R, ratios)
    R_inf = R[-1] + (R[-1] - R[-2]) / 9.0
    inc = [sp.simulate(P.replace(K=None), Free(), 75.0, T, model="incompressible",
                       options=SolverOptions(N=n), output_interval=None).R[-1]
           for n in (100, 200)]
    R_inc = inc[1] + (inc[1] - inc[0]) / 3.0
    assert abs(R_inf / R_inc - 1.0) < 2e-3, (R_inf, R_inc)


def test_converges_at_second_order_to_the_damped_solution():
    T, t_eval = 10.0, [5.0, 10.0]
    R = [sp.simulate(P, Gel(0.34), 50.0, T, options=QS.replace(N=N), t_eval=t_eval).R
         for N in (20, 40, 80)]
    d1 = np.max(np.abs(R[1] - R[0]))
    d2 = np.max(np.abs(R[2] - R[1]))
    assert 3.0 < d1 / d2 < 5.0, (d1, d2)
    R_qs = R[2] + (R[2] - R[1]) / 3.0
    ref = sp.simulate(P, Gel(0.34), 50.0, T, options=SolverOptions(N=160, mechanics="damped"),
                     t_eval=t_eval).R
    assert np.max(np.abs(R_qs / ref - 1.0)) < 1e-4, (R_qs, ref)


def test_release_jump_is_saved_on_both_sides_and_dissipates():
    prot = Protocol.release(Gel(0.87), 3.0)
    sol = sp.simulate(P, prot, 50.0, 5.0, t_eval=[3.0, 4.0], options=QS.replace(N=40))
    assert sol.ok, sol.message
    i = np.flatnonzero(sol.t == 3.0)
    assert i.size == 2
    Rm, Rp = sol.R[i]
    assert Rp > 1.01 * Rm
    rec = sol.stats["switches"][0]
    assert (rec["t"], rec["R_minus"], rec["R_plus"]) == (3.0, Rm, Rp)
    assert rec["newton_iterations"] >= 1 and rec["D_jump"] >= 0.0
    j = np.flatnonzero(sol.trace_t == 3.0)
    assert j.size == 2 and list(sol.trace_R[j]) == [Rm, Rp]
    # the same jump as the damped model's elastic response at a fine grid
    ref = sp.simulate(P, prot, 50.0, 5.0, t_eval=[3.0, 4.0],
                      options=SolverOptions(N=80, mechanics="damped"))
    k = np.flatnonzero(ref.t == 3.0)
    assert np.allclose(sol.R[i], ref.R[k], rtol=2e-3)
    assert sol.R[-1] == pytest.approx(ref.R[-1], rel=2e-3)


def test_stiff_tissue_costs_what_soft_tissue_costs():
    """No stiffness bound: a fixed step of 0.05 day runs at K = 1e4 as at K = 10, and the
    error control (the default) takes about the same steps for both."""
    steps = [sp.simulate(P.replace(K=K), Free(), 75.0, 10.0, options=QS.replace(N=30, dt=0.05),
                         output_interval=None).stats["n_steps"] for K in (10.0, 1e4)]
    assert steps[0] == steps[1] == 200
    steps = [sp.simulate(P.replace(K=K), Free(), 75.0, 10.0, options=SolverOptions(N=30),
                         output_interval=None).stats["n_steps"] for K in (10.0, 1e4)]
    assert abs(steps[0] - steps[1]) <= 2 and steps[0] < 120, steps


def test_options_of_the_damped_scheme_are_refused():
    with pytest.raises(sp.ParameterError, match="ros2"):
        sp.simulate(P, Free(), 75.0, 1.0, options=QS.replace(scheme="ros2"))
    with pytest.raises(sp.ParameterError, match="mechanics"):
        SolverOptions(mechanics="elastic")
    for change in ({"beta_tilde": 10.0}, {"centre": "paper"}, {"switch_response": "damped"},
                   {"velocity": "paper"}):
        with pytest.raises(sp.ParameterError, match=f"{next(iter(change))}.*mechanics="):
            sp.simulate(P, Free(), 75.0, 1.0, options=SolverOptions(**change))
        assert sp.simulate(P, Free(), 75.0, 0.1, options=SolverOptions(
            N=16, mechanics="damped", **change)).ok


def test_pressure_above_the_bulk_modulus_is_refused():
    with pytest.raises(sp.ParameterError, match="J_e <= 0"):
        sp.simulate(P, Pressure(0.65 * P.K * 2), 100.0, 1.0, options=QS)


def test_energy_identity_converges_away_from_t0():
    """dE/dt of the material grid's discrete energy against the terms of the identity
    from the saved fields: the residual falls at about second order in N after the
    nutrient transient (at t = 0 it is O(h), the boundary influx of the start)."""
    res = []
    for N in (20, 40):
        s = sp.simulate(P, Gel(0.34), 50.0, 10.0, output_interval=5.0,
                        options=QS.replace(N=N, diagnostics=True))
        res.append(np.abs(s.diagnostics["energy_residual_rel"][1:]))
        E = s.diagnostics["E"]
    assert np.all(res[0] / res[1] > 3.0), res
    assert np.all(res[1] < 5e-4), res
    ref = sp.simulate(P, Gel(0.34), 50.0, 10.0, output_interval=5.0,
                      options=SolverOptions(N=40, diagnostics=True, mechanics="damped"))
    assert np.allclose(E, ref.diagnostics["E"], rtol=5e-3)  # two discrete energies, O(h^2)


@pytest.mark.parametrize("load,T", [(Gel(0.87), 200.0), (Pressure(1.0), 600.0)],
                         ids=["gel-1%", "P1.0"])
def test_long_time_equilibria_agree_with_the_shooting(load, T):
    """An independent check: R(T) Richardson-extrapolated in N (50, 100) against the
    shooting equilibria of spheroid.radial.equilibrium (N = 1000/2000, extrapolated)."""
    from spheroid.radial.equilibrium import equilibrium_radius

    R = []
    for N in (50, 100):
        s = sp.simulate(P, load, 100.0, T, output_interval=T / 4,
                        options=QS.replace(N=N, dt_max=0.5, rtol=1e-4))
        assert s.ok and abs(s.R[-1] / s.R[-2] - 1.0) < 1e-9
        R.append(s.R[-1])
    R_sim = R[1] + (R[1] - R[0]) / 3.0
    R1 = equilibrium_radius(P, load, 100.0, N=1000).R_eq
    R2 = equilibrium_radius(P, load, 100.0, N=2000).R_eq
    assert abs(R_sim / (R2 + (R2 - R1) / 3.0) - 1.0) < 1e-6


def test_defaults_are_resolved_per_scheme_and_explicit_values_are_kept():
    """N, dt_max and rtol left unset are those of the scheme that runs: unchanged for the
    incompressible model and the damped scheme, the quasi-static scheme's own otherwise;
    given values are used as given; resolving twice changes nothing."""
    from spheroid.radial.solvers.options import SCHEME_DEFAULTS, resolve_options

    o = SolverOptions()
    assert (o.N, o.dt_max, o.rtol) == (None, None, None)
    for model, opts in (("incompressible", o), ("compressible", o.replace(mechanics="damped"))):
        r = resolve_options(opts, model)
        assert (r.N, r.dt_max, r.rtol) == (100, 0.05, None)
    q = resolve_options(o, "compressible")
    d = SCHEME_DEFAULTS["quasistatic"]
    assert (q.N, q.dt_max, q.rtol) == (d["N"], d["dt_max"], d["rtol"])
    assert resolve_options(q, "compressible") is q
    mine = resolve_options(SolverOptions(N=17, dt_max=0.2, rtol=1e-2), "compressible")
    assert (mine.N, mine.dt_max, mine.rtol) == (17, 0.2, 1e-2)
    # error control comes with the default step: not with a dt_max or a fixed step given,
    # nor with the Euler scheme
    assert resolve_options(o.replace(N=30), "compressible").rtol == d["rtol"]
    for given in ({"dt_max": 0.05}, {"dt": 0.1}, {"scheme": "euler"}):
        r = resolve_options(o.replace(**given), "compressible")
        assert r.rtol is None and r.N == d["N"], given
    # the run's record keeps them unset (TOML round trip); the Solution carries the values
    # used
    from spheroid.io.config import RunConfig

    cfg = RunConfig(model="compressible", parameters=P, R0=75.0, load=Free(), t_end=1.0,
                    output_interval=1.0, options=SolverOptions(diagnostics=True))
    back = RunConfig.from_toml(cfg.to_dict())
    assert back.options == cfg.options and back.options.N is None
    sol = sp.simulate(P, Free(), 75.0, 1.0)
    assert (sol.options.N, sol.options.rtol) == (d["N"], d["rtol"])
    assert sol.xi.size == d["N"] + 1
    with pytest.raises(sp.ParameterError, match="'N'"):
        SolverOptions(N=4)


def test_incompressible_default_is_bitwise_the_former_default():
    """SolverOptions() on the incompressible model is exactly N = 100, dt_max = 0.05."""
    inc = sp.parameter_set("table1-incompressible").parameters
    a = sp.simulate(inc, Gel(0.34), 75.0, 5.0)
    b = sp.simulate(inc, Gel(0.34), 75.0, 5.0, options=SolverOptions(N=100, dt_max=0.05))
    assert np.array_equal(a.R, b.R) and np.array_equal(a.trace_R, b.trace_R)
    assert np.array_equal(a.fields["p"], b.fields["p"])


@pytest.mark.slow
@pytest.mark.parametrize("case", ["t1-free-K1e4", "t2-5000Pa-K1e4"])
def test_defaults_are_within_1e3_of_a_converged_solution(case):
    """SolverOptions() at K = 1e4 (30 days, R0 = 75 um) against the Richardson value of
    N = 200 and 400 at rtol = 1e-6: within 1e-3 over the daily outputs (measured 1.6e-4
    and 7.6e-4: the Table 2 pressure case, beta > 0, sets the default grid)."""
    par, load = {"t1-free-K1e4": (P.replace(K=1e4), Free()),
                 "t2-5000Pa-K1e4": (sp.parameter_set("table2-compressible").parameters
                                    .replace(K=1e4), Pressure(0.65))}[case]
    a, b = (sp.simulate(par, load, 75.0, 30.0, options=SolverOptions(N=n, dt_max=0.5,
                                                                     rtol=1e-6)).R
            for n in (200, 400))
    ref = b + (b - a) / 3.0
    err = np.max(np.abs(sp.simulate(par, load, 75.0, 30.0).R / ref - 1.0))
    assert err < 1e-3, err
