"""Speed of the compressible model at a stated accuracy: error control and the compiled
ROS2 step, with the settings they replace measured in the same run.

Usage::

    python benchmarks/compressible_speed.py            # ~1.5 min on one core
    python benchmarks/compressible_speed.py --quick    # fewer repeats, no NumPy ROS2
    python benchmarks/compressible_speed.py --quick --only-section3 \
        --baseline-src /tmp/main/src --refs /tmp/refs.json  # section 3 paired with main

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
   balance solved at every stage, K adds no stiffness. Against the same R∞ as cases 1 and
   2, with ``rtol``; at the default ``SolverOptions()`` (its free, gel and pressure cases
   at K = 10⁴ against converged quasi-static solutions, N = 200/400 at rtol = 1e-6,
   Richardson-extrapolated) against the incompressible model's default run of the same
   case; and the incompressible rows of the same run (Table 1 at 1e-4; the 100-day
   β = 0.1 case at its 1e-4 settings). With ``--baseline-src PATH`` (the ``src`` folder
   of another checkout, e.g. ``git archive`` of main) section 3 runs in child processes
   of both trees, alternately, and prints them side by side (min over all repeats of both
   rounds). ``--refs FILE`` keeps the reference solutions between runs.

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
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

if "--child-src" in sys.argv:  # a child of --baseline-src: that tree's spheroid
    sys.path.insert(0, sys.argv[sys.argv.index("--child-src") + 1])
    import spheroid as sp  # noqa: E402
else:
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


# ------------------------------------------------------------ section 3, paired
T2 = sp.parameter_set("table2-compressible").parameters
#: (label, parameters, load, options as keywords or None for SolverOptions(), model,
#: reference); the reference: "K10"/"K1e4" (the R∞ of cases 1/2), "qs:<case>" (a
#: converged quasi-static solution), "inc" (settings.json Table 1 incompressible),
#: "inc100" (the 100-day beta = 0.1 case), None (not measured)
QS_ROWS = [
    ("qs K=1e4 N=40 dt_max=0.5 rtol=3e-4", P1E4, "free", dict(N=40, dt_max=0.5, rtol=3e-4),
     "compressible", "K1e4"),
    ("qs K=1e4 N=35 dt_max=0.5 rtol=3e-4", P1E4, "free", dict(N=35, dt_max=0.5, rtol=3e-4),
     "compressible", "K1e4"),
    ("qs K=10  N=45 dt_max=0.5 rtol=3e-4", P10, "free", dict(N=45, dt_max=0.5, rtol=3e-4),
     "compressible", "K10"),
    ("qs K=10  N=40 dt_max=0.5 rtol=3e-4", P10, "free", dict(N=40, dt_max=0.5, rtol=3e-4),
     "compressible", "K10"),
    ("qs K=1e4 free, SolverOptions()", P1E4, "free", None, "compressible", "qs:free"),
    ("qs K=1e4 gel 0.7 %, SolverOptions()", P1E4, "gel", None, "compressible", "qs:gel"),
    ("qs K=1e4 Table 2 5000 Pa, SolverOptions()", dataclasses.replace(T2, K=1e4), "P",
     None, "compressible", "qs:P"),
    ("incompressible (K unset), SolverOptions()", dataclasses.replace(P10, K=None), "free",
     None, "incompressible", None),
    ("inc. Table 1 N=141 dt_max=0.5 rtol=3e-4", "inc", "free",
     dict(N=141, dt_max=0.5, rtol=3e-4), "incompressible", "inc"),
    ("inc. Table 1 N=100 dt_max=0.5 rtol=1e-4", "inc", "free",
     dict(N=100, dt_max=0.5, rtol=1e-4), "incompressible", "inc"),
    ("inc. 100 d beta=0.1 N=566 dt_max=0.0283", "inc100", "free",
     dict(N=566, dt_max=0.028284271247461905), "incompressible", "inc100"),
    ("inc. 100 d beta=0.1 N=200 dt_max=0.113 (1e-3)", "inc100", "free",
     dict(N=200, dt_max=0.11313708498984762), "incompressible", "inc100"),
]
_LOADS = {"free": sp.Free(), "gel": sp.Gel(0.34), "P": sp.Pressure(0.65)}


def _qs_case(P, load, opts, model):
    """(parameters, load, R0, t_end, options, model) of a section-3 row."""
    t_end = 30.0
    if P == "inc":
        P = sp.parameter_set("table1-incompressible").parameters
    elif P == "inc100":
        P = sp.parameter_set("table1-incompressible").parameters.replace(beta=0.1)
        t_end = 100.0
    o = SolverOptions() if opts is None else SolverOptions(**opts)
    return P, _LOADS[load], 75.0, t_end, o, model


def _section3_walls(reps):
    """{label: (walls, R, n_steps, n_rejected, options repr)} of the rows in this tree."""
    out = {}
    for label, P, load, opts, model, _ in QS_ROWS:
        P, L, R0, t_end, o, m = _qs_case(P, load, opts, model)
        sol = sp.simulate(P, L, R0, t_end, model=m, options=o)  # compile / warm up
        walls = []
        for _ in range(reps if t_end <= 30 else max(3, reps // 2)):
            t0 = time.perf_counter()
            sol = sp.simulate(P, L, R0, t_end, model=m, options=o)
            walls.append(time.perf_counter() - t0)
        out[label] = (walls, [float(r) for r in sol.R], sol.stats["n_steps"],
                      sol.stats["n_rejected"], f"N={sol.xi.size - 1}")
    return out


def _section3_references(R_inf, R_inf4, cache=None):
    """The reference R(t) of each kind in section 3 (the converged quasi-static ones are
    computed here, or read from ``cache``, a JSON file this writes)."""
    if cache is not None and cache.exists():
        return {k: np.array(v) for k, v in json.loads(cache.read_text()).items()}
    st = json.loads((HERE / "settings.json").read_text())
    refs = {"K10": R_inf, "K1e4": R_inf4,
            "inc": np.array(st["t1-inc-free"]["R_inf"]),
            "inc100": np.array(st["t1-inc-free-beta0.1-100d"]["R_inf"])}
    for _label, P, load, opts, model, ref in QS_ROWS:
        if ref and ref.startswith("qs:") and ref not in refs:
            P, L, R0, t_end, _, m = _qs_case(P, load, opts, model)
            a, b = (np.asarray(sp.simulate(P, L, R0, t_end, model=m, options=SolverOptions(
                N=n, dt_max=0.5, rtol=1e-6, mechanics="quasistatic")).R) for n in (200, 400))
            refs[ref] = b + (b - a) / 3.0
    if cache is not None:
        cache.write_text(json.dumps({k: np.asarray(v).tolist() for k, v in refs.items()}))
    return refs


def _section3(args, reps, R_inf, R_inf4):
    print("\n3. Quasi-static mechanics (the compressible default) and the incompressible "
          "rows of the same run")
    refs = _section3_references(R_inf, R_inf4, args.refs)
    trees = {"this": None}
    if args.baseline_src:
        trees = {"base": str(args.baseline_src), "this": None}
    walls = {k: {} for k in trees}
    results = {}
    for _ in range(2 if args.baseline_src else 1):
        for tree, src in trees.items():
            if src is None and not args.baseline_src:
                res = _section3_walls(reps)
            else:
                cmd = [sys.executable, str(Path(__file__).resolve()), "--child-src",
                       src or str(HERE.parent / "src"), "--child-reps", str(reps)]
                res = json.loads(subprocess.run(cmd, capture_output=True, text=True,
                                                check=True).stdout.strip().splitlines()[-1])
            for label, v in res.items():
                walls[tree].setdefault(label, []).extend(v[0])
                results[(tree, label)] = v
    head = "  ".join(f"{t + ' min [ms]':>14}" for t in trees)
    print(f"  {'setting':<48} {'tree':>5} {'N':>5} {'steps':>6} {'rej':>4} {'error':>9}  "
          f"{head}")
    rows = []
    for label, *_, ref in QS_ROWS:
        mins = {t: 1e3 * min(walls[t][label]) for t in trees}
        for tree in trees:
            _, R, steps, rej, n = results[(tree, label)]
            err = float(np.max(np.abs(np.asarray(R) / refs[ref] - 1.0))) if ref else None
            print(f"  {label:<48} {tree:>5} {n[2:]:>5} {steps:>6} {rej:>4} "
                  f"{(f'{err:.2e}' if err is not None else ''):>9}  "
                  + "  ".join(f"{mins[t]:>14.2f}" if t == tree else f"{'':>14}"
                              for t in trees))
            rows.append({"label": label, "tree": tree, "N": int(n[2:]), "steps": steps,
                         "rejected": rej, "rel_error": err,
                         "wall_min_s": mins[tree] / 1e3})
    for tree in trees:
        m = {r["label"]: r for r in rows if r["tree"] == tree}
        inc_def = m["incompressible (K unset), SolverOptions()"]["wall_min_s"]
        qs_def = m["qs K=1e4 free, SolverOptions()"]["wall_min_s"]
        best_q = min((r for r in m.values() if r["label"].startswith("qs K=1e4 N")
                      and r["rel_error"] <= 1e-4), key=lambda r: r["wall_min_s"], default=None)
        best_q10 = min((r for r in m.values() if r["label"].startswith("qs K=10 ")
                        and r["rel_error"] <= 1e-4), key=lambda r: r["wall_min_s"],
                       default=None)
        best_i = min((r for r in m.values() if r["label"].startswith("inc. Table 1")
                      and r["rel_error"] <= 1e-4), key=lambda r: r["wall_min_s"], default=None)
        print(f"  [{tree}] defaults: quasi-static K=1e4 / incompressible = "
              f"{qs_def / inc_def:.2f} (target <= 2)")
        for name, b in (("K=1e4", best_q), ("K=10", best_q10)):
            if b and best_i:
                print(f"  [{tree}] at 1e-4, fastest here: quasi-static {name} "
                      f"{1e3 * b['wall_min_s']:.2f} ms ({b['label']!r}) / incompressible "
                      f"{1e3 * best_i['wall_min_s']:.2f} ms ({best_i['label']!r}) = "
                      f"{b['wall_min_s'] / best_i['wall_min_s']:.2f}")
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", type=Path)
    ap.add_argument("--baseline-src", type=Path,
                    help="src folder of another checkout: section 3 is timed in both")
    ap.add_argument("--only-section3", action="store_true",
                    help="skip the damped cases 1 and 2 (their R-infinity is still computed)")
    ap.add_argument("--refs", type=Path,
                    help="JSON cache of the reference solutions (written if absent)")
    ap.add_argument("--child-src", help=argparse.SUPPRESS)
    ap.add_argument("--child-reps", type=int, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child_src:  # a child of --baseline-src: the rows' walls and R as JSON
        print(json.dumps(_section3_walls(args.child_reps)))
        return 0
    reps = 5 if args.quick else 20
    print("uptime:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    out = {}

    print("\n1. Table 1 compressible (K = 10), free growth, 30 days; target 1e-4")
    R_inf = np.array(json.loads((HERE / "settings.json").read_text())["t1-comp-free"]["R_inf"])
    _header()
    rows = []
    for label, opts in [] if args.only_section3 else [
            ("before: uniform N=25 dt_max=0.02", DAMPED.replace(N=25, dt_max=0.02)),
            ("after:  N=25 dt_max=0.5 rtol=3e-4",
             DAMPED.replace(N=25, dt_max=0.5, rtol=3e-4)),
            ("after:  N=25 dt_max=0.5 rtol=1e-4",
             DAMPED.replace(N=25, dt_max=0.5, rtol=1e-4))]:
        sol, walls = _timed(P10, opts, reps)
        rows.append(_row(label, sol, walls, R_inf))
    out["K10"] = rows

    print("\n2. K = 1e4, free growth, 30 days")
    if args.refs is not None and args.refs.exists():
        R_inf4 = np.array(json.loads(args.refs.read_text())["K1e4"])
    else:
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
    for label, opts, r in [] if args.only_section3 else cases:
        if opts.backend == "numpy":  # no compile to warm up
            t0 = time.perf_counter()
            sol = _run(P1E4, opts)
            walls = [time.perf_counter() - t0]
        else:
            sol, walls = _timed(P1E4, opts, r)
        rows.append(_row(label, sol, walls, R_inf4))
    out["K1e4"] = rows

    out["quasistatic"] = _section3(args, reps, R_inf, R_inf4)
    print("\nuptime:", subprocess.run(["uptime"], capture_output=True,
                                      text=True).stdout.strip())
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
