"""Fit the model to your own CSV.

Writes ``my_spheroid.csv`` — here synthetic "measurements": diameters every day for 10
days of a free-growing spheroid simulated with eta = 1.2, k = 3.0 and 3 % noise, with
error bars — and fits eta and k to it with ``spheroid fit`` and
``examples/fit_your_data.toml``. Replace the CSV by your own data (columns: time [day],
radius or diameter [µm], optional error or lower/upper bars).
"""

import json
import shutil
from pathlib import Path

import numpy as np

import spheroid as sp
from spheroid.cli import main

# --- "your" data: a CSV of diameters with error bars --------------------------------
truth = sp.parameter_set("table1-incompressible").parameters.replace(eta=1.2, k=3.0)
sol = sp.simulate(truth, sp.Free(), R0=60.0, t_end=10.0, output_interval=1.0)
rng = np.random.default_rng(1)
diameter = 2 * sol.R * (1 + 0.03 * rng.standard_normal(sol.R.size))
diameter[0] = 2 * sol.R[0]
with open("my_spheroid.csv", "w") as fh:
    fh.write("# my spheroids, free suspension; diameter [um], mean +- std\n")
    fh.write("t_day,diameter_um,std_um\n")
    for t, d in zip(sol.t, diameter, strict=True):
        fh.write(f"{t:g},{d:.1f},{0.03 * d:.1f}\n")
print(Path("my_spheroid.csv").read_text())

# --- the fit --------------------------------------------------------------------------
shutil.copy(Path(__file__).with_name("fit_your_data.toml"), "fit_your_data.toml")
code = main(["fit", "fit_your_data.toml", "--out", "fit-out", "--workers", "1"])
summary = json.loads(Path("fit-out/summary.json").read_text())
best = summary["parameters"]
print("exit code", code, "| status", "success" if code == 0 else "failed")
print(f"fitted eta = {best['eta']:.3f} (truth 1.2), k = {best['k']:.3f} (truth 3.0)")
print(f"ERR = {summary['ERR']:.4f}, AICc = {summary['AICc']:.2f}, n = {summary['n']}, "
      f"m = {summary['m']}")
print("files:", sorted(p.name for p in Path("fit-out").iterdir()))
