"""Speed of the axisymmetric finite-element solver on the 30-day spherical validation run.

    nice python benchmarks/axisym.py                    # h = 10, 7, 5 um, dt = 0.1 day
    nice python benchmarks/axisym.py --h 7 --dt 0.1     # one setting

Case: Table 1 compressible parameters, free growth, R0 = 50 um, 30 days, daily output.
Reference: the radial solver (spheroid.simulate, model="compressible") at N = 400, in the
same process (its own accuracy is printed: N = 200 vs N = 400). For each mesh the script
prints the mesh (h, elements, DOFs), the steps, the wall time, the cost per step, where
the time goes (mechanics = assembly + Newton solves, nutrient, growth update), the
largest relative error of R(t) over the daily outputs (all, and up to day 20) and the
final departure of the aspect ratio from 1. The free sphere is shape-unstable at
R >> L (docs/axisymmetric.md): mesh-level asymmetries grow and, after day ~25, make R(t)
depart from the radially symmetric solution; the day-20 column is the discretisation
error.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(var, "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

from spheroid import simulate  # noqa: E402
from spheroid.axisym.solver import AxisymmetricModel  # noqa: E402
from spheroid.parameters import parameter_set  # noqa: E402
from spheroid.scenarios import Free  # noqa: E402
from spheroid.solvers.options import SolverOptions  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, nargs="*", default=[10.0, 7.0, 5.0])
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--t-end", type=float, default=30.0)
    ap.add_argument("--scheme", default="heun")
    args = ap.parse_args(argv)
    p = parameter_set("table1-compressible").parameters
    T = args.t_end
    t0 = time.perf_counter()
    ref = simulate(p, Free(), 50.0, T, model="compressible",
                   options=SolverOptions(N=400), output_interval=1.0)
    t_ref = time.perf_counter() - t0
    ref2 = simulate(p, Free(), 50.0, T, model="compressible",
                    options=SolverOptions(N=200), output_interval=1.0)
    days = np.arange(0.0, T + 1e-9, 1.0)
    R_ref = ref.radius_at(days)
    print(f"machine load (uptime): {os.getloadavg()}")
    print(f"radial reference N=400: R({T:g}) = {R_ref[-1]:.2f} um, {t_ref:.2f} s; "
          f"N=200 vs 400: max |dR/R| = "
          f"{np.max(np.abs(ref2.radius_at(days) / R_ref - 1)):.2e}")
    print(f"{'h_um':>6} {'elems':>6} {'dofs':>6} {'steps':>6} {'wall_s':>8} {'ms/step':>8} "
          f"{'mech%':>6} {'nutr%':>6} {'grow%':>6} {'newton/step':>11} {'max|dR/R|':>10} "
          f"{'(t<=20d)':>9} {'|AR-1|(T)':>10}")
    for h in args.h:
        m = AxisymmetricModel(p, Free(), 50.0, 50.0, h=h, scheme=args.scheme)
        res = m.run(T, dt=args.dt, output_interval=1.0, keep_snapshots=False)
        st = res.stats
        rel = np.abs(res.R / R_ref[: len(res.R)] - 1)
        err = np.max(rel)
        err20 = np.max(rel[res.t <= 20.0 + 1e-9])
        ar = abs(res.aspect_ratio[-1] - 1)
        w = st["wall_s"]
        print(f"{h:6.1f} {st['n_elements']:6d} {st['n_dofs']:6d} {st['steps']:6d} {w:8.2f} "
              f"{1e3 * w / st['steps']:8.1f} {100 * st['t_mech'] / w:6.1f} "
              f"{100 * st['t_nutrient'] / w:6.1f} {100 * st['t_growth'] / w:6.1f} "
              f"{st['newton_iterations'] / st['steps']:11.2f} {err:10.2e} {err20:9.2e} "
              f"{ar:10.2e}  {res.status}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
