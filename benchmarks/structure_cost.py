"""Cost of one log-posterior point of the 983b fits: radius only (baseline) against
radius + inhibited + necrotic fractions, and what dominates it.

For the bundled ``browning983b-radius-paper`` and ``browning983b-structure-paper`` fits
(all 6063 / 6975 spheroid values, four seeding densities, one simulation each), the same
parameter point is evaluated ``--repeats`` times in this process (compiled path, the
fit's solver settings N = 40, dt_max = 0.05). Times are CPU times of this process
(``time.process_time``: on a shared machine they do not count the waits for a core, as
wall times would; one thread, so CPU = wall on an idle core). Printed per problem: time per point,
the time in the compiled time loop (the calls of the loop function itself, summed over
the four simulations) and the rest (setup, saved fields, observables, likelihood sums), and the
projected sampler cost: walkers x steps x point / workers.

With ``--baseline-src DIR`` (the ``src`` folder of another version of the package, e.g.
``git worktree add /tmp/base <commit>``), the same measurement runs in child processes
for that version and for this one, alternately (A B A B ...), and both are printed side
by side with the objective value of each, which must agree: the before/after pair of one
run on one machine state.

Usage::

    python benchmarks/structure_cost.py              # ~20 s
    python benchmarks/structure_cost.py --repeats 50 --walkers 52 --steps 3000
    python benchmarks/structure_cost.py --baseline-src /tmp/base/src --rounds 3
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
SRC = str(Path(__file__).resolve().parents[1] / "src")
if "--src" in sys.argv:  # a child process measuring another version of the package
    SRC = sys.argv[sys.argv.index("--src") + 1]
sys.path.insert(0, SRC)


from spheroid.calibration import problem as fp  # noqa: E402
from spheroid.calibration.config import load_fit_config, paper_fit_path  # noqa: E402
from spheroid.calibration.fit import stage_problem  # noqa: E402
from spheroid.radial.solvers import stepping  # noqa: E402

POINT = {"eta": 0.12, "k": 15.9, "gamma_c": 1.9, "L": 94.0, "c_i": 0.43, "c_n": 0.21,
         "R0_1250": 15.6, "R0_2500": 121.0, "R0_5000": 154.5, "R0_10000": 192.6}


def measure(name: str, repeats: int) -> dict[str, float]:
    cfg = load_fit_config(paper_fit_path(name))
    pr = stage_problem(cfg, cfg.stages[0], {})
    x = [POINT[n] for n in pr.names]
    loop = []
    real = stepping.loop_for

    def timed_loop_for(kernels):
        run = real(kernels)

        def timed(*args):
            t0 = time.process_time()
            out = run(*args)
            loop.append(time.process_time() - t0)
            return out
        return timed

    stepping.loop_for = timed_loop_for  # time the compiled loop calls only
    try:
        fp.evaluate_point(pr, x)          # compile / warm up
        loop.clear()
        t0 = time.process_time()
        for _ in range(repeats):
            rec = fp.evaluate_point(pr, x)
        wall = (time.process_time() - t0) / repeats
    finally:
        stepping.loop_for = real
    assert rec["status"] == "success", rec["message"]
    return {"n": pr.n, "m": pr.m, "point_s": wall, "objective": rec["objective"],
            "loop_s": (sum(loop) / repeats) if loop else float("nan")}


def paired(baseline_src: str, repeats: int, rounds: int) -> None:
    """Baseline and this version measured alternately in child processes."""
    import json
    import subprocess

    got: dict[str, list[dict]] = {"baseline": [], "this": []}
    for _ in range(rounds):
        for label, src in (("baseline", baseline_src), ("this", SRC)):
            out = subprocess.run([sys.executable, __file__, "--child", "--src", src,
                                  "--repeats", str(repeats)], check=True,
                                 capture_output=True, text=True).stdout
            got[label].append(json.loads(out.strip().splitlines()[-1]))
    print(f"{rounds} rounds x {repeats} repeats, alternating; best round per version")
    for prob in ("radius", "joint"):
        row = {}
        for label in got:
            best = min((r[prob] for r in got[label]), key=lambda r: r["point_s"])
            row[label] = best
            other = best["point_s"] - best["loop_s"]
            print(f"{prob:7s} {label:9s}: {1e3 * best['point_s']:6.1f} ms per point, "
                  f"{1e3 * best['loop_s']:5.1f} ms in the time loop, {1e3 * other:5.1f} ms "
                  f"other; objective {best['objective']!r}")
        b, t = row["baseline"], row["this"]
        print(f"{prob:7s} speed-up {b['point_s'] / t['point_s']:.2f}x; overhead "
              f"{1e3 * (b['point_s'] - b['loop_s']):.1f} -> "
              f"{1e3 * (t['point_s'] - t['loop_s']):.1f} ms; objective change "
              f"{abs(t['objective'] - b['objective']):.3g}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--walkers", type=int, default=52)
    ap.add_argument("--steps", type=int, default=3000, help="sampler steps to project")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--baseline-src", help="src folder of the version to compare with")
    ap.add_argument("--rounds", type=int, default=3, help="alternations with --baseline-src")
    ap.add_argument("--src", help=argparse.SUPPRESS)
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        import json
        print(json.dumps({"radius": measure("browning983b-radius-paper", a.repeats),
                          "joint": measure("browning983b-structure-paper", a.repeats)}))
        return
    if a.baseline_src:
        print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        paired(a.baseline_src, a.repeats, a.rounds)
        print(f"load average {os.getloadavg()[0]:.1f} at the end")
        return
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    base = measure("browning983b-radius-paper", a.repeats)
    joint = measure("browning983b-structure-paper", a.repeats)
    for label, r in (("R only (baseline)", base), ("R + phi + eta", joint)):
        proj = a.walkers * a.steps * r["point_s"] / a.workers
        loop = f"{1e3 * r['loop_s']:.1f} ms in the compiled loop"
        print(f"{label:18s} n = {r['n']:5d}, m = {r['m']:2d}: {1e3 * r['point_s']:6.1f} ms "
              f"per point ({loop}); {a.walkers} walkers x {a.steps} steps on "
              f"{a.workers} workers: {proj / 60:.0f} min")
    print(f"joint / baseline: {joint['point_s'] / base['point_s']:.2f}x per point")


if __name__ == "__main__":
    main()
