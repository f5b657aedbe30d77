"""The compiled fast path (backend="numba") agrees with the NumPy reference path.

Both discretise the same equations with the same schemes; they differ only in the order
of floating-point operations (reciprocals instead of divisions, the Thomas algorithm
instead of LAPACK's pivoted banded solve). So R(t), every saved field, the step count and
the status must agree to round-off: relative 1e-10 is some 10^5 ulp of slack over a few
thousand steps, far below any discretisation error (>= 1e-6 on these grids).
"""

from __future__ import annotations

import numpy as np
import pytest
from agreement import assert_agree, simulate_pair

import spheroid as sp
from spheroid.radial.solvers.options import SolverOptions

T1 = sp.parameter_set("table1-incompressible")
T2 = sp.parameter_set("table2-incompressible")
RTOL = 1e-10

CASES = {
    "free": (T1.parameters, sp.Free(), 75.0, 6.0),
    "gel": (T1.parameters, T1.load("gel-0.7%"), 50.0, 6.0),
    "pressure": (T2.parameters, T2.load("5000Pa"), 100.0, 4.0),
    "gel-release": (T1.parameters, sp.Protocol.release(sp.Gel(0.82), 2.5), 50.0, 5.0),
    "beta": (T1.parameters.replace(beta=0.1), sp.Free(), 75.0, 5.0),
    # P_ext > k/2: the compressive pressure beats the chemical drive and the tumour vanishes
    "vanishing": (T1.parameters, sp.Pressure(2.5), 60.0, 40.0),
}


def _pair(case, output_interval=0.5, **opts):
    return simulate_pair(*CASES[case], output_interval=output_interval, **opts)


def _assert_agree(ref, fast):
    assert_agree(ref, fast, RTOL)


@pytest.mark.parametrize("scheme", ["imex2", "euler"])
@pytest.mark.parametrize("case", sorted(CASES))
def test_fast_matches_reference(case, scheme):
    ref, fast = _pair(case, N=40, dt_max=0.02, scheme=scheme)
    if case == "vanishing":
        assert ref.status == "vanished", ref.message
    else:
        assert ref.status == "success", ref.message
    _assert_agree(ref, fast)


def test_fast_matches_reference_fixed_step():
    ref, fast = _pair("gel-release", N=40, dt=0.013)
    assert ref.status == "success"
    _assert_agree(ref, fast)


def test_fast_reports_cfl_violation_like_reference():
    ref, fast = _pair("free", N=200, dt=0.2)
    assert ref.status == "cfl_violated"
    _assert_agree(ref, fast)


def test_fast_reports_max_steps_like_reference():
    ref, fast = _pair("free", N=40, max_steps=37)
    assert ref.status == "max_steps"
    _assert_agree(ref, fast)


def test_fast_reports_breakdown_like_reference():
    # far too large a fixed step with the CFL guard switched off: the stretches blow up
    ref, fast = _pair("pressure", output_interval=2.0, N=20, dt=1.9, cfl_max=2.0)
    assert ref.status == "breakdown", ref.message
    _assert_agree(ref, fast)


def test_fast_trace_buffer_grows():
    """Steps beyond the first trace-buffer estimate (CFL-limited steps) are all kept."""
    par, load, R0, _ = CASES["free"]
    opts = SolverOptions(N=400, dt_max=0.32, cfl=0.05, backend="numba")
    fast = sp.simulate(par, load, R0, 3.0, options=opts, output_interval=3.0)
    ref = sp.simulate(par, load, R0, 3.0, options=opts.replace(backend="numpy"),
                      output_interval=3.0)
    first_capacity = int(1.2 * 3.0 / 0.32) + 2 + 16  # FastIncompressibleModel.integrate
    assert fast.stats["n_steps"] > 4 * first_capacity
    _assert_agree(ref, fast)


def test_compiled_formulas_are_the_constitutive_ones():
    """The kernel's formulas are constitutive.py's and the growth law's, compiled (not
    re-written copies)."""
    import math

    from spheroid.model import constitutive as cm
    from spheroid.model.growth.paper import paper_rates
    from spheroid.model.loads import GEL, SHIPPED_LOADS
    from spheroid.radial.solvers import fast
    from spheroid.radial.solvers.load_kernels import load_traction

    rng = np.random.default_rng(7)
    c, p, fe_r, fe, R = rng.uniform(0.5, 1.5, size=(5, 20))
    tumour = np.array([0.8, 2.5, 0.8, 4225.0, 0.1, math.nan])
    theta = np.empty(0)
    for i in range(20):
        got = fast._rates(c[i], 1.0, 1.0, fe_r[i], fe[i], 0.0, 0.0, p[i], 1.0, 0.5, 1.0,
                          tumour, theta)
        assert got[0] == pytest.approx(
            cm.growth_rate_incompressible(c[i], p[i], fe_r[i], fe[i], 0.8, 2.5), rel=1e-15)
        assert got[1:] == pytest.approx(cm.rearrangement_rates(fe_r[i], fe[i], 0.1),
                                        rel=1e-15)
        # the gel's slot of the compiled loads (the shipped plug-in, loads.GEL)
        assert load_traction(2, np.array([0.32, 80.0]), 100 * R[i], 0.0) == pytest.approx(
            cm.gel_traction(100 * R[i], 0.32, 80.0), rel=1e-15)
    assert fast._rates.py_func.__code__ is paper_rates.__code__
    assert SHIPPED_LOADS[2] is GEL


def test_one_loop_source_for_every_model_and_path():
    """The compiled loops of both models and the reference loop are one function,
    :func:`stepping.advance` (compiled with each model's kernels, or run by Python)."""
    from spheroid.radial.solvers import stepping
    from spheroid.radial.solvers.compressible import CompressibleModel
    from spheroid.radial.solvers.fast import FastIncompressibleModel
    from spheroid.radial.solvers.fast_compressible import FastCompressibleModel
    from spheroid.radial.solvers.incompressible import IncompressibleModel

    T1c = sp.parameter_set("table1-compressible").parameters
    models = [IncompressibleModel(T1.parameters, 16),
              FastIncompressibleModel(T1.parameters, 16),
              CompressibleModel(T1c, 16, sp.SolverOptions(N=16)),
              FastCompressibleModel(T1c, 16, sp.SolverOptions(N=16))]
    loops = [stepping.loop_for(m.loop_kernels()) for m in models]
    assert [m.loop_kernels().compiled for m in models] == [False, True, False, True]
    for fn in loops:
        code = fn.py_func.__code__ if hasattr(fn, "py_func") else fn.__code__
        assert code is stepping.advance.__code__
    assert loops[1] is not loops[3]  # compiled with different kernels


def test_every_status_has_one_label_and_message():
    from spheroid.radial.solution import STATUSES
    from spheroid.radial.solvers.stepping import Status

    internal = (Status.TRACE_FULL, Status.HOST_SWITCH)  # the driver resumes the loop
    public = {s.label for s in Status if s not in internal}
    assert public <= set(STATUSES)


def test_borrowed_array_is_the_same_memory():
    """``_jit.borrowed`` (how the kernels pass ctx's arrays on) returns the same data,
    shape and strides: writes go to the owner, and row views of a borrowed 2-D array work,
    so the kernels compute on the arrays of ctx themselves."""
    import numba

    from spheroid.radial.solvers._jit import borrowed

    @numba.njit
    def fill(a, w):
        b = borrowed(a)
        for i in range(b.size):
            b[i] = 2.0 * b[i] + 1.0
        rows = borrowed(w)
        r = rows[1]
        for i in range(r.size):
            r[i] = b[i]
        return b.shape[0], rows.strides[0]

    a = np.arange(5.0)
    w = np.zeros((3, 5))
    n, stride = fill(a, w)
    assert n == 5 and stride == w.strides[0]
    np.testing.assert_array_equal(a, 2.0 * np.arange(5.0) + 1.0)
    np.testing.assert_array_equal(w[1], a)
    np.testing.assert_array_equal(w[0], 0.0)
