"""Shared checks that the compiled fast path agrees with the NumPy reference path."""

from __future__ import annotations

import numpy as np

import spheroid as sp
from spheroid.radial.solvers.options import SolverOptions


def simulate_pair(par, load, R0, t_end, output_interval=0.5, **opts):
    """The same run on the reference (``backend="numpy"``) and compiled paths.

    The reference backend is named explicitly: the default ``"auto"`` is the compiled
    path, so leaving it unset would compare the fast path with itself. The compressible
    runs use the paper's damped scheme (``mechanics="damped"``) unless told otherwise:
    it is the one with both a compiled and a NumPy path.
    """
    kw = dict(output_interval=output_interval)
    # the compressible model's readable reference path is the damped scheme's (the
    # quasi-static default is compiled only); the incompressible model ignores this
    opts.setdefault("mechanics", "damped")
    ref = sp.simulate(par, load, R0, t_end, options=SolverOptions(backend="numpy", **opts),
                      **kw)
    fast = sp.simulate(par, load, R0, t_end, options=SolverOptions(backend="numba", **opts),
                       **kw)
    assert ref.stats["backend"] == "numpy"
    if opts.get("velocity", "discrete") == "discrete":  # "paper" falls back to the reference
        assert fast.stats["backend"] == "numba"
    return ref, fast


def assert_agree(ref, fast, rtol):
    """Status, message, step count, R(t), the per-step trace and every saved field."""
    assert fast.status == ref.status
    assert fast.message == ref.message
    assert fast.stats["n_steps"] == ref.stats["n_steps"]
    np.testing.assert_array_equal(fast.t, ref.t)
    np.testing.assert_allclose(fast.R, ref.R, rtol=rtol, atol=0)
    np.testing.assert_allclose(fast.trace_t, ref.trace_t, rtol=rtol, atol=1e-14)
    np.testing.assert_allclose(fast.trace_R, ref.trace_R, rtol=rtol, atol=0)
    assert set(fast.fields) == set(ref.fields)
    for name, arr in ref.fields.items():
        scale = max(1.0, float(np.nanmax(np.abs(arr)))) if arr.size else 1.0
        np.testing.assert_allclose(fast.fields[name], arr, rtol=0, atol=rtol * scale,
                                   err_msg=name)
