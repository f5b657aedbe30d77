"""Benchmark: the cost of one simulation at a stated accuracy.

Usage::

    python benchmarks/run.py [--quick] [--json FILE] [--cases NAME ...] [--no-sweep]

Per case (the paper's Table 1 / Table 2 set-ups, see ``cases.py``) and per target accuracy
(10⁻³ and 10⁻⁴ max relative error of R(t) over the run, against the Richardson-extrapolated
converged value; settings from ``settings.json``, made by ``accuracy.py``) it prints the
settings, the accuracy reached, the median wall time of :func:`spheroid.simulate` on the
fast path (``backend="numba"``) over repeated runs, and in the same run the baselines —
the NumPy reference path at the same settings and a ``scipy.integrate.solve_ivp`` BDF
method-of-lines solve at matched accuracy — as ratios to the fast path. Then: one-time
compilation cost (cold and cached, in fresh processes), peak memory, scaling exponents of
cost with N and with simulated time, a 1,000-simulation sweep on 2 processes, and a
profile of one time step.

Everything runs on one core per process: the thread counts of Numba and BLAS are set
to 1 before NumPy is imported.
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
             "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import multiprocessing as mp  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import accuracy  # noqa: E402
from cases import CASE_BY_NAME, CASES, options_for, run_case  # noqa: E402

from spheroid.radial.simulate import make_model  # noqa: E402  (the checkout's, via cases)

TOLS = ("1e-03", "1e-04")


# ----------------------------------------------------------------------------- helpers
def _median_wall(fn, repeats, budget_s=None):
    """Median wall time of ``fn()`` over ``repeats`` calls (fewer if over budget)."""
    times = []
    t_start = time.perf_counter()
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
        if budget_s is not None and time.perf_counter() - t_start > budget_s and len(times) >= 3:
            break
    return statistics.median(times), len(times), out


def _rel_err(R, R_inf):
    return float(np.max(np.abs(np.asarray(R) / R_inf - 1.0)))


def _fit_exponent(x, y):
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def _fmt_s(s):
    return f"{s * 1e3:8.2f} ms" if s < 1 else f"{s:8.3f} s "


# ------------------------------------------------------------------------------- cases
def bench_case(case, settings, R_inf, repeats, quick):
    """Fast path, NumPy reference and scipy BDF at the settings of each target accuracy."""
    out = {}
    for tol in TOLS:
        s = settings.get(tol)
        if s is None:
            out[tol] = {"error": "tolerance not reached on the ladders of accuracy.py"}
            continue
        N, dt_max = s["N"], s["dt_max"]
        compiled = make_model(case.model, case.parameters(),
                              options_for(case, N, dt_max)).loop_kernels().compiled
        run_case(case, N, dt_max, "numba")  # warm-up (compilation / cache load)

        def fast(N=N, dt_max=dt_max):
            return run_case(case, N, dt_max, "numba")

        fast_s, n_rep, sol = _median_wall(fast, repeats, budget_s=5.0)
        kernel_s = sol.stats["wall_s"]
        rel = _rel_err(sol.R, R_inf)
        # the NumPy reference path at the same settings (same accuracy, up to round-off)
        ref_s, _, ref = _median_wall(lambda N=N, dt_max=dt_max: run_case(case, N, dt_max, "numpy"),
                                     1 if quick else 3, budget_s=10.0)
        agree = _rel_err(sol.R, ref.R)
        # scipy BDF method of lines at matched accuracy
        scipy = bench_scipy(case, N, R_inf, float(tol), quick)
        # peak memory of one simulation with only the end state saved
        tracemalloc.start()
        run_case(case, N, dt_max, "numba", output_interval=case.t_end)
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        n = N + 1
        workspace = (4 * (4 * n + 1) + 7 * n) * 8  # kernel's own arrays (not traced)
        out[tol] = {
            "settings": {"N": N, "dt_max": dt_max, "cfl": 0.5, "scheme": "imex2",
                         "n_steps": int(sol.stats["n_steps"])},
            "rel_accuracy": rel,
            "wall_s_median": fast_s, "repeats": n_rep, "kernel_s": kernel_s,
            "baseline_numpy_s": ref_s, "ratio_numpy": ref_s / fast_s,
            "numpy_agreement_rel": agree,
            "baseline_scipy_s": scipy.get("wall_s"), "scipy": scipy,
            "ratio_scipy": (scipy["wall_s"] / fast_s) if scipy.get("wall_s") else None,
            "peak_mem_mb": (peak + workspace) / 1e6,
            "status": sol.status,
            "fast_path": "compiled" if compiled else
            "reference (no compiled kernel for this model yet)",
        }
    return out


def bench_scipy(case, N, R_inf, tol, quick):
    """The loosest rtol of solve_ivp(BDF) at grid N whose R(t) is within ``tol``."""
    if case.model != "incompressible":
        return {"skipped": "scipy baseline implemented for the incompressible model only"}
    from baselines import bdf_radius

    best = None
    for rtol in [r for r in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7) if r <= tol]:
        t0 = time.perf_counter()
        R, status, stats = bdf_radius(case.parameters(), case.load(), case.R0, case.t_end, N,
                                      rtol)
        wall = time.perf_counter() - t0
        err = _rel_err(R, R_inf) if status == "success" else math.inf
        if err <= tol:
            best = {"rtol": rtol, "rel_accuracy": err, "wall_s": wall, **stats}
            break
        if wall > (20.0 if quick else 60.0):
            break
    return best or {"skipped": f"no rtol down to 1e-7 reached {tol:g} at N = {N}"}


# ---------------------------------------------------------------------- compilation
_COMPILE_SNIPPET = r"""
import json, time
t0 = time.perf_counter()
import spheroid as sp
from spheroid.radial.solvers.options import SolverOptions
t1 = time.perf_counter()
ps = sp.parameter_set("table1-incompressible")
o = SolverOptions(N=50, backend="numba")
sp.simulate(ps.parameters, sp.Free(), 75.0, 1.0, options=o)
t2 = time.perf_counter()
sp.simulate(ps.parameters, sp.Free(), 75.0, 1.0, options=o)
t3 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "first_call_s": t2 - t1, "second_call_s": t3 - t2}))
"""


def bench_compile():
    """First-call cost in fresh processes: with an empty Numba cache, then with it filled."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    with tempfile.TemporaryDirectory() as cache:
        env["NUMBA_CACHE_DIR"] = cache
        runs = []
        for _ in range(2):
            r = subprocess.run([sys.executable, "-c", _COMPILE_SNIPPET], env=env,
                               capture_output=True, text=True, check=True)
            runs.append(json.loads(r.stdout.strip().splitlines()[-1]))
    cold, warm = runs
    return {"compile_s": cold["first_call_s"] - cold["second_call_s"],
            "cold_first_call_s": cold["first_call_s"],
            "cached_first_call_s": warm["first_call_s"],
            "cache_load_s": warm["first_call_s"] - warm["second_call_s"],
            "import_s": warm["import_s"]}


# ------------------------------------------------------------------ authors' settings
def bench_authors_settings(settings):
    """The authors' MATLAB settings (1001 points, Euler, dt = 1e-3 day) on the fast path."""
    case = CASE_BY_NAME["t1-inc-free"]
    import spheroid as sp
    from spheroid.radial.solvers.options import SolverOptions

    opts = SolverOptions(N=1000, dt=1e-3, scheme="euler", backend="numba")

    def once():
        return sp.simulate(case.parameters(), case.load(), case.R0, case.t_end, options=opts)

    once()
    wall, n, sol = _median_wall(once, 3, budget_s=10.0)
    R_inf = np.array(settings[case.name]["R_inf"])
    return {"case": case.name, "N": 1000, "dt": 1e-3, "scheme": "euler",
            "n_steps": int(sol.stats["n_steps"]), "wall_s": wall,
            "rel_accuracy": _rel_err(sol.R, R_inf)}


# --------------------------------------------------------------------------- scaling
def bench_scaling(quick):
    case = CASE_BY_NAME["t1-inc-free"]
    Ns = [50, 100, 200, 400] if quick else [50, 100, 200, 400, 800]
    rows = []
    for N in Ns:
        run_case(case, N, 0.02, "numba")
        w, _, sol = _median_wall(lambda N=N: run_case(case, N, 0.02, "numba"), 5, 2.0)
        rows.append({"N": N, "wall_s": w, "n_steps": int(sol.stats["n_steps"]),
                     "per_step_us": 1e6 * sol.stats["wall_s"] / sol.stats["n_steps"]})
    N_arr = np.array(Ns, float)
    e_total = _fit_exponent(N_arr, [r["wall_s"] for r in rows])
    e_step = _fit_exponent(N_arr, [r["per_step_us"] for r in rows])
    # simulated time, at the 1e-4 settings of the 100-day case
    long = CASE_BY_NAME["t1-inc-free-beta0.1-100d"]
    s = _settings()[long.name]["settings"]["1e-04"]
    Ts = [12.5, 25.0, 50.0, 100.0]
    trows = []
    for T in Ts:
        c = type(long)(**{**long.__dict__, "t_end": T})
        w, _, sol = _median_wall(lambda c=c: run_case(c, s["N"], s["dt_max"], "numba"), 3, 2.0)
        trows.append({"t_end": T, "wall_s": w, "n_steps": int(sol.stats["n_steps"])})
    e_T = _fit_exponent(np.array(Ts), [r["wall_s"] for r in trows])
    return {"vs_N": {"case": case.name, "dt_max": 0.02, "rows": rows,
                     "exponent_total": e_total, "exponent_per_step": e_step},
            "vs_t_end": {"case": long.name, "N": s["N"], "dt_max": s["dt_max"],
                         "rows": trows, "exponent": e_T}}


# ---------------------------------------------------------------------------- sweep
_SWEEP = {}


def _sweep_init(N, dt_max):
    _SWEEP.update(N=N, dt_max=dt_max)
    import spheroid as sp
    from spheroid.radial.solvers.options import SolverOptions
    ps = sp.parameter_set("table1-incompressible")
    _SWEEP["sp"], _SWEEP["base"] = sp, ps.parameters
    _SWEEP["opts"] = SolverOptions(N=N, dt_max=dt_max, backend="numba")
    sp.simulate(ps.parameters, sp.Free(), 75.0, 1.0, options=_SWEEP["opts"])  # load cache


def _sweep_one(point):
    eta, k = point
    sp = _SWEEP["sp"]
    sol = sp.simulate(_SWEEP["base"].replace(eta=eta, k=k), sp.Free(), 75.0, 30.0,
                      options=_SWEEP["opts"])
    return float(sol.R[-1]), sol.status


def bench_sweep(tol, n_points=1000, processes=2):
    s = _settings()["t1-inc-free"]["settings"][tol]
    etas = np.linspace(0.5, 1.1, 40)
    ks = np.linspace(2.0, 3.0, n_points // 40)
    points = [(float(e), float(k)) for e in etas for k in ks]
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    with ctx.Pool(processes, initializer=_sweep_init, initargs=(s["N"], s["dt_max"])) as pool:
        pool.map(_sweep_one, points[:processes * 2], chunksize=1)  # workers warm
        t0 = time.perf_counter()
        results = pool.map(_sweep_one, points, chunksize=10)
        wall = time.perf_counter() - t0
    ok = sum(st == "success" for _, st in results)
    return {"tolerance": tol, "N": s["N"], "dt_max": s["dt_max"], "points": len(points),
            "processes": processes, "wall_s": wall, "sims_per_s": len(points) / wall,
            "succeeded": ok, "parameters": "eta in [0.5, 1.1] x k in [2, 3], table1 free 30 d"}


# --------------------------------------------------------------------------- profile
def bench_profile(N):
    """Time the kernel pieces of one ARS(2,2,2) step at grid N (compiled loops)."""
    import numba

    import spheroid as sp
    from spheroid.radial.solvers import fast as F
    from spheroid.radial.solvers.options import SolverOptions

    ps = sp.parameter_set("table1-incompressible")
    par = ps.parameters
    m = F.FastIncompressibleModel(par, N)
    sol = sp.simulate(par, sp.Free(), 75.0, 10.0, options=SolverOptions(N=N, backend="numba"))
    y = np.concatenate([sol.fields[k][-1] for k in ("fe_theta", "c", "g_r", "g_theta")]
                       + [sol.R[-1:]])
    n = N + 1
    K = np.empty_like(y)
    w = [np.empty(n) for _ in range(11)]

    lo, di, up = m._lower, m._diag, m._upper
    D, uptake = par.D, par.gamma_c
    rhs = F._k_rhs  # the loop's rhs kernel (module default: the paper law)
    ctx = m.kernel_context()

    @numba.njit
    def loop_rhs(reps, ctx, y, K):
        s = 0.0
        for _ in range(reps):
            s += rhs(ctx, y, 0, np.zeros(1), K)[0]
        return s

    @numba.njit
    def loop_solve(reps, y, lo, di, up, D, uptake, cp, dp):
        for _ in range(reps):
            F._nutrient_solve(y, y.size // 4, lo, di, up, D, uptake, 0.005, cp, dp)

    @numba.njit
    def loop_apply(reps, y, lo, di, up, D, uptake, out):
        for _ in range(reps):
            F._nutrient_apply(y, y.size // 4, lo, di, up, D, uptake, out)

    @numba.njit
    def loop_update(reps, y, K1, K2, y3):
        bad = False
        for _ in range(reps):
            for j in range(y.size):  # the stage updates: y2 = y + g dt K1, y3 = ...
                y3[j] = y[j] + 0.01 * K1[j]
            for j in range(y.size):
                y3[j] = y[j] + 0.02 * (0.3 * K1[j] + 0.7 * K2[j])
            bad |= F._any_bad(y3, y.size // 4)
        return bad

    pieces = {
        "rhs (explicit F: stresses, growth, velocity, transport)":
            (loop_rhs, (ctx, y, K), 2),
        "nutrient tridiagonal solve":
            (loop_solve, (y.copy(), lo, di, up, D, uptake, w[6], w[7]), 2),
        "nutrient operator apply": (loop_apply, (y, lo, di, up, D, uptake, w[8]), 1),
        "stage updates + breakdown screen": (loop_update, (y, K, K.copy(), y.copy()), 1),
    }
    reps = max(200, 200_000 // n)
    out = {}
    for name, (fn, args, per_step) in pieces.items():
        fn(1, *args)
        best = min(_timed(fn, reps, args) for _ in range(9))
        out[name] = {"us_per_call": best * 1e6, "calls_per_step": per_step,
                     "us_per_step": best * 1e6 * per_step}
    step_sum = sum(v["us_per_step"] for v in out.values())
    # whole simulation: kernel time per step, and the Python overhead around it
    case = CASE_BY_NAME["t1-inc-free"]
    s = _settings()[case.name]["settings"]["1e-04"]
    sols = [run_case(case, s["N"], s["dt_max"], "numba") for _ in range(5)]
    walls = []
    for _ in range(5):
        t0 = time.perf_counter()
        so = run_case(case, s["N"], s["dt_max"], "numba")
        walls.append((time.perf_counter() - t0, so.stats["wall_s"], so.stats["n_steps"]))
    total, kern, nst = min(walls)
    del sols
    # arithmetic: floating-point operations per grid point, counted from the kernels
    flops_point = {"rhs": 83, "solve": 13, "apply": 8, "updates": 30}
    flops_step = (2 * flops_point["rhs"] + 2 * flops_point["solve"] + flops_point["apply"]
                  + flops_point["updates"]) * n
    python_driven = bench_python_driven(N)
    return {"N": N, "pieces": out, "sum_us_per_step": step_sum,
            "python_driven_us_per_step": 1e6 * python_driven,
            "simulation": {"case": case.name, "N": s["N"], "total_s": total,
                           "kernel_s": kern, "python_overhead_s": total - kern,
                           "kernel_us_per_step": 1e6 * kern / nst},
            "flops_per_point_per_step": flops_step / n, "flops_per_step": flops_step}


def bench_python_driven(N, n_steps=400):
    """Design alternative: the same compiled pieces, but the step loop in Python.

    Measures what compiling the whole loop saves: per ARS(2,2,2) step, two calls of the
    compiled right-hand side, two compiled nutrient solves, one operator apply, and the
    stage updates as NumPy expressions (no output, no step-size logic: a lower bound).
    """
    import spheroid as sp
    from spheroid.radial.solvers import fast as F
    from spheroid.radial.solvers.stepping import _DELTA, _G

    par = sp.parameter_set("table1-incompressible").parameters
    m = F.FastIncompressibleModel(par, N)
    n = N + 1
    y = m.initial_state(75.0, sp.Free())
    q = m.quad
    w = [np.empty(n) for _ in range(10)]
    K1, K2 = np.empty_like(y), np.empty_like(y)
    G2 = np.empty(n)
    args = (m.xi, m.inv_xi, q.inv_xi3, q.w_left, q.w_right, m.h, m.tumour, m.theta)
    sol_args = (m._lower, m._diag, m._upper, par.D, par.gamma_c)
    dt = 0.02

    def steps(k):
        nonlocal y
        for _ in range(k):
            F._rhs(y, n, *args, 0.0, K1, *w[:8])
            y2 = y + (_G * dt) * K1
            y2[0] = 1.0
            y2[2 * n - 1] = 1.0
            F._nutrient_solve(y2, n, *sol_args, _G * dt, w[8], w[9])
            F._rhs(y2, n, *args, 0.0, K2, *w[:8])
            F._nutrient_apply(y2, n, *sol_args, G2)
            y3 = y + dt * (_DELTA * K1 + (1.0 - _DELTA) * K2)
            y3[n:2 * n] += ((1.0 - _G) * dt) * G2
            y3[0] = 1.0
            y3[2 * n - 1] = 1.0
            F._nutrient_solve(y3, n, *sol_args, _G * dt, w[8], w[9])
            y = y3

    steps(2)
    t0 = time.process_time()
    steps(n_steps)
    return (time.process_time() - t0) / n_steps


def _timed(fn, reps, args):
    """CPU time per call of a compiled loop (process time: robust to other processes)."""
    t0 = time.process_time()
    fn(reps, *args)
    return (time.process_time() - t0) / reps


# ------------------------------------------------------------------------------ main
_SETTINGS_CACHE: dict = {}


def _settings():
    if not _SETTINGS_CACHE:
        if accuracy.SETTINGS.exists():
            _SETTINGS_CACHE.update(json.loads(accuracy.SETTINGS.read_text()))
    return _SETTINGS_CACHE


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="spheroid speed benchmark")
    ap.add_argument("--json", metavar="FILE", help="also write the results as JSON")
    ap.add_argument("--quick", action="store_true", help="fewer repeats, smaller studies")
    ap.add_argument("--cases", nargs="*", default=None)
    ap.add_argument("--no-sweep", action="store_true", help="skip the 1,000-point sweep")
    ap.add_argument("--recompute-settings", action="store_true",
                    help="rerun the accuracy study (accuracy.py) for the cases")
    args = ap.parse_args(argv)
    repeats = 5 if args.quick else 21
    t_all = time.perf_counter()
    import numba
    import scipy

    import spheroid

    print(f"spheroid {spheroid.__version__}, numpy {np.__version__}, numba "
          f"{numba.__version__}, scipy {scipy.__version__}, python "
          f"{platform.python_version()}, {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cpus; one thread per process")
    names = args.cases or [c.name for c in CASES]
    settings = _settings()
    records = []
    print("\n== cases: fast path (backend='numba') vs NumPy reference vs scipy BDF ==")
    print("   accuracy = max_t |R(t)/R_inf(t) - 1| over the daily outputs, R_inf Richardson-"
          "extrapolated")
    for name in names:
        case = CASE_BY_NAME[name]
        if not case.available():
            print(f"\n{name}: SKIPPED - spheroid.radial.solvers.compressible is not available in "
                  "this checkout (rerun after merging the compressible model)")
            records.append({"case": name, "model": case.model, "skipped": True})
            continue
        if args.recompute_settings or name not in settings:
            print(f"\n{name}: accuracy study (accuracy.py) ...", flush=True)
            settings[name] = accuracy.study(case)
            accuracy.SETTINGS.write_text(json.dumps(settings, indent=1))
        st = settings[name]
        R_inf = np.array(st["R_inf"])
        res = bench_case(case, st["settings"], R_inf, repeats, args.quick)
        conv = st["converged"]
        print(f"\n{name}  [{case.source}]")
        print(f"   converged R(t_end) = {conv['R_end_converged_um']:.4f} um (observed order "
              f"{conv['observed_order']:.2f}; finest level {conv['series'][-1]['N']}/"
              f"{conv['series'][-1]['dt_max']:g} within {conv['finest_level_rel_error']:.1e})")
        for tol in TOLS:
            r = res[tol]
            if "error" in r:
                print(f"   target {tol}: {r['error']}")
                continue
            se = r["settings"]
            sc = r["scipy"]
            sc_txt = (f"scipy BDF {_fmt_s(sc['wall_s'])} (rtol {sc['rtol']:g}, acc "
                      f"{sc['rel_accuracy']:.1e}) = {r['ratio_scipy']:7.1f}x"
                      if "wall_s" in sc else f"scipy: {sc['skipped']}")
            print(f"   target {tol}: N={se['N']:4d} dt_max={se['dt_max']:.4f} "
                  f"({se['n_steps']} steps)  acc {r['rel_accuracy']:.2e}  fast "
                  f"{_fmt_s(r['wall_s_median'])} (median of {r['repeats']}, kernel "
                  f"{_fmt_s(r['kernel_s'])})")
            if r["fast_path"] != "compiled":
                print(f"                  NOTE: fast path = {r['fast_path']}")
            print(f"                  numpy ref {_fmt_s(r['baseline_numpy_s'])} = "
                  f"{r['ratio_numpy']:6.1f}x (agrees to {r['numpy_agreement_rel']:.0e})  "
                  f"{sc_txt}  peak mem {r['peak_mem_mb']:.2f} MB")
        head = res.get("1e-04", {})
        records.append({
            "case": name, "model": case.model, "source": case.source,
            "settings": head.get("settings"), "rel_accuracy": head.get("rel_accuracy"),
            "wall_s_median": head.get("wall_s_median"),
            "baseline_numpy_s": head.get("baseline_numpy_s"),
            "baseline_scipy_s": head.get("baseline_scipy_s"),
            "ratio_numpy": head.get("ratio_numpy"), "ratio_scipy": head.get("ratio_scipy"),
            "peak_mem_mb": head.get("peak_mem_mb"), "target_rel_accuracy": 1e-4,
            "at_1e-3": res.get("1e-03"), "at_1e-4": head, "converged": conv,
        })

    print("\n== one-time compilation (fresh processes, own Numba cache dir) ==", flush=True)
    comp = bench_compile()
    print(f"   compile {comp['compile_s']:.2f} s (first call, empty cache); first call with "
          f"the cache filled {comp['cached_first_call_s']:.3f} s (cache load "
          f"{comp['cache_load_s']:.3f} s); import spheroid {comp['import_s']:.3f} s")
    for rec in records:
        rec["compile_s"] = comp["compile_s"]
        rec["cache_load_s"] = comp["cache_load_s"]

    print("\n== the authors' settings (N = 1000, Euler, dt = 1e-3 day) on the fast path ==",
          flush=True)
    auth = bench_authors_settings(settings)
    print(f"   {auth['case']}: {auth['n_steps']} steps in {_fmt_s(auth['wall_s'])} "
          f"(about 1 h in the authors' MATLAB code under Octave); accuracy "
          f"{auth['rel_accuracy']:.1e}")

    print("\n== scaling ==", flush=True)
    scal = bench_scaling(args.quick)
    vn = scal["vs_N"]
    for r in vn["rows"]:
        print(f"   N={r['N']:4d} dt_max=0.02: {_fmt_s(r['wall_s'])} {r['n_steps']:6d} steps "
              f"{r['per_step_us']:7.2f} us/step")
    print(f"   cost ~ N^{vn['exponent_total']:.2f} in total (steps grow once the CFL bound "
          f"binds), ~ N^{vn['exponent_per_step']:.2f} per step")
    vt = scal["vs_t_end"]
    for r in vt["rows"]:
        print(f"   t_end={r['t_end']:6.1f} d (N={vt['N']}, dt_max={vt['dt_max']:.4f}): "
              f"{_fmt_s(r['wall_s'])} {r['n_steps']:6d} steps")
    print(f"   cost ~ t_end^{vt['exponent']:.2f}")

    sweeps = []
    if not args.no_sweep:
        print("\n== 1,000-point sweep, 2 processes (multiprocessing pool) ==", flush=True)
        for tol in TOLS:
            sw = bench_sweep(tol)
            sweeps.append(sw)
            print(f"   accuracy {tol} (N={sw['N']}, dt_max={sw['dt_max']:.4f}): "
                  f"{sw['points']} simulations in {sw['wall_s']:.2f} s = "
                  f"{sw['sims_per_s']:.0f} simulations/s ({sw['succeeded']} succeeded)")

    print("\n== profile of one ARS(2,2,2) step (compiled pieces timed in loops, CPU time) ==",
          flush=True)
    N_prof = _settings()["t1-inc-free"]["settings"]["1e-04"]["N"]
    prof = bench_profile(N_prof)
    for name, p in prof["pieces"].items():
        print(f"   {name:58s} {p['us_per_call']:7.2f} us x {p['calls_per_step']} = "
              f"{p['us_per_step']:7.2f} us ({100 * p['us_per_step'] / prof['sum_us_per_step']:.0f}"
              "%)")
    sim = prof["simulation"]
    print(f"   sum {prof['sum_us_per_step']:.2f} us/step; in a whole run "
          f"{sim['kernel_us_per_step']:.2f} us/step; Python overhead per simulation "
          f"(set-up + saving 31 outputs) {1e3 * sim['python_overhead_s']:.2f} ms of "
          f"{1e3 * sim['total_s']:.2f} ms")
    print(f"   design alternative, the same compiled pieces driven by a Python step loop: "
          f"{prof['python_driven_us_per_step']:.2f} us/step "
          f"({prof['python_driven_us_per_step'] / sim['kernel_us_per_step']:.1f}x the "
          "whole-loop kernel)")
    print(f"   arithmetic: ~{prof['flops_per_point_per_step']:.0f} flops per grid point per "
          f"step (6 divisions), {prof['flops_per_step'] / 1e3:.0f} kflop per step at N="
          f"{N_prof}: {prof['flops_per_step'] / (sim['kernel_us_per_step'] * 1e3):.2f} "
          "Gflop/s achieved")

    print(f"\nbenchmark finished in {time.perf_counter() - t_all:.0f} s")
    if args.json:
        doc = {"cases": records, "compile": comp, "scaling": scal, "sweep": sweeps,
               "authors_settings": auth,
               "profile": prof, "machine": {"cpus": os.cpu_count(),
                                            "processor": platform.processor()},
               "quick": args.quick}
        Path(args.json).write_text(json.dumps(doc, indent=1, default=float))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
