"""The linearly implicit ROS2 scheme for stiff compressible tissue (scheme="ros2")."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from spheroid import SolverOptions, simulate
from spheroid.errors import ParameterError
from spheroid.parameters import parameter_set
from spheroid.scenarios import Free

P4 = dataclasses.replace(parameter_set("table1-compressible").parameters, K=1e4)


def _explicit_reference(N, t_end):
    """Today's small-step run: the explicit IMEX scheme at its stiffness-limited step."""
    return simulate(P4, Free(), 75.0, t_end, options=SolverOptions(N=N),
                    output_interval=0.5)


def _ros2(N, t_end, dt_max):
    return simulate(P4, Free(), 75.0, t_end,
                    options=SolverOptions(N=N, dt_max=dt_max, scheme="ros2"),
                    output_interval=0.5)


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


def test_ros2_same_on_both_backends():
    a = simulate(P4, Free(), 75.0, 0.2, options=SolverOptions(N=12, scheme="ros2",
                                                             backend="numpy"))
    b = simulate(P4, Free(), 75.0, 0.2, options=SolverOptions(N=12, scheme="ros2",
                                                             backend="auto"))
    assert b.stats["backend"] == "numpy"  # the compiled backend runs the reference loop
    assert np.max(np.abs(a.R / b.R - 1.0)) < 1e-10  # (its velocity solve is compiled)
