r"""Accuracy study: which grid N and largest time step dt_max reach a stated accuracy.

For each benchmark case:

1. **Converged value.** Three runs refining space and time together,
   :math:`(N, \Delta t_{max}) = (N_0 2^j, \Delta t_0 2^{-j})`, j = 0, 1, 2. Both the ξ
   discretisation and ARS(2,2,2) are second order, and the automatic step
   :math:`\min(\Delta t_{max}, \mathrm{cfl}\,\Delta\xi/\max|\tilde v|)` halves with the pair,
   so the error of R(t) falls by 4 per level. The observed order
   :math:`p = \log_2(\|R_1 - R_0\|_\infty / \|R_2 - R_1\|_\infty)` is reported, and R(t) is
   Richardson-extrapolated with the formal order 2:
   :math:`R_\infty = R_2 + (R_2 - R_1)/3`.
2. **Error of a setting**: :math:`\max_t |R_{N,\Delta t}(t)/R_\infty(t) - 1|` over the daily
   outputs t = 0, 1, …, t_end of the whole run.
3. **Cheapest setting** for each tolerance (10⁻³, 10⁻⁴): N on a √2-geometric ladder, and for
   each N, dt_max on a √2-geometric ladder from large to small, until the tolerance is
   met (or the error stops falling — the spatial floor of that N). A setting counts only
   if the tolerance also holds at dt_max/√2 and dt_max/2 on the same grid, so that a
   cancellation of time against space error is not mistaken for accuracy. The cost of a setting
   is its work ``n_steps × (N + 1)`` (deterministic, unaffected by machine load; wall time
   is proportional to it, see ``run.py``'s scaling exponents).

Run ``python benchmarks/accuracy.py`` (about a minute for the incompressible cases, on one
core); it writes ``benchmarks/settings.json``, which ``run.py`` reads.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cases import CASE_BY_NAME, CASES, run_case  # noqa: E402

HERE = Path(__file__).resolve().parent
SETTINGS = HERE / "settings.json"
TOLERANCES = (1e-3, 1e-4)
N_LADDER = [25, 35, 50, 71, 100, 141, 200, 283, 400, 566, 800, 1131]
DT_LADDER = [0.32 * 2.0 ** (-j / 2) for j in range(15)]  # 0.32 ... 0.0025 day
#: (N0, dt0) of the refinement series, per model
SERIES = {"incompressible": (200, 0.01), "compressible": (100, 0.01),
          # 100 days: the nutrient boundary layer L/R ~ 0.06 at the end needs finer grids
          "t1-inc-free-beta0.1-100d": (400, 0.01)}


def _radius(case, N, dt_max, backend):
    sol = run_case(case, N, dt_max, backend)
    if sol.status != "success":
        raise RuntimeError(f"{case.name} at N={N}, dt_max={dt_max}: {sol.status}: "
                           f"{sol.message}")
    return sol.R, int(sol.stats["n_steps"])


def converged(case, backend="numba", levels=3):
    """Richardson-extrapolated R(t) at the daily outputs, with the series' diagnostics."""
    N0, dt0 = SERIES.get(case.name, SERIES[case.model])
    Rs, series = [], []
    for j in range(levels):
        N, dt = N0 * 2**j, dt0 / 2**j
        t0 = time.perf_counter()
        R, n_steps = _radius(case, N, dt, backend)
        Rs.append(R)
        series.append({"N": N, "dt_max": dt, "n_steps": n_steps,
                       "wall_s": time.perf_counter() - t0})
    d1 = np.max(np.abs(Rs[-2] / Rs[-3] - 1))
    d2 = np.max(np.abs(Rs[-1] / Rs[-2] - 1))
    p_obs = math.log2(d1 / d2) if d2 > 0 else math.inf
    R_inf = Rs[-1] + (Rs[-1] - Rs[-2]) / 3.0
    return R_inf, {"series": series, "observed_order": p_obs,
                   "finest_level_rel_error": float(np.max(np.abs(Rs[-1] / R_inf - 1))),
                   "R_end_converged_um": float(R_inf[-1])}


def cheapest(case, R_inf, tol, backend="numba", cache=None, budget_s=300.0):
    """Cheapest (N, dt_max) on the ladders with max relative error of R(t) <= tol.

    Stops after ``budget_s`` seconds with the best setting found so far (a guard for a
    slow model; the incompressible cases take seconds).
    """
    cache = {} if cache is None else cache
    deadline = time.perf_counter() + budget_s
    best = None
    tried = []

    def err_of(N, dt):
        key = (N, dt)
        if key not in cache:
            try:
                R, n_steps = _radius(case, N, dt, backend)
                err = float(np.max(np.abs(R / R_inf - 1)))
            except RuntimeError:
                err, n_steps = math.inf, 0
            cache[key] = (err, n_steps)
        return cache[key]

    for N in N_LADDER:
        if time.perf_counter() > deadline:
            break
        prev, prev_steps = math.inf, 0
        for j, dt in enumerate(DT_LADDER):
            err, n_steps = err_of(N, dt)
            work = n_steps * (N + 1)
            tried.append({"N": N, "dt_max": dt, "rel_error": err, "n_steps": n_steps})
            if best is not None and work >= best["work"]:
                break  # smaller steps at this N only cost more
            # robust: the tolerance must also hold at dt/sqrt(2) and dt/2, so that a
            # lucky cancellation of time against space error is not taken for accuracy
            if err <= tol and all(err_of(N, d)[0] <= tol for d in DT_LADDER[j + 1:j + 3]):
                best = {"N": N, "dt_max": dt, "rel_error": err, "n_steps": n_steps,
                        "work": work}
                break
            if err > 0.9 * prev and n_steps > prev_steps:
                break  # the spatial error of this N dominates: refine N instead
            # (a dt_max above a model's own step bound - the stiffness bound of the
            # compressible model - changes no step: go on down the ladder)
            prev, prev_steps = err, n_steps
        if best is not None and j == 0 and N > best["N"]:
            break  # even the largest step at this N costs more; finer N costs more still
    return best, tried


def study(case, backend="numba"):
    R_inf, conv = converged(case, backend)
    cache = {}
    out = {"case": case.name, "model": case.model, "source": case.source,
           "converged": conv, "settings": {}}
    budget = 300.0 if case.model == "incompressible" else 120.0
    for tol in TOLERANCES:
        best, _ = cheapest(case, R_inf, tol, backend, cache, budget_s=budget)
        out["settings"][f"{tol:.0e}"] = best
    out["R_inf"] = R_inf.tolist()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="*", default=None, help="case names (default: all)")
    ap.add_argument("--out", default=str(SETTINGS))
    args = ap.parse_args(argv)
    names = args.cases or [c.name for c in CASES]
    path = Path(args.out)
    results = json.loads(path.read_text()) if path.exists() else {}
    for name in names:
        case = CASE_BY_NAME[name]
        if not case.available():
            print(f"{name}: skipped (spheroid.radial.solvers.compressible is not available)")
            continue
        t0 = time.perf_counter()
        r = study(case)
        results[name] = r
        c = r["converged"]
        print(f"{name}: R(t_end) -> {c['R_end_converged_um']:.6f} um, observed order "
              f"{c['observed_order']:.2f}, finest level error {c['finest_level_rel_error']:.1e}"
              f"  ({time.perf_counter() - t0:.0f} s)")
        for tol, s in r["settings"].items():
            if s is None:
                print(f"   tol {tol}: not reached on the ladders")
            else:
                print(f"   tol {tol}: N = {s['N']}, dt_max = {s['dt_max']:.4g} day -> "
                      f"error {s['rel_error']:.2e}, {s['n_steps']} steps")
        path.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
