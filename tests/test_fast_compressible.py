"""The compiled compressible fast path (backend="numba") agrees with the NumPy reference.

Both discretise the same equations with the same schemes (discrete velocity solve,
ARS(2,2,2) or Euler); they differ only in the order of floating-point operations (the
compiled banded LU and Thomas solves instead of LAPACK's). So R(t), every saved field,
the step count, the status and its message must agree to round-off: relative 1e-9 is far
below any discretisation error (>= 1e-6 on these grids) and far above round-off.
"""

from __future__ import annotations

import numpy as np
import pytest
from agreement import assert_agree, simulate_pair

import spheroid as sp
from spheroid.radial.simulate import make_model
from spheroid.radial.solvers.compressible import CompressibleModel
from spheroid.radial.solvers.fast_compressible import FastCompressibleModel
from spheroid.radial.solvers.options import SolverOptions
from spheroid.radial.solvers.quasistatic import QuasiStaticCompressibleModel

T1 = sp.parameter_set("table1-compressible")
T2 = sp.parameter_set("table2-compressible")
RTOL = 1e-9

CASES = {
    "t1-free": (T1.parameters, sp.Free(), 75.0, 3.0),
    "t1-gel0.7": (T1.parameters, T1.load("gel-0.7%"), 50.0, 3.0),
    # P_ext = 0.65 at t = 0: the elastic pre-load of the initial state
    "t2-5000Pa": (T2.parameters, T2.load("5000Pa"), 100.0, 2.0),
    "gel-release": (T1.parameters, sp.Protocol.release(sp.Gel(0.34), 1.5), 50.0, 3.0),
}


_pair = simulate_pair


def _assert_agree(ref, fast):
    assert_agree(ref, fast, RTOL)


@pytest.mark.parametrize("centre", ["symmetry", "paper"])
@pytest.mark.parametrize("scheme", ["imex2", "euler"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_fast_compressible_matches_reference(case, scheme, centre):
    ref, fast = _pair(*CASES[case], N=30, scheme=scheme, centre=centre)
    assert ref.status == "success", ref.message
    _assert_agree(ref, fast)
    # the run really moved: the comparison is not of two initial states
    assert abs(ref.R[-1] - ref.R[0]) > 1.0


def test_fast_compressible_fixed_step_matches_reference():
    ref, fast = _pair(*CASES["gel-release"], N=30, dt=0.013)
    assert ref.status == "success", ref.message
    _assert_agree(ref, fast)


def test_fast_compressible_stiff_fixed_step_refused_like_reference():
    ref, fast = _pair(T2.parameters, T2.load("5000Pa"), 100.0, 2.0, N=20, dt=0.06)
    assert ref.status == "stiffness_violated" and "stiff explicit terms" in ref.message
    _assert_agree(ref, fast)


@pytest.mark.parametrize("P, scheme", [(15.0, "imex2"), (30.0, "euler")])
def test_pressure_above_K_collapses_the_tissue_on_both_paths(P, scheme):
    """A pressure above K switched on at t = 1 crushes the tissue. With the instantaneous
    elastic response (default) there is no elastic equilibrium of the new load: both paths
    refuse it at the switch. With the damped response the tissue is driven towards J_e = 0
    and the growth rate (its -W/J_e term) to -inf: the step control follows the collapse
    (instead of stepping R through zero, as the loop did before it) and both paths report
    it as vanished at the same time, with R > 0 and finite fields in every output. (Near
    J_e = 0 round-off is amplified, so the paths agree to 1e-3 there, not to 1e-9.)"""
    load = sp.Protocol(((0.0, sp.Free()), (1.0, sp.Pressure(P))))
    with np.errstate(all="ignore"):
        ref, fast = _pair(T1.parameters, load, 75.0, 4.0, output_interval=1.0, N=20,
                          scheme=scheme)
    assert ref.status == fast.status == "solve_failed"
    assert "no elastic equilibrium" in ref.message and fast.message == ref.message
    with np.errstate(all="ignore"):
        ref, fast = _pair(T1.parameters, load, 75.0, 4.0, output_interval=1.0, N=20,
                          scheme=scheme, switch_response="damped")
    for sol in (ref, fast):
        assert sol.status == "vanished", sol.message
        assert 1.0 < sol.stats["t_vanished"] < 1.1
        assert np.all(sol.R > 0) and np.all(sol.trace_R > 0)
        assert all(np.all(np.isfinite(f)) for f in sol.fields.values())
    assert fast.stats["t_vanished"] == pytest.approx(ref.stats["t_vanished"], rel=1e-3)
    np.testing.assert_allclose(fast.R[:-1], ref.R[:-1], rtol=1e-9)


def test_fast_compressible_max_steps_like_reference():
    ref, fast = _pair(*CASES["t1-free"], N=30, max_steps=23)
    assert ref.status == "max_steps"
    _assert_agree(ref, fast)


def test_paper_velocity_falls_back_to_reference():
    """``velocity="paper"`` has no compiled loop: asking for the compiled path must run
    the reference loop (and say so in ``stats["backend"]``), and what it runs must be the
    paper's continuum velocity solve — close to, but not the same as, the discrete one."""
    par, load, R0, t_end = CASES["t1-gel0.7"]
    ref, fast = _pair(par, load, R0, t_end, N=30, velocity="paper")
    assert ref.status == "success"
    assert fast.stats["backend"] == "numpy"  # the fallback happened and is reported
    _assert_agree(ref, fast)
    discrete = sp.simulate(par, load, R0, t_end, output_interval=0.5,
                           options=SolverOptions(N=30, backend="numba", mechanics="damped"))
    assert discrete.stats["backend"] == "numba"
    rel = np.max(np.abs(fast.R / discrete.R - 1.0))
    assert 1e-9 < rel < 1e-2, rel  # another velocity solve, same equations


def test_backend_routing():
    """The default compressible model is the quasi-static one (compiled only); the
    paper's damped scheme has the compiled and the NumPy path."""
    par = T1.parameters
    assert type(make_model("compressible", par, SolverOptions())) \
        is QuasiStaticCompressibleModel
    damped = SolverOptions(mechanics="damped")
    assert type(make_model("compressible", par, damped.replace(backend="numba"))) \
        is FastCompressibleModel
    assert type(make_model("compressible", par, damped)) is FastCompressibleModel
    assert type(make_model("compressible", par, damped.replace(backend="numpy"))) \
        is CompressibleModel


def test_compiled_formulas_are_the_constitutive_ones():
    """The kernel's formulas are constitutive.py's and the generated module's, compiled."""
    from spheroid.model import constitutive as cm
    from spheroid.radial.solvers import _compressible_coefficients as cc
    from spheroid.radial.solvers import fast_compressible as fc

    rng = np.random.default_rng(3)
    fr, ft, c = rng.uniform(0.7, 1.3, size=(3, 10))
    for i in range(10):
        assert fc._sigma_rr(fr[i], ft[i], 10.0) == pytest.approx(
            cm.sigma_rr_compressible(fr[i], ft[i], 10.0), rel=1e-14)
        tumour = np.array([0.7, 2.5, 1.3, 8100.0, 0.0, 10.0])
        gamma = fc._rates(c[i], 1.0, 1.0, fr[i], ft[i], 0.0, 0.0, 0.0, 1.0, 0.5, 1.0,
                          tumour, np.empty(0))[0]
        assert gamma == pytest.approx(
            cm.growth_rate_compressible(c[i], fr[i], ft[i], 0.7, 2.5, 10.0), rel=1e-13)
        np.testing.assert_allclose(fc._stress_gradients(fr[i], ft[i], 10.0),
                                   cc.stress_gradients(fr[i], ft[i], 10.0), rtol=1e-13)
    assert fc._stress_gradients.py_func.__code__ is cc.stress_gradients.__code__
    from spheroid.model.growth.paper import paper_rates

    assert fc._rates.py_func.__code__ is paper_rates.__code__


def test_band_solver_pivots():
    """The compiled pentadiagonal LU with partial pivoting solves a system whose leading
    pivot is zero (no pivoting would divide by 0) to round-off."""
    from spheroid.radial.solvers.fast_compressible import _band_solve2

    rng = np.random.default_rng(11)
    N = 12
    A = np.zeros((N, N))
    for d in range(-2, 3):
        A += np.diag(rng.uniform(-1.0, 1.0, N - abs(d)), d)
    A[0, 0] = 0.0
    X = rng.normal(size=(N, 2))
    b = A @ X
    ab = np.zeros((7, N))
    for i in range(N):
        for j in range(max(0, i - 2), min(N, i + 3)):
            ab[4 + i - j, j] = A[i, j]
    assert _band_solve2(ab, b, N)
    np.testing.assert_allclose(b, X, rtol=1e-9, atol=1e-9)
