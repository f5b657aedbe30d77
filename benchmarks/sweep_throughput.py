"""Throughput of the sweep engine against worker count, before and after chunking.

The sweep: a grid over k and c_H of Table 1 incompressible gel-confined growth (R0 =
50 µm, 25 days) at the settings of 10⁻⁴ accuracy (``settings.json``, case t1-inc-gel0.7:
made by ``accuracy.py``). Measured in one run:

* the single-simulation time *t₁* (median of timed calls in this process) — the
  reference: the target is ≥ 1.8 / *t₁* simulations/s on 2 processes;
* the serial engine (same points, into a store);
* the process pool and a Dask local cluster with 1 and 2 workers, *before* (one point
  per task and no prefetch: the engine's behaviour without chunks) and *after*
  (automatic chunks, the next chunk sent while a worker runs its current one), and
  both executors at the *same* fixed chunk size; every store bitwise equal to the serial
  one;
* the per-task overhead *o* of each executor (the probe: the fastest round trip of an
  empty task) and the parent's cost per point *p* (a near-zero-cost task through the
  engine and store);
* a cost model fitted from those figures that predicts larger worker counts:

      throughput(W, n) = min( W / (c + o / n),  1 / p )

  with *c* the cost of a simulation inside a worker, *n* the chunk size: W workers each
  pay o once per chunk, and the single parent (results, store) caps the rate at 1 / p.

Usage::

    python benchmarks/sweep_throughput.py            # 1,000 points
    python benchmarks/sweep_throughput.py --quick    # 200 points
    python benchmarks/sweep_throughput.py --json out.json
    python benchmarks/sweep_throughput.py --pair 5   # only pool vs Dask at chunk 32, 5 times

``--pair R`` times the process pool and the Dask local cluster (2 workers each) on the
same sweep at the same chunk size R times, alternating which goes first; both executors
are started and run through real points (solver loaded, batch contexts built) before the
clock starts. Per run it prints, besides the rate: the CPU per simulation in the workers'
task threads, in the worker processes and in the parent; the workers' idle time before
their first point, between points (and the waits > 2 ms) and after their last; the CPU
time other processes and the hypervisor (steal) took meanwhile; and the share of the
free core time (2 × wall − others − steal) spent simulating, which compares the two
executors whatever else the machine runs and however fast it runs at the moment.

Timings on a machine shared with other work are not meaningful (the load average is
printed at the start and end); rerun on a quiet one.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

# one core per process (as benchmarks/run.py): threaded BLAS would spin in workers
for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
             "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

_HERE = Path(__file__).resolve().parent
_SRC = _HERE.parent / "src"
if (_SRC / "spheroid").is_dir() and str(_SRC) not in sys.path:
    sys.path.insert(0, str(_SRC))

_CASE = "t1-inc-gel0.7"


def _settings(tol: str) -> dict:
    s = json.loads((_HERE / "settings.json").read_text())[_CASE]["settings"][tol]
    return {"N": int(s["N"]), "dt_max": float(s["dt_max"]), "rel_error": s["rel_error"]}


def _task(N: int, dt_max: float, model: str = "incompressible"):
    from spheroid.sweeps import SimulationTask

    base = {"model": model, "parameter_set": f"table1-{model}",
            "initial": {"R0": 50.0}, "load": {"kind": "gel", "c_H": 0.32},
            "time": {"t_end": 25.0, "output_interval": 1.0},
            "solver": {"N": N, "dt_max": dt_max}}
    return SimulationTask.from_config(base, names=("parameters.k", "load.c_H"))


def _design(n_points: int):
    from spheroid.sweeps import grid

    n_c = 20 if n_points >= 200 else 10
    return grid({"parameters.k": {"min": 1.5, "max": 3.5, "num": max(1, n_points // n_c)},
                 "load.c_H": {"min": 0.1, "max": 0.82, "num": n_c}})


def _executor(kind: str, workers: int, chunk, dask_config=None):
    from spheroid.sweeps import DaskExecutor, ProcessExecutor, SerialExecutor

    if kind == "serial":
        return SerialExecutor(chunk)
    if kind == "process":
        return ProcessExecutor(workers, chunk=chunk)
    return DaskExecutor(workers=workers, chunk=chunk, dask_config=dask_config)


def _cpu_seconds() -> tuple[float, float]:
    """CPU time [s] used so far by this process (all its threads: engine, store and, for
    a local Dask cluster, scheduler and nannies) and by its live child processes (the
    workers). Unlike wall times, these hardly depend on what else the machine runs."""
    import psutil

    me = psutil.Process()
    own = me.cpu_times()
    kids = 0.0
    for child in me.children(recursive=True):
        try:
            t = child.cpu_times()
        except psutil.Error:  # exited meanwhile
            continue
        kids += t.user + t.system
    return own.user + own.system, kids


def _sweep(task, design, ex, store: Path) -> dict:
    """One sweep; the executor is opened first so that starting workers or a cluster is
    timed apart from the sweep."""
    from spheroid.sweeps import open_results, run_sweep

    t0 = time.perf_counter()
    if hasattr(ex, "open"):
        ex.open()
        if ex.name == "process":  # start the workers now: a null map
            from spheroid.sweeps import null_task

            list(ex.map(null_task, [(i, {}) for i in range(ex.workers)], 0, 1))
            ex.chunk.cost = None  # forget the null task's cost
            ex.chunk.largest = 0
    t1 = time.perf_counter()
    cpu0 = _cpu_seconds()
    s = run_sweep(task, design, store, executor=ex, progress=False)
    wall = time.perf_counter() - t1
    cpu1 = _cpu_seconds()
    ds = open_results(store)
    n = max(1, s.n_run)
    out = {"points": s.n_run, "wall_s": wall, "per_s": s.n_run / wall,
           "parent_cpu_ms": 1e3 * (cpu1[0] - cpu0[0]) / n,
           "workers_cpu_ms": 1e3 * (cpu1[1] - cpu0[1]) / n,
           "failed": s.n_failed, "startup_s": t1 - t0,
           "in_worker_ms": 1e3 * float(np.nanmean(ds.wall_s.values)),
           "overhead_ms": 1e3 * ex.chunk.overhead if ex.chunk.overhead else None,
           "largest_chunk": ex.chunk.largest, "executor": s.executor}
    if hasattr(ex, "close"):
        ex.close()
    return out


def _same(a: Path, b: Path) -> bool:
    from spheroid.sweeps import open_results

    x, y = open_results(a), open_results(b)
    return all(np.array_equal(x[v].values, y[v].values, equal_nan=True)
               for v in ("R", "R_final", "R_max", "n_steps")) and \
        bool((x.status.values == y.status.values).all())


def _single_time(task, design, repeats: int, clock=time.perf_counter) -> float:
    """Median time of one lone point (``task(point)``) by ``clock``: wall time, or CPU
    time (``time.process_time``, which hardly depends on the machine's load)."""
    pts = [design.point(i) for i in np.linspace(0, len(design) - 1, repeats).astype(int)]
    times = []
    for p in pts:
        t0 = clock()
        task(p)
        times.append(clock() - t0)
    return statistics.median(times)


def _batch_saving(task, design, repeats: int = 3, n: int = 60) -> dict:
    """CPU time per simulation [s] of the same points as lone ``spheroid.simulate`` calls
    (the point's inputs, model object, kernels and Solution made per call: the path
    before the batch entry) and as rows of one batch (``SimulationTask.batch``: one
    context), best of ``repeats`` rounds (the two alternating first), paired in one
    process; and the model set-up per row alone: ``make_model`` against the context's
    reused model object (``BatchContext._model_for``)."""
    import spheroid as sp
    from spheroid.radial.simulate import make_model
    from spheroid.radial.solvers.batch import context_for

    pts = [design.point(i) for i in np.linspace(0, len(design) - 1, n).astype(int)]
    grid = task.time

    def lone():
        for p in pts:
            a = task.inputs(p)
            sp.simulate(a["parameters"], a["load"], a["R0"], float(grid[-1]),
                        model=a["model"], options=task.options, t_eval=grid,
                        output_interval=None, growth=task.growth,
                        growth_parameters=a["growth_parameters"])

    def rows():
        for _ in task.batch(pts):
            pass

    best = {"lone": math.inf, "rows": math.inf}
    for r in range(repeats):
        for name, fn in (("lone", lone), ("rows", rows))[::1 if r % 2 == 0 else -1]:
            c0 = time.process_time()
            fn()
            best[name] = min(best[name], (time.process_time() - c0) / len(pts))
    a = [task.inputs(p) for p in pts]
    ctx = context_for(a[0]["model"], task.options, grid, growth=task.growth)
    theta = ctx.law.theta()
    ctx._model_for(a[0]["parameters"], theta)  # the context's model object
    k = 20
    c0 = time.process_time()
    for _ in range(k):
        for x in a:
            make_model(x["model"], x["parameters"], task.options, growth=task.growth)
    c1 = time.process_time()
    for _ in range(k):
        for x in a:
            ctx._model_for(x["parameters"], theta)
    c2 = time.process_time()
    return {"lone_simulate_cpu_ms": 1e3 * best["lone"], "batch_row_cpu_ms": 1e3 * best["rows"],
            "make_model_cpu_ms": 1e3 * (c1 - c0) / (k * len(a)),
            "context_model_cpu_ms": 1e3 * (c2 - c1) / (k * len(a))}


def _parent_cost(folder: Path, n: int) -> float:
    """Seconds per point the parent spends (results, store) on a near-zero-cost task."""
    from spheroid.sweeps import ProcessExecutor, StandInTask, grid, run_sweep

    ex = ProcessExecutor(2)
    d = grid({"a": np.arange(float(n))})
    t0 = time.perf_counter()
    run_sweep(StandInTask(), d, folder / "parent.zarr", executor=ex, progress=False)
    return (time.perf_counter() - t0) / n


class Timed:
    """A task wrapper that adds, per point, when it ran in which worker and the CPU time
    of its thread (keys ``_pid``, ``_t0``, ``_t1``, ``_cpu``; the store skips keys
    starting with ``_``) — the diagnosis of the pool-vs-Dask pairs (idle gaps, the end
    of the sweep, CPU per simulation in the task thread)."""

    def __init__(self, task):
        self.task = task
        for name in ("output_coords", "output_dims", "output_attrs", "config_dict",
                     "sweep_name"):
            if hasattr(task, name):
                setattr(self, name, getattr(task, name))

    def __call__(self, point):
        return next(iter(self.batch([point])))

    def batch(self, points):
        pid = os.getpid()
        t0, c0 = time.perf_counter(), time.thread_time()
        for out in self.task.batch(points):
            t1, c1 = time.perf_counter(), time.thread_time()
            yield {**out, "_pid": pid, "_t0": t0, "_t1": t1, "_cpu": c1 - c0}
            t0, c0 = time.perf_counter(), time.thread_time()


def _recording(ex):
    """An executor proxy that keeps the ``_`` keys of every outcome (the timeline)."""
    from spheroid.sweeps import Executor

    class Recording(Executor):
        def __init__(self, ex):
            self.ex, self.name, self.chunk = ex, ex.name, ex.chunk
            self.timeline: list[tuple[int, float, float, float, float]] = []

        def describe(self) -> str:
            return self.ex.describe()

        def map(self, task, items, retries=2, chunk=None):
            for index, out, attempts in self.ex.map(task, items, retries, chunk):
                if "_pid" in out:
                    self.timeline.append((out["_pid"], out["_t0"], out["_t1"],
                                          out["_cpu"], time.perf_counter()))
                yield index, out, attempts

    return Recording(ex)


def _machine_jiffies() -> tuple[float, float]:
    """(busy, steal) CPU seconds of the whole machine so far (/proc/stat)."""
    try:
        f = [float(x) for x in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    except OSError:
        return math.nan, math.nan
    hz = os.sysconf("SC_CLK_TCK")
    user, nice, system, _idle, _iow, irq, softirq, steal = f[:8]
    return (user + nice + system + irq + softirq) / hz, steal / hz


def _thread_cpu() -> dict[str, float]:
    """CPU seconds so far of this process's threads, summed by thread name (digits
    dropped: zarr's and asyncio's pools, Dask's scheduler and client loops, ...)."""
    import re
    import threading

    import psutil

    names = {t.native_id: re.sub(r"[-_ ]?\d+$", "", t.name) for t in threading.enumerate()}
    out: dict[str, float] = {}
    for t in psutil.Process().threads():
        name = names.get(t.id, "(not a Python thread)")
        out[name] = out.get(name, 0.0) + t.user_time + t.system_time
    return out


def _warm_executor(ex, task, design, workers: int) -> None:
    """Open ``ex`` and run every worker through real points before the clock starts
    (processes started, solver loaded, each worker's batch context built), the same for
    both executors; then forget the measured costs."""
    ex.open()
    pts = [(i, design.point(i)) for i in range(4 * workers)]
    list(ex.map(task, pts, 0, 1))
    ex.chunk.cost, ex.chunk.largest = None, 0


def _timeline_stats(timeline, t_start: float, t_end: float) -> dict:
    """Per worker: busy time (sum of its points' wall), CPU in the task thread, the idle
    time before its first point, between points, and after its last point until the
    sweep ended (the tail)."""
    by: dict[int, list] = {}
    for pid, t0, t1, cpu, _ in timeline:
        by.setdefault(pid, []).append((t0, t1, cpu))
    busy = cpu = first = tail = 0.0
    n = 0
    gaps: list[float] = []
    for rows in by.values():
        rows.sort()
        busy += sum(t1 - t0 for t0, t1, _ in rows)
        cpu += sum(c for _, _, c in rows)
        first += rows[0][0] - t_start
        gaps += [max(0.0, b[0] - a[1]) for a, b in zip(rows, rows[1:], strict=False)]
        tail += t_end - rows[-1][1]
        n += len(rows)
    n = max(1, n)
    big = sorted(g for g in gaps if g > 2e-3)  # waits between chunks, not a send
    return {"workers_seen": len(by), "task_wall_ms": 1e3 * busy / n,
            "task_cpu_ms": 1e3 * cpu / n, "idle_start_s": first,
            "idle_gaps_s": sum(gaps), "idle_tail_s": tail, "long_gaps": len(big),
            "long_gap_median_ms": 1e3 * big[len(big) // 2] if big else 0.0,
            "long_gap_max_ms": 1e3 * big[-1] if big else 0.0}


def _paired(task, design, kind: str, workers: int, chunk: int, store: Path) -> dict:
    """One timed sweep of the pool-vs-Dask pair: warmed executor, the Timed task, CPU of
    this process, its children and the rest of the machine over the sweep."""
    from spheroid.sweeps import run_sweep

    ex = _executor(kind, workers, chunk)
    timed = Timed(task)
    _warm_executor(ex, timed, design, workers)
    rec = _recording(ex)
    m0, s0 = _machine_jiffies()
    cpu0, th0 = _cpu_seconds(), _thread_cpu()
    t_start = time.perf_counter()
    s = run_sweep(timed, design, store, executor=rec, progress=False)
    t_end = time.perf_counter()
    cpu1, th1 = _cpu_seconds(), _thread_cpu()
    m1, s1 = _machine_jiffies()
    ex.close()
    wall = t_end - t_start
    n = max(1, s.n_run)
    ours = (cpu1[0] - cpu0[0]) + (cpu1[1] - cpu0[1])
    out = {"kind": kind, "points": s.n_run, "wall_s": wall, "per_s": s.n_run / wall,
           "parent_cpu_ms": 1e3 * (cpu1[0] - cpu0[0]) / n,
           "workers_cpu_ms": 1e3 * (cpu1[1] - cpu0[1]) / n,
           "other_cpu_s": (m1 - m0) - ours, "steal_s": s1 - s0, "failed": s.n_failed,
           "parent_threads_ms": {k: 1e3 * (v - th0.get(k, 0.0)) / n for k, v in th1.items()
                                 if v - th0.get(k, 0.0) > 1e-3}}
    out.update(_timeline_stats(rec.timeline, t_start, t_end))
    # simulations per core-second the sweep had: the 2 cores' time less what other
    # processes and the hypervisor (steal) took meanwhile
    free = 2.0 * wall - max(0.0, out["other_cpu_s"]) - max(0.0, out["steal_s"])
    out["per_free_core_s"] = s.n_run / free if free > 0 else math.nan
    # the share of that time spent simulating (in the workers' task threads): how much of
    # the cores it had the executor turned into simulations, whatever the machine's speed
    out["sim_share"] = s.n_run * 1e-3 * out["task_cpu_ms"] / free if free > 0 else math.nan
    return out


def pairs(args, task, design, t1: float) -> dict:
    """``--pair R``: only the pool-vs-Dask comparison at the same chunk, R times, the
    order alternating (pool first, then Dask first, ...), each store checked bitwise
    against a serial one."""
    res: dict = {"pairs": []}
    with tempfile.TemporaryDirectory(prefix="sweep-pair-") as tmp:
        folder = Path(tmp)
        ref = folder / "serial.zarr"
        _sweep(task, design, _executor("serial", 1, None), ref)
        for rep in range(args.pair):
            order = ("process", "dask") if rep % 2 == 0 else ("dask", "process")
            pair = {}
            for kind in order:
                store = folder / f"{kind}-{rep}.zarr"
                r = _paired(task, design, kind, 2, args.same_chunk, store)
                r["bitwise_equal_serial"] = _same(ref, store)
                pair[kind] = r
                print(f"  pair {rep + 1} {kind:8s} chunk {args.same_chunk}: "
                      f"{r['per_s']:6.1f} sims/s = {r['per_s'] * t1:4.2f} / t1; CPU per "
                      f"sim: task thread {r['task_cpu_ms']:.2f} ms (wall "
                      f"{r['task_wall_ms']:.2f}), workers {r['workers_cpu_ms']:.2f}, parent "
                      f"{r['parent_cpu_ms']:.2f}; idle per sweep: start "
                      f"{r['idle_start_s']:.2f} s, gaps {r['idle_gaps_s']:.2f} s ({r['long_gaps']} "
                      f"> 2 ms, median {r['long_gap_median_ms']:.1f} ms, max "
                      f"{r['long_gap_max_ms']:.0f} ms), tail "
                      f"{r['idle_tail_s']:.2f} s (sum over workers); rest of the machine "
                      f"{r['other_cpu_s']:.1f} s CPU, steal {r['steal_s']:.1f} s; share of "
                      f"the free core time spent simulating {r['sim_share']:.3f}; "
                      f"bitwise = serial: {r['bitwise_equal_serial']}", flush=True)
            pair["ratio"] = pair["dask"]["per_s"] / pair["process"]["per_s"]
            pair["ratio_free"] = (pair["dask"]["per_free_core_s"]
                                  / pair["process"]["per_free_core_s"])
            pair["ratio_share"] = pair["dask"]["sim_share"] / pair["process"]["sim_share"]
            print(f"pair {rep + 1}: Dask / pool = {pair['ratio']:.3f} (per free core-second "
                  f"{pair['ratio_free']:.3f}; share simulating {pair['ratio_share']:.3f})",
                  flush=True)
            res["pairs"].append(pair)
    ratios = [p["ratio"] for p in res["pairs"]]
    res["ratio_mean"], res["ratio_min"], res["ratio_max"] = (
        statistics.fmean(ratios), min(ratios), max(ratios))
    res["ratio_median"] = statistics.median(ratios)
    free = [p["ratio_free"] for p in res["pairs"]]
    res["ratio_free_median"] = statistics.median(free)
    share = [p["ratio_share"] for p in res["pairs"]]
    res["ratio_share_median"] = statistics.median(share)
    pool = ", ".join(f"{p['process']['per_s'] * t1:.2f}" for p in res["pairs"])
    print(f"Dask / pool at chunk {args.same_chunk}, 2 workers, {len(ratios)} pairs: median "
          f"{res['ratio_median']:.3f}, mean {res['ratio_mean']:.3f}, range "
          f"{res['ratio_min']:.3f}-{res['ratio_max']:.3f} (target >= 0.90); per free "
          f"core-second: median {res['ratio_free_median']:.3f}, range {min(free):.3f}-"
          f"{max(free):.3f}; share of the free core time spent simulating: median "
          f"{res['ratio_share_median']:.3f}, range {min(share):.3f}-{max(share):.3f}; the "
          f"pool: {pool} x 1/t1", flush=True)
    return res


def model(W: int, c: float, o: float, n: int, p: float) -> float:
    """Predicted simulations/s of W workers (see the module docstring)."""
    return min(W / (c + o / max(1, n)), 1.0 / p)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="200 points instead of 1,000")
    ap.add_argument("--points", type=int, default=None)
    ap.add_argument("--tol", default="1e-04", help="accuracy of settings.json (1e-03, "
                    "1e-04)")
    ap.add_argument("--executors", default="process,dask")
    ap.add_argument("--same-chunk", type=int, default=32,
                    help="fixed chunk size of the like-for-like comparison")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    ap.add_argument("--pair", type=int, default=0, metavar="R",
                    help="time only the pool-vs-Dask pair at --same-chunk, R times "
                    "(alternating order), with the diagnosis of each run")
    args = ap.parse_args(argv)
    n_points = args.points or (200 if args.quick else 1000)
    st = _settings(args.tol)
    task, design = _task(st["N"], st["dt_max"]), _design(n_points)
    executors = [e.strip() for e in args.executors.split(",") if e.strip()]
    res: dict = {"points": len(design), "accuracy": args.tol, "settings": st,
                 "case": _CASE, "cpu_count": os.cpu_count(),
                 "python": platform.python_version(), "loadavg_start": os.getloadavg(),
                 "runs": {}}
    print(f"load average at start: {res['loadavg_start']} on {os.cpu_count()} cores",
          flush=True)
    with tempfile.TemporaryDirectory(prefix="sweep-bench-") as tmp:
        folder = Path(tmp)
        task(design.point(0))  # compiled solver loaded, imports done
        t1 = _single_time(task, design, 60)
        res["single_simulation_s"] = t1
        t1_cpu = _single_time(task, design, 60, clock=time.process_time)
        res["single_simulation_cpu_s"] = t1_cpu
        print(f"one simulation ({_CASE}, accuracy {args.tol}: N = {st['N']}, dt_max = "
              f"{st['dt_max']:.4f}): {1e3 * t1:.2f} ms -> reference 1/t1 = {1 / t1:.1f} "
              f"sims/s (CPU time {1e3 * t1_cpu:.2f} ms)", flush=True)
        if args.pair:
            res.update(pairs(args, task, design, t1))
            res["loadavg_end"] = os.getloadavg()
            print(f"load average at end: {res['loadavg_end']}")
            if args.json:
                Path(args.json).write_text(json.dumps(res, indent=2))
            return 0
        b = _batch_saving(task, design)
        res["batch_entry"] = b
        print(f"CPU per simulation: lone spheroid.simulate {b['lone_simulate_cpu_ms']:.2f} ms, "
              f"a row of one batch {b['batch_row_cpu_ms']:.2f} ms (saving "
              f"{1 - b['batch_row_cpu_ms'] / b['lone_simulate_cpu_ms']:.0%}; model set-up per "
              f"row {b['make_model_cpu_ms']:.3f} ms built, {b['context_model_cpu_ms']:.3f} ms "
              f"on the context)", flush=True)
        # the compressible (quasi-static) model: one model object per context as well
        bc = _batch_saving(_task(st["N"], st["dt_max"], "compressible"), design, n=20)
        res["batch_entry_compressible"] = bc
        print(f"compressible, CPU per simulation: lone spheroid.simulate "
              f"{bc['lone_simulate_cpu_ms']:.2f} ms, a row of one batch "
              f"{bc['batch_row_cpu_ms']:.2f} ms (saving "
              f"{bc['lone_simulate_cpu_ms'] - bc['batch_row_cpu_ms']:.2f} ms = "
              f"{1 - bc['batch_row_cpu_ms'] / bc['lone_simulate_cpu_ms']:.1%}; model set-up "
              f"per row {bc['make_model_cpu_ms']:.3f} ms built, "
              f"{bc['context_model_cpu_ms']:.3f} ms on the context)", flush=True)
        ref = folder / "serial.zarr"
        r = _sweep(task, design, _executor("serial", 1, None), ref)
        res["runs"]["serial"] = r
        print(f"serial engine: {r['per_s']:7.1f} sims/s", flush=True)
        from spheroid.sweeps import ChunkPolicy

        # before: one point per task, a worker idle until the parent sends the next
        # (the engine without chunks); after: automatic chunks
        plans = [(kind, w, chunk) for kind in executors for w in (1, 2)
                 for chunk in ("before", None)]
        plans += [(kind, 2, args.same_chunk) for kind in executors]
        if "dask" in executors:  # the same chunks under Dask's own default settings
            plans.append(("dask", 2, f"{args.same_chunk}-daskdefaults"))
        for kind, w, chunk in plans:
            label = f"{kind}-{w}-{'auto' if chunk is None else chunk}"
            dask_config = None
            if chunk == "before":
                chunk = ChunkPolicy(1, prefetch=False)
            elif isinstance(chunk, str):  # Dask's defaults but the engine's fault policy
                chunk, dask_config = args.same_chunk, {
                    "distributed.scheduler.allowed-failures": 0,
                    "distributed.scheduler.worker-saturation": 1.0}
            store = folder / f"{label}.zarr"
            r = _sweep(task, design, _executor(kind, w, chunk, dask_config), store)
            r["bitwise_equal_serial"] = _same(ref, store)
            res["runs"][label] = r
            print(f"{kind:8s} {w} worker(s), chunk {label.split('-', 2)[2]:>6}: "
                  f"{r['per_s']:7.1f} sims/s = {r['per_s'] * t1:5.2f} / t1 "
                  f"({r['per_s'] / w:6.1f} per worker; in-worker "
                  f"{r['in_worker_ms']:.2f} ms/sim; overhead "
                  f"{r['overhead_ms'] if r['overhead_ms'] is not None else float('nan'):.2f}"
                  f" ms/task, largest chunk {r['largest_chunk']}; CPU per sim: parent "
                  f"{r['parent_cpu_ms']:.2f} ms, workers {r['workers_cpu_ms']:.2f} ms; "
                  f"start-up "
                  f"{r['startup_s']:.1f} s; bitwise = serial: {r['bitwise_equal_serial']})",
                  flush=True)
        p = _parent_cost(folder, 20_000)
        res["parent_cost_ms_per_point"] = 1e3 * p
    runs = res["runs"]
    print(f"parent (results + store) per point: {1e3 * p:.3f} ms -> cap "
          f"{1 / p:,.0f} points/s")
    verdict = {}
    if "process-2-auto" in runs:
        ratio = runs["process-2-auto"]["per_s"] * t1
        verdict["process_2_vs_reference"] = ratio
        print(f"process pool, 2 workers, automatic chunks: {ratio:.2f} x 1/t1 "
              f"(target >= 1.8); before chunking: "
              f"{runs['process-2-before']['per_s'] * t1:.2f} x")
    if "dask-2-auto" in runs and "process-2-auto" in runs:
        d = runs["dask-2-auto"]["per_s"] / runs["process-2-auto"]["per_s"]
        same = (runs[f"dask-2-{args.same_chunk}"]["per_s"]
                / runs[f"process-2-{args.same_chunk}"]["per_s"])
        verdict.update(dask_vs_process_auto=d, dask_vs_process_same_chunk=same)
        print(f"Dask local cluster / process pool, 2 workers: automatic chunks {d:.2f}, "
              f"same chunk {args.same_chunk}: {same:.2f} (target >= 0.90); Dask before "
              f"chunking: {runs['dask-2-before']['per_s'] * t1:.2f} x 1/t1")
    # the cost model, from the 2-worker runs with automatic chunks
    pred = {}
    for kind in executors:
        r = runs.get(f"{kind}-2-auto")
        if not r or r["overhead_ms"] is None:
            continue
        c, o, n = 1e-3 * r["in_worker_ms"], 1e-3 * r["overhead_ms"], r["largest_chunk"]
        pred[kind] = {W: model(W, c, o, n, p) for W in (1, 2, 4, 8, 16, 64, 256, 1024)}
        measured = ", ".join(f"W={w}: {runs[f'{kind}-{w}-auto']['per_s']:.0f} measured / "
                             f"{model(w, c, o, n, p):.0f} predicted" for w in (1, 2))
        print(f"cost model {kind} (c = {1e3 * c:.2f} ms, o = {1e3 * o:.3f} ms, n = {n}, "
              f"p = {1e3 * p:.3f} ms): {measured}; predicted " + ", ".join(
                  f"W={W}: {v:,.0f}" for W, v in pred[kind].items() if W > 2) + " sims/s")
        # the same model from CPU times (what a quiet machine with W free cores would
        # give): c = the workers' CPU per simulation, p = the parent's CPU per point
        c_cpu, p_cpu = 1e-3 * r["workers_cpu_ms"], 1e-3 * max(r["parent_cpu_ms"], 1e-3)
        pred[f"{kind}-cpu"] = {W: model(W, c_cpu, o, n, p_cpu)
                               for W in (1, 2, 4, 8, 16, 64, 256, 1024)}
        print(f"cost model {kind} from CPU times (c = {1e3 * c_cpu:.2f} ms, p = "
              f"{1e3 * p_cpu:.3f} ms): predicted " + ", ".join(
                  f"W={W}: {v:,.0f}" for W, v in pred[f"{kind}-cpu"].items())
              + " sims/s")
        for label in (f"{kind}-2-auto", f"{kind}-2-{args.same_chunk}"):
            q = runs[label]
            # every CPU second of the sweep (workers, parent, scheduler) shares 2 cores
            bound = 2.0 / (1e-3 * (q["workers_cpu_ms"] + q["parent_cpu_ms"]))
            verdict[f"{label}_cpu_bound_vs_reference"] = bound * t1_cpu
            print(f"  {label}: CPU-bound rate on 2 free cores 2 / (workers + parent CPU "
                  f"per sim) = {bound:.0f} sims/s = {bound * t1_cpu:.2f} x 1/t1 (CPU)")
    res["verdict"], res["model_predictions"] = verdict, pred
    res["loadavg_end"] = os.getloadavg()
    print(f"load average at end: {res['loadavg_end']}")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
