"""Verification of the incompressible solver: convergence orders, analytic limits, outcomes."""

import numpy as np
import pytest
from scipy.integrate import simpson

import spheroid as sp
from spheroid.model.constitutive import steady_nutrient

T1 = sp.parameter_set("table1-incompressible")
T2 = sp.parameter_set("table2-incompressible")


def _observed_order(values, ratio=2.0):
    """Orders from successive differences of a refinement series (refined by ``ratio``)."""
    v = np.asarray(values, dtype=float)
    d = np.abs(np.diff(v, axis=0))
    d = d.reshape(d.shape[0], -1).max(axis=1)
    return np.log(d[:-1] / d[1:]) / np.log(ratio)


# ------------------------------------------------------------------ (a) convergence
def test_grid_convergence_second_order():
    """R(T) and the f_etheta profile converge at second order in the grid spacing."""
    Ns = [20, 40, 80, 160]
    R_T, profiles = [], []
    for N in Ns:
        s = sp.simulate(T1.parameters, T1.load("gel-0.7%"), 50.0, 10.0,
                        options=sp.SolverOptions(N=N, dt=0.05), output_interval=10.0)
        assert s.status == "success"
        R_T.append(s.R[-1])
        stride = N // Ns[0]
        profiles.append(s["fe_theta"][-1][::stride])  # common nodes xi = i/20
    orders_R = _observed_order(R_T)
    orders_p = _observed_order(profiles)
    assert np.all(orders_R > 1.8), orders_R
    assert np.all(orders_p > 1.7), orders_p


@pytest.mark.parametrize("scheme, dt0, low, high", [("imex2", 0.4, 1.8, 2.3),
                                                    ("euler", 0.05, 0.85, 1.15)])
def test_time_convergence_order(scheme, dt0, low, high):
    """ARS(2,2,2) is second order in dt, the paper's Euler scheme first order."""
    R_T, gam = [], []
    for dt in dt0 / 2.0 ** np.arange(4):
        s = sp.simulate(T1.parameters, T1.load("free"), 75.0, 12.0,
                        options=sp.SolverOptions(N=40, dt=dt, scheme=scheme),
                        output_interval=12.0)
        R_T.append(s.R[-1])
        gam.append(s["gamma"][-1])
    orders = _observed_order(R_T)
    assert np.all((orders > low) & (orders < high)), orders
    orders_g = _observed_order(gam)
    assert np.all(orders_g > low - 0.15), orders_g


# ------------------------------------------------------------ (b) nutrient, eta = 0
def test_nutrient_converges_to_analytic_steady_state():
    """With eta = 0 there is no growth; c relaxes to R sinh(xi R a)/(xi R sinh(R a))."""
    par = T1.parameters.replace(eta=0.0)
    R0 = 150.0
    errs = []
    for N in [25, 50, 100]:
        s = sp.simulate(par, sp.Free(), R0, 20.0, options=sp.SolverOptions(N=N, dt_max=0.05),
                        output_interval=20.0)
        assert s.R[-1] == pytest.approx(R0, rel=1e-12)
        exact = steady_nutrient(s.xi * R0, R0, par.gamma_c, par.D)
        errs.append(np.max(np.abs(s["c"][-1] - exact)))
    errs = np.array(errs)
    assert errs[-1] < 2e-4
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all(orders > 1.8), orders


# ------------------------------------------------------- (c) gel, beta = 0: equilibrium
def test_gel_beta0_reaches_equilibrium_with_zero_growth():
    s = sp.simulate(T1.parameters, T1.load("gel-1%"), 50.0, 100.0,
                    options=sp.SolverOptions(N=40, dt_max=0.1), output_interval=10.0)
    gmax = np.abs(s["gamma"]).max(axis=1)
    assert gmax[0] == pytest.approx(1.0)  # eta k / 2 at t = 0
    assert gmax[-1] < 1e-8
    assert np.all(np.diff(gmax[1:]) < 0)  # decays monotonically
    # R approaches a constant
    assert abs(s.R[-1] - s.R[-2]) / s.R[-1] < 1e-8
    assert s.R[-1] > 50.0  # the gel never pushes it below its stress-free radius


# -------------------------------------------------- (d) pressure threshold P_ext = k/2
def test_pressure_above_half_k_shrinks_below_reaches_equilibrium():
    par = T2.parameters.replace(beta=0.0)
    P = 0.65
    shrink = sp.simulate(par.replace(k=1.0), sp.Pressure(P), 100.0, 60.0,
                         options=sp.SolverOptions(N=40, dt_max=0.1), output_interval=5.0)
    assert np.all(np.diff(shrink.R) < 0)
    assert shrink.R[-1] < 0.05 * 100.0
    grow = sp.simulate(par.replace(k=3.5), sp.Pressure(P), 100.0, 100.0,
                       options=sp.SolverOptions(N=40, dt_max=0.1), output_interval=5.0)
    assert grow.R[-1] > 100.0
    assert abs(grow.R[-1] - grow.R[-2]) / grow.R[-1] < 1e-3


def test_vanishing_tumour_is_a_reported_outcome():
    par = T2.parameters.replace(beta=0.0, k=0.4)
    s = sp.simulate(par, sp.Pressure(0.65), 100.0, 200.0,
                    options=sp.SolverOptions(N=30, dt_max=0.1), output_interval=10.0)
    assert s.status == "vanished" and s.ok
    assert "vanished" in s.message and "t = " in s.message
    assert s.t[-1] < 200.0 and s.R[-1] < 0.1


# ------------------------------------------------------------- (e) volume balance
def test_volume_balance():
    """d(4 pi R^3/3)/dt = int gamma dV, checked with an independent quadrature (Simpson)
    and time derivative (of the per-step trace): the mismatch is discretisation error and
    converges at second order in the grid."""
    mismatch = []
    for N in [20, 40, 80]:
        s = sp.simulate(T2.parameters, sp.Gel(0.32), 100.0, 10.0,
                        options=sp.SolverOptions(N=N, dt=0.01), output_interval=1.0)
        V = 4.0 / 3.0 * np.pi * s.trace_R**3
        dVdt = np.gradient(V, s.trace_t)
        rel = []
        for i in range(1, len(s.t) - 1):
            j = int(np.argmin(np.abs(s.trace_t - s.t[i])))
            r = s.r[i]
            source = simpson(4.0 * np.pi * s["gamma"][i] * r**2, x=r)
            rel.append(abs(dVdt[j] - source) / abs(source))
        mismatch.append(max(rel))
    mismatch = np.array(mismatch)
    assert mismatch[-1] < 5e-4
    orders = np.log2(mismatch[:-1] / mismatch[1:])
    assert np.all(orders > 1.8), (mismatch, orders)


# ------------------------------------------------------ (f) free growth never stops
def test_free_growth_beta0_keeps_growing_to_T100():
    s = sp.simulate(T1.parameters, sp.Free(), 75.0, 100.0,
                    options=sp.SolverOptions(N=40, dt_max=0.1), output_interval=10.0)
    assert s.status == "success"
    dR = np.diff(s.R)
    assert np.all(dR > 0)
    assert dR[-1] > 5.0  # still growing by > 5 um per 10 days at T = 100
    assert np.all(s["gamma"][-1] > 0)


# ------------------------------------------------------------ breakdown & inputs
def test_fixed_step_violating_cfl_is_refused():
    s = sp.simulate(T1.parameters.replace(beta=0.5), sp.Free(), 75.0, 30.0,
                    options=sp.SolverOptions(N=200, dt=2.0, max_step_change=1.0))
    assert s.status == "cfl_violated" and not s.ok
    assert "Courant" in s.message and "dt <=" in s.message


def test_breakdown_reports_when_where_and_what():
    s = sp.simulate(T1.parameters.replace(eta=500.0), sp.Free(), 75.0, 30.0,
                    options=sp.SolverOptions(N=50, dt=0.05))
    assert s.status == "breakdown"
    assert "t = " in s.message and "xi = " in s.message and "reduce dt" in s.message
    with pytest.raises(sp.SolverError, match="breakdown"):
        sp.simulate(T1.parameters.replace(eta=500.0), sp.Free(), 75.0, 30.0,
                    options=sp.SolverOptions(N=50, dt=0.05), raise_on_failure=True)


@pytest.mark.parametrize("kw, word", [(dict(R0=0.0), "R0"), (dict(R0=-3.0), "R0"),
                                      (dict(t_end=0.0), "t_end"), (dict(t_end=np.inf), "t_end")])
def test_bad_simulate_arguments(kw, word):
    args = dict(R0=50.0, t_end=10.0)
    args.update(kw)
    with pytest.raises(sp.ParameterError, match=word):
        sp.simulate(T1.parameters, sp.Free(), args["R0"], args["t_end"])


def test_incompressible_refuses_K():
    with pytest.raises(sp.ParameterError, match="'K'"):
        sp.simulate(T1.parameters.replace(K=10.0), sp.Free(), 50.0, 1.0,
                    model="incompressible")


def test_release_protocol_switches_load_at_T():
    """Removing the gel at T: before T identical to the gel run, after T growth speeds up."""
    gel = sp.simulate(T1.parameters, sp.Gel(0.82), 50.0, 30.0, output_interval=1.0,
                      options=sp.SolverOptions(N=40))
    rel = sp.simulate(T1.parameters, sp.Protocol.release(sp.Gel(0.82), 20.0), 50.0, 30.0,
                      output_interval=1.0, options=sp.SolverOptions(N=40))
    i20 = int(np.argmin(np.abs(gel.t - 20.0)))
    np.testing.assert_allclose(rel.R[: i20 + 1], gel.R[: i20 + 1], rtol=1e-13)
    assert rel.R[-1] > 1.2 * gel.R[-1]
    # sigma_rr(R) = -F_ext before (gel) and 0 after release
    assert rel["sigma_rr"][i20 - 1][-1] < 0
    assert rel["sigma_rr"][-1][-1] == pytest.approx(0.0, abs=1e-12)


def test_traction_boundary_condition_sign():
    """sigma_rr(R) = -F_ext: a pressure P compresses the rim."""
    s = sp.simulate(T2.parameters, sp.Pressure(0.45), 100.0, 2.0, output_interval=1.0,
                    options=sp.SolverOptions(N=40))
    np.testing.assert_allclose(s["sigma_rr"][:, -1], -0.45, atol=1e-12)
