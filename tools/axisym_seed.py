"""The unperturbed free sphere (Table 1 compressible, R0 = 50 um) against the radial
solver and the linear stability analysis: does the mesh seed grow at the linear rates,
and how large is the volume-equivalent radius's departure compared with the square of
the shape amplitudes?

    nice python tools/axisym_seed.py                 # h = 10, 6.25 um, 30 days
    nice python tools/axisym_seed.py --h 6.25 --t-end 25

Prints, every 2 days: |dR/R| (R the volume-equivalent radius against the radial
solver), the surface amplitudes a_2 ... a_12 (AxisymmetricModel.surface_modes), their
sum of squares S, and the ratio |dR/R| / S; then, for each l, the amplification of
|a_l| between days T1 and T2 in the run against exp(int sigma_l dt) of the linear
analysis (spheroid.axisym.stability).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

import spheroid as sp  # noqa: E402
from spheroid.axisym.solver import AxisymmetricModel  # noqa: E402
from spheroid.axisym.stability import stability  # noqa: E402
from spheroid.core.errors import SolverError  # noqa: E402
from spheroid.model.parameters import parameter_set  # noqa: E402

LS = (2, 4, 6, 8, 10, 12)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, nargs="*", default=[10.0, 6.25])
    ap.add_argument("--t-end", type=float, default=30.0)
    ap.add_argument("--window", type=float, nargs=2, default=[14.0, 22.0])
    args = ap.parse_args(argv)
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()}")
    p = parameter_set("table1-compressible").parameters
    base = sp.simulate(p, sp.Free(), 50.0, args.t_end, output_interval=0.02,
                       options=sp.SolverOptions(mechanics="quasistatic"))
    lin = {ll: stability(base, ll, dt=0.05, N=16, output_interval=1.0) for ll in LS}
    t1, t2 = args.window
    for h in args.h:
        t0 = time.perf_counter()
        m = AxisymmetricModel(p, sp.Free(), 50.0, 50.0, h=h)
        m.solve_equilibrium(0.0)
        dt, t, rows = 0.1, 0.0, {}
        for k in range(round(args.t_end / dt)):
            try:
                m.step(dt, t)
            except SolverError as exc:
                print(f"  stopped at t = {t:g}: {exc}")
                break
            t = (k + 1) * dt
            if (k + 1) % 10 == 0:
                rows[round(t)] = (m.radius(), m.surface_modes(l_max=max(LS)))
        print(f"h = {h:g} um ({time.perf_counter() - t0:.0f} s)")
        for d, (R, a) in rows.items():
            if d % 2:
                continue
            dR = abs(R / float(base.radius_at([float(d)])[0]) - 1.0)
            S = sum(a[ll] ** 2 for ll in LS)
            print(f"  day {d:2d}: |dR/R| = {dR:.2e}  "
                  + " ".join(f"a{ll} = {a[ll]:+.1e}" for ll in LS)
                  + f"  S = {S:.2e}  |dR/R|/S = {dR / S if S > 0 else math.nan:.2g}")
        if round(t1) in rows and round(t2) in rows:
            for ll in LS:
                a1, a2 = abs(rows[round(t1)][1][ll]), abs(rows[round(t2)][1][ll])
                r = lin[ll].relative(ll)
                i, j = (int(np.argmin(abs(lin[ll].t - tt))) for tt in (t1, t2))
                print(f"  l = {ll:2d}: |a| day {t1:g} -> {t2:g}: x{a2 / a1:.3g} in the run, "
                      f"x{abs(r[j] / r[i]):.3g} linear")
    return 0


if __name__ == "__main__":
    sys.exit(main())
