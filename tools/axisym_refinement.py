"""Refinement study of the axisymmetric solver: a sphere (Table 1, R0 = 50 um)
to 30 days on three meshes, free, in a gel (c_H = 0.87), under a pressure (P = 0.65)
and between plates (z = +-60 um), against the radial solver where it applies.

    nice python tools/axisym_refinement.py                      # h = 10, 6.25, 5 um
    nice python tools/axisym_refinement.py --h 10 7 --t-end 20 --loads free gel
    nice python tools/axisym_refinement.py --model incompressible --loads free gel pressure

Prints one row per (load, mesh): status, the time reached, step retries, max |dR/R|
against the radial solver (N = 200) over the daily outputs up to days 10, 20 and the
end (plates: against the finest mesh), |aspect ratio - 1| at days 10, 20 and the end
(plates: the aspect ratio), and the wall time. With --json FILE the rows are also
written as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

from spheroid import simulate  # noqa: E402
from spheroid.axisym.solver import AxisymmetricModel  # noqa: E402
from spheroid.model.loads import Free, Gel, Pressure  # noqa: E402
from spheroid.model.parameters import parameter_set  # noqa: E402
from spheroid.radial.solvers.options import SolverOptions  # noqa: E402

LOADS = {"free": (Free(), None), "gel": (Gel(0.87), None), "pressure": (Pressure(0.65), None),
         "plates": (Free(), 60.0)}


def run_case(load_name: str, h: float, t_end: float, dt: float,
             model: str = "compressible") -> dict:
    p = parameter_set(f"table1-{model}").parameters
    load, wall_z = LOADS[load_name]
    t0 = time.perf_counter()
    m = AxisymmetricModel(p, load, 50.0, 50.0, h=h, wall_z=wall_z)
    res = m.run(t_end, dt=dt, output_interval=1.0, keep_snapshots=False)
    return {"load": load_name, "h": h, "status": res.status, "message": res.message,
            "t": res.t.tolist(), "R": res.R.tolist(), "aspect": res.aspect_ratio.tolist(),
            "retries": int(res.stats["retries"]), "steps": int(res.stats["steps"]),
            "wall_s": time.perf_counter() - t0, "load_avg": os.getloadavg()[0]}


def _upto(t, x, day):
    sel = np.asarray(t) <= day + 1e-9
    return float(np.max(np.asarray(x)[sel])) if sel.any() else float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, nargs="*", default=[10.0, 6.25, 5.0])
    ap.add_argument("--t-end", type=float, default=30.0)
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--loads", nargs="*", default=list(LOADS))
    ap.add_argument("--model", default="compressible",
                    choices=("compressible", "incompressible"))
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    p = parameter_set(f"table1-{args.model}").parameters
    T = args.t_end
    days = np.arange(0.0, T + 1e-9, 1.0)
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()}; dt = {args.dt}; "
          f"model = {args.model} (Table 1)")
    print(f"{'load':>8} {'h_um':>5} {'status':>9} {'t_end':>5} {'retry':>5} "
          f"{'dR/R<=10d':>9} {'<=20d':>9} {'<=end':>9} {'|AR-1|10d':>9} {'20d':>9} "
          f"{'end':>9} {'wall_s':>6}")
    rows = []
    for name in args.loads:
        load, wall_z = LOADS[name]
        runs = [run_case(name, h, T, args.dt, args.model) for h in args.h]
        if wall_z is None:
            sol = simulate(p, load, 50.0, T, model=args.model,
                           options=SolverOptions(N=200), output_interval=1.0)
            ref_R = sol.radius_at(days)
        else:
            ref_R = np.asarray(runs[-1]["R"])          # plates: the finest mesh
        for r in runs:
            n = len(r["R"])
            rel = np.abs(np.asarray(r["R"]) / ref_R[:n] - 1)
            ar = np.abs(np.asarray(r["aspect"]) - 1) if wall_z is None else \
                np.asarray(r["aspect"])
            r.update(err10=_upto(r["t"], rel, 10), err20=_upto(r["t"], rel, 20),
                     err_end=float(rel.max()),
                     ar10=float(ar[min(10, n - 1)]), ar20=float(ar[min(20, n - 1)]),
                     ar_end=float(ar[-1]))
            print(f"{name:>8} {r['h']:5.2f} {r['status']:>9} {r['t'][-1]:5.1f} "
                  f"{r['retries']:5d} {r['err10']:9.2e} {r['err20']:9.2e} "
                  f"{r['err_end']:9.2e} {r['ar10']:9.2e} {r['ar20']:9.2e} {r['ar_end']:9.2e} "
                  f"{r['wall_s']:6.1f}", flush=True)
            if r["status"] != "success":
                print(f"         {r['message']}")
            rows.append(r)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
