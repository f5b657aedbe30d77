"""The energy budget (paper Secs. 3.1–3.2) for both models.

The identity as a discrete identity (second order in h, exact at t = 0) is that of the
incompressible model and of the compressible model's damped scheme (``mechanics="damped"``,
whose budget terms are quadratures on its own ξ grid). The quasi-static default computes
its dE/dt on its material grid and the terms from fields interpolated to ξ, so there the
residual is a diagnostic of the discretisation (test_quasistatic.py checks that it falls
with N away from t = 0); those tests pin the damped scheme."""

from __future__ import annotations

import math

import numpy as np
import pytest

import spheroid as sp
from spheroid.model import constitutive as cm
from spheroid.radial.solvers import energy
from spheroid.radial.solvers.options import SolverOptions

CASES = [
    ("table1-compressible", "free", 75.0),
    ("table1-incompressible", "gel-0.7%", 50.0),
    ("table2-compressible", "5000Pa", 100.0),
    ("table2-incompressible", "5000Pa", 100.0),
]


def _run(name, load, R0, T, N, mechanics="quasistatic", **kw):
    ps = sp.parameter_set(name)
    return sp.simulate(ps.parameters, ps.load(load), R0, T,
                       options=SolverOptions(N=N, diagnostics=True, mechanics=mechanics), **kw)


@pytest.mark.parametrize("name, load, R0", CASES)
def test_energy_identity_residual_converges(name, load, R0):
    """dE/dt − (Q − dissipation + influx + external work) → 0 at second order in h."""
    res = [abs(_run(name, load, R0, 3.0, N, "damped", output_interval=None)
               .diagnostics["energy_residual_rel"][-1]) for N in (20, 40, 80)]
    orders = np.log2(np.array(res[:-1]) / np.array(res[1:]))
    assert np.all(orders > 1.7), (res, orders)
    assert res[-1] < 3e-3


def test_sphere_integral_second_order():
    R = 3.0
    err = [abs(energy.sphere_integral(np.linspace(0, 1, N + 1), R, np.ones(N + 1))
               - 4.0 / 3.0 * math.pi * R**3) for N in (10, 20, 40)]
    assert np.log2(err[0] / err[1]) == pytest.approx(2.0, abs=0.05)
    assert np.log2(err[1] / err[2]) == pytest.approx(2.0, abs=0.05)


def test_rearrangement_dissipation_nonnegative_pointwise():
    """σ_D:Γ_D ≥ 0 for β ≥ 0 (both stress laws), = 0 for β = 0."""
    rng = np.random.default_rng(7)
    fr, ft = rng.uniform(0.5, 1.5, 500), rng.uniform(0.5, 1.5, 500)
    for beta in (0.0, 0.08, 1.0):
        for srr, stt in ((cm.sigma_rr_compressible(fr, ft, 30.0),
                          cm.sigma_tt_compressible(fr, ft, 30.0)),
                         (cm.sigma_rr_incompressible(fr, 0.3),
                          cm.sigma_tt_incompressible(ft, 0.3))):
            d = cm.rearrangement_dissipation(srr, stt, fr, ft, beta)
            assert np.all(d >= 0.0)
            if beta == 0.0:
                assert np.all(d == 0.0)


@pytest.mark.parametrize("name", ["table2-compressible", "table2-incompressible"])
def test_budget_signs_along_runs(name):
    """D_rearrangement ≥ 0 (β > 0), Q ≤ 0 (γ = ηc × bracket), uptake/diffusion ≥ 0."""
    s = _run(name, "2000Pa", 100.0, 4.0, 30, output_interval=1.0)
    d = s.diagnostics
    assert np.all(d["D_rearrangement"] >= 0.0) and d["D_rearrangement"][-1] > 0.0
    assert np.all(d["Q"] <= 0.0)
    assert np.all(d["D_uptake"] >= 0.0) and np.all(d["D_diffusion"] >= 0.0)
    assert np.all(d["external_work"] <= 0.0)  # a compressive load on a growing tumour


@pytest.mark.parametrize("name, load, R0", CASES[:2])
def test_energy_rate_matches_time_derivative_of_trace(name, load, R0):
    """∫ dE/dt dt over [1, 3] day (Simpson, saved every 0.125 day) → E(3) − E(1) as the
    time step shrinks (the rate is of the semi-discrete system, the trace carries the
    time-stepping error)."""
    errs = []
    for dt_max in (0.02, 0.01, 0.005):
        ps = sp.parameter_set(name)
        s = sp.simulate(ps.parameters, ps.load(load), R0, 3.0, output_interval=0.125,
                        options=SolverOptions(N=40, dt_max=dt_max, diagnostics=True,
                                              mechanics="damped"))
        t, E, dE = s.t, s.diagnostics["E"], s.diagnostics["dE_dt"]
        m = t >= 1.0 - 1e-12
        t, E, dE = t[m], E[m], dE[m]
        h = t[1] - t[0]
        simpson = h / 3.0 * (dE[0] + dE[-1] + 4.0 * dE[1:-1:2].sum() + 2.0 * dE[2:-1:2].sum())
        errs.append(abs(simpson / (E[-1] - E[0]) - 1.0))
    assert errs[0] > errs[1] > errs[2], errs
    assert np.log2(errs[0] / errs[2]) / 2.0 > 1.3, errs
    assert errs[-1] < 1e-4, errs


def test_budget_in_solution_and_xarray():
    s = _run("table1-compressible", "gel-0.7%", 50.0, 1.0, 20, output_interval=0.5)
    ds = s.to_xarray()
    for name in energy.BUDGET_TERMS + ("force_residual", "traction_error"):
        assert name in s.diagnostics and s.diagnostics[name].shape == s.t.shape
        assert name in ds.variables
    assert s["E_w"].shape == s.t.shape


def test_boundary_influx_is_second_order_where_the_nutrient_is_quasi_steady():
    """c = 1 + a(ξ² − 1), ρ = 1, with a such that Dc/Dt = 0 at ξ = 1: the discrete influx
    (last-face flux + boundary half-cell) → 4πR²Dk c ∂_r c at order 2; the one-sided
    difference of a profile that is not quasi-steady there is off by the half-cell term."""
    R, D, k, gamma_c, gamma = 80.0, 8100.0, 2.5, 1.3, 0.4
    a = (gamma_c + gamma) * R * R / (6.0 * D)  # (D/R²)·Δc = (γ_c + γ) c at ξ = 1
    exact = 4.0 * math.pi * R * R * D * k * 2.0 * a / R
    err = []
    for N in (10, 20, 40, 80):
        xi = np.linspace(0.0, 1.0, N + 1)
        c = 1.0 + a * (xi * xi - 1.0)
        phi = energy.boundary_influx(xi, R, c, np.ones(N + 1), k, D, gamma_c=gamma_c,
                                     gamma=gamma)
        err.append(abs(phi / exact - 1.0))
    order = np.polyfit(np.log([10, 20, 40, 80]), np.log(err), 1)[0]
    assert order < -1.9, (err, order)


# Table 1 compressible tumour, 1 % gel (c_H = 0.87) released at day 26 (paper Fig. 2B;
# configs/gel-release.toml is the incompressible twin), R0 = 50 µm.
RELEASE_T = 26.0
EARLY = (0.02, 0.05, 0.1)        # first outputs after t = 0 [day]
TRANSIENT = (0.002, 0.005, 0.01)  # inside the nutrient's boundary-layer transient


def _gel_release_residuals(N):
    """Relative identity residual at t = 0, the early outputs, every day, T⁻, T⁺ and
    after the switch, for N grid intervals and dt_max = 1.25/N day (dt ∝ h)."""
    ps = sp.parameter_set("table1-compressible")
    T = RELEASE_T
    after = (T + 0.002, T + 0.01, T + 0.1)
    t_eval = [*TRANSIENT, *EARLY, *range(1, int(T)), T, *after]
    s = sp.simulate(ps.parameters, sp.Protocol.release(ps.load("gel-1%"), T), 50.0, T + 0.1,
                    options=SolverOptions(N=N, dt_max=1.25 / N, diagnostics=True,
                                          mechanics="damped"),
                    t_eval=t_eval, output_interval=None)
    assert s.ok
    r = s.diagnostics["energy_residual_rel"]
    i_minus, i_plus = np.flatnonzero(s.t == T)
    assert s.switch_side[i_minus] == -1 and s.switch_side[i_plus] == 1

    def at(t):
        return r[np.flatnonzero(np.isclose(s.t, t, rtol=0, atol=1e-12))[0]]

    daily = np.abs([at(float(d)) for d in range(1, int(T))])
    return {"t0": r[0], "early": np.array([at(t) for t in EARLY]),
            "transient": np.array([at(t) for t in TRANSIENT]), "daily_max": daily.max(),
            "minus": r[i_minus], "plus": r[i_plus], "after": np.array([at(t) for t in after])}


def test_energy_identity_at_t0_and_across_a_switch_converges_at_second_order():
    """The budget's residual right after the elastic jump (T⁺) and at the first outputs
    after t = 0 is at the level of the rest of the run and falls at order 2 under joint
    refinement (N doubled, dt halved). (With a one-sided ∂ξc influx it was O(h) there:
    1.2 % at T⁺ and 1.9 % at t = 0 for N = 100, 20× the rest of the run.)"""
    Ns = (25, 50, 100)
    res = [_gel_release_residuals(N) for N in Ns]
    for N, r in zip(Ns, res, strict=True):
        # t = 0: uniform state, c = 1: the identity is exact up to round-off
        assert abs(r["t0"]) < 1e-8, (N, r["t0"])
        level = r["daily_max"]
        assert abs(r["plus"]) < 2.0 * level, (N, r["plus"], level)
        assert np.all(np.abs(r["after"]) < 2.0 * level), (N, r["after"], level)
        assert np.all(np.abs(r["early"]) < 2.0 * level), (N, r["early"], level)
        assert np.all(np.abs(r["transient"]) < 2.0 * level), (N, r["transient"], level)

    def order(values):
        return -np.polyfit(np.log(Ns), np.log(np.abs(values)), 1)[0]

    for name in ("plus", "minus"):
        p = order([r[name] for r in res])
        assert p > 1.8, (name, [r[name] for r in res], p)
    for j, t in enumerate(EARLY):
        p = order([r["early"][j] for r in res])
        assert p > 1.8, (t, [r["early"][j] for r in res], p)
    p = order([r["after"][-1] for r in res])
    assert p > 1.8, ("T + 0.1", p)
    assert abs(res[-1]["plus"]) < 5e-5


def test_energy_budget_books_the_jump_separately():
    """Across a release, E(T+½) − E(T−½) = ∫ dE/dt dt on both sides (Simpson on the saved
    rates, the T⁻ and T⁺ rows closing the two intervals) + the jump's dE from
    ``stats["switches"]``; dE = E(T⁺) − E(T⁻) = W_load − D_jump with D_jump > 0. Without
    the jump the balance is off by 5 %."""
    from scipy.integrate import simpson

    ps = sp.parameter_set("table1-compressible")
    T = 2.0
    t_eval = np.concatenate([np.linspace(T - 0.5, T, 257), np.linspace(T, T + 0.5, 257)])
    s = sp.simulate(ps.parameters, sp.Protocol.release(ps.load("gel-1%"), T), 50.0, T + 0.5,
                    options=SolverOptions(N=40, diagnostics=True), t_eval=t_eval,
                    output_interval=None)
    t, E, dE = s.t, s.diagnostics["E"], s.diagnostics["dE_dt"]
    i_minus, i_plus = np.flatnonzero(t == T)
    a = np.flatnonzero(t >= T - 0.5 - 1e-12)[0]
    jump = s.stats["switches"][0]
    assert E[i_plus] - E[i_minus] == pytest.approx(jump["dE"], rel=1e-12)
    assert jump["dE"] == pytest.approx(jump["W_load"] - jump["D_jump"], rel=1e-12)
    assert jump["W_load"] == 0.0 and jump["D_jump"] > 0.0  # a release: no load left
    rates = (simpson(dE[a:i_minus + 1], x=t[a:i_minus + 1])
             + simpson(dE[i_plus:], x=t[i_plus:]))
    total = E[-1] - E[a]
    assert abs((rates + jump["dE"]) / total - 1.0) < 2e-4
    assert abs(rates / total - 1.0) > 1e-2
