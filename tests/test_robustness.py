"""Nothing lost, nothing misread, nothing run by surprise: one writer per output folder,
resume only of the same configuration, columns read by name through the command line,
Ctrl-C at a random moment followed by a rerun into the same folder, and code named in a
configuration imported only when allowed.

Subprocess tests send a real SIGINT (the child gets the default handler back, as in a
terminal). The default suite keeps them to a few tiny problems; ``-m slow`` runs more.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from test_cli_properties import _snapshot, _write

import spheroid as sp
from spheroid.cli import main
from spheroid.cli._lock import acquire, lock_path

SRC = Path(sp.__file__).resolve().parents[1]

RUN = {"model": "incompressible", "parameter_set": "table1-incompressible",
       "initial": {"R0": 50.0}, "load": {"kind": "gel", "c_H": 0.32},
       "time": {"t_end": 0.5, "output_interval": 0.25}, "solver": {"N": 12, "dt_max": 0.1}}
FIT = {"name": "lock", "model": "incompressible", "solver": {"N": 12, "dt_max": 0.5},
       "fixed": {"k": 2.5, "gamma_c": 0.8, "D": 4225.0, "beta": 0.0},
       "stage": [{"name": "fit", "parameters": {"eta": {"low": 0.6, "high": 1.0}},
                  "search": {"method": "grid",
                             "grid": {"points": 2, "levels": 1, "refine_points": 2}},
                  "curves": [{"dataset": "helmlinger1997-fig1a", "condition": "free"}]}]}


def _call(argv) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(argv)
    return rc, err.getvalue()


def test_the_lock_is_never_stale_and_the_fallback_takes_over_a_dead_owner(tmp_path,
                                                                          monkeypatch):
    out = tmp_path / "o"
    # a holder killed with SIGKILL: the kernel frees its flock at once
    code = (f"import sys, time; sys.path.insert(0, {str(SRC)!r})\n"
            "from spheroid.cli._lock import acquire\n"
            f"lk = acquire({str(out)!r}); print('locked', flush=True); time.sleep(60)\n")
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "locked"
    with pytest.raises(sp.ConfigError, match=f"pid {child.pid}"):
        acquire(out)
    child.kill()
    child.wait()
    acquire(out).release()
    # without flock (Windows, some network file systems): an O_EXCL file with a pid
    import spheroid.cli._lock as lock_module

    monkeypatch.setattr(lock_module, "fcntl", None)
    lock_path(out).write_text(json.dumps({"pid": child.pid, "host": os.uname().nodename}))
    held = acquire(out)               # the dead owner's file is stale: taken over
    with pytest.raises(sp.ConfigError, match=f"pid {os.getpid()}"):
        acquire(out)
    held.release()
    assert not lock_path(out).exists()


def _spheroid(args, cwd, **kw):
    env = dict(os.environ, PYTHONPATH=str(SRC))
    env.pop("SPHEROID_ALLOW_IMPORT", None)
    return subprocess.Popen([sys.executable, "-m", "spheroid", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                            **kw)


def test_two_commands_started_together_one_wins_the_other_is_refused(tmp_path):
    """`spheroid run A --out same & spheroid run B --out same`: one writes, the other
    is refused (while the first runs, or after it, by its results), the winner's files
    are complete and its own."""
    a = _write(tmp_path, "a.toml", RUN)
    b = _write(tmp_path, "b.toml", {**RUN, "load": {"kind": "free"}})
    procs = [_spheroid(["run", str(c), "--out", "same", "--quiet"], tmp_path) for c in (a, b)]
    results = [(p.wait(timeout=300), *p.communicate()) for p in procs]
    codes = sorted(r[0] for r in results)
    assert codes == [0, 2], results
    loser = next(r for r in results if r[0] == 2)
    assert "Traceback" not in loser[2] and len(loser[2].strip().splitlines()) == 1
    assert ("being written by another" in loser[2]
            or "holds the results of an earlier `spheroid run`" in loser[2])
    winner = procs[[r[0] for r in results].index(0)]
    summary = json.loads((tmp_path / "same" / "summary.json").read_text())
    config = (tmp_path / "same" / "config.toml").read_text()
    assert ("gel" in summary["load"]["kind"]) == (winner is procs[0])
    assert ('kind = "gel"' in config) == (winner is procs[0])
    assert not lock_path(tmp_path / "same").exists()


def test_another_configuration_is_not_resumed_into_a_fit_folder(tmp_path):
    out = tmp_path / "F"
    a = _write(tmp_path, "A.toml", FIT)
    other = json.loads(json.dumps(FIT))
    other["stage"][0]["parameters"]["eta"]["high"] = 1.5
    other["solver"]["N"] = 14
    b = _write(tmp_path, "B.toml", other)
    base = ["--out", str(out), "--quiet", "--workers", "1", "--no-figures"]
    assert _call(["fit", str(a), *base])[0] == 0
    before = _snapshot(out)
    rc, err = _call(["fit", str(b), *base])
    assert rc == 2 and "another configuration" in err, err
    assert "eta.high: 1.0 -> 1.5" in err and "solver.N: 12 -> 14" in err
    assert _snapshot(out) == before
    rc, _ = _call(["fit", str(a), *base])        # the same configuration resumes
    assert rc == 0
    assert json.loads((out / "summary.json").read_text())["simulated"] == 0
    rc, _ = _call(["fit", str(b), *base, "--overwrite"])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stages"][0]["solver"]["N"] == 14


# ------------------------------------------------------------------ column headers
def test_a_fit_of_a_misnamed_or_headerless_file_is_refused_and_columns_reads_it(tmp_path):
    cfg = json.loads(json.dumps(FIT))
    csv = tmp_path / "mine.csv"
    cfg["stage"][0]["curves"] = [{"file": "mine.csv", "condition": "mine"}]
    for text, what in (("t_dya,raduis_um\n0,50\n2,60\n", "unit 'dya'"),
                       ("t_day,raduis_um\n0,50\n2,60\n", "did you mean 'radius_um'"),
                       ("0,100\n2,120\n", "no header line")):
        csv.write_text(text)
        rc, err = _call(["fit", str(_write(tmp_path, "f.toml", cfg)), "--out",
                         str(tmp_path / "o"), "--quiet"])
        assert rc == 2 and what in err and "mine.csv, line 1" in err, err
        assert not (tmp_path / "o").exists()
    cfg["stage"][0]["curves"][0]["columns"] = ["t_day", "diameter_um"]
    from spheroid.calibration.config import load_fit_config

    with pytest.warns(sp.SpheroidWarning, match="halved"):
        fit = load_fit_config(_write(tmp_path, "f.toml", cfg))
    assert fit.stages[0].targets[0].curve.R.tolist() == [50.0, 60.0]


# ------------------------------------------------------------------ interrupts
def _interrupt_then_rerun(tmp_path, args, delay):
    """Run ``args`` into DIR, SIGINT after ``delay`` s, then rerun into the same DIR."""
    p = _spheroid(args, tmp_path)
    time.sleep(delay)
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=120)
    latency = time.perf_counter() - sent
    return p.returncode, err, latency


def _fit_result(folder: Path) -> dict:
    s = json.loads((folder / "summary.json").read_text())
    return {"parameters": s["parameters"], "ERR": s["ERR"], "AICc": s["AICc"],
            "evaluations": s["evaluations"],
            "best": (folder / "best_parameters.toml").read_text()}


@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow),
                                  pytest.param(2, marks=pytest.mark.slow)])
def test_ctrl_c_at_a_random_moment_of_a_fit_then_rerun_is_identical(tmp_path, seed):
    """SIGINT at a random moment of the search: one line, exit 130, no traceback; the
    rerun into the same folder resumes, and its results are those of an uninterrupted
    fit, bit for bit."""
    cfg = json.loads(json.dumps(FIT))
    cfg["solver"] = {"N": 200, "dt_max": 0.01}
    cfg["stage"][0]["search"] = {"method": "grid",
                                 "grid": {"points": 12, "levels": 1, "refine_points": 3}}
    _write(tmp_path, "f.toml", cfg)
    ref = tmp_path / "ref"
    t0 = time.perf_counter()
    rc, err = _call(["fit", str(tmp_path / "f.toml"), "--out", str(ref), "--quiet",
                     "--workers", "1", "--no-figures"])
    wall = time.perf_counter() - t0
    assert rc == 0, err
    args = ["fit", "f.toml", "--out", "cut", "--quiet", "--workers", "1", "--no-figures"]
    p = _spheroid(args, tmp_path)
    lock = lock_path(tmp_path / "cut")   # taken just before the fit starts computing
    deadline = time.time() + 120
    while not lock.exists() and time.time() < deadline and p.poll() is None:
        time.sleep(0.01)
    time.sleep(random.Random(seed).uniform(0.0, wall))
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=120)
    assert "Traceback" not in err and "emcee" not in err
    # 0: finished before the signal; -2: the signal came while the interpreter was
    # exiting (Python has given SIGINT back to the system then; the results are written)
    assert p.returncode in (0, 130, -signal.SIGINT), err
    if p.returncode == -signal.SIGINT:
        assert (tmp_path / "cut" / "summary.json").exists()
    if p.returncode == 130:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("spheroid fit: interrupted; the "
                                                       "finished work is kept in"), err
    p = _spheroid(args, tmp_path)
    _, err2 = p.communicate(timeout=300)
    assert p.returncode == 0 and "Traceback" not in err2, err2
    assert _fit_result(tmp_path / "cut") == _fit_result(ref)


def test_ctrl_c_stops_a_long_single_run_within_a_second_and_leaves_nothing(tmp_path):
    """N = 40000 for 30 days takes many minutes; the interrupt is seen within ~1 s (the loop
    returns to Python every ~0.2 s), one line, exit 130, no folder; the run warned of
    its cost first."""
    cfg = {**RUN, "solver": {"N": 40000}, "time": {"t_end": 30.0, "output_interval": 1.0}}
    _write(tmp_path, "big.toml", cfg)
    p = _spheroid(["run", "big.toml", "--out", "big"], tmp_path)
    deadline = time.time() + 120
    seen = ""
    while "spheroid run: t =" not in seen and time.time() < deadline:  # compiled, running
        seen += p.stderr.readline()
    time.sleep(1.0)
    sent = time.perf_counter()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    latency = time.perf_counter() - sent
    err = seen + err
    assert p.returncode == 130, err
    assert "may take roughly" in err and "Traceback" not in err
    assert err.strip().splitlines()[-1] == "spheroid run: interrupted; nothing was written " \
        "to 'big'"
    assert latency < 5.0, latency   # stop <= 0.2 s + interpreter exit on a loaded machine
    assert not (tmp_path / "big").exists()


# ------------------------------------------------------------------ imports
def test_a_py_file_beside_a_configuration_is_never_run(tmp_path):
    (tmp_path / "evil.py").write_text(
        "open('RAN', 'w').write('the configuration ran code')\nLAW = None\n")
    cfg = {**RUN, "growth": {"law": "evil:LAW"}}
    _write(tmp_path, "c.toml", cfg)
    for extra in ([], ["--allow-import"]):
        p = _spheroid(["run", "c.toml", "--out", "o", "--quiet", *extra], tmp_path)
        _, err = p.communicate(timeout=120)
        assert p.returncode == 2 and "Traceback" not in err, err
        assert not (tmp_path / "RAN").exists() and not (tmp_path / "o").exists()
        assert ("--allow-import" in err) if not extra else ("current folder" in err), err


# ------------------------------------------------------------------ the time loop's chunks
@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_the_loop_returning_to_python_in_chunks_changes_nothing(backend, monkeypatch):
    """The loop pauses every few steps (here every 16; normally ~0.2 s) for progress and
    Ctrl-C; the solution is bit-identical to one uninterrupted call, and progress is
    reported along the way."""
    from spheroid.radial.solvers import stepping

    ps = sp.parameter_set("table1-incompressible")
    opts = sp.SolverOptions(N=24, backend=backend)
    seen = []
    monkeypatch.setattr(stepping, "_CHUNK_FIRST", 16)
    monkeypatch.setattr(stepping, "_CHUNK_SECONDS", 1e-6)
    a = sp.simulate(ps.parameters, sp.Gel(c_H=0.3), 75.0, 6.0, options=opts,
                    progress=lambda t, t_end: seen.append(t))
    monkeypatch.setattr(stepping, "_CHUNK_FIRST", 1 << 30)
    b = sp.simulate(ps.parameters, sp.Gel(c_H=0.3), 75.0, 6.0, options=opts)
    assert a.status == b.status == "success"
    np.testing.assert_array_equal(a.R, b.R)
    np.testing.assert_array_equal(a.fields["c"], b.fields["c"])
    assert a.stats["n_steps"] == b.stats["n_steps"]
    assert len(seen) > 5 and seen == sorted(seen) and 0 < seen[0] < 6.0


def test_a_cost_warning_only_for_runs_that_take_long():
    from spheroid.radial.solvers.cost import cost_warning, estimate_seconds

    assert cost_warning(sp.SolverOptions(), 30.0) is None
    assert estimate_seconds(sp.SolverOptions(), 30.0) < 0.1
    text = cost_warning(sp.SolverOptions(N=100_000), 30.0)
    assert text and "N = 100000" in text and "N^2" in text
    # the N^2 growth of the CFL-bound regime
    big, bigger = (estimate_seconds(sp.SolverOptions(N=n), 30.0) for n in (10_000, 20_000))
    assert bigger / big == pytest.approx(4.0, rel=1e-6)


def test_a_folder_in_an_unwritable_place_is_locked_from_inside(tmp_path, monkeypatch):
    """An existing folder whose parent cannot be written holds its own lock file, which
    is not taken for a user's file and survives --overwrite."""
    import spheroid.cli._lock as lock_module
    from spheroid.cli._output import prepare_output

    out = tmp_path / "o"
    out.mkdir()
    real = os.access
    monkeypatch.setattr(lock_module.os, "access",
                        lambda p, mode: False if Path(p) == tmp_path else real(p, mode))
    assert lock_path(out) == out / lock_module.INSIDE
    with prepare_output(out, kind="fit") as folder:
        assert folder.fresh and (out / lock_module.INSIDE).exists()
        with pytest.raises(sp.ConfigError, match="being written by another"):
            prepare_output(out, kind="fit")
        (out / "evaluations.jsonl").write_text("{}\n")
    assert not (out / lock_module.INSIDE).exists()
    with prepare_output(out, kind="fit", overwrite=True):
        assert (out / lock_module.INSIDE).exists()
        assert not (out / "evaluations.jsonl").exists()
