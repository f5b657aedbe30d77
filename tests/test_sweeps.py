"""Tests of the sweep engine: designs, store and resume, executors, faults, CLI.

The synthetic task (``SyntheticTask``) returns y = sum of squared point values, so every
stored value can be checked against its point; simulations are short (N = 16, 3 days).
"""

from __future__ import annotations

import os
import signal
import sys
import textwrap

import numpy as np
import pytest
import xarray as xr
from sweep_doubles import BatchCountingTask, SyntheticTask

from spheroid import ConfigError, Free, Gel, Pressure, Protocol, simulate
from spheroid.core.errors import SpheroidError
from spheroid.sweeps import (
    DaskExecutor,
    ProcessExecutor,
    SimulationTask,
    design_from_config,
    evaluate,
    from_list,
    grid,
    latin_hypercube,
    open_results,
    run_sweep,
    sobol,
    sweep_status,
)
from spheroid.sweeps.tasks import apply_load_overrides


def expected_y(ds):
    names = [n for n in ds.coords if n not in ("point", "time")]
    return sum(ds[n].values ** 2 for n in names)


# ----------------------------------------------------------------------------- designs

def test_grid_is_full_factorial_with_last_name_fastest():
    d = grid({"k": [1.5, 2.5, 3.5], "c_H": [0.1, 0.32]})
    assert d.names == ("k", "c_H") and len(d) == 6
    assert d.values[:, 0].tolist() == [1.5, 1.5, 2.5, 2.5, 3.5, 3.5]
    assert d.values[:, 1].tolist() == [0.1, 0.32] * 3
    assert len({tuple(r) for r in d.values}) == 6


def test_grid_log_axis_is_geometric():
    d = grid({"D": {"min": 1e2, "max": 1e4, "num": 5, "scale": "log"}})
    v = d.values[:, 0]
    assert v[0] == pytest.approx(1e2) and v[-1] == pytest.approx(1e4)
    np.testing.assert_allclose(v[1:] / v[:-1], 10 ** 0.5, rtol=1e-12)
    lin = grid({"k": {"min": 1.0, "max": 2.0, "num": 3}}).values[:, 0]
    np.testing.assert_allclose(lin, [1.0, 1.5, 2.0])


def test_list_design_zips_and_checks_lengths():
    d = from_list({"k": [1.0, 2.0], "eta": [0.5, 0.6]})
    assert d.points() == [{"k": 1.0, "eta": 0.5}, {"k": 2.0, "eta": 0.6}]
    with pytest.raises(ConfigError, match="equal length"):
        from_list({"k": [1.0, 2.0], "eta": [0.5]})


@pytest.mark.parametrize("sampler", [latin_hypercube, sobol])
def test_random_designs_respect_bounds_and_log_scale(sampler):
    bounds = {"k": {"min": 1.0, "max": 5.0}, "D": {"min": 1e2, "max": 1e4, "scale": "log"}}
    d = sampler(bounds, 64, seed=3)
    assert d.values.shape == (64, 2)
    k, D = d.values.T
    assert (k >= 1.0).all() and (k <= 5.0).all() and (D >= 1e2).all() and (D <= 1e4).all()
    # log scale: log10 D is spread over [2, 4], half the points below the geometric middle
    assert 24 <= (D < 1e3).sum() <= 40
    again = sampler(bounds, 64, seed=3)
    np.testing.assert_array_equal(d.values, again.values)


def test_latin_hypercube_is_stratified():
    n = 20
    d = latin_hypercube({"a": {"min": 0.0, "max": 1.0}, "b": {"min": -1.0, "max": 1.0}}, n)
    for j, (lo, hi) in enumerate([(0.0, 1.0), (-1.0, 1.0)]):
        bins = np.floor((d.values[:, j] - lo) / (hi - lo) * n).astype(int)
        assert sorted(bins.tolist()) == list(range(n))  # one sample per stratum


def test_design_from_config_and_errors():
    d = design_from_config({"design": "sobol", "samples": 8,
                            "parameters": {"k": {"min": 1.0, "max": 5.0}}})
    assert d.kind == "sobol" and len(d) == 8
    with pytest.raises(ConfigError, match="design = 'cube' is unknown"):
        design_from_config({"design": "cube", "parameters": {"k": [1.0]}})
    with pytest.raises(ConfigError, match="needs 'samples'"):
        design_from_config({"design": "lhs", "parameters": {"k": {"min": 1, "max": 2}}})
    with pytest.raises(ConfigError, match="max > min"):
        design_from_config({"design": "lhs", "samples": 4,
                            "parameters": {"k": {"min": 2, "max": 1}}})
    with pytest.raises(ConfigError, match="unknown key"):
        design_from_config({"design": "grid", "points": 3, "parameters": {"k": [1.0]}})


# ----------------------------------------------------------------------------- store

def test_store_layout_opens_in_xarray(tmp_path):
    store = tmp_path / "s.zarr"
    d = grid({"x": [1.0, 2.0, 3.0], "z": [0.5, 1.5]})
    s = run_sweep(SyntheticTask(), d, store, executor="serial", progress=False,
                  config={"base": 1})
    assert s.complete and s.counts == {"success": 6}
    ds = xr.open_zarr(store)
    assert ds.sizes["point"] == 6 and "x" in ds.coords and "z" in ds.coords
    assert ds.curve.dims == ("point", "time") and ds.status.dims == ("point",)
    np.testing.assert_allclose(ds.y.values, expected_y(ds))
    np.testing.assert_allclose(ds.curve.values, ds.y.values[:, None] * (1 + ds.time.values))
    assert (ds.status.values == "success").all()
    assert ds.attrs["spheroid_version"] and '"base": 1' in ds.attrs["config"]
    assert open_results(store).sizes["point"] == 6


def test_interrupted_sweep_resumes_and_computes_only_missing_points(tmp_path):
    store, log = tmp_path / "s.zarr", tmp_path / "calls.log"
    d = grid({"x": np.arange(10.0)})
    interrupting = SyntheticTask(interrupt_after_file=str(tmp_path / "n"), interrupt_after=4,
                                 log_file=str(log))
    with pytest.raises(KeyboardInterrupt):
        run_sweep(interrupting, d, store, executor="serial", progress=False)
    ds = xr.open_zarr(store)
    assert (ds.status.values == "success").sum() == 4
    assert (ds.status.values == "pending").sum() == 6
    first = log.read_text().splitlines()
    resumed = SyntheticTask(log_file=str(log))  # same task, no more Ctrl-C
    s = run_sweep(resumed, d, store, executor="serial", progress=False, stop_after=3)
    assert s.n_skipped == 4 and s.n_run == 3 and s.n_pending == 3
    s = run_sweep(resumed, d, store, executor="serial", progress=False)
    assert s.n_skipped == 7 and s.n_run == 3 and s.complete
    calls = log.read_text().splitlines()
    # 5 calls in the first run (the 5th was interrupted), then exactly the 6 missing points
    assert len(first) == 5 and len(calls) == 5 + 6
    ds = xr.open_zarr(store)
    np.testing.assert_allclose(ds.y.values, ds.x.values ** 2)
    s = run_sweep(resumed, d, store, executor="serial", progress=False)
    assert s.n_run == 0 and len(log.read_text().splitlines()) == 11


_HARD_KILL_SCRIPT = """
import sys
import numpy as np
from spheroid.sweeps import ProcessExecutor, grid, run_sweep
from spheroid.sweeps.store import ResultsStore
from sweep_doubles import SyntheticTask
if __name__ == "__main__":
    # a write every second whatever it costs: the kill must find points on disk and
    # points still pending, on a busy machine too
    ResultsStore.max_flush_seconds = ResultsStore.flush_seconds
    ex = "serial" if sys.argv[3] == "serial" else ProcessExecutor(2, chunk=4)
    run_sweep(SyntheticTask(sleep=float(sys.argv[5]), log_file=sys.argv[2]),
              grid({"x": np.arange(float(sys.argv[4]))}), sys.argv[1], executor=ex,
              progress=False)
"""


@pytest.mark.parametrize("where, n, sleep", [("serial", 40, 0.08),
                                              ("process-chunk-4", 60, 0.15)])
def test_sweep_killed_hard_resumes_computing_exactly_the_missing_points(tmp_path, where, n,
                                                                        sleep):
    import subprocess
    import time

    import zarr

    store, log1, log2 = tmp_path / "s.zarr", tmp_path / "run1.log", tmp_path / "run2.log"
    script = tmp_path / "sweep_script.py"
    script.write_text(_HARD_KILL_SCRIPT)
    proc = subprocess.Popen([sys.executable, str(script), str(store), str(log1), where,
                             str(n), str(sleep)], env=os.environ.copy())
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            time.sleep(0.2)
            if (store / "zarr.json").exists():
                try:  # the status array alone: cheaper than opening the Dataset
                    done = (zarr.open_group(str(store), mode="r")["status"][:]
                            != "pending").sum()
                except Exception:  # being written right now
                    continue
                if done >= 5:
                    break
        os.kill(proc.pid, signal.SIGKILL)  # no clean-up, no flush
    finally:
        proc.wait(timeout=30)
    before = xr.open_zarr(store).status.values
    missing = {float(i) for i in np.flatnonzero(before == "pending")}
    assert 0 < len(missing) < n
    s = run_sweep(SyntheticTask(log_file=str(log2)), grid({"x": np.arange(float(n))}), store,
                  executor="serial", progress=False)
    assert s.complete and s.n_run == len(missing) and s.counts == {"success": n}
    recomputed = [ln.split(" ", 1)[1] for ln in log2.read_text().splitlines()]
    assert sorted(recomputed) == sorted(str([("x", x)]) for x in missing)
    ds = xr.open_zarr(store)
    np.testing.assert_allclose(ds.y.values, ds.x.values ** 2)


def test_resume_refuses_a_different_sweep(tmp_path, monkeypatch):
    store = tmp_path / "s.zarr"
    run_sweep(SyntheticTask(), grid({"x": [1.0, 2.0]}), store, executor="serial",
              progress=False, config={"a": 1})
    with pytest.raises(ConfigError, match="design differ"):
        run_sweep(SyntheticTask(), grid({"x": [1.0, 3.0]}), store, executor="serial",
                  progress=False, config={"a": 1})
    with pytest.raises(ConfigError, match="config differ"):
        run_sweep(SyntheticTask(), grid({"x": [1.0, 2.0]}), store, executor="serial",
                  progress=False, config={"a": 2})
    import spheroid.core.version

    monkeypatch.setattr(spheroid.core.version, "__version__", "99.0")
    with pytest.raises(ConfigError, match="made by spheroid [0-9.]+, this is 99.0"):
        run_sweep(SyntheticTask(), grid({"x": [1.0, 2.0]}), store, executor="serial",
                  progress=False, config={"a": 1})
    assert not [p for p in tmp_path.iterdir() if ".creating-" in p.name]


def test_failing_points_are_recorded_not_fatal(tmp_path):
    store = tmp_path / "s.zarr"
    d = grid({"x": [1.0, 2.0, 3.0, 4.0]})
    task = SyntheticTask(fail_where=(("x", 2.0),), raise_where=(("x", 4.0),))
    s = run_sweep(task, d, store, executor="serial", progress=False)
    assert s.complete and s.counts == {"success": 2, "breakdown": 1, "error": 1}
    assert s.n_failed == 2 and "ValueError: synthetic failure" in s.report()
    ds = xr.open_zarr(store)
    assert ds.status.values.tolist() == ["success", "breakdown", "success", "error"]
    assert "synthetic breakdown" in str(ds.message.values[1])
    assert np.isnan(ds.y.values[3]) and ds.y.values[2] == 9.0
    assert "2 failed" in sweep_status(store)


# ----------------------------------------------------------------------------- processes

@pytest.mark.parametrize("chunk", [None, 1, 4])
def test_process_executor_matches_serial(tmp_path, chunk):
    d = grid({"x": np.linspace(0.0, 1.0, 7), "z": [2.0, 3.0]})
    run_sweep(SyntheticTask(), d, tmp_path / "a.zarr", executor="serial", progress=False)
    run_sweep(SyntheticTask(), d, tmp_path / "b.zarr", executor=ProcessExecutor(2),
              progress=False, chunk=chunk)
    a, b = xr.open_zarr(tmp_path / "a.zarr"), xr.open_zarr(tmp_path / "b.zarr")
    xr.testing.assert_equal(a[["curve", "y", "status"]], b[["curve", "y", "status"]])


@pytest.mark.parametrize("chunk", [None, 3])
def test_worker_that_dies_costs_only_its_point(tmp_path, chunk):
    store = tmp_path / "s.zarr"
    d = grid({"x": np.arange(8.0)})
    # x == 3 kills its worker once (then succeeds); x == 5 kills its worker every time;
    # with chunks of 3 the neighbours sharing a chunk with them are not charged
    task = SyntheticTask(kill_where=(("x", 3.0),), kill_once_file=str(tmp_path / "once"))
    always = SyntheticTask(kill_where=(("x", 5.0),))
    s = run_sweep(task, d, store, executor=ProcessExecutor(2, chunk=chunk), retries=2,
                  progress=False)
    ds = xr.open_zarr(store)
    assert s.counts == {"success": 8}
    assert ds.attempts.values.tolist() == [1, 1, 1, 2, 1, 1, 1, 1]
    np.testing.assert_allclose(ds.y.values, ds.x.values ** 2)
    s = run_sweep(always, d, tmp_path / "t.zarr", executor=ProcessExecutor(2, chunk=chunk),
                  retries=1, progress=False)
    ds = xr.open_zarr(tmp_path / "t.zarr")
    assert s.counts == {"success": 7, "crashed": 1} and ds.status.values[5] == "crashed"
    assert ds.attempts.values[5] == 2 and "SIGKILL" in str(ds.message.values[5])


@pytest.mark.parametrize("chunk", [None, 4])
def test_worker_killed_by_pid_mid_sweep_process(tmp_path, chunk):
    import multiprocessing as mp

    store = tmp_path / "s.zarr"
    d = grid({"x": np.arange(24.0)})
    killed = []

    def kill_one(done, failed, total):
        if done == 4 and not killed:
            victim = mp.active_children()[0]
            killed.append(victim.pid)
            os.kill(victim.pid, signal.SIGKILL)

    s = run_sweep(SyntheticTask(sleep=0.05, log_file=str(tmp_path / "log")), d, store,
                  executor=ProcessExecutor(2, chunk=chunk), progress=kill_one)
    assert killed and s.counts == {"success": 24}
    ds = xr.open_zarr(store)
    np.testing.assert_allclose(ds.y.values, ds.x.values ** 2)
    assert ds.attempts.values.sum() in (24, 25)  # the killed worker's point ran twice


# ----------------------------------------------------------------------------- Dask



def _dask_or_skip():
    return pytest.importorskip("distributed")


@pytest.fixture
def dask_cluster():
    dd = _dask_or_skip()
    cluster = dd.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                              host="127.0.0.1", dashboard_address=None)
    try:
        yield cluster
    finally:
        cluster.close()


def test_dask_matches_serial_and_survives_a_killed_worker(tmp_path, dask_cluster):
    dd = _dask_or_skip()
    d = grid({"x": np.arange(30.0)})
    run_sweep(SyntheticTask(), d, tmp_path / "serial.zarr", executor="serial",
              progress=False)
    # the --scheduler path: the executor connects to the cluster by address
    ex = DaskExecutor(dask_cluster.scheduler_address)
    run_sweep(SyntheticTask(), d, tmp_path / "dask.zarr", executor=ex, progress=False)
    a, b = xr.open_zarr(tmp_path / "serial.zarr"), xr.open_zarr(tmp_path / "dask.zarr")
    xr.testing.assert_equal(a[["curve", "y", "status"]], b[["curve", "y", "status"]])
    # and real simulations: bitwise the same R(t) wherever they run
    sims = grid({"k": [1.5, 3.5], "c_H": [0.1, 0.82]})
    task = SimulationTask.from_config(BASE, names=sims.names)
    run_sweep(task, sims, tmp_path / "sim-serial.zarr", executor="serial", progress=False)
    run_sweep(task, sims, tmp_path / "sim-dask.zarr", executor=ex, progress=False)
    a, b = xr.open_zarr(tmp_path / "sim-serial.zarr"), xr.open_zarr(tmp_path / "sim-dask.zarr")
    assert (a.status.values == "success").all()
    xr.testing.assert_equal(a[["R", "R_max", "status"]], b[["R", "R_max", "status"]])
    # and the command line: spheroid sweep CONFIG --out STORE --scheduler ADDR
    from spheroid.cli import main

    cfg = tmp_path / "sweep.toml"
    cfg.write_text(SWEEP_TOML)
    assert main(["sweep", str(cfg), "--out", str(tmp_path / "cli.zarr"), "--scheduler",
                 dask_cluster.scheduler_address, "--quiet"]) == 0
    c = xr.open_zarr(tmp_path / "cli.zarr")
    assert c.sizes["point"] == 9 and (c.status.values == "success").all()

    with dd.Client(dask_cluster) as client:
        pids = list(client.run(os.getpid).values())
    killed = []

    def kill_one(done, failed, total):
        if done == 5 and not killed:
            killed.append(pids[0])
            os.kill(pids[0], signal.SIGKILL)

    store = tmp_path / "killed.zarr"
    s = run_sweep(SyntheticTask(sleep=0.1, log_file=str(tmp_path / "log")), d, store,
                  executor=ex, progress=kill_one)
    assert killed and s.complete and s.counts == {"success": 30}
    ds = xr.open_zarr(store)
    assert ds.sizes["point"] == 30
    np.testing.assert_allclose(ds.y.values, ds.x.values ** 2)
    calls = (tmp_path / "log").read_text().splitlines()
    # the point(s) the killed worker was running were started again elsewhere
    assert len(calls) > 30, len(calls)


def test_dask_missing_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ConfigError, match=r"pip install 'spheroid\[dask\]'"):
        DaskExecutor()


# ----------------------------------------------------------------------------- simulations

BASE = {"model": "incompressible", "parameter_set": "table1-incompressible",
        "initial": {"R0": 50.0}, "load": {"kind": "gel", "c_H": 0.32},
        "time": {"t_end": 3.0, "output_interval": 1.0}, "solver": {"N": 16}}


SWEEP_TOML = textwrap.dedent("""
    model = "incompressible"
    parameter_set = "table1-incompressible"
    [initial]
    R0 = 50.0
    [load]
    kind = "gel"
    c_H = 0.32
    [time]
    t_end = 2.0
    output_interval = 1.0
    [solver]
    N = 16
    [sweep]
    design = "grid"
    [sweep.parameters]
    k = [1.5, 2.5, 3.5]
    c_H = [0.1, 0.32, 0.82]
    """)


def test_load_overrides():
    assert apply_load_overrides(Free(), {"c_H": 0.5}) == Gel(0.5)
    assert apply_load_overrides(Free(), {"P_ext": 0.2}) == Pressure(0.2)
    assert apply_load_overrides(Gel(0.3), {"release_time": 2.0}) == \
        Protocol.release(Gel(0.3), 2.0)
    p = Protocol(((0.0, Gel(0.82)), (26.0, Free())))
    assert apply_load_overrides(p, {"c_H": 0.1, "release_time": 5.0}) == \
        Protocol(((0.0, Gel(0.1)), (5.0, Free())))
    with pytest.raises(ConfigError, match="gel"):
        apply_load_overrides(Pressure(0.1), {"c_H": 0.5})


def test_simulation_task_matches_direct_simulation(tmp_path):
    d = grid({"k": [1.5, 3.5], "c_H": [0.1, 0.82]})
    task = SimulationTask.from_config(BASE, names=d.names, profiles=("sigma_rr",))
    s = run_sweep(task, d, tmp_path / "s.zarr", executor="serial", progress=False)
    assert s.counts == {"success": 4}
    ds = xr.open_zarr(tmp_path / "s.zarr")
    assert ds.R.dims == ("point", "time") and ds.sigma_rr.dims == ("point", "time", "xi")
    i = 2  # k = 3.5, c_H = 0.1
    assert (float(ds.k[i]), float(ds.c_H[i])) == (3.5, 0.1)
    sol = simulate(task.parameters.replace(k=3.5), Gel(0.1), 50.0, 3.0,
                   options=task.options, t_eval=ds.time.values)
    np.testing.assert_allclose(ds.R.values[i], sol.R, rtol=1e-12)
    np.testing.assert_allclose(ds.sigma_rr.values[i], sol["sigma_rr"], rtol=1e-12)
    assert float(ds.R_final[i]) == pytest.approx(sol.R[-1], rel=1e-12)
    with pytest.raises(ConfigError, match="cannot sweep 'mu'"):
        SimulationTask.from_config(BASE, names=("mu",))


def test_invalid_simulation_point_is_recorded(tmp_path):
    task = SimulationTask.from_config(BASE, names=("k",))
    out = evaluate(task, [{"k": -1.0}, {"k": 2.5}])
    assert out[0]["status"] == "error" and "'k'" in out[0]["message"]
    assert out[1]["status"] == "success"


def test_cli_sweep_end_to_end(tmp_path, capsys):
    from spheroid.cli import main

    cfg = tmp_path / "sweep.toml"
    cfg.write_text(SWEEP_TOML)
    store = tmp_path / "out.zarr"
    assert main(["sweep", str(cfg), "--out", str(store), "--executor", "serial",
                 "--quiet"]) == 0
    ds = xr.open_zarr(store)
    assert ds.sizes["point"] == 9 and ds.R.dims == ("point", "time")
    assert set(ds.coords) >= {"k", "c_H", "time"} and (ds.status.values == "success").all()
    assert "[sweep.parameters]" in ds.attrs["config_toml"]
    # larger k grows faster under the same gel (the growth law's k sign)
    R = ds.R.isel(time=-1).values.reshape(3, 3)
    assert (np.diff(R, axis=0) > 0).all() and (np.diff(R, axis=1) < 0).all()
    capsys.readouterr()
    assert main(["sweep", "--status", str(store)]) == 0
    assert "9 finished, 0 pending, 0 failed" in capsys.readouterr().out
    assert main(["sweep", str(cfg), "--out", str(store), "--executor", "serial",
                 "--quiet"]) == 0
    assert "this run finished 0" in capsys.readouterr().out




# ----------------------------------------------------------------------------- map layer

def _square(x):
    if x == 3:
        raise ValueError("three")
    return x * x


@pytest.mark.parametrize("kind", ["serial", "process"])
def test_map_points_keeps_order_and_reports_errors(kind):
    from spheroid.sweeps import Mapper, PointError, make_executor, map_points

    items = [5, 1, 4, 2, 0]
    assert map_points(_square, items, executor=kind, workers=2) == [25, 1, 16, 4, 0]
    # an opened executor keeps its workers between calls (no start-up per batch)
    ex = make_executor(kind, workers=2)
    with Mapper(ex) as m:
        out = map_points(_square, [2, 3], executor=ex, on_error="return")
        assert out[0] == 4 and out[1]["status"] == "error" and "three" in out[1]["message"]
        with pytest.raises(PointError, match=r"item 1 \(3\).*ValueError: three"):
            map_points(_square, [2, 3], executor=ex)
        assert m.map(_square, [5, 4, 0]) == [25, 16, 0]
        # the same processes serve every call (which of them takes a chunk varies)
        pids = set().union(*(m.map(_pid, range(6)) for _ in range(4)))
        assert len(pids) <= (1 if kind == "serial" else 2)
        assert (os.getpid() in pids) == (kind == "serial")


def _pid(_):
    return os.getpid()


@pytest.mark.parametrize("name", ["sweep_k_cH.toml", "sweep_lhs.toml"])
def test_example_sweep_configs_parse(name):
    from pathlib import Path

    from spheroid.io.config import load_config

    path = Path(__file__).parent.parent / "examples" / name
    cfg = load_config(path, extra_sections=("sweep",))
    design = design_from_config(cfg.extra["sweep"])
    task = SimulationTask.from_config(cfg, names=design.names)
    assert len(design) in (9, 64)
    assert design.names == ("parameters.k", "load.c_H")
    assert task.inputs(design.point(0))["load"].c_H == design.point(0)["load.c_H"]


@pytest.mark.slow
def test_example_sweep_runs(tmp_path):
    from pathlib import Path

    from spheroid.cli import main

    path = Path(__file__).parent.parent / "examples" / "sweep_k_cH.toml"
    assert main(["sweep", str(path), "--out", str(tmp_path / "o.zarr"), "--quiet"]) == 0
    assert (xr.open_zarr(tmp_path / "o.zarr").status.values == "success").all()


def test_growth_diagram_pressure_against_mechanical_feedback(tmp_path):
    """Paper Sec. 5 (Fig. Resultsk C): under 5000 Pa pressure a tumour with strong
    mechanical feedback (small k) shrinks, while free growth with weak feedback grows."""
    from spheroid.sweeps import growth_diagram

    base = {"model": "incompressible", "parameter_set": "table2-incompressible",
            "initial": {"R0": 100.0}, "load": {"kind": "free"},
            "time": {"t_end": 3.0, "output_interval": 1.0}, "solver": {"N": 16}}
    task = SimulationTask.from_config(base, names=("k", "P_ext"))
    pd = growth_diagram(task, {"k": [0.5, 3.5], "P_ext": [0.0, 0.65]}, tmp_path / "p.zarr",
                       executor="serial", progress=False)
    assert pd.outcome.dims == ("k", "P_ext")
    assert pd.outcome.sel(k=3.5, P_ext=0.0) == "growing"
    assert pd.outcome.sel(k=0.5, P_ext=0.65) == "shrinking"
    # more pressure never speeds growth
    assert (pd.end_rate.sel(P_ext=0.65) < pd.end_rate.sel(P_ext=0.0)).all()


def test_classify_end_behaviour():
    from spheroid.sweeps import classify

    t = np.arange(4.0)
    R = np.array([[50, 60, 70, 80], [50, 60, 70, 70.001], [50, 40, 30, 20],
                  [50, 10, 1, np.nan], [50, np.nan, np.nan, np.nan]], dtype=float)
    ds = xr.Dataset({"R": (("point", "time"), R),
                     "status": ("point", ["success", "success", "success", "vanished",
                                          "breakdown"])}, coords={"time": t})
    out = classify(ds, rate_tol=1e-3)
    assert out.outcome.values.tolist() == ["growing", "steady", "shrinking", "vanished",
                                           "failed"]
    assert out.end_rate.values[0] == pytest.approx(10 / 80)


def test_equilibrium_phase_diagram_runs_through_the_engine():
    """spheroid.analysis.phase.phase_diagram maps its grid with the sweep engine: local processes
    give exactly the serial Dataset."""
    from spheroid.analysis.phase import FIGURE8_PARAMETERS, phase_diagram

    kw = dict(c_H=[0.1, 1.0], N=200)
    a = phase_diagram(FIGURE8_PARAMETERS, [1.0, 3.0], **kw)
    b = phase_diagram(FIGURE8_PARAMETERS, [1.0, 3.0], executor="process", workers=2, **kw)
    xr.testing.assert_identical(a, b)
    assert np.isfinite(a.R_eq.values).all()


def test_unpicklable_task_is_refused_with_advice(tmp_path):
    with pytest.raises(ConfigError, match="top-level function"):
        run_sweep(lambda p: {"y": 1.0}, grid({"x": [1.0]}), tmp_path / "s.zarr",
                  executor=ProcessExecutor(1), progress=False)


def test_dask_on_demand_cluster_marks_a_point_that_keeps_killing_workers(tmp_path):
    _dask_or_skip()
    d = grid({"x": np.arange(6.0)})
    task = SyntheticTask(kill_where=(("x", 2.0),), sleep=0.2)
    # chunk 3: the chunk holding x = 2 dies, none of its points is charged, each runs
    # alone, and then the deaths are charged to x = 2 only
    s = run_sweep(task, d, tmp_path / "s.zarr", executor=DaskExecutor(workers=2, chunk=3),
                  retries=2, progress=False)
    ds = xr.open_zarr(tmp_path / "s.zarr")
    assert s.complete and s.counts == {"success": 5, "crashed": 1}
    assert ds.status.values[2] == "crashed" and "KilledWorker" in str(ds.message.values[2])
    # each death is charged to the running point only (one task per worker at a time)
    assert ds.attempts.values.tolist() == [1, 1, 3, 1, 1, 1]
    np.testing.assert_allclose(np.delete(ds.y.values, 2), np.delete(ds.x.values, 2) ** 2)


def test_retry_failed_reruns_only_failed_points(tmp_path):
    store, log = tmp_path / "s.zarr", tmp_path / "log"
    d = grid({"x": [1.0, 2.0, 3.0]})
    run_sweep(SyntheticTask(raise_where=(("x", 2.0),)), d, store, executor="serial",
              progress=False)
    s = run_sweep(SyntheticTask(log_file=str(log)), d, store, executor="serial",
                  progress=False)
    assert s.n_run == 0 and s.counts == {"success": 2, "error": 1}
    s = run_sweep(SyntheticTask(log_file=str(log)), d, store, executor="serial",
                  progress=False, retry_failed=True)
    assert s.n_run == 1 and s.counts == {"success": 3}
    assert len(log.read_text().splitlines()) == 1
    assert xr.open_zarr(store).y.values.tolist() == [1.0, 4.0, 9.0]


def test_task_workers_cannot_import_is_recorded_as_error(tmp_path, monkeypatch):
    import types

    mod = types.ModuleType("sweep_test_not_importable")
    exec("def f(point):\n    return {'y': 1.0}", mod.__dict__)
    monkeypatch.setitem(sys.modules, mod.__name__, mod)
    s = run_sweep(mod.f, grid({"x": [1.0, 2.0]}), tmp_path / "s.zarr",
                  executor=ProcessExecutor(1), progress=False)
    assert s.counts == {"error": 2} and "could not be loaded in the worker" in s.report()


# ----------------------------------------------------------------------------- chunks

def test_chunk_policy_sizes_from_overhead_and_cost():
    from spheroid.sweeps.executors import ChunkPolicy

    p = ChunkPolicy()
    assert p.size(1000, 2) == 1          # nothing measured yet: one point per worker
    p.overhead = 4e-3                    # a Dask round trip
    for _ in range(10):
        p.observe(3e-3)                  # 3 ms per simulation
    # overhead <= 2 % of a chunk: ceil(4e-3 / (0.02 * 3e-3)) = 67
    assert p.size(10**6, 2) == 67
    # few points left: every worker still gets several chunks
    assert p.size(100, 2) == 13 and p.size(8, 2) == 3
    assert ChunkPolicy(5).size(10**6, 2) == 5
    # a fast pipe: still >= 20 ms of work per task (the parent wakes once per task)
    q = ChunkPolicy()
    q.overhead = 5e-5
    q.observe(4.5e-3)
    assert q.size(1000, 2) == 5 and q.size(6, 2) == 1
    with pytest.raises(ConfigError, match="chunk size must be a positive integer"):
        ChunkPolicy(0)


def test_batch_entry_runs_a_chunk_in_one_call_and_a_failure_stays_alone(tmp_path):
    log = tmp_path / "batches"
    task = BatchCountingTask(raise_where=(("x", 3.0),), log_file=str(log))
    d = grid({"x": np.arange(10.0)})
    s = run_sweep(task, d, tmp_path / "s.zarr", executor=ProcessExecutor(2, chunk=5),
                  progress=False)
    ds = xr.open_zarr(tmp_path / "s.zarr")
    assert s.counts == {"success": 9, "error": 1} and ds.status.values[3] == "error"
    assert "batch failure" in str(ds.message.values[3])
    np.testing.assert_allclose(np.delete(ds.y.values, 3), np.delete(ds.x.values, 3) ** 2)
    # two chunks of 5 in one call each; after the failure at x = 3 the rest of its chunk
    # ran one by one (the per-point entry, which does not log)
    assert sorted(int(n) for n in log.read_text().split()) == [5, 5]


def test_simulation_task_batch_is_bitwise_the_single_call_and_isolates_a_bad_point():
    task = SimulationTask.from_config(BASE, names=("k", "c_H"))
    points = [{"k": 1.5, "c_H": 0.1}, {"k": 2.5, "c_H": -1.0}, {"k": 3.5, "c_H": 0.82}]
    batch = list(task.batch(points))
    assert [b["status"] for b in batch] == ["success", "error", "success"]
    assert "c_H" in batch[1]["message"]
    for p, b in zip(points, batch, strict=True):
        if b["status"] != "success":
            with pytest.raises(SpheroidError, match="c_H"):
                task(p)
            continue
        one = task(p)
        np.testing.assert_array_equal(one["R"], b["R"])
        assert all(one[k] == b[k] for k in ("R_final", "R_max", "n_steps"))


def test_map_points_sends_a_function_with_a_batch_entry_in_chunks(tmp_path):
    """The path of fits, emcee half-ensembles and profiles (``ProblemPoints.batch``)."""
    from spheroid.calibration.search import ProblemPoints
    from spheroid.sweeps import map_points

    log = tmp_path / "batches"
    fn = BatchCountingTask(log_file=str(log))
    items = [{"x": float(i)} for i in range(12)]
    out = map_points(fn, items, executor=ProcessExecutor(2, chunk=4))
    assert [o["y"] for o in out] == [i * i for i in range(12)]
    assert sorted(int(n) for n in log.read_text().split()) == [4, 4, 4]
    # the fitting evaluator's unit of work has the batch entry
    pp = ProblemPoints(lambda problem, x: {"x": x, "problem": problem}, "P")
    assert list(pp.batch([1, 2])) == [pp(1), pp(2)] == [{"x": 1, "problem": "P"},
                                                       {"x": 2, "problem": "P"}]


def test_slow_store_writes_are_spaced_out_but_bounded(tmp_path):
    """The store writes its buffer not before 50 times the last write's duration (at
    least flush_seconds, at most max_flush_seconds), and nothing buffered is lost."""
    import time

    from spheroid.sweeps.store import ResultsStore

    rs = ResultsStore.create_or_resume(tmp_path / "s.zarr", grid({"x": np.arange(6.0)}))
    real, calls = rs.flush, []

    def slow_flush():  # 40 ms of CPU
        calls.append(len(rs._buffer))
        c0 = time.process_time()
        while time.process_time() - c0 < 0.04:
            pass
        real()

    rs.flush = slow_flush
    rs._last_flush -= rs.flush_seconds  # the first write is due at once
    rs.write(0, {"y": 0.0}, 1)
    assert calls == [1] and 50 * 0.04 <= rs._interval <= rs.max_flush_seconds
    for i in range(1, 4):  # within the longer interval: buffered, not written
        rs.write(i, {"y": float(i)}, 1)
    assert calls == [1]
    rs._last_flush -= rs._interval
    rs.write(4, {"y": 4.0}, 1)
    assert calls == [1, 4]
    rs.flush_seconds, rs.max_flush_seconds = 1.0, 1.5  # the bound
    rs._last_flush -= 10.0
    rs.write(5, {"y": 5.0}, 1)
    assert rs._interval == 1.5
    ds = xr.open_zarr(tmp_path / "s.zarr")
    np.testing.assert_array_equal(ds.y.values, np.arange(6.0))
    assert (ds.status.values == "success").all()
