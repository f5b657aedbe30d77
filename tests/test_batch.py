"""The solvers' batch entry: many parameter sets of one model structure on one context.

A parameter set gives the same bits alone (``spheroid.simulate``), as the first row of a
batch and after other rows (the reused model object and kernels carry nothing over), and
a refused row fails alone.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import spheroid as sp
from spheroid.io.config import PointSpec
from spheroid.radial.runner import run_point
from spheroid.radial.simulate import make_model
from spheroid.radial.solvers.batch import BatchContext, BatchPoint, context_for, simulate_batch

T1 = sp.parameter_set("table1-incompressible").parameters
OPTS = sp.SolverOptions(N=20)
TIMES = np.arange(0.0, 41.0, 4.0)


def _rows():
    return [BatchPoint(T1, sp.Gel(0.3), 50.0),
            BatchPoint(T1.replace(k=3.0, eta=0.8), sp.Free(), 75.0, t_end=6.0),
            BatchPoint(T1, sp.Pressure(2.0), 75.0),  # vanishes
            BatchPoint(T1.replace(gamma_c=0.5), sp.Gel(1.5, 40.0), 40.0)]


def _alone(p: BatchPoint, grid=TIMES):
    t_end = grid[-1] if p.t_end is None else p.t_end
    times = grid[grid <= t_end]
    return sp.simulate(p.parameters, p.load, p.R0, float(times[-1]), options=OPTS,
                       t_eval=times, output_interval=None)


def test_rows_are_bitwise_the_lone_simulation_in_any_order():
    rows = _rows()
    ctx = BatchContext("incompressible", OPTS, TIMES, fields=("c",))
    for order in (range(len(rows)), reversed(range(len(rows)))):
        order = list(order)
        out = simulate_batch(ctx, [rows[k] for k in order])
        for j, k in enumerate(order):
            sol = _alone(rows[k])
            n = sol.t.size if sol.status == "success" else int((TIMES <= sol.t[-1]).sum())
            assert out.status[j] == sol.status and out.message[j] == sol.message
            np.testing.assert_array_equal(out.R[j, :n], sol.R[:n])
            np.testing.assert_array_equal(out.fields["c"][j, :n], sol.fields["c"][:n])
            assert out.n_steps[j] == sol.stats["n_steps"]
            assert out.R_last[j] == sol.trace_R[-1]
    # the row with its own end time: NaN after it; the vanishing row: 0 after vanishing
    j = order.index(1)
    assert np.all(np.isnan(out.R[j, TIMES > 6.0]))
    j = order.index(2)
    assert out.status[j] == "vanished" and out.R[j, -1] == 0.0


def test_a_refused_row_fails_alone_and_its_neighbours_keep_their_bits():
    rows = _rows()
    bad = dataclasses.replace(rows[0], R0=-1.0)
    ctx = BatchContext("incompressible", OPTS, TIMES)
    out = simulate_batch(ctx, [rows[0], bad, rows[3]])
    assert out.status == ["success", "invalid", "success"]
    assert "R0" in out.message[1] and np.all(np.isnan(out.R[1]))
    np.testing.assert_array_equal(out.R[2], _alone(rows[3]).R)


def test_the_swapped_model_is_the_fresh_model_of_its_parameters():
    """The context sets only (p, tumour, theta) on its model object per row: any other
    parameter-dependent state of the model would show here."""
    ctx = BatchContext("incompressible", OPTS, TIMES)
    theta = ctx.law.theta()
    ctx._model_for(T1, theta)  # the template
    other = T1.replace(k=2.5, eta=0.3, gamma_c=0.7, D=2.0e4, beta=0.2)
    swapped = ctx._model_for(other, theta)
    fresh = make_model("incompressible", other, OPTS)
    assert type(swapped) is type(fresh)
    assert vars(swapped).keys() - {"loop_kernels"} == vars(fresh).keys()
    for name, value in vars(fresh).items():
        _assert_same(getattr(swapped, name), value, name)
    assert swapped.loop_kernels() is fresh.loop_kernels()


def _assert_same(a, b, name):
    if isinstance(b, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=name)
    elif hasattr(b, "__dict__") and not isinstance(b, type) and type(b).__module__ \
            .startswith("spheroid.radial.solvers"):
        for k, v in vars(b).items():
            _assert_same(getattr(a, k), v, f"{name}.{k}")
    else:
        assert a == b, name


T2 = sp.parameter_set("table1-compressible").parameters
CTIMES = TIMES[:4]


def _compressible_rows():
    return [BatchPoint(T2, sp.Gel(0.3), 50.0),
            BatchPoint(T2.replace(k=3.0, K=5.0, eta=0.8), sp.Free(), 75.0, t_end=4.0),
            BatchPoint(T2.replace(gamma_c=0.5), sp.Pressure(0.4), 40.0),
            # a release at day 6: a load switch in the run
            BatchPoint(T2.replace(K=20.0), sp.Protocol([(0.0, sp.Gel(1.5, 40.0)),
                                                        (6.0, sp.Free())]), 40.0)]


def _compressible_alone(p: BatchPoint):
    return _alone(p, CTIMES)


def test_compressible_rows_are_bitwise_the_lone_simulation_on_one_model_object():
    """The quasi-static compressible model is built once per context and takes each row's
    parameters; a row gives simulate()'s bits in any order, and a refused row (no K)
    fails alone."""
    rows = _compressible_rows()
    ctx = BatchContext("compressible", OPTS, CTIMES, fields=("c", "J_e"))
    no_K = dataclasses.replace(rows[0], parameters=T1)
    for order in ([0, 1, 2, 3], [3, 2, 1, 0]):
        out = simulate_batch(ctx, [rows[k] for k in order] + [no_K])
        for j, k in enumerate(order):
            sol = _compressible_alone(rows[k])
            # the saved row of each output time (a switch time is saved twice: T+)
            times = CTIMES[CTIMES <= (rows[k].t_end or CTIMES[-1])]
            i = np.searchsorted(sol.t, times, side="right") - 1
            n = times.size
            assert np.array_equal(sol.t[i], times)
            assert out.status[j] == sol.status and out.message[j] == sol.message
            np.testing.assert_array_equal(out.R[j, :n], sol.R[i])
            for f in ("c", "J_e"):
                np.testing.assert_array_equal(out.fields[f][j, :n], sol.fields[f][i])
            assert out.n_steps[j] == sol.stats["n_steps"]
            assert out.R_last[j] == sol.trace_R[-1]
        assert out.status[-1] == "invalid" and "'K'" in out.message[-1]
    assert ctx._template is not None  # one model object served every row
    # the Solution on the context is the lone one, switch records included
    got, ref = ctx.solution(rows[3]), _compressible_alone(rows[3])
    np.testing.assert_array_equal(got.trace_R, ref.trace_R)
    assert got.stats["switches"] == ref.stats["switches"]


def test_the_compressible_model_with_other_parameters_is_the_fresh_model():
    """with_parameters sets everything __init__ derives from the parameters: any other
    parameter-dependent state of the model would show here."""
    ctx = BatchContext("compressible", OPTS, CTIMES)
    theta = ctx.law.theta()
    first = ctx._model_for(T2, theta)
    first.initial_state(50.0, sp.Gel(0.3, 50.0))  # run state that must not carry over
    other = T2.replace(k=2.5, K=4.0, eta=0.3, gamma_c=0.7, D=2.0e4)
    swapped = ctx._model_for(other, theta)
    fresh = make_model("compressible", other, OPTS)
    assert swapped is not first and type(swapped) is type(fresh)
    assert vars(swapped).keys() == vars(fresh).keys()
    for name, value in vars(fresh).items():
        _assert_same(getattr(swapped, name), value, name)
    assert swapped.X is first.X  # the grid is shared, not rebuilt


def test_compressible_rows_and_the_runner_reach_the_same_entry():
    t2 = T2
    ctx = BatchContext("compressible", OPTS, TIMES[:3])
    out = simulate_batch(ctx, [BatchPoint(t2, sp.Gel(0.3), 50.0)])
    sol = sp.simulate(t2, sp.Gel(0.3), 50.0, float(TIMES[2]), options=OPTS,
                      t_eval=TIMES[:3], output_interval=None)
    np.testing.assert_array_equal(out.R[0], sol.R)
    # run_point goes through the process's context of its structure
    res = run_point(PointSpec(T1, sp.Gel(0.3), 50.0, tuple(TIMES), options=OPTS))
    assert context_for("incompressible", OPTS, TIMES)._template is not None
    np.testing.assert_array_equal(res.R, _alone(_rows()[0]).R)


def test_bad_structure_is_refused_by_name():
    with pytest.raises(sp.ParameterError, match="model"):
        BatchContext("nope", OPTS, TIMES)
    with pytest.raises(sp.ParameterError, match="times"):
        BatchContext("incompressible", OPTS, [0.0, 2.0, 1.0])


def test_the_solution_on_a_context_is_the_lone_solution():
    """Callers that need every field (structure observables) get simulate()'s Solution,
    on the context's reused model object."""
    ctx = BatchContext("incompressible", OPTS, TIMES)
    first, row = _rows()[0], _rows()[3]
    ctx.solution(first)  # the template comes from another parameter set
    got, ref = ctx.solution(row), _alone(row)
    assert got.status == ref.status and got.message == ref.message
    for name in ("t", "R", "trace_t", "trace_R"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))
    assert got.fields.keys() == ref.fields.keys()
    for name, value in ref.fields.items():
        np.testing.assert_array_equal(got.fields[name], value, err_msg=name)


def test_simulate_on_context_is_simulate():
    from spheroid.radial.solvers.batch import simulate_on_context

    row = _rows()[3]
    got = simulate_on_context(row.parameters, row.load, row.R0, 12.0, options=OPTS,
                              t_eval=[12.0, 4.0, 6.0])
    ref = sp.simulate(row.parameters, row.load, row.R0, 12.0, options=OPTS,
                      t_eval=[12.0, 4.0, 6.0], output_interval=None)
    np.testing.assert_array_equal(got.t, ref.t)
    np.testing.assert_array_equal(got.fields["c"], ref.fields["c"])
    with pytest.raises(sp.ParameterError, match="t_eval"):  # refused as simulate() does
        simulate_on_context(row.parameters, row.load, row.R0, 12.0, options=OPTS,
                            t_eval=[13.0])
