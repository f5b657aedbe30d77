"""The linearly implicit ROS2 scheme for stiff compressible tissue (scheme="ros2") of the
paper's damped scheme (mechanics="damped"; the quasi-static default has no stiffness in K:
test_quasistatic.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from spheroid import SolverOptions, simulate
from spheroid.core.errors import ParameterError
from spheroid.model.loads import Free
from spheroid.model.parameters import parameter_set

P4 = dataclasses.replace(parameter_set("table1-compressible").parameters, K=1e4)


def _explicit_reference(N, t_end):
    """Today's small-step run: the explicit IMEX scheme at its stiffness-limited step."""
    return simulate(P4, Free(), 75.0, t_end, options=SolverOptions(N=N, mechanics="damped"),
                    output_interval=0.5)


def _ros2(N, t_end, dt_max):
    return simulate(P4, Free(), 75.0, t_end,
                    options=SolverOptions(N=N, dt_max=dt_max, scheme="ros2", mechanics="damped"),
                    output_interval=0.5)


@pytest.mark.slow
def test_K_1e4_runs_at_the_default_dt_max_with_small_step_accuracy():
    ref = _explicit_reference(20, 0.5)
    sol = _ros2(20, 0.5, 0.05)
    assert sol.ok and ref.ok
    assert sol.stats["n_steps"] == 10  # the step is dt_max, not ~1/(eta K)
    assert ref.stats["n_steps"] > 100 * sol.stats["n_steps"]
    assert np.max(np.abs(sol.R / ref.R - 1.0)) < 3e-4


def test_ros2_observed_order_in_dt_at_K_1e4():
    ref = _explicit_reference(20, 2.0)
    err = []
    for dt in (0.1, 0.05, 0.025):
        sol = _ros2(20, 2.0, dt)
        assert sol.ok, sol.message
        err.append(np.max(np.abs(sol.R / ref.R - 1.0)))
    order = np.log2(np.array(err[:-1]) / np.array(err[1:]))
    assert np.all(order > 1.7), (err, order)


def test_ros2_is_refused_for_the_incompressible_model():
    P = parameter_set("table1-incompressible").parameters
    with pytest.raises(ParameterError, match="ros2"):
        simulate(P, Free(), 75.0, 1.0, options=SolverOptions(scheme="ros2"))


def test_ros2_compiled_agrees_with_the_reference():
    """The compiled ROS2 step (own LU) against the NumPy one (LAPACK), with the error
    control and a gel release (so steps are rejected, retried and land on a switch).
    Bound 1e-8: the forward-difference Jacobian turns the round-off difference of the
    two right-hand sides (~1e-15) into ~1e-8 relative differences of W."""
    from spheroid.model.loads import Gel, Protocol

    load = Protocol.release(Gel(0.87), 0.3)
    runs = [simulate(P4, load, 75.0, 0.6, options=SolverOptions(
        N=12, scheme="ros2", dt_max=0.5, rtol=1e-3, backend=b, mechanics="damped"))
        for b in ("numpy", "numba")]
    a, b = runs
    assert (a.stats["backend"], b.stats["backend"]) == ("numpy", "numba")
    assert a.ok and b.ok
    assert a.stats["n_steps"] == b.stats["n_steps"]
    assert a.stats["n_rejected"] == b.stats["n_rejected"]
    np.testing.assert_allclose(a.trace_R, b.trace_R, rtol=1e-8)


def test_ros2_error_control_at_K_1e4():
    """With rtol the ROS2 steps follow the accuracy: the error against today's
    small-step explicit run falls with rtol (about linearly), with far fewer steps than
    at dt_max = 0.05."""
    ref = _explicit_reference(20, 2.0)
    err, steps = [], []
    for rt in (1e-2, 1e-3, 1e-4):
        sol = simulate(P4, Free(), 75.0, 2.0, output_interval=0.5, options=SolverOptions(
            N=20, dt_max=0.5, scheme="ros2", rtol=rt, mechanics="damped"))
        assert sol.ok, sol.message
        err.append(np.max(np.abs(sol.R / ref.R - 1.0)))
        steps.append(sol.stats["n_steps"])
    order = np.polyfit(np.log([1e-2, 1e-3, 1e-4]), np.log(err), 1)[0]
    assert order > 0.7, (err, order)
    assert err[-1] < 1e-4
    assert steps[0] < steps[1] < steps[2] < 2.0 / 1.4e-4 / 50
