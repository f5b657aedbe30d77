"""Throughput of the sweep engine: simulations per second with each executor.

Runs the same sweep of simulations (a grid over k and c_H, Table 1 incompressible,
gel-confined growth from R0 = 50 µm: with the compiled backend the paper's 25-day gel
experiment at the default N = 100, with the numpy fallback a short N = 16, 2-day run)
with the serial, process and Dask (local cluster) executors into fresh Zarr stores, and a
sweep of a near-zero-cost task (``null_task``) to measure the engine's scheduling overhead
per point (executor round trip + store write).

The serial executor is the baseline measured in the same run. The first use of the process
executor in a Python process starts its fork server (~1 s: it imports spheroid and loads
the compiled solver once for all workers); that one-off is printed on its own line.
The mean time of one simulation *inside* its worker is printed too: when it exceeds the
serial figure, the workers were competing for cores (other load on the machine), not
waiting on the engine.

Usage::

    python benchmarks/sweep_throughput.py            # 1,000 points, 2 workers
    python benchmarks/sweep_throughput.py --quick    # 100 points
    python benchmarks/sweep_throughput.py --json out.json

Timings on a shared machine are unreliable; rerun on a quiet one.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _backend() -> str:
    try:
        import spheroid.solvers.fast  # noqa: F401
        return "numba"
    except ImportError:
        return "numpy"


def _task(n_grid: int, t_end: float, backend: str):
    from spheroid.sweeps import SimulationTask

    base = {"model": "incompressible", "parameter_set": "table1-incompressible",
            "initial": {"R0": 50.0}, "load": {"kind": "gel", "c_H": 0.32},
            "time": {"t_end": t_end, "output_interval": 1.0},
            "solver": {"N": n_grid, "backend": backend}}
    return SimulationTask.from_config(base, names=("k", "c_H"))


def _design(n_points: int):
    from spheroid.sweeps import grid

    n_c = 25 if n_points >= 250 else 10
    n_k = n_points // n_c
    return grid({"k": {"min": 1.5, "max": 3.5, "num": n_k},
                 "c_H": {"min": 0.1, "max": 0.82, "num": n_c}})


def _executor(name: str, workers: int):
    from spheroid.sweeps import DaskExecutor, ProcessExecutor, SerialExecutor

    if name == "serial":
        return SerialExecutor()
    if name == "process":
        return ProcessExecutor(workers)
    return DaskExecutor(workers=workers)


def _run(task, design, executor, folder: Path, label: str) -> dict:
    from spheroid.sweeps import open_results, run_sweep

    store = folder / f"{label}.zarr"
    t0 = time.perf_counter()
    s = run_sweep(task, design, store, executor=executor, progress=False)
    wall = time.perf_counter() - t0
    in_worker = float(np.nanmean(open_results(store).wall_s.values))
    return {"points": s.n_run, "wall_s": wall, "per_s": s.n_run / wall,
            "failed": s.n_failed, "in_worker_s": in_worker}


def _null_runs(executor_name, workers, design, folder, label, repeat):
    """Fastest of ``repeat`` null sweeps (the least disturbed by other load)."""
    from spheroid.sweeps import null_task

    runs = [_run(null_task, design, _executor(executor_name, workers), folder,
                 f"{label}-{r}") for r in range(repeat)]
    return min(runs, key=lambda r: r["wall_s"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 points instead of 1,000")
    ap.add_argument("--points", type=int, default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--N", type=int, default=None, help="grid intervals of each simulation "
                    "(default 100 with the compiled backend, 16 with numpy)")
    ap.add_argument("--t-end", type=float, default=None, help="days per simulation "
                    "(default 25 with the compiled backend, 2 with numpy)")
    ap.add_argument("--executors", default="serial,process,dask")
    ap.add_argument("--repeat", type=int, default=2, help="null sweeps per size (fastest "
                    "kept)")
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    args = ap.parse_args(argv)
    n_points = args.points or (100 if args.quick else 1000)
    executors = [e.strip() for e in args.executors.split(",") if e.strip()]
    backend = _backend()
    if args.N is None:
        args.N = 100 if backend == "numba" else 16
    if args.t_end is None:
        args.t_end = 25.0 if backend == "numba" else 2.0
    task = _task(args.N, args.t_end, backend)
    design = _design(n_points)
    from spheroid.sweeps import grid

    null_design = grid({"x": np.arange(float(len(design)))})
    n_small = max(2, len(design) // 20)
    small_design = grid({"x": np.arange(float(n_small))})
    results: dict = {"points": len(design), "workers": args.workers, "backend": backend,
                     "N": args.N, "t_end": args.t_end, "cpu_count": os.cpu_count(),
                     "python": platform.python_version(),
                     "loadavg_start": os.getloadavg(), "executors": {}}
    with tempfile.TemporaryDirectory(prefix="sweep-bench-") as tmp:
        folder = Path(tmp)
        # warm up this process (imports of xarray/zarr, the solver's JIT) so that the
        # serial baseline is not charged for them
        task(design.point(0))
        _run(task, grid({"k": [2.5], "c_H": [0.3]}), _executor("serial", 1), folder, "warm")
        if "process" in executors:
            from spheroid.sweeps import ProcessExecutor, null_task

            t0 = time.perf_counter()
            list(ProcessExecutor(1).map(null_task, [(0, {})]))
            results["fork_server_start_s"] = time.perf_counter() - t0
            print(f"process executor fork server start (once per Python process, not in "
                  f"the figures below): {results['fork_server_start_s']:.2f} s", flush=True)
        for name in executors:
            sim = _run(task, design, _executor(name, args.workers), folder, f"sim-{name}")
            null = _null_runs(name, args.workers, null_design, folder, f"null-{name}",
                              args.repeat)
            small = _null_runs(name, args.workers, small_design, folder, f"small-{name}",
                               args.repeat)
            # wall(n) = start-up + n * overhead: two null sweeps give both
            overhead = (null["wall_s"] - small["wall_s"]) / (null["points"] - small["points"])
            startup = max(0.0, small["wall_s"] - small["points"] * overhead)
            steady = sim["points"] / max(1e-9, sim["wall_s"] - startup)
            results["executors"][name] = {
                "simulations": sim, "null": null, "null_small": small,
                "overhead_ms_per_point": 1e3 * overhead, "startup_s": startup,
                "sims_per_s_excluding_startup": steady}
            print(f"{name:8s} {sim['points']} sims in {sim['wall_s']:7.2f} s = "
                  f"{sim['per_s']:7.1f} sims/s end to end ({steady:7.1f} without the "
                  f"{startup:.2f} s start-up; {sim['failed']} failed; "
                  f"{1e3 * sim['in_worker_s']:.1f} ms per sim inside the worker); "
                  f"scheduling overhead {1e3 * overhead:6.2f} ms/point", flush=True)
    base = results["executors"].get("serial")
    if base:
        for r in results["executors"].values():
            r["speedup_vs_serial"] = r["simulations"]["per_s"] / base["simulations"]["per_s"]
        print("speed-up vs serial: " + ", ".join(
            f"{n} {r['speedup_vs_serial']:.2f}x" for n, r in results["executors"].items()))
    serial_cost = base["simulations"]["wall_s"] / base["simulations"]["points"] if base else 0
    print(f"one simulation (serial): {1e3 * serial_cost:.1f} ms; backend {backend}, "
          f"N = {args.N}, t_end = {args.t_end} d; load average at start "
          f"{results['loadavg_start'][0]:.2f} on {os.cpu_count()} cores")
    results["loadavg_end"] = os.getloadavg()
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
