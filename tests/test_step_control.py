"""Step control: a numerical blow-up is never a result.

The time loop bounds the relative change of R and of the elastic stretches in one step
(``SolverOptions.max_step_change``), rejecting and retrying larger automatic steps. A huge
but legitimate load then gives the physically right outcome — the tumour vanishes, at a
time that converges as the steps are refined — and a genuine blow-up ends as a failure;
R is never negative and a successful run's fields are never NaN.
"""

from __future__ import annotations

import numpy as np
import pytest

import spheroid as sp
from spheroid.io.config import PointSpec
from spheroid.radial.runner import run_point

T2 = sp.parameter_set("table2-incompressible")


def _assert_clean(sol):
    """R > 0 everywhere it is reported; the saved fields of an ok run are finite."""
    assert np.all(sol.R > 0) and np.all(np.asarray(sol.trace_R) > 0)
    if sol.ok:
        for name, arr in sol.fields.items():
            assert np.all(np.isfinite(arr)), name


def test_huge_pressure_vanishes_at_a_converged_time():
    """P_ext = 2000 (a pressure typed in Pa instead of units of mu): the tumour is resorbed
    within hours. The loop used to report R = -2e5 um after one step; now the vanishing
    time converges as the per-step change is refined (dt ~ max_step_change here)."""
    t_v = []
    for m in (0.1, 0.05, 0.025, 0.0125):
        sol = sp.simulate(T2.parameters, sp.Pressure(2000.0), 100.0, 5.0,
                          options=sp.SolverOptions(max_step_change=m))
        assert sol.status == "vanished", sol.message
        _assert_clean(sol)
        t_v.append(sol.stats["t_vanished"])
    d = np.abs(np.diff(t_v))
    assert np.all(d[1:] < 0.6 * d[:-1]), t_v  # successive differences shrink
    assert d[-1] < 5e-4 * t_v[-1]
    assert 0.004 < t_v[-1] < 0.007  # hours, not days: -gamma ~ eta P_ext


def test_huge_pressure_on_both_paths_and_through_the_runner():
    ref = sp.simulate(T2.parameters, sp.Pressure(2000.0), 100.0, 5.0,
                      options=sp.SolverOptions(backend="numpy"))
    fast = sp.simulate(T2.parameters, sp.Pressure(2000.0), 100.0, 5.0,
                       options=sp.SolverOptions(backend="numba"))
    for sol in (ref, fast):
        assert sol.status == "vanished" and sol.stats["n_rejected"] > 0
        _assert_clean(sol)
    # accept/reject decisions near the bound can flip on round-off: same time to 1e-4
    assert fast.stats["t_vanished"] == pytest.approx(ref.stats["t_vanished"], rel=1e-4)
    res = run_point(PointSpec(T2.parameters, sp.Pressure(2000.0), 100.0, (0.0, 0.05, 1.0)))
    assert res.status == "vanished"
    np.testing.assert_array_equal(res.R, [100.0, 0.0, 0.0])


def test_genuine_blow_up_is_a_failure():
    """P_ext = 1e6: the nutrient is concentrated faster than it diffuses and the growth
    rate (cubic in c) explodes — no step, however small, follows it: breakdown, with a
    message that says so and points at the units, never a radius <= 0."""
    par = sp.parameter_set("table1-incompressible").parameters
    sol = sp.simulate(par, sp.Pressure(1e6), 75.0, 1.0)
    assert sol.status == "breakdown" and not sol.ok
    assert "no time step" in sol.message and "units of mu" in sol.message
    _assert_clean(sol)


def test_fixed_step_exceeding_the_bound_is_refused():
    sol = sp.simulate(T2.parameters, sp.Pressure(20.0), 100.0, 1.0,
                      options=sp.SolverOptions(dt=0.05))
    assert sol.status == "step_change_violated"
    assert "max_step_change" in sol.message and "dt" in sol.message
    _assert_clean(sol)


def test_step_control_does_not_touch_ordinary_runs():
    sol = sp.simulate(T2.parameters, T2.load("5000Pa"), 100.0, 10.0)
    assert sol.status == "success" and sol.stats["n_rejected"] == 0
    loose = sp.simulate(T2.parameters, T2.load("5000Pa"), 100.0, 10.0,
                        options=sp.SolverOptions(max_step_change=1.0))
    np.testing.assert_array_equal(sol.R, loose.R)


@pytest.mark.parametrize("P", [0.0, 0.5, 5.0, 50.0, 5000.0])
@pytest.mark.parametrize("model", ["incompressible", "compressible"])
def test_no_negative_radius_or_nan_field_at_any_pressure(P, model):
    ps = sp.parameter_set(f"table1-{model}")
    load = sp.Protocol(((0.0, sp.Free()), (0.5, sp.Pressure(P))))  # also after a switch
    with np.errstate(all="ignore"):
        sol = sp.simulate(ps.parameters, load, 75.0, 3.0, output_interval=0.5,
                          options=sp.SolverOptions(N=20))
    assert sol.status in ("success", "vanished", "breakdown", "solve_failed"), sol.message
    _assert_clean(sol)


def test_a_step_bound_below_an_integer_number_of_sub_steps_ends_the_run():
    """A point of the gel fit's prior box where the velocity blows up (max|v| ~ 1e18
    um/day at t = 26.4 day): the CFL bound asks for ~4e19 sub-steps of the output
    interval, more than an int64 holds. The compiled loop turned that count into 1 and
    retried the whole interval for ever; it must end in a breakdown, as the same loop run
    by Python does (run in a subprocess so that a regression fails instead of hanging)."""
    import subprocess
    import sys

    code = (
        "import spheroid as sp\n"
        "p = sp.Parameters(eta=5.745740609602635, k=20.981153932730116, "
        "gamma_c=0.7550418598744795, D=70.98323588265929**2, beta=0.25595070832114775)\n"
        "sol = sp.simulate(p, sp.Gel(c_H=0.03202276237053459), 50.0, 40.0, "
        "options=sp.SolverOptions(N=25, dt_max=0.2))\n"
        "print(sol.status, sol.t[-1])\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=180)
    status, t_last = out.stdout.split()
    assert status == "breakdown", out.stdout + out.stderr
    assert 25.9 < float(t_last) < 26.4  # the last saved day before the failure at 26.36
