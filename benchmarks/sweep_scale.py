"""A 10⁶-point sweep into its Zarr store: peak memory, throughput, resume, lazy opening.

The physics would take ~1 h of two cores for 10⁶ points (3–6 ms each), so the points run
a near-zero-cost stand-in with the outputs of a simulation
(:class:`spheroid.sweeps.StandInTask`: R on 26 daily times, R_final, status, message):
the engine, the executor and the store — everything whose memory could grow with the
number of points — do exactly what they do for a simulation sweep. Measured:

* the peak resident memory of the sweep's own process and of the whole process tree
  (parent, fork server, workers), sampled every 0.2 s;
* the sweep interrupted after half its points (``stop_after``), then resumed: the second
  run computes exactly the missing half;
* the finished store opened lazily (``xarray.open_zarr``: Dask arrays, nothing read) and
  one reduction over R computed chunk by chunk.

Usage::

    python benchmarks/sweep_scale.py                   # 10^6 points, 2 workers
    python benchmarks/sweep_scale.py --points 100000   # quicker
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import threading
import time
from pathlib import Path

# one core per process (as benchmarks/run.py): threaded BLAS would spin in workers
for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
             "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

_SRC = Path(__file__).resolve().parent.parent / "src"
if (_SRC / "spheroid").is_dir() and str(_SRC) not in sys.path:
    sys.path.insert(0, str(_SRC))


class _PeakMemory:
    """Peak RSS of this process and of its whole process tree, sampled in a thread."""

    def __init__(self, every: float = 0.2):
        self.every, self.parent, self.tree = every, 0, 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        try:
            import psutil
        except ImportError:  # then only ru_maxrss of this process is reported
            return
        me = psutil.Process()
        while not self._stop.is_set():
            try:
                rss = me.memory_info().rss
                tree = rss
                for child in me.children(recursive=True):
                    try:
                        tree += child.memory_info().rss
                    except psutil.Error:
                        pass
            except psutil.Error:
                continue
            self.parent, self.tree = max(self.parent, rss), max(self.tree, tree)
            self._stop.wait(self.every)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        self.parent = max(self.parent, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
                          * 1024)


def main(argv: list[str] | None = None) -> int:
    from spheroid.sweeps import ProcessExecutor, StandInTask, grid, open_results, run_sweep

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=1_000_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None, help="also write the figures to this file")
    args = ap.parse_args(argv)
    n_b = 1000 if args.points >= 1000 else 1
    design = grid({"a": np.linspace(0.0, 1.0, args.points // n_b),
                   "b": np.linspace(0.0, 1.0, n_b)})
    n = len(design)
    res: dict = {"points": n, "workers": args.workers, "cpu_count": os.cpu_count(),
                 "loadavg_start": os.getloadavg()}
    with tempfile.TemporaryDirectory(prefix="sweep-scale-") as tmp:
        store = Path(tmp) / "big.zarr"
        ex = ProcessExecutor(args.workers)
        with _PeakMemory() as mem:
            t0 = time.perf_counter()
            first = run_sweep(StandInTask(), design, store, executor=ex, progress=False,
                              stop_after=n // 2)
            t1 = time.perf_counter()
            second = run_sweep(StandInTask(), design, store, executor=ex, progress=False)
            t2 = time.perf_counter()
        res.update(first_run=first.n_run, resumed_run=second.n_run,
                   skipped_on_resume=second.n_skipped, complete=second.complete,
                   wall_s=t2 - t0, points_per_s=n / (t2 - t0),
                   create_and_first_half_s=t1 - t0, peak_rss_parent_mib=mem.parent / 2**20,
                   peak_rss_tree_mib=mem.tree / 2**20, executor=second.executor)
        t3 = time.perf_counter()
        ds = open_results(store)
        lazy = type(ds["R"].data).__module__.startswith("dask")
        t4 = time.perf_counter()
        mean_final = float(ds["R"].isel(time=-1).mean().compute())
        t5 = time.perf_counter()
        expected = float(np.mean(50.0 * (1.0 + design.values.sum(axis=1) * 25 / 10.0)))
        res.update(open_lazily=lazy, open_s=t4 - t3, reduce_R_s=t5 - t4,
                   mean_R_final=mean_final, mean_R_final_expected=expected,
                   store_mib=sum(f.stat().st_size for f in store.rglob("*") if f.is_file())
                   / 2**20)
    res["loadavg_end"] = os.getloadavg()
    print(f"{n:,} points ({res['first_run']:,} then resumed: {res['resumed_run']:,} "
          f"computed, {res['skipped_on_resume']:,} skipped; complete: {res['complete']}) "
          f"in {res['wall_s']:.1f} s = {res['points_per_s']:,.0f} points/s on "
          f"{res['executor']}")
    print(f"peak memory: sweep process {res['peak_rss_parent_mib']:.0f} MiB; whole "
          f"process tree (parent + fork server + {args.workers} workers) "
          f"{res['peak_rss_tree_mib']:.0f} MiB; store on disk {res['store_mib']:.0f} MiB")
    print(f"opened lazily with xarray/Dask: {res['open_lazily']} ({res['open_s']:.2f} s); "
          f"mean R(25 d) over all points {res['mean_R_final']:.4f} (expected "
          f"{res['mean_R_final_expected']:.4f}) in {res['reduce_R_s']:.2f} s")
    print(f"load average {res['loadavg_start'][0]:.2f} at start, "
          f"{res['loadavg_end'][0]:.2f} at end, on {os.cpu_count()} cores")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2))
    ok = (res["complete"] and res["first_run"] + res["resumed_run"] == n
          and abs(mean_final - expected) < 1e-9 * expected)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
