"""Linear stability of the growing sphere (Table 1 compressible, free growth, R0 = 50 um):
growth rate of each Legendre mode P_l against l and t (spheroid.axisym.stability), and
the imposed-mode rates of the nonlinear axisymmetric solver next to it.

    nice python tools/axisym_stability.py OUT                 # l = 0..16, 30 days
    nice python tools/axisym_stability.py OUT --l 2 3 4 --t-end 12
    nice python tools/axisym_stability.py OUT --parameter-set table1-incompressible

Prints the relative growth rates ln(a(10)/a(4))/6 of every l (the interval over which
the nonlinear solver's imposed-mode rates are measured, tools/axisym_modes.py) and
sigma_l(t) = d ln a_l/dt at days 5, 10, 20, 30; writes OUT/axisym-stability.png
(sigma_l(t) for several l, and sigma_l against l at several times with the nonlinear
solver's rates).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

import spheroid as sp  # noqa: E402
from spheroid.axisym.stability import stability  # noqa: E402
from spheroid.model.parameters import parameter_set  # noqa: E402

#: the nonlinear solver's imposed-mode rates, days 4-10 (docs/axisymmetric.md,
#: tools/axisym_modes.py; h = 10 and 6.25 um)
NONLINEAR = {2: (0.128, 0.126), 3: (0.193, 0.192), 4: (0.229, 0.233), 6: (0.263, 0.275)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--l", type=int, nargs="*", default=list(range(0, 17)))
    ap.add_argument("--t-end", type=float, default=30.0)
    ap.add_argument("--N", type=int, default=24)
    ap.add_argument("--dt", type=float, default=0.025)
    ap.add_argument("--parameter-set", default="table1-compressible")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()}")
    p = parameter_set(args.parameter_set).parameters
    inc = p.K is None
    t0 = time.perf_counter()
    base = sp.simulate(p, sp.Free(), 50.0, args.t_end, output_interval=0.02,
                       options=None if inc else sp.SolverOptions(mechanics="quasistatic"))
    print(f"radial base: {time.perf_counter() - t0:.1f} s, R({args.t_end:g}) = "
          f"{base.R[-1]:.2f} um")
    res = {}
    for ll in args.l:
        t0 = time.perf_counter()
        r = stability(base, ll, t_end=args.t_end, dt=args.dt, N=args.N)
        res[ll] = r
        sig = r.rate(ll)
        at = {d: sig[int(np.argmin(abs(r.t - d)))] for d in (5, 10, 20, 30) if d <= r.t[-1]}
        m410 = r.mean_rate(ll, 4, 10) if ll != 1 else float("nan")
        print(f"l = {ll:2d}: mean rate days 4-10 = {m410:+.4f} /day; sigma(t) "
              + " ".join(f"d{d}: {v:+.4f}" for d, v in at.items())
              + f"; a_l(t_end) = {r.relative(ll)[-1]:.4g}; {time.perf_counter() - t0:.1f} s",
              flush=True)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 4.0), layout="constrained")
    ax0, ax1 = fig.subplots(1, 2)
    for ll in [v for v in (0, 2, 3, 4, 6, 8, 12, 16) if v in res]:
        r = res[ll]
        ax0.plot(r.t[1:], r.rate(ll)[1:], label=f"l = {ll}")
    ax0.axhline(0.0, color="k", lw=0.5)
    ax0.set_xlabel("t [day]")
    ax0.set_ylabel("sigma_l = d ln(delta_l / R)/dt [1/day]")
    ax0.set_title("linear growth rate of P_l relative to the base")
    ax0.legend(fontsize=7)
    ls = sorted(v for v in res if v >= 2)
    for d in (5, 10, 20, 30):
        if d > args.t_end:
            continue
        vals = [res[ll].rate(ll)[int(np.argmin(abs(res[ll].t - d)))] for ll in ls]
        ax1.plot(ls, vals, "o-", ms=3, label=f"sigma_l at day {d}")
    ax1.plot(ls, [res[ll].mean_rate(ll, 4, 10) for ll in ls], "k--",
             label="linear, mean days 4-10")
    for ll, (a, b) in ({} if inc else NONLINEAR).items():
        ax1.plot([ll, ll], [a, b], "ks", ms=5,
                 label="nonlinear solver, days 4-10" if ll == 2 else None)
    ax1.axhline(0.0, color="k", lw=0.5)
    ax1.set_xlabel("l")
    ax1.set_title("against l")
    ax1.legend(fontsize=7)
    fig.savefig(args.out / ("axisym-stability-incompressible.png" if inc
                            else "axisym-stability.png"), dpi=100)
    return 0


if __name__ == "__main__":
    sys.exit(main())
