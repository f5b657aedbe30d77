"""Imposed Legendre modes on the growing sphere (Table 1 compressible, free growth,
R0 = 50 um): does a shape perturbation grow, how fast for each l, and is that the same
on two meshes? Also the unperturbed sphere, whose departure is seeded by the mesh.

    nice python tools/axisym_modes.py OUT                  # l = 2, 4, 6; h = 10, 6.25 um
    nice python tools/axisym_modes.py OUT --l 2 4 --h 10 --t-end 12
    nice python tools/axisym_modes.py OUT --half --l 2 3 4 --t-end 14   # odd l too

Each run starts from r = R0(1 + eps P_l(cos theta)) (eps = 0.01;
AxisymmetricModel(mode=(l, eps))) and records the surface's Legendre amplitudes
a_2, a_4, a_6, a_8 (AxisymmetricModel.surface_modes: r_s/R - 1 fitted by
sum a_l P_l) every day. Prints a_l(t) of the imposed mode and its mean growth rate
ln(a(t2)/a(t1))/(t2 - t1) over days 4-10 (linear regime: the amplitude stays < 0.07);
writes OUT/axisym-modes.png (OUT/axisym-modes-half.png with --half). The quarter
section's mirror plane z = 0 admits only even l; --half solves on the half section
(AxisymmetricModel(half=True)), where odd l are admitted.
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

from spheroid.axisym.solver import AxisymmetricModel  # noqa: E402
from spheroid.core.errors import SolverError  # noqa: E402
from spheroid.model.loads import Free  # noqa: E402
from spheroid.model.parameters import parameter_set  # noqa: E402


def mode_history(l: int, eps: float, h: float, t_end: float, dt: float = 0.1,
                 half: bool = False):
    """Days and the surface amplitudes {l: a_l(t)} of one run (l = 0: unperturbed)."""
    p = parameter_set("table1-compressible").parameters
    m = AxisymmetricModel(p, Free(), 50.0, 50.0, h=h, mode=(l, eps) if l else None,
                          half=half)
    t, ts, amps = 0.0, [0.0], [m.surface_modes()]
    m.solve_equilibrium(0.0)
    per_day = round(1.0 / dt)
    for k in range(round(t_end / dt)):
        try:
            m.step(dt, t)
        except SolverError as exc:          # a strongly nonlinear shape: stop here
            print(f"  (l = {l}, h = {h:g}: stopped at t = {t:g} day: {exc})")
            break
        t = (k + 1) * dt
        if (k + 1) % per_day == 0:
            ts.append(t)
            amps.append(m.surface_modes())
    return np.array(ts), {ll: np.array([a[ll] for a in amps]) for ll in amps[0]}


def growth_rate(t, a, t1=4.0, t2=10.0) -> float:
    i, j = int(np.argmin(abs(t - t1))), int(np.argmin(abs(t - t2)))
    return math.log(abs(a[j]) / abs(a[i])) / (t[j] - t[i])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--l", type=int, nargs="*", default=[2, 4, 6])
    ap.add_argument("--h", type=float, nargs="*", default=[10.0, 6.25])
    ap.add_argument("--eps", type=float, default=0.01)
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--half", action="store_true",
                    help="half section (no mirror plane): odd l are admitted")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()}")
    runs = {}
    for h in args.h:
        for l in [0] + args.l:
            t0 = time.perf_counter()
            t, a = mode_history(l, args.eps, h, args.t_end, half=args.half)
            runs[h, l] = (t, a)
            shown = " ".join(f"a{ll}({t[-1]:g}d) = {a[ll][-1]:+.2e}" for ll in a)
            if l:
                print(f"h = {h:5.2f} imposed l = {l}: a_{l}(t) every 2 days "
                      + " ".join(f"{v:.3g}" for v in a[l][::2])
                      + f"; rate days 4-10 = {growth_rate(t, a[l]):.3f} /day; {shown}; "
                      f"{time.perf_counter() - t0:.0f} s", flush=True)
            else:
                print(f"h = {h:5.2f} unperturbed: {shown}; {time.perf_counter() - t0:.0f} s",
                      flush=True)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10.0, 4.0), layout="constrained")
    ax0, ax1 = fig.subplots(1, 2)
    styles = dict(zip(args.h, ("-", "--", ":", "-."), strict=False))
    for (h, l), (t, a) in runs.items():
        if l:
            ax0.semilogy(t, np.abs(a[l]), styles[h], color=f"C{l}",
                         label=f"l = {l}, h = {h:g} µm")
        else:
            for ll in ((2, 3, 4) if args.half else (2, 4, 6)):
                ax1.semilogy(t, np.abs(a[ll]) + 1e-12, styles[h], color=f"C{ll}",
                             label=f"a_{ll}, h = {h:g} µm")
    ax0.set_title(f"imposed mode, eps = {args.eps:g}: |a_l(t)|")
    ax1.set_title("unperturbed sphere (mesh seed): |a_l(t)|")
    for ax in (ax0, ax1):
        ax.set_xlabel("t [day]")
        ax.legend(fontsize=7)
    fig.savefig(args.out / ("axisym-modes-half.png" if args.half else "axisym-modes.png"),
                dpi=100)
    return 0


if __name__ == "__main__":
    sys.exit(main())
