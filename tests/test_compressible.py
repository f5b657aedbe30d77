"""Verification tests of the compressible model (paper Secs. 4.1–4.2)."""

from __future__ import annotations

import numpy as np
import pytest

import spheroid as sp
from spheroid.core.errors import ParameterError
from spheroid.model import constitutive as cm
from spheroid.model.loads import Free, Gel, Pressure, Protocol
from spheroid.radial.solvers._compressible_coefficients import (
    boundary_coefficients,
    bulk_coefficients,
    stress_gradients,
)
from spheroid.radial.solvers.compressible import CompressibleModel, default_beta_tilde
from spheroid.radial.solvers.options import SolverOptions

T1 = sp.parameter_set("table1-compressible")
T2 = sp.parameter_set("table2-compressible")


# ------------------------------------------------------------------ generated code
def test_generated_module_is_up_to_date():
    """The committed coefficients equal a fresh run of tools/derive_compressible.py."""
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[1] / "tools" / "derive_compressible.py"
    spec = importlib.util.spec_from_file_location("derive_compressible", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    assert mod.OUT.read_text() == mod.src


def _profiles():
    """Smooth test fields on ξ and their ξ-derivatives."""
    fr = (lambda x: 1.0 + 0.06 * np.cos(np.pi * x) - 0.02 * x**2,
          lambda x: -0.06 * np.pi * np.sin(np.pi * x) - 0.04 * x)
    ft = (lambda x: 0.97 + 0.05 * np.cos(np.pi * x) ** 2,
          lambda x: -0.1 * np.pi * np.cos(np.pi * x) * np.sin(np.pi * x))
    g = (lambda x: 0.3 + 0.4 * x**2, lambda x: 0.8 * x)
    v = (lambda x: 4.0 * x + 3.0 * x**3, lambda x: 4.0 + 9.0 * x**2,
         lambda x: 18.0 * x)
    return fr, ft, g, v


def _residual(frf, ftf, R, x, K, d=1e-5):
    """f = (∂ξ σ_rr)/R + 2(σ_rr − σ_θθ)/(ξR) with a 4th-order difference in ξ."""
    srr = lambda z: cm.sigma_rr_compressible(frf(z), ftf(z), K)  # noqa: E731
    dsrr = (-srr(x + 2 * d) + 8 * srr(x + d) - 8 * srr(x - d) + srr(x - 2 * d)) / (12 * d)
    s = srr(x) - cm.sigma_tt_compressible(frf(x), ftf(x), K)
    return dsrr / R + 2.0 * s / (x * R)


@pytest.mark.parametrize("K", [10.0, 300.0])
def test_bulk_coefficients_match_finite_differences(K):
    """a1 v + a2 v' + a3 v'' + a4 equals d/dt(∇·σ) + β̃ ∇·σ computed by finite
    differences in time of the constitutive stresses along the evolution laws."""
    (fr, dfr), (ft, dft), (g, dg), (v, dv, d2v) = _profiles()
    R, beta, bt = 120.0, 0.08, 7.0
    Rdot = v(1.0)
    x = np.linspace(0.1, 0.9, 9)
    Grr = lambda z: cm.rearrangement_rates(fr(z), ft(z), beta)[0]  # noqa: E731
    Gtt = lambda z: cm.rearrangement_rates(fr(z), ft(z), beta)[1]  # noqa: E731
    vt = lambda z: (v(z) - z * Rdot) / R  # noqa: E731
    # Eulerian rates on the ξ grid: ∂t f|ξ = -ṽ ∂ξ f + (rate) f
    rate_r = lambda z: -vt(z) * dfr(z) + (dv(z) / R - g(z) / 3 - Grr(z)) * fr(z)  # noqa: E731
    rate_t = lambda z: -vt(z) * dft(z) + (v(z) / (z * R) - g(z) / 3 - Gtt(z)) * ft(z)  # noqa
    eps = 1e-5

    def f_at(tau, z):
        return _residual(lambda s: fr(s) + tau * rate_r(s), lambda s: ft(s) + tau * rate_t(s),
                         R + tau * Rdot, z, K)

    dfdt = (f_at(eps, x) - f_at(-eps, x)) / (2 * eps)
    d = 1e-5
    dfdxi = (f_at(0.0, x + d) - f_at(0.0, x - d)) / (2 * d)
    expected = dfdt + vt(x) * dfdxi + bt * f_at(0.0, x)  # material derivative + damping
    a1, a2, a3, a4 = bulk_coefficients(x, R, fr(x), ft(x), dfr(x), dft(x), g(x), dg(x),
                                       beta, K, bt)
    got = a1 * v(x) + a2 * dv(x) + a3 * d2v(x) + a4
    scale = np.max(np.abs(a3 * d2v(x))) + np.max(np.abs(expected))
    np.testing.assert_allclose(got, expected, atol=1e-6 * scale, rtol=0)


def test_boundary_coefficients_match_finite_differences():
    """a5 v' + a6 v − a7 equals d/dt(σ_rr + F_ext) + β̃(σ_rr + F_ext) at ξ = 1."""
    (fr, dfr), (ft, dft), (g, dg), (v, dv, d2v) = _profiles()
    R, beta, bt, K = 90.0, 0.06, 5.0, 30.0
    gel = Gel(0.34, 80.0)
    Grr, Gtt = cm.rearrangement_rates(fr(1.0), ft(1.0), beta)
    rr = (dv(1.0) / R - g(1.0) / 3 - Grr) * fr(1.0)  # ṽ(1) = 0: no advection
    rt = (v(1.0) / R - g(1.0) / 3 - Gtt) * ft(1.0)
    eps = 1e-6

    def G(tau):
        return cm.sigma_rr_compressible(fr(1.0) + tau * rr, ft(1.0) + tau * rt, K) \
            + gel.traction(R + tau * v(1.0))

    expected = (G(eps) - G(-eps)) / (2 * eps) + bt * G(0.0)
    a5, a6, a7 = boundary_coefficients(R, fr(1.0), ft(1.0), g(1.0), beta, K, bt,
                                       gel.traction(R), gel.traction_derivative(R))
    assert a5 * dv(1.0) + a6 * v(1.0) - a7 == pytest.approx(expected, rel=1e-6, abs=1e-9)


def test_stress_gradients_match_finite_differences():
    rng = np.random.default_rng(3)
    fr, ft = rng.uniform(0.8, 1.2, 20), rng.uniform(0.8, 1.2, 20)
    K, d = 25.0, 1e-6
    got = stress_gradients(fr, ft, K)
    srr, stt = cm.sigma_rr_compressible, cm.sigma_tt_compressible
    exp = [(srr(fr + d, ft, K) - srr(fr - d, ft, K)) / (2 * d),
           (srr(fr, ft + d, K) - srr(fr, ft - d, K)) / (2 * d),
           (stt(fr + d, ft, K) - stt(fr - d, ft, K)) / (2 * d),
           (stt(fr, ft + d, K) - stt(fr, ft - d, K)) / (2 * d)]
    for a, b in zip(got, exp, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-7, atol=1e-6)


# -------------------------------------------------------------- velocity solve
def _perturbed_state(model, R=150.0, amp=0.03):
    y = model.initial_state(R, Free())
    s = model.slices
    xi = model.xi
    y[s["fe_r"]] = 1.0 + amp * np.cos(np.pi * xi) ** 2
    y[s["fe_theta"]] = 1.0 + amp * np.cos(np.pi * xi) ** 2 - 0.5 * amp * xi**2
    y[s["c"]] = 0.6 + 0.4 * xi**2
    model.constrain(y)
    return y


@pytest.mark.parametrize("velocity", ["discrete", "paper"])
def test_velocity_solve_damps_force_residual(velocity):
    """Along the semi-discrete rhs, d/dt (discrete R∇·σ) = −β̃ (R∇·σ): exactly for the
    discrete solve, up to the O(h²) consistency error for the paper's continuum BVP."""
    par = T1.parameters
    model = CompressibleModel(par, 80, SolverOptions(N=80, beta_tilde=4.0))
    model.velocity = velocity
    y = _perturbed_state(model)
    s = model.slices
    dy, _ = model.rhs(y, Free())
    eps = 1e-6
    fp = model.force_residual((y + eps * dy)[s["fe_r"]], (y + eps * dy)[s["fe_theta"]])
    fm = model.force_residual((y - eps * dy)[s["fe_r"]], (y - eps * dy)[s["fe_theta"]])
    f0 = model.force_residual(y[s["fe_r"]], y[s["fe_theta"]])
    lhs = (fp - fm) / (2 * eps)
    err = np.max(np.abs(lhs + 4.0 * f0)) / np.max(np.abs(4.0 * f0))
    if velocity == "discrete":
        assert err < 1e-6
    else:
        assert err < 0.2  # continuum BVP: consistent, not exact on the grid


def test_beta_tilde_default():
    par = T1.parameters
    assert default_beta_tilde(SolverOptions(), par) == pytest.approx(1.0 / 0.05)
    assert default_beta_tilde(SolverOptions(dt=0.01), par) == pytest.approx(100.0)
    stiff = par.replace(K=1e4)
    assert default_beta_tilde(SolverOptions(), stiff) == pytest.approx(0.5 * 0.7 * 1e4)
    assert default_beta_tilde(SolverOptions(beta_tilde=3.0), par) == 3.0


# ------------------------------------------------------------------ convergence
def _order(a, b, c):
    return np.log2(abs(a - b) / abs(b - c))


def test_grid_convergence_order():
    """R(T) on the Table 1 free case, N = 80, 160, 320: observed order ≥ 1.7.

    (On coarser grids, N = 20–80, the nutrient and mechanical discretisation errors have
    opposite signs and nearly cancel — R(T) is already within 2e-5 relative — so the
    three-point order there is not yet asymptotic.)"""
    R = [sp.simulate(T1.parameters, Free(), 75.0, 4.0, output_interval=None,
                     options=SolverOptions(N=N, dt_max=0.01)).R[-1] for N in (80, 160, 320)]
    assert _order(*R) > 1.7, R


@pytest.mark.parametrize("damping", [{}, {"mechanics": "damped", "beta_tilde": 10.0}],
                         ids=["quasistatic", "damped"])
def test_time_step_convergence_order(damping):
    """Fixed steps dt = 0.08, 0.04, 0.02 with the IMEX2 scheme: order ≥ 1.8 (the damped
    scheme with a fixed β̃, so that only dt changes)."""
    R = [sp.simulate(T1.parameters, Gel(0.34), 50.0, 4.0, output_interval=None,
                     options=SolverOptions(N=30, dt=dt, **damping)).R[-1]
         for dt in (0.08, 0.04, 0.02)]
    assert _order(*R) > 1.8, R


# -------------------------------------------------------------------- K -> inf
def _incompressible_reference(load, R0, T, t_eval):
    """Converged incompressible R(t): Richardson extrapolation of N = 200 and 400 (the
    incompressible discretisation is second order; at N = 50 its own error is ~8e-4 on
    the Table 1 free case, larger than the K = 1e4 gap)."""
    R = [sp.simulate(T1.parameters.replace(K=None), load, R0, T, model="incompressible",
                     options=SolverOptions(N=N), t_eval=t_eval).R for N in (200, 400)]
    return R[1] + (R[1] - R[0]) / 3.0


def _gaps(Ks, load, R0, T, N):
    t_eval = np.linspace(0.0, T, 5)
    ref = _incompressible_reference(load, R0, T, t_eval)
    gaps = []
    for K in Ks:
        com = sp.simulate(T1.parameters.replace(K=K), load, R0, T, options=SolverOptions(N=N),
                          t_eval=t_eval)
        assert com.ok
        gaps.append(float(np.max(np.abs(com.R / ref - 1.0))))
    return gaps


def test_large_K_approaches_incompressible_fast():
    gaps = _gaps((10.0, 30.0, 100.0), Free(), 75.0, 6.0, N=40)
    assert gaps[0] > gaps[1] > gaps[2], gaps
    assert gaps[2] < 0.01


@pytest.mark.slow
@pytest.mark.parametrize("case", ["free", "gel"])
def test_large_K_limit_table1(case):
    load, R0, T = (Free(), 75.0, 30.0) if case == "free" else (T1.load("gel-0.7%"), 50.0, 25.0)
    gaps = _gaps((10.0, 100.0, 1000.0, 1e4), load, R0, T, N=50)
    assert gaps[-1] < 0.01, gaps
    assert all(a > b for a, b in zip(gaps, gaps[1:], strict=False)), gaps


# ----------------------------------------------------------------- physics checks
def test_Je_core_above_one_rim_below_one_table1_free():
    """Paper Sec. 5.2.2: J_e is larger in the core than at the rim (here > 1 / < 1)."""
    s = sp.simulate(T1.parameters, T1.load("free"), 75.0, 30.0, output_interval=30.0,
                    options=SolverOptions(N=40, diagnostics=True))
    J = s["J_e"][-1]
    assert s.ok
    assert J[0] > 1.0 and J[-1] < 1.0
    assert s.diagnostics["force_residual"].max() < 1e-3
    assert s.diagnostics["traction_error"].max() < 1e-3


def test_centre_options():
    out = {}
    for centre in ("symmetry", "paper"):
        s = sp.simulate(T1.parameters, Free(), 75.0, 5.0, output_interval=5.0,
                        options=SolverOptions(N=40, centre=centre, mechanics="damped"))
        assert s.ok
        out[centre] = s
    sym, pap = out["symmetry"], out["paper"]
    assert sym["fe_r"][-1, 0] == pytest.approx(sym["fe_theta"][-1, 0], abs=1e-14)
    assert abs(sym["J_e"][-1, 0] - 1.0) > 1e-3  # not fixed by the equations
    assert pap["J_e"][-1, 0] == pytest.approx(1.0, abs=1e-14)


# ------------------------------------------------------------------- pre-load
def test_pressure_preload_at_t0():
    """Constant pressure: uniform elastic compression J = 1 − P/K at t = 0, in equilibrium.
    The damped scheme on its uniform ξ grid: exact to round-off. (The quasi-static default
    is exact on uniform labels and second order on its graded ones:
    test_quasistatic.py::test_uniform_compression_is_exact_on_uniform_labels.)"""
    P = T2.load("5000Pa").P_ext
    par = T2.parameters
    # dt_max = 0.02: the residual of the start-up transient scales with the step (1.6e-3 mu
    # at dt_max = 0.05, 3e-4 at 0.0125); the stated tolerance 1e-3 mu holds for dt <= 0.02
    s = sp.simulate(par, Pressure(P), 100.0, 1.0, output_interval=0.5,
                    options=SolverOptions(N=40, dt_max=0.02, diagnostics=True,
                                          mechanics="damped"))
    J0 = 1.0 - P / par.K
    np.testing.assert_allclose(s["J_e"][0], J0, rtol=1e-13)
    assert s.R[0] == pytest.approx(100.0 * J0 ** (1 / 3), rel=1e-13)
    np.testing.assert_allclose(s["sigma_rr"][0], -P, atol=1e-12)
    assert s.diagnostics["traction_error"][0] < 1e-12
    assert s.diagnostics["force_residual"][0] < 1e-12
    # later: stated tolerance of the damped force balance (time-discretisation error)
    assert s.diagnostics["traction_error"].max() < 1e-3
    assert s.diagnostics["force_residual"].max() < 1e-3


def test_pressure_above_bulk_modulus_refused():
    par = T2.parameters.replace(K=0.5)
    with pytest.raises(ParameterError, match="J_e <= 0"):
        sp.simulate(par, Pressure(0.65), 100.0, 1.0)


def test_release_protocol_relaxes_traction():
    """Gel then free at day 3: the traction jump is relaxed at rate β̃."""
    prot = Protocol(((0.0, Gel(0.34)), (3.0, Free())))
    s = sp.simulate(T1.parameters, prot, 50.0, 5.0, t_eval=[3.5, 4.0],
                    options=SolverOptions(N=30, diagnostics=True))
    assert s.ok
    assert s.diagnostics["traction_error"][-1] < 1e-3


# ------------------------------------------------------------------- bad input
def test_K_required_and_refused():
    with pytest.raises(ParameterError, match="'K'"):
        sp.simulate(T1.parameters.replace(K=None), Free(), 50.0, 1.0, model="compressible")
    with pytest.raises(ParameterError, match="'K'"):
        sp.simulate(T1.parameters, Free(), 50.0, 1.0, model="incompressible")


def test_fixed_step_above_stiffness_bound_refused():
    """A fixed step above the stiffness bound 2/(ηK) stops with a status saying what to do."""
    s = sp.simulate(T1.parameters.replace(K=2000.0), Free(), 75.0, 2.0,
                    options=SolverOptions(N=30, dt=0.02, beta_tilde=10.0, mechanics="damped"))
    assert s.status == "stiffness_violated"
    assert "t = 0 day" in s.message and "use dt <=" in s.message


def test_breakdown_status_when_Je_nonpositive():
    """A velocity solve that drives J_e <= 0 ends with status breakdown, time and advice."""
    model = CompressibleModel(T1.parameters, 30, SolverOptions(N=30))
    y = model.initial_state(75.0, Free())
    y[model.slices["fe_r"]][5] = -0.1
    what, i = model.check(y)
    assert "J_e <= 0" in what and i == 5 and "dt" in what
    # an unstable damping (beta_tilde*dt > 2) is refused up front
    with pytest.raises(ParameterError, match="beta_tilde"):
        sp.simulate(T1.parameters, Pressure(0.65), 75.0, 2.0,
                    options=SolverOptions(N=30, dt=0.02, beta_tilde=2000.0,
                                          mechanics="damped"))


def test_preload_gel_with_offset_reference_radius():
    """A gel whose stress-free radius differs from R0 pre-stresses the tissue at t = 0:
    the uniform equilibrium K(J − 1) = −F_ext(J^{1/3} R0) is solved for J."""
    gel = Gel(0.34, R_ref=60.0)
    model = CompressibleModel(T1.parameters, 30, SolverOptions(N=30))
    y = model.initial_state(50.0, gel)
    R = model.radius(y)
    s_rr, _ = model.stresses(y[model.slices["fe_r"]], y[model.slices["fe_theta"]])
    np.testing.assert_allclose(s_rr, -gel.traction(R), atol=1e-12)
    assert R > 50.0  # the gel pulls (F_ext < 0) and the tissue expands


def test_singular_velocity_solve_reported():
    model = CompressibleModel(T1.parameters, 30, SolverOptions(N=30))
    y = model.initial_state(75.0, Free())
    y[model.slices["fe_r"]][3] = np.nan
    model.rhs(y, Free())
    what, _ = model.check(y)
    assert "velocity system" in what and "beta_tilde" in what
