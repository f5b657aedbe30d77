"""The cluster recipe: the [scheduler] table, the job script it generates, and the same
start / scale / tear-down code path run without a queue (dask-jobqueue's local
subprocess cluster)."""

from __future__ import annotations

import sys
import textwrap

import numpy as np
import pytest
import xarray as xr

from spheroid import ConfigError
from spheroid.sweeps.cluster import (
    job_script,
    open_executor,
    resolve_scheduler,
    scheduler_from_config,
)

pytest.importorskip("dask_jobqueue")

SLURM = {"kind": "slurm", "jobs": 4, "cores": 8, "memory": "16GB", "walltime": "02:30:00",
         "queue": "compute", "account": "proj-42", "job_extra": ["--constraint=cpu"],
         "prologue": ["module load python/3.11", "source /opt/venvs/spheroid/bin/activate"],
         "python": "/opt/venvs/spheroid/bin/python", "lifetime": "140m"}


def test_slurm_job_script_for_a_stated_config():
    spec = scheduler_from_config(SLURM)
    assert spec.describe() == ("slurm cluster: 4 job(s) x 8 core(s), 16GB, walltime "
                               "02:30:00")
    script = job_script(spec)
    lines = script.splitlines()
    for directive in ("#SBATCH -p compute", "#SBATCH -A proj-42", "#SBATCH -n 1",
                      "#SBATCH --cpus-per-task=8", "#SBATCH --mem=15G",
                      "#SBATCH -t 02:30:00", "#SBATCH --constraint=cpu",
                      "#SBATCH -J spheroid-worker"):
        assert directive in lines, (directive, script)
    assert lines.index("module load python/3.11") < lines.index(
        "source /opt/venvs/spheroid/bin/activate")
    worker = next(ln for ln in lines if "dask_worker" in ln)
    assert worker.startswith("/opt/venvs/spheroid/bin/python -m distributed.cli.dask_worker")
    # one single-threaded worker process per core; retire before the walltime
    for part in ("--nthreads 1", "--nworkers 8", "--lifetime 140m"):
        assert part in worker, (part, worker)


def test_pbs_job_script():
    spec = scheduler_from_config({"kind": "pbs", "cores": 4, "processes": 2,
                                  "memory": "8GB", "walltime": "01:00:00",
                                  "queue": "workq"})
    script = job_script(spec)
    assert "#PBS -q workq" in script and "#PBS -l walltime=01:00:00" in script
    assert "ncpus=4" in script and "--nworkers 2" in script and "--nthreads 2" in script


@pytest.mark.parametrize("table, match", [
    ({"kind": "slurm"}, "needs memory"),
    ({"kind": "slurm", "memory": "lots"}, "memory = 'lots' must be an amount"),
    ({"kind": "slurm", "memory": "4GB", "walltime": "2h"}, "walltime = '2h'"),
    ({"kind": "slurm", "memory": "4GB", "cores": 6, "processes": 4}, "must divide cores"),
    ({"kind": "slurm", "memory": "4GB", "jobs": 0}, "jobs must be an integer >= 1"),
    ({"kind": "lsf"}, "kind = 'lsf' is unknown; allowed: 'local', 'slurm', 'pbs'"),
    ({"kind": "local", "cpus": 2}, "unknown key 'cpus' in \\[scheduler\\]; allowed: kind"),
    ({"address": "10.0.0.5:8786"}, "must look like 'tcp://host:port'"),
])
def test_bad_scheduler_tables_are_refused_with_the_key(table, match):
    with pytest.raises(ConfigError, match=match):
        scheduler_from_config(table)


def test_option_and_table_resolution():
    assert resolve_scheduler(None, None) is None
    assert resolve_scheduler("tcp://10.0.0.5:8786", SLURM).address == "tcp://10.0.0.5:8786"
    assert resolve_scheduler(None, SLURM).kind == "slurm"
    # --scheduler KIND takes the table's parameters under another kind
    assert resolve_scheduler("pbs", SLURM).cores == 8
    with pytest.raises(ConfigError, match="neither a Dask scheduler address"):
        resolve_scheduler("slrum", SLURM)


SWEEP = textwrap.dedent("""
    model = "incompressible"
    parameter_set = "table1-incompressible"
    [initial]
    R0 = 50.0
    [load]
    kind = "gel"
    c_H = 0.32
    [time]
    t_end = 3.0
    output_interval = 1.0
    [solver]
    N = 16
    [sweep]
    design = "grid"
    [sweep.parameters]
    k = [1.5, 2.5, 3.5]
    c_H = [0.1, 0.82]
    [scheduler]
    kind = "slurm"
    jobs = 1
    cores = 2
    memory = "2GB"
    walltime = "00:10:00"
    """)


@pytest.mark.slow  # ~30 s: starts a job cluster and its worker processes
def test_the_queue_code_path_runs_a_sweep_with_a_local_job_cluster(tmp_path, capsys):
    """``--scheduler subprocess``: the slurm recipe's cluster object, job script, scale
    and tear-down, with the job started as a local subprocess instead of sbatch."""
    import psutil

    from spheroid.cli import main

    cfg = tmp_path / "sweep.toml"
    cfg.write_text(SWEEP)
    before = {p.pid for p in psutil.Process().children(recursive=True)}
    assert main(["sweep", str(cfg), "--out", str(tmp_path / "q.zarr"), "--scheduler",
                 "subprocess", "--quiet"]) == 0
    # an explicit local executor ignores the [scheduler] table
    assert main(["sweep", str(cfg), "--out", str(tmp_path / "serial.zarr"), "--executor",
                 "serial", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert err == ""  # --quiet: no job script printed
    assert main(["sweep", str(cfg), "--out", str(tmp_path / "x.zarr"), "--executor",
                 "serial", "--scheduler", "subprocess"]) != 0
    assert "contradicts --scheduler" in capsys.readouterr().err
    q, s = xr.open_zarr(tmp_path / "q.zarr"), xr.open_zarr(tmp_path / "serial.zarr")
    assert (q.status.values == "success").all() and q.sizes["point"] == 6
    xr.testing.assert_equal(q[["R", "R_max", "status"]], s[["R", "R_max", "status"]])
    # the cluster was torn down: no worker process left behind
    left = [p for p in psutil.Process().children(recursive=True) if p.pid not in before
            and p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert not left, [p.cmdline() for p in left]


def test_open_executor_scales_runs_and_tears_down_on_error(tmp_path):
    """The queue code path in the default run: cluster, scale(jobs=1), client, a task on
    the job's worker, and the tear-down when the block raises."""
    spec = scheduler_from_config({"kind": "subprocess", "cores": 1, "memory": "1GB"})
    with pytest.raises(RuntimeError, match="boom"):
        with open_executor(spec) as ex:
            client = ex.client
            assert client.submit(np.add, 1, 2).result(timeout=60) == 3
            raise RuntimeError("boom")
    assert client.status == "closed"


def test_scheduler_option_is_on_sweep_fit_and_infer():
    from spheroid.cli import build_parser

    parser = build_parser()
    for cmd in ("sweep", "fit", "infer"):
        args = parser.parse_args([cmd, "x.toml", "--scheduler", "slurm", "--chunk", "8"])
        assert args.scheduler == "slurm" and args.chunk == 8, cmd


if __name__ == "__main__":  # pragma: no cover
    sys.exit(pytest.main([__file__, "-q"]))
