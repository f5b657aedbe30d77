"""Sphere validation figure of docs/axisymmetric.md: the axisymmetric solver against the
radial solver (Table 1 compressible, R0 = 50 um, 10 days; free, pressure 0.65, gel 0.87).

    nice python tools/axisym_sphere_validation.py OUT    # ~2-4 min on 2 loaded cores

Prints max |dR/R| over the daily outputs and writes OUT/axisym-sphere-validation.png:
R(t) of both solvers and, at day 10, J_e, sigma_rr, sigma_tt and c at every quadrature
point of the tumour against the radial profiles (r = distance from the centre).
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

from spheroid import simulate  # noqa: E402
from spheroid.axisym.solver import AxisymmetricModel  # noqa: E402
from spheroid.model.loads import Free, Gel, Pressure  # noqa: E402
from spheroid.model.parameters import parameter_set  # noqa: E402


def main(argv=None) -> int:
    out = Path((argv or sys.argv[1:] or ["."])[0])
    out.mkdir(parents=True, exist_ok=True)
    p = parameter_set("table1-compressible").parameters
    T = 10.0
    loads = {"free": Free(), "pressure P = 0.65": Pressure(0.65), "gel c_H = 0.87": Gel(0.87)}
    from matplotlib.figure import Figure
    fig = Figure(figsize=(13.0, 6.5), layout="constrained")
    axes = fig.subplots(len(loads), 5)
    for row, (label, load) in enumerate(loads.items()):
        m = AxisymmetricModel(p, load, 50.0, 50.0, h=7.0)
        res = m.run(T, dt=0.05, output_interval=1.0, keep_snapshots=False)
        sol = simulate(p, load, 50.0, T, model="compressible", output_interval=T)
        R_rad = sol.radius_at(res.t)
        err = np.max(np.abs(res.R / R_rad - 1))
        print(f"{label:18s}: max |dR/R| = {err:.2e} over 10 days; aspect ratio - 1 at day "
              f"10 = {res.aspect_ratio[-1] - 1:+.1e}; {res.stats['wall_s']:.1f} s")
        ax = axes[row, 0]
        ax.plot(res.t, R_rad, "k-", label="radial")
        ax.plot(res.t, res.R, "o", ms=3, label="axisymmetric FE")
        ax.set_ylabel(f"{label}\nR [µm]")
        ax.legend(fontsize=7)
        q = m.quadrature_fields()
        r_rad = sol.xi * sol.R[-1]
        for col, name in enumerate(("J_e", "sigma_rr", "sigma_tt", "c"), start=1):
            ax = axes[row, col]
            ax.plot(q["rho"].ravel(), q[name].ravel(), ".", ms=1.5, alpha=0.5)
            ax.plot(r_rad, sol.profile(name, T), "k-", lw=1)
            ax.set_title(name if row == 0 else "", fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("r [µm]")
    axes[-1, 0].set_xlabel("t [day]")
    fig.savefig(out / "axisym-sphere-validation.png", dpi=100)
    return 0


if __name__ == "__main__":
    sys.exit(main())
