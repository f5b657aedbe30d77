"""The energy budget (paper Secs. 3.1–3.2) for both models."""

from __future__ import annotations

import math

import numpy as np
import pytest

import spheroid as sp
from spheroid import constitutive as cm
from spheroid import energy
from spheroid.solvers.options import SolverOptions

CASES = [
    ("table1-compressible", "free", 75.0),
    ("table1-incompressible", "gel-0.7%", 50.0),
    ("table2-compressible", "5000Pa", 100.0),
    ("table2-incompressible", "5000Pa", 100.0),
]


def _run(name, load, R0, T, N, **kw):
    ps = sp.parameter_set(name)
    return sp.simulate(ps.parameters, ps.load(load), R0, T,
                       options=SolverOptions(N=N, diagnostics=True), **kw)


@pytest.mark.parametrize("name, load, R0", CASES)
def test_energy_identity_residual_converges(name, load, R0):
    """dE/dt − (Q − dissipation + influx + external work) → 0 at second order in h."""
    res = [abs(_run(name, load, R0, 3.0, N, output_interval=None)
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
                        options=SolverOptions(N=40, dt_max=dt_max, diagnostics=True))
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
