"""Speed of the compressible model at a stated accuracy: error control and the compiled
ROS2 step, with the settings they replace measured in the same run.

Usage::

    python benchmarks/compressible_speed.py            # ~1.5 min on one core
    python benchmarks/compressible_speed.py --quick    # fewer repeats, no NumPy ROS2

Two cases, 30 days of free growth from R0 = 75 µm with the Table 1 compressible
parameters; accuracy = max over the daily outputs of |R(t)/R∞(t) − 1|:

Cases 1 and 2 run the paper's damped scheme (``mechanics="damped"``).

1. **K = 10** (the paper's value). R∞ is the Richardson-extrapolated value in
   ``settings.json`` (``accuracy.py``). *Before*: the cheapest uniform setting that meets
   1e-4 (N = 25, dt_max = 0.02, 1,500 steps). *After*: the error control,
   ``SolverOptions(N=25, dt_max=0.5, rtol=3e-4)``.
2. **K = 10⁴** (stiff tissue). R∞ is extrapolated in this run from explicit runs at
   N = 50 and 100 (their steps are set by the stiffness bound 1/(ηK c J_e) ≈ 1.4e-4 day,
   so their time error is negligible). *Before*: the compiled explicit scheme (210,030
   steps), and ``scheme="ros2"`` on the NumPy reference loop (what every backend ran
   before the compiled step; N = 25 only, ~13 s). *After*: the compiled ROS2 at
   dt_max = 0.05 and with ``rtol``.

3. **Quasi-static mechanics** (``mechanics="quasistatic"``, the default): the force
   balance solved at every stage, K adds no stiffness. Against the same R∞ as cases 1 and 2, with
   ``rtol``, and at the default settings against the incompressible model's default run
   of the same case (the wall-time ratio is printed).

Every process uses one core (thread counts set to 1 before NumPy is imported). The
machine load (``uptime``) is printed before and after.
"""

from __future__ import annotations

import os

for _v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
           "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from cases import sp  # noqa: E402  (the checkout's spheroid)

from spheroid.radial.solvers.options import SolverOptions  # noqa: E402

HERE = Path(__file__).resolve().parent
P10 = sp.parameter_set("table1-compressible").parameters
P1E4 = dataclasses.replace(P10, K=1e4)
#: cases 1 and 2: the paper's damped scheme (the default is quasi-static, case 3)
DAMPED = SolverOptions(mechanics="damped")


def _run(P, opts):
    return sp.simulate(P, sp.Free(), 75.0, 30.0, model="compressible", options=opts)


def _timed(P, opts, repeats):
    sol = _run(P, opts)  # compile / warm up
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sol = _run(P, opts)
        walls.append(time.perf_counter() - t0)
    return sol, walls


def _row(label, sol, walls, R_inf):
    err = float(np.max(np.abs(np.asarray(sol.R) / R_inf - 1.0)))
    med = float(np.median(walls))
    print(f"  {label:<44} {sol.stats['backend']:>6} {sol.stats['n_steps']:>8} "
          f"{sol.stats['n_rejected']:>5} {err:>9.2e} {1e3 * min(walls):>10.2f} "
          f"{1e3 * med:>10.2f}")
    return {"label": label, "backend": sol.stats["backend"], "steps": sol.stats["n_steps"],
            "rejected": sol.stats["n_rejected"], "rel_error": err, "wall_min_s": min(walls),
            "wall_median_s": med, "status": sol.status}


def _header():
    print(f"  {'setting':<44} {'path':>6} {'steps':>8} {'rej.':>5} {'error':>9} "
          f"{'min [ms]':>10} {'median':>10}")


def _incompressible_at_1e4(reps):
    """The Table 1 incompressible free case (its own parameter set, R0 = 75 µm, 30 days)
    at 1e-4: the uniform setting of settings.json and the error control, against its R∞
    (same error measure)."""
    ref = json.loads((HERE / "settings.json").read_text())["t1-inc-free"]
    R_inf = np.array(ref["R_inf"])
    uni = ref["settings"]["1e-04"]
    inc = sp.parameter_set("table1-incompressible").parameters
    print("  Table 1 incompressible, free, 30 days, at 1e-4:")
    rows = []
    for label, opts in [
            (f"incompressible N={uni['N']} dt_max={uni['dt_max']:.3g}",
             SolverOptions(N=int(uni["N"]), dt_max=float(uni["dt_max"]))),
            ("incompressible N=141 dt_max=0.5 rtol=3e-4",
             SolverOptions(N=141, dt_max=0.5, rtol=3e-4)),
            ("incompressible N=100 dt_max=0.5 rtol=1e-4",
             SolverOptions(N=100, dt_max=0.5, rtol=1e-4))]:
        sol = sp.simulate(inc, sp.Free(), 75.0, 30.0, model="incompressible", options=opts)
        walls = []
        for _ in range(reps):
            t0 = time.perf_counter()
            sol = sp.simulate(inc, sp.Free(), 75.0, 30.0, model="incompressible",
                              options=opts)
            walls.append(time.perf_counter() - t0)
        rows.append(_row(label, sol, walls, R_inf))
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    reps = 5 if args.quick else 20
    print("uptime:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    out = {}

    print("\n1. Table 1 compressible (K = 10), free growth, 30 days; target 1e-4")
    R_inf = np.array(json.loads((HERE / "settings.json").read_text())["t1-comp-free"]["R_inf"])
    _header()
    rows = []
    for label, opts in [
            ("before: uniform N=25 dt_max=0.02", DAMPED.replace(N=25, dt_max=0.02)),
            ("after:  N=25 dt_max=0.5 rtol=3e-4",
             DAMPED.replace(N=25, dt_max=0.5, rtol=3e-4)),
            ("after:  N=25 dt_max=0.5 rtol=1e-4",
             DAMPED.replace(N=25, dt_max=0.5, rtol=1e-4))]:
        sol, walls = _timed(P10, opts, reps)
        rows.append(_row(label, sol, walls, R_inf))
    out["K10"] = rows

    print("\n2. K = 1e4, free growth, 30 days")
    ex50 = _run(P1E4, DAMPED.replace(N=50))
    ex100 = _run(P1E4, DAMPED.replace(N=100))
    R_inf4 = np.asarray(ex100.R) + (np.asarray(ex100.R) - np.asarray(ex50.R)) / 3.0
    print(f"  R_inf(30 d) = {R_inf4[-1]:.4f} um (N = 50/100 explicit, Richardson)")
    _header()
    rows = []
    cases = [("before: explicit N=25", DAMPED.replace(N=25), 1),
             ("before: explicit N=50", DAMPED.replace(N=50), 1),
             ("after:  ros2 compiled N=25 dt_max=0.05",
              DAMPED.replace(N=25, scheme="ros2"), 3),
             ("after:  ros2 compiled N=25 dt_max=0.5 rtol=1e-4",
              DAMPED.replace(N=25, dt_max=0.5, scheme="ros2", rtol=1e-4), 3),
             ("after:  ros2 compiled N=50 dt_max=0.5 rtol=1e-4",
              DAMPED.replace(N=50, dt_max=0.5, scheme="ros2", rtol=1e-4), 1)]
    if not args.quick:
        cases.insert(2, ("before: ros2 NumPy loop N=25 dt_max=0.05",
                         DAMPED.replace(N=25, scheme="ros2", backend="numpy"), 1))
    for label, opts, r in cases:
        if opts.backend == "numpy":  # no compile to warm up
            t0 = time.perf_counter()
            sol = _run(P1E4, opts)
            walls = [time.perf_counter() - t0]
        else:
            sol, walls = _timed(P1E4, opts, r)
        rows.append(_row(label, sol, walls, R_inf4))
    out["K1e4"] = rows

    print("\n3. Quasi-static mechanics (the default), the same two cases")
    qs = SolverOptions(mechanics="quasistatic")
    _header()
    rows = []
    for label, P, R_ref, opts in [
            ("K=10  N=35 dt_max=0.5 rtol=3e-4", P10, R_inf,
             qs.replace(N=35, dt_max=0.5, rtol=3e-4)),
            ("K=10  N=45 dt_max=0.5 rtol=3e-4", P10, R_inf,
             qs.replace(N=45, dt_max=0.5, rtol=3e-4)),
            ("K=1e4 N=35 dt_max=0.5 rtol=3e-4", P1E4, R_inf4,
             qs.replace(N=35, dt_max=0.5, rtol=3e-4)),
            ("K=1e4 N=40 dt_max=0.5 rtol=3e-4", P1E4, R_inf4,
             qs.replace(N=40, dt_max=0.5, rtol=3e-4)),
            ("K=1e4 defaults (N=100, dt_max=0.05)", P1E4, R_inf4, qs)]:
        sol, walls = _timed(P, opts, reps)
        rows.append(_row(label, sol, walls, R_ref))
    # the incompressible model at its defaults, the same case (the 2x criterion)
    inc = dataclasses.replace(P10, K=None)
    out["incompressible_1e-4"] = _incompressible_at_1e4(reps)
    best_c = min((r for r in rows if r.get("rel_error", 1.0) <= 1e-4),
                 key=lambda r: r["wall_min_s"], default=None)
    best_i = min((r for r in out["incompressible_1e-4"] if r["rel_error"] <= 1e-4),
                 key=lambda r: r["wall_min_s"], default=None)
    if best_c and best_i:
        print(f"  at 1e-4, each model's fastest setting here: compressible (quasi-static) "
              f"{best_c['label']!r} / incompressible {best_i['label']!r}: "
              f"{best_c['wall_min_s'] / best_i['wall_min_s']:.2f}")
    sol_i = sp.simulate(inc, sp.Free(), 75.0, 30.0, model="incompressible")
    walls = []
    for _ in range(reps):
        t0 = time.perf_counter()
        sol_i = sp.simulate(inc, sp.Free(), 75.0, 30.0, model="incompressible")
        walls.append(time.perf_counter() - t0)
    print(f"  {'incompressible, defaults':<44} {sol_i.stats['backend']:>6} "
          f"{sol_i.stats['n_steps']:>8} {sol_i.stats['n_rejected']:>5} {'':>9} "
          f"{1e3 * min(walls):>10.2f} {1e3 * float(np.median(walls)):>10.2f}")
    rows.append({"label": "incompressible defaults", "wall_min_s": min(walls),
                 "wall_median_s": float(np.median(walls))})
    print(f"  wall ratio, quasi-static K=1e4 at defaults / incompressible at defaults: "
          f"{rows[-2]['wall_min_s'] / min(walls):.2f} (min over repeats)")
    out["quasistatic"] = rows
    print("\nuptime:", subprocess.run(["uptime"], capture_output=True,
                                      text=True).stdout.strip())
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
