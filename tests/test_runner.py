"""The per-point runner: one convention for vanished and failed runs, used by studies,
sweeps and fits."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import spheroid as sp
from spheroid.io.config import PointSpec
from spheroid.model.growth import GrowthLaw
from spheroid.radial.runner import run_point, varying_names

T1 = sp.parameter_set("table1-incompressible")
OPTS = sp.SolverOptions(N=20)


def test_success_samples_the_requested_times():
    times = (0.0, 0.5, 1.0, 2.5)
    res = run_point(PointSpec(T1.parameters, sp.Free(), 75.0, times, options=OPTS,
                              profile_times=(1.0,), fields=("c", "sigma_rr")))
    assert res.ok and res.status == "success"
    sol = sp.simulate(T1.parameters, sp.Free(), 75.0, 2.5, options=OPTS, t_eval=times)
    np.testing.assert_allclose(res.R, sol.R, rtol=1e-13)
    np.testing.assert_array_equal(res.t, times)
    np.testing.assert_allclose(res.profiles["c"][0], sol.fields["c"][2], rtol=1e-13)
    assert res.profiles["sigma_rr"].shape == (1, 21)
    assert res.n_steps == sol.stats["n_steps"] and res.t_final == 2.5


def test_vanished_gives_zero_after_the_vanishing_time():
    # P_ext > k/2: the tumour shrinks to zero (a legitimate outcome)
    times = tuple(float(t) for t in range(0, 41, 2))
    res = run_point(PointSpec(T1.parameters, sp.Pressure(2.0), 75.0, times, options=OPTS,
                              profile_times=(0.0, 40.0), fields=("c",)))
    assert res.status == "vanished" and res.ok, res.message
    after = res.t > res.t_final
    assert after.any() and (~after).any()
    assert np.all(res.R[after] == 0.0)
    assert np.all(res.R[~after] > 0.0)
    assert np.all(np.isnan(res.profiles["c"][1])) and np.all(np.isfinite(res.profiles["c"][0]))
    assert res.radius_at([res.t_final + 1.0])[0] == 0.0


def test_failure_gives_nan_after_the_failure_time():
    res = run_point(PointSpec(T1.parameters, sp.Free(), 75.0, (0.0, 1.0, 2.0, 3.0),
                              options=sp.SolverOptions(N=20, max_steps=30)))
    assert res.status == "max_steps" and not res.ok
    assert np.isfinite(res.R[0]) and np.all(np.isnan(res.R[res.t > res.t_final]))
    assert np.isnan(res.radius_at([3.0])[0])


@pytest.mark.parametrize("change, status", [
    (dict(R0=-1.0), "invalid"),
    (dict(times=(0.0,)), "invalid"),
    (dict(times=(0.0, math.nan)), "invalid"),
    (dict(model="nope"), "invalid"),
    (dict(growth="no-such-law"), "invalid"),
    (dict(load="not a load"), "invalid"),
    (dict(growth=GrowthLaw(name="t-raises", rates=lambda *a: 1 / 0, uses=()),
          options=sp.SolverOptions(N=20, backend="numpy")), "error"),
])
def test_bad_input_is_a_status_never_an_exception(change, status):
    spec = dataclasses.replace(PointSpec(T1.parameters, sp.Free(), 75.0, (0.0, 1.0),
                                         options=OPTS), **change)
    res = run_point(spec)
    assert res.status == status, res.message
    assert not res.ok and np.all(np.isnan(res.R)) and res.message


def test_consumers_share_the_convention():
    """Study and sweep points store 0 after vanishing; a fit point that vanishes is
    infinitely bad (objective = inf)."""
    from spheroid.analysis.studies import _run_point
    from spheroid.calibration.problem import FitProblem, LoadSpec, Target, evaluate_point
    from spheroid.io.config import RunConfig
    from spheroid.io.data.curves import Curve
    from spheroid.sweeps.tasks import SimulationTask

    times = tuple(float(t) for t in range(0, 41, 4))
    spec = RunConfig("incompressible", T1.parameters, 75.0, sp.Pressure(2.0), 40.0, 4.0,
                     OPTS, times=times)
    study = _run_point(spec)
    assert study["status"] == "vanished" and study["R"][-1] == 0.0
    task = SimulationTask(model="incompressible", parameters=T1.parameters, R0=75.0,
                          load=sp.Pressure(2.0), t_end=40.0, output_interval=4.0,
                          options=OPTS)
    sweep = task({})
    assert sweep["status"] == "vanished" and sweep["R"][-1] == 0.0
    np.testing.assert_allclose(sweep["R"], study["R"], rtol=1e-13)
    assert 0 < sweep["R_final"] < 0.1 and sweep["t_final"] < 40.0
    curve = Curve(name="c", condition="test", t=np.array(times), R=np.full(len(times), 75.0))
    problem = FitProblem(model="incompressible",
                         targets=(Target(curve, LoadSpec("pressure", {"P_ext": "P"})),),
                         free=(), fixed={"eta": 0.8, "k": 2.5, "gamma_c": 0.8, "L": 65.0,
                                         "P": 2.0}, options=OPTS)
    fit = evaluate_point(problem, [])
    assert fit["status"] == "vanished" and fit["objective"] == math.inf


def test_what_can_vary_is_derived_from_the_definitions():
    from dataclasses import fields

    from spheroid.analysis.studies import STUDY_PARAMETERS
    from spheroid.calibration.problem import TUMOUR_PARAMETERS
    from spheroid.sweeps.tasks import LOAD_NAMES, PARAMETER_NAMES

    names = varying_names()
    assert set(names["parameters"]) == {f.name for f in fields(sp.Parameters)} | {"L"}
    assert set(names["load"]) == {"c_H", "R_ref", "P_ext", "release_time"}
    assert PARAMETER_NAMES == TUMOUR_PARAMETERS == STUDY_PARAMETERS == names["parameters"]
    assert LOAD_NAMES == names["load"]
    assert names["growth"] == ()
