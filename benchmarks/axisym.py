"""Speed of the axisymmetric finite-element solver on the 30-day spherical validation run.

    nice python benchmarks/axisym.py                          # default mesh, dt = 0.1 day
    nice python benchmarks/axisym.py --h 10 6.25 5            # several meshes
    nice python benchmarks/axisym.py --baseline 8e062c9       # and a baseline revision

Case: Table 1 compressible parameters, free growth, R0 = 50 um, 30 days, daily output,
Heun scheme. Each run is a separate Python process (one BLAS thread) that times
``AxisymmetricModel.run`` only (imports, mesh and set-up excluded; they are reported
apart): wall seconds and CPU seconds of the process (the CPU time is what one core
costs; on a loaded machine the wall time is longer). With ``--baseline REV`` the same
case is run, alternating with the current source, with the solver of git revision REV
(extracted with ``git archive`` into a temporary folder), so both are measured under
the same machine load.

Printed per run: mesh (h, elements, DOFs), steps, wall and CPU seconds, ms of CPU per
step, where the (wall) time goes (residuals, tangents, LU factorisations and solves,
nutrient, growth update), Newton iterations, residual evaluations and factorisations
per step, step retries, the largest relative error of R(t) against the radial solver
(N = 200) over the daily outputs (all, and up to day 20) and |aspect ratio - 1| at the
end. Imposed shape perturbations of the free sphere grow (docs/axisymmetric.md): the
seed the mesh gives grows and, after day ~20, makes R(t) depart from the radially
symmetric solution.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(var, "1")
ROOT = Path(__file__).resolve().parents[1]


def worker(h: float, dt: float, t_end: float, scheme: str) -> dict:
    """One timed run in this process (the source on sys.path)."""
    from spheroid.axisym.solver import AxisymmetricModel
    from spheroid.model.loads import Free
    from spheroid.model.parameters import parameter_set

    p = parameter_set("table1-compressible").parameters
    t0 = time.perf_counter()
    m = AxisymmetricModel(p, Free(), 50.0, 50.0, h=h, scheme=scheme)
    setup = time.perf_counter() - t0
    c0, w0 = time.process_time(), time.perf_counter()
    res = m.run(t_end, dt=dt, output_interval=1.0, keep_snapshots=False)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    return {"h": h, "setup_s": setup, "wall_s": wall, "cpu_s": cpu, "status": res.status,
            "t": res.t.tolist(), "R": res.R.tolist(),
            "aspect_end": float(res.aspect_ratio[-1]), "load": os.getloadavg()[0],
            "stats": {k: v for k, v in res.stats.items() if isinstance(v, (int, float))}}


def _spawn(src: Path, args) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", "--h", str(args[0]),
           "--dt", str(args[1]), "--t-end", str(args[2]), "--scheme", args[3]]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def _row(label: str, r: dict, R_ref, days) -> str:
    import numpy as np

    st = r["stats"]
    n = max(st.get("steps", 1), 1)
    R = np.array(r["R"])
    rel = np.abs(R / R_ref[: len(R)] - 1)
    w = r["wall_s"]

    def pc(key):
        return f"{100 * st[key] / w:5.0f}" if key in st else "    -"

    def per(key):
        return f"{st[key] / n:5.2f}" if key in st else "    -"

    return (f"{label:>9} {r['h']:5.2f} {st.get('n_elements', 0):5d} {st.get('n_dofs', 0):5d} "
            f"{n:5d} {w:7.2f} {r['cpu_s']:7.2f} {1e3 * r['cpu_s'] / n:6.1f} "
            f"{pc('t_residual')} {pc('t_tangent')} {pc('t_solve')} {pc('t_mech')} "
            f"{pc('t_nutrient')} {pc('t_growth')} {per('newton_iterations')} "
            f"{per('residuals')} {per('factorizations')} {st.get('retries', 0):3d} "
            f"{rel.max():9.2e} {rel[np.array(r['t']) <= 20 + 1e-9].max():9.2e} "
            f"{abs(r['aspect_end'] - 1):9.2e} {r['load']:5.1f} {r['status']}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, nargs="*", default=[6.25])
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--t-end", type=float, default=30.0)
    ap.add_argument("--scheme", default="heun")
    ap.add_argument("--baseline", help="git revision whose solver is timed alongside")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each (A B A B ...)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.h[0], args.dt, args.t_end, args.scheme)))
        return 0
    import numpy as np

    sys.path.insert(0, str(ROOT / "src"))
    from spheroid import simulate
    from spheroid.model.loads import Free
    from spheroid.model.parameters import parameter_set
    from spheroid.radial.solvers.options import SolverOptions

    p = parameter_set("table1-compressible").parameters
    T = args.t_end
    days = np.arange(0.0, T + 1e-9, 1.0)
    ref = simulate(p, Free(), 50.0, T, model="compressible", options=SolverOptions(N=200),
                   output_interval=1.0)
    R_ref = ref.radius_at(days)
    print(f"machine: {os.cpu_count()} cores, load average at start {os.getloadavg()}")
    print(f"radial reference N = 200: R({T:g}) = {R_ref[-1]:.2f} um")
    print(f"{'source':>9} {'h_um':>5} {'elems':>5} {'dofs':>5} {'steps':>5} {'wall_s':>7} "
          f"{'cpu_s':>7} {'ms/st':>6} {'res%':>5} {'tan%':>5} {'LU%':>5} {'mech%':>5} "
          f"{'nutr%':>5} {'grow%':>5} {'newt':>5} {'resid':>5} {'fact':>5} {'rty':>3} "
          f"{'max|dR/R|':>9} {'(t<=20d)':>9} {'|AR-1|':>9} {'load':>5}")
    with tempfile.TemporaryDirectory() as tmp:
        base = None
        if args.baseline:
            arch = subprocess.run(["git", "-C", str(ROOT), "archive", args.baseline, "src"],
                                  capture_output=True, check=True).stdout
            subprocess.run(["tar", "-x", "-C", tmp], input=arch, check=True)
            base = Path(tmp) / "src"
        for h in args.h:
            case = (h, args.dt, T, args.scheme)
            for _ in range(args.repeat):
                print(_row("current", _spawn(ROOT / "src", case), R_ref, days), flush=True)
                if base is not None:
                    print(_row(args.baseline[:9], _spawn(base, case), R_ref, days),
                          flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
