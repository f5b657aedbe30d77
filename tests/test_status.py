"""The one status vocabulary: every documented status can occur, each failure has its
own, and the solver, the runner, the sweep store and the command line share it."""

from __future__ import annotations

import numpy as np
import pytest

import spheroid as sp
from spheroid.core.status import OK_STATUSES, RunStatus, status_info
from spheroid.io.config import PointSpec
from spheroid.radial.runner import POINT_STATUSES, run_point
from spheroid.radial.solution import STATUSES
from spheroid.sweeps import OK_STATUSES as STORE_OK
from spheroid.sweeps import PENDING

T1I = sp.parameter_set("table1-incompressible").parameters
T2I = sp.parameter_set("table2-incompressible").parameters
T1C = sp.parameter_set("table1-compressible").parameters


def _success():
    return sp.simulate(T1I, sp.Free(), 75.0, 1.0).status


def _vanished():
    return sp.simulate(T2I, sp.Pressure(2000.0), 100.0, 1.0).status


def _breakdown():
    # the growth rate (cubic in c) explodes under a huge pressure: no step follows it
    return sp.simulate(T1I, sp.Pressure(1e6), 75.0, 1.0).status


def _solve_failed():
    # a pressure far above K switched on: the force balance has no elastic equilibrium
    load = sp.Protocol(((0.0, sp.Free()), (1.0, sp.Pressure(15.0))))
    with np.errstate(all="ignore"):
        return sp.simulate(T1C, load, 75.0, 4.0, model="compressible",
                           options=sp.SolverOptions(N=20)).status


def _cfl_violated():
    return sp.simulate(T1I.replace(beta=0.5), sp.Free(), 75.0, 30.0,
                       options=sp.SolverOptions(N=200, dt=2.0, max_step_change=1.0)).status


def _stiffness_violated():
    return sp.simulate(T1C.replace(K=2000.0), sp.Free(), 75.0, 2.0, model="compressible",
                       options=sp.SolverOptions(N=30, dt=0.02, beta_tilde=10.0,
                                                mechanics="damped")).status


def _step_change_violated():
    return sp.simulate(T2I, sp.Pressure(20.0), 100.0, 1.0,
                       options=sp.SolverOptions(dt=0.05)).status


def _max_steps():
    return sp.simulate(T1I, sp.Free(), 75.0, 5.0,
                       options=sp.SolverOptions(N=40, max_steps=37)).status


def _invalid():
    return run_point(PointSpec(T1I, sp.Free(), -1.0, (0.0, 1.0))).status


def _error(monkeypatch):
    import importlib

    def boom(*args, **kwargs):
        raise RuntimeError("an unexpected failure")

    # both ways a point is run: the process's batch context and simulate() itself
    batch = importlib.import_module("spheroid.radial.solvers.batch")
    monkeypatch.setattr(batch, "context_for", boom)
    monkeypatch.setattr(importlib.import_module("spheroid.radial.simulate"), "simulate", boom)
    return run_point(PointSpec(T1I, sp.Free(), 75.0, (0.0, 1.0))).status


PRODUCERS = {
    RunStatus.SUCCESS: _success, RunStatus.VANISHED: _vanished,
    RunStatus.BREAKDOWN: _breakdown, RunStatus.SOLVE_FAILED: _solve_failed,
    RunStatus.CFL_VIOLATED: _cfl_violated, RunStatus.STIFFNESS_VIOLATED: _stiffness_violated,
    RunStatus.STEP_CHANGE_VIOLATED: _step_change_violated, RunStatus.MAX_STEPS: _max_steps,
    RunStatus.INVALID: _invalid,
}


@pytest.mark.parametrize("status", list(PRODUCERS), ids=lambda s: s.value)
def test_every_solver_and_runner_status_occurs(status):
    with np.errstate(all="ignore"):
        assert PRODUCERS[status]() == status.value


def test_error_status_occurs(monkeypatch):
    assert _error(monkeypatch) == RunStatus.ERROR.value


def test_pending_status_occurs_in_a_sweep_store(tmp_path):
    from sweep_doubles import SyntheticTask

    from spheroid.sweeps import grid, run_sweep

    store = tmp_path / "s.zarr"
    run_sweep(SyntheticTask(), grid({"x": np.arange(4.0)}), store, executor="serial",
              progress=False, stop_after=2)
    import xarray as xr

    assert PENDING == RunStatus.PENDING.value
    assert (xr.open_zarr(store).status.values == PENDING).sum() == 2


def test_every_status_is_covered_and_described():
    # crashed: produced by the sweep executors when a worker dies (tests/test_sweeps.py)
    covered = set(PRODUCERS) | {RunStatus.ERROR, RunStatus.PENDING, RunStatus.CRASHED}
    assert covered == set(RunStatus)
    for s in RunStatus:
        assert s.meaning
        assert bool(s.fix) == (not s.ok), s  # a failure says what to change
    assert OK_STATUSES == STORE_OK == {"success", "vanished"}
    assert set(STATUSES) | {"invalid", "error", "crashed", "pending"} == {
        s.value for s in RunStatus}
    assert set(POINT_STATUSES) == {s.value for s in RunStatus} - {"pending", "crashed"}
    from spheroid.sweeps.executors import _crashed

    assert _crashed(2, "killed")["status"] == RunStatus.CRASHED  # the executors' record



def test_status_is_a_plain_string_and_unknown_names_are_refused():
    assert RunStatus("success") == "success" and RunStatus.SUCCESS.ok
    assert not status_info("breakdown").ok
    with pytest.raises(sp.ParameterError, match="unknown status 'fine'.*success"):
        status_info("fine")
