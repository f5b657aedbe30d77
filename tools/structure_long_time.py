"""Figure long-time.png of the structure page: the optima of the paper's law and of
greenspan (docs/structure/optima.json: the best points of the profile likelihoods of the
bundled 983b fits, each a converged local re-fit) run on to day 100 for the 10000-cell
spheroids, against the medians of the data; prints R at day 21 (the last data day), the
growth rate over days 17-21 and R at day 100. Run from the repository root:
    python tools/structure_long_time.py [--fits docs/structure/optima.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import spheroid as sp  # noqa: E402
from spheroid.io.data.structure import load_structure_dataset  # noqa: E402
from spheroid.radial.solvers.options import SolverOptions  # noqa: E402

HERE = Path(__file__).resolve().parents[1] / "docs" / "structure"
LAW = {"paper": "paper", "greenspan": "greenspan"}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--fits", default=str(HERE / "optima.json"))
    fits = json.loads(Path(ap.parse_args().fits).read_text())
    data = load_structure_dataset("browning2021-983b-incucyte").get("10000")
    tu = data.t_unique
    med = np.array([np.median(data.values[data.t == t]) for t in tu])
    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    ax.plot(tu, med, "k.", ms=3, label="data, median of the spheroids (10000 cells)")
    t = np.linspace(0.0, 98.0, 197)
    for i, (name, fit) in enumerate(fits.items()):
        v = fit["parameters"]
        law = name.split("-")[1]
        p = sp.Parameters(eta=v["eta"], k=v["k"], gamma_c=v["gamma_c"], D=v["L"] ** 2)
        gp = {k: v[k] for k in ("lambda_M", "lambda_A", "lambda_N", "c_N", "eps_N")
              if k in v}
        sol = sp.simulate(p, sp.Free(), v["R0_10000"], float(t[-1]), t_eval=t,
                          options=SolverOptions(N=40, dt_max=0.05), growth=LAW[law],
                          growth_parameters=gp)
        t21, t17 = 19.0, 15.0  # days 21 and 17 on the simulation axis (starts at day 2)
        r21, r17 = np.interp([t21, t17], t, sol.R)
        print(f"{name}: R(21 d) = {r21:.0f} um, dR/dt(17-21 d) = {(r21 - r17) / 4:.1f} "
              f"um/day, R(100 d) = {sol.R[-1]:.0f} um, R(99-100 d) rate = "
              f"{(sol.R[-1] - sol.R[-3]) / (t[-1] - t[-3]):.2f} um/day")
        ax.plot(t + 2.0, sol.R, "-" if law == "paper" else "--", color=f"C{i}",
                label=f"{name} best fit: R(100 d) = {sol.R[-1]:.0f} um")
    ax.axhspan(350, 380, color="0.85", lw=0, label="arrest of the data, 350-380 um")
    ax.set_xlabel("time [day]")
    ax.set_ylabel("radius R [um]")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(HERE / "long-time.png", dpi=110)
    print("wrote", HERE / "long-time.png")


if __name__ == "__main__":
    main()
