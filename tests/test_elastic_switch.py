"""The instantaneous elastic response of the compressible model at a load switch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spheroid import SolverOptions, simulate
from spheroid.io.config import PointSpec
from spheroid.model.loads import Free, Gel, Pressure, Protocol
from spheroid.model.parameters import parameter_set
from spheroid.radial.runner import run_point
from spheroid.radial.solvers.compressible import CompressibleModel
from spheroid.radial.solvers.compressible_elastic import elastic_equilibrium, jump_energy

P = parameter_set("table1-compressible").parameters


def _analytic_state(N):
    """A smooth, non-equilibrium, non-uniformly grown state sampled on the N-grid."""
    m = CompressibleModel(P, N, SolverOptions(N=N))
    xi, s = m.xi, m.slices
    y = np.ones(m.size)
    y[s["fe_r"]] = 0.9 + 0.05 * xi**2
    y[s["fe_theta"]] = 0.9 + 0.03 * xi**2
    y[s["g_r"]] = 1.0 + 0.3 * xi**2
    y[s["g_theta"]] = 1.0 + 0.2 * xi**2
    y[s["c"]] = 0.5 + 0.5 * xi**2
    y[-1] = 100.0
    return m, y


def _mass(m, y):
    """Tissue mass ∫ρ dV = ∫ J_e^{-1} 4π r² dr (trapezoid), conserved by the jump."""
    s = m.slices
    J = y[s["fe_r"]] * y[s["fe_theta"]] ** 2
    g = m.xi**2 / J
    return 4.0 * math.pi * y[-1] ** 3 * m.h * (g.sum() - 0.5 * (g[0] + g[-1]))


def test_uniform_state_jumps_to_the_closed_form_compression():
    """F_g = I, stress-free sphere, then a pressure P: the exact discrete equilibrium is
    the uniform compression J = 1 - P/K, R⁺ = J^{1/3} R⁻ (the t = 0 pre-load)."""
    m = CompressibleModel(P, 40, SolverOptions(N=40))
    y = np.ones(m.size)
    y[-1] = 80.0
    load = Pressure(0.4)
    yn, info = elastic_equilibrium(m, y, load)
    J = 1.0 - 0.4 / P.K
    assert yn[-1] == pytest.approx(80.0 * J ** (1.0 / 3.0), rel=1e-11)
    assert np.allclose(yn[m.slices["fe_r"]], J ** (1.0 / 3.0), rtol=1e-11, atol=0)
    assert np.allclose(yn[m.slices["fe_theta"]], J ** (1.0 / 3.0), rtol=1e-11, atol=0)
    assert np.allclose(yn[m.slices["g_r"]], 1.0) and info["iterations"] >= 1
    # and the same as the model's own pre-load at t = 0
    assert yn[-1] == pytest.approx(m.initial_state(80.0, load)[-1], rel=1e-11)


def test_jump_satisfies_the_discrete_balance_conserves_mass_and_dissipates():
    m, y = _analytic_state(50)
    yn, info = elastic_equilibrium(m, y, Free())
    s = m.slices
    assert np.max(np.abs(m.force_residual(yn[s["fe_r"]], yn[s["fe_theta"]]))) < 1e-9
    s_rr, _ = m.stresses(yn[s["fe_r"]], yn[s["fe_theta"]])
    assert abs(s_rr[-1]) < 1e-9
    assert yn[-1] > y[-1]  # a compressed tissue released expands
    assert _mass(m, yn) == pytest.approx(_mass(m, y), rel=2e-4)
    e = jump_energy(m, y, yn, Free())
    assert e["W_load"] == 0.0 and e["D_jump"] > 0.0
    # a pressure applied: the load does positive work, the jump still dissipates
    ym, _ = elastic_equilibrium(m, y, Free())
    yp, _ = elastic_equilibrium(m, ym, Pressure(0.5))
    e = jump_energy(m, ym, yp, Pressure(0.5))
    assert yp[-1] < ym[-1]
    W = 0.5 * 4.0 / 3.0 * math.pi * (ym[-1] ** 3 - yp[-1] ** 3)
    assert e["W_load"] == pytest.approx(W, rel=1e-10)
    assert e["D_jump"] > 0.0


def test_jump_converges_at_second_order_in_N():
    R = []
    for N in (20, 40, 80, 160):
        m, y = _analytic_state(N)
        R.append(elastic_equilibrium(m, y, Free())[0][-1])
    d = np.abs(np.diff(R))
    order = np.log2(d[:-1] / d[1:])
    assert order[-1] > 1.8, order
    assert order[0] > 1.5, order


def _release(backend, **kw):
    # steps of at most 0.05 day without error control (other save times then change the
    # step sequence only by round-off)
    opts = SolverOptions(N=40, backend=backend, **{"dt_max": 0.05, **kw})
    return simulate(P, Protocol.release(Gel(0.87), 3.0), 50.0, 4.0, options=opts,
                    output_interval=1.0)


def test_release_saves_both_sides_of_the_jump():
    sol = _release("numpy")
    assert sol.ok
    i = np.flatnonzero(sol.t == 3.0)
    assert i.size == 2 and list(sol.switch_side[i]) == [-1, 1]
    Rm, Rp = sol.R[i]
    rec = sol.stats["switches"][0]
    assert (rec["t"], rec["R_minus"], rec["R_plus"]) == (3.0, Rm, Rp)
    assert Rp > Rm * 1.01  # the gel held the tumour compressed
    # the per-step trace holds the jump too; radius_at takes R(T+) at T
    j = np.flatnonzero(sol.trace_t == 3.0)
    assert j.size == 2 and list(sol.trace_R[j]) == [Rm, Rp]
    assert sol.radius_at([3.0])[0] == Rp
    assert sol.radius_at([3.0 - 1e-9])[0] == pytest.approx(Rm, rel=1e-8)
    assert sol.radius_at([3.0 + 1e-9])[0] == pytest.approx(Rp, rel=1e-8)
    assert np.all(np.diff(sol.trace_t) >= 0)
    # the state after the jump is in elastic equilibrium of the new load
    k = i[1]
    assert abs(sol["sigma_rr"][k][-1]) < 1e-9
    assert np.array_equal(sol.profile("J_e", 3.0), sol["J_e"][k])


def test_release_outputs_csv_netcdf_and_run_point(tmp_path):
    sol = _release("numpy")
    rows = (tmp_path / "r.csv")
    sol.to_csv(rows)
    lines = rows.read_text().splitlines()
    assert sum(1 for ln in lines[1:] if float(ln.split(",")[0]) == 3.0) == 2
    ds = sol.to_xarray()
    assert list(ds["switch_side"].values).count(-1) == 1
    sol.to_netcdf(tmp_path / "s.nc")
    import xarray as xr
    with xr.open_dataset(tmp_path / "s.nc") as back:
        assert np.array_equal(back["R"].values, sol.R)
    res = run_point(PointSpec(parameters=P, load=Protocol.release(Gel(0.87), 3.0), R0=50.0,
                              times=(1.0, 3.0, 4.0), model="compressible",
                              options=SolverOptions(N=40, backend="numpy", dt_max=0.05),
                              profile_times=(3.0,), fields=("c",)))
    assert res.ok
    i = np.flatnonzero(sol.t == 3.0)[1]
    # R(T+) at a switch time (the step sequence differs by round-off: other save times)
    assert res.R[1] == pytest.approx(sol.R[i], rel=1e-10)
    assert abs(res.R[1] / sol.R[i - 1] - 1.0) > 1e-2
    assert np.allclose(res.profiles["c"][0], sol["c"][i], rtol=1e-9, atol=0)


def test_damped_option_keeps_the_old_relaxation():
    sol = _release("numpy", switch_response="damped", mechanics="damped")
    assert np.count_nonzero(sol.t == 3.0) == 1 and sol.stats["switches"] == []
    el = _release("numpy", mechanics="damped")
    # the damped traction lags the jump: R is low just after the switch
    assert sol.radius_at([3.05])[0] < el.radius_at([3.05])[0] * 0.995


def test_both_paths_agree_across_a_switch():
    pytest.importorskip("numba")
    a = _release("numpy")
    b = _release("numba")
    assert b.stats["backend"] == "numba"
    assert np.array_equal(a.t, b.t)
    assert np.max(np.abs(a.R / b.R - 1.0)) < 1e-10
    assert np.max(np.abs(a.trace_R / b.trace_R - 1.0)) < 1e-10
    for name in ("fe_r", "c", "g_theta"):
        assert np.max(np.abs(a[name] - b[name])) < 1e-10


def test_post_switch_radius_converges_at_second_order_in_dt():
    """dt_max halved (β̃ = 1/dt_max follows it): R(T + 1) after the release converges at
    the integrator's second order (the damped relaxation only reaches first order)."""
    R = []
    for dt in (0.1, 0.05, 0.025, 0.0125):
        sol = simulate(P, Protocol.release(Gel(0.87), 5.0), 50.0, 6.0,
                       options=SolverOptions(N=40, dt_max=dt), t_eval=[5.25, 6.0],
                       output_interval=None)
        R.append(sol.radius_at([5.25, 6.0]))
    d = np.abs(np.diff(np.array(R), axis=0))
    order = np.log2(d[:-1] / d[1:])
    assert np.all(order[-1] > 1.7), order


@pytest.mark.parametrize("mechanics", ["quasistatic", "damped"])
def test_failed_jump_is_reported_with_the_switch_time(mechanics):
    """A pressure far beyond what the tissue bears (K(J-1) = -P with J <= 0)."""
    sol = simulate(P, Protocol.apply(Pressure(50.0), 1.0), 50.0, 2.0,
                   options=SolverOptions(N=20, backend="numpy", mechanics=mechanics))
    assert sol.status == "solve_failed"
    assert "load switch t = 1 day" in sol.message
    assert "no elastic equilibrium" in sol.message
    assert sol.t[-1] == 1.0


def test_energy_identity_holds_again_right_after_the_jump():
    """At T⁺ the state is in force balance, so the energy-rate identity applies: its
    residual is as small as at T⁻ and falls with N (at second order, see
    test_energy.py::test_energy_identity_at_t0_and_across_a_switch_converges_at_second_order);
    with the damped relaxation it is O(1) at the switch (the identity assumes ∇·σ = 0).
    The damped scheme's discrete identity (mechanics="damped")."""
    res = {}
    for N in (25, 50):
        sol = simulate(P, Protocol.release(Gel(0.87), 2.0), 50.0, 2.0 + 1e-3,
                       options=SolverOptions(N=N, diagnostics=True, backend="numpy",
                                             mechanics="damped"),
                       t_eval=[2.0], output_interval=None)
        i = np.flatnonzero(sol.t == 2.0)
        res[N] = sol.diagnostics["energy_residual_rel"][i]
    assert abs(res[50][1]) < 2.0 * abs(res[50][0]) + 1e-4
    assert abs(res[50][1]) < 0.35 * abs(res[25][1])
    damped = simulate(P, Protocol.release(Gel(0.87), 2.0), 50.0, 2.0 + 1e-3,
                      options=SolverOptions(N=50, diagnostics=True, backend="numpy",
                                            switch_response="damped", mechanics="damped"),
                      t_eval=[2.0], output_interval=None)
    j = np.flatnonzero(damped.t == 2.0)[0]
    assert abs(damped.diagnostics["energy_residual_rel"][j]) > 10 * abs(res[50][1])


@pytest.mark.parametrize("mechanics", ["damped", "quasistatic"])
def test_one_loop_applies_every_switch_and_reports_on_one_time_axis(mechanics):
    """Two switches (gel -> free -> pressure) in one run of the one loop: each switch time
    is saved twice with its record, the trace and the progress times never go back, and
    a failure after a switch is reported at its absolute time (no per-segment clocks)."""
    prot = Protocol(((0.0, Gel(0.87)), (1.5, Free()), (2.5, Pressure(0.3))))
    seen = []
    sol = simulate(P, prot, 50.0, 3.0, output_interval=1.0,
                   options=SolverOptions(N=24, mechanics=mechanics),
                   progress=lambda t, t_end: seen.append(t))
    assert sol.ok, sol.message
    assert [rec["t"] for rec in sol.stats["switches"]] == [1.5, 2.5]
    for T in (1.5, 2.5):
        i = np.flatnonzero(sol.t == T)
        assert i.size == 2 and list(sol.switch_side[i]) == [-1, 1]
    assert sol.R[sol.t == 1.5][1] > sol.R[sol.t == 1.5][0]  # the gel let go
    assert sol.R[sol.t == 2.5][1] < sol.R[sol.t == 2.5][0]  # the pressure compresses
    assert np.all(np.diff(sol.trace_t) >= 0) and seen == sorted(seen) and seen[-1] == 3.0
    late = simulate(P, prot, 50.0, 3.0, options=SolverOptions(
        N=24, mechanics=mechanics, max_steps=sol.stats["n_steps"] - 3))
    assert late.status == "max_steps", late.message
    t_stop = float(late.message.split("t = ")[1].split(" day")[0])
    assert 2.5 < t_stop < 3.0, late.message
