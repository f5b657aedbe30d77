"""Cost of one log-posterior point of the 983b fits: radius only (baseline) against
radius + inhibited + necrotic fractions, and what dominates it.

For the bundled ``browning983b-radius-paper`` and ``browning983b-structure-paper`` fits
(all 6063 / 6975 spheroid values, four seeding densities, one simulation each), the same
parameter point is evaluated ``--repeats`` times in this process (compiled path, the
fit's solver settings N = 40, dt_max = 0.05). Printed per problem: wall time per point,
the time in the compiled time loop (``Solution.stats['wall_s']``, summed over the four
simulations) and the rest (setup, saved fields, observables, likelihood sums), and the
projected sampler cost: walkers x steps x point / workers.

Usage::

    python benchmarks/structure_cost.py              # ~20 s
    python benchmarks/structure_cost.py --repeats 50 --walkers 52 --steps 3000
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

from spheroid import runner  # noqa: E402
from spheroid.fitting import problem as fp  # noqa: E402
from spheroid.fitting.config import load_fit_config, paper_fit_path  # noqa: E402
from spheroid.fitting.run import stage_problem  # noqa: E402

POINT = {"eta": 0.12, "k": 15.9, "gamma_c": 1.9, "L": 94.0, "c_i": 0.43, "c_n": 0.21,
         "R0_1250": 15.6, "R0_2500": 121.0, "R0_5000": 154.5, "R0_10000": 192.6}


def measure(name: str, repeats: int) -> dict[str, float]:
    cfg = load_fit_config(paper_fit_path(name))
    pr = stage_problem(cfg, cfg.stages[0], {})
    x = [POINT[n] for n in pr.names]
    loop = []
    real = runner.run_point

    def timed(spec):
        res = real(spec)
        if res.solution is not None:
            loop.append(float(res.solution.stats.get("wall_s", 0.0)))
        return res

    fp.run_point = timed
    fp.evaluate_point(pr, x)          # compile / warm up
    loop.clear()
    t0 = time.perf_counter()
    for _ in range(repeats):
        rec = fp.evaluate_point(pr, x)
    wall = (time.perf_counter() - t0) / repeats
    fp.run_point = real
    assert rec["status"] == "success", rec["message"]
    return {"n": pr.n, "m": pr.m, "point_s": wall,
            "loop_s": (sum(loop) / repeats) if loop else float("nan")}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--walkers", type=int, default=52)
    ap.add_argument("--steps", type=int, default=3000, help="sampler steps to project")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args()
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    base = measure("browning983b-radius-paper", a.repeats)
    joint = measure("browning983b-structure-paper", a.repeats)
    for label, r in (("R only (baseline)", base), ("R + phi + eta", joint)):
        proj = a.walkers * a.steps * r["point_s"] / a.workers
        loop = (f"{1e3 * r['loop_s']:.1f} ms in the compiled loop"
                if np.isfinite(r["loop_s"]) else "loop time not reported (radius path)")
        print(f"{label:18s} n = {r['n']:5d}, m = {r['m']:2d}: {1e3 * r['point_s']:6.1f} ms "
              f"per point ({loop}); {a.walkers} walkers x {a.steps} steps on "
              f"{a.workers} workers: {proj / 60:.0f} min")
    print(f"joint / baseline: {joint['point_s'] / base['point_s']:.2f}x per point")


if __name__ == "__main__":
    main()
