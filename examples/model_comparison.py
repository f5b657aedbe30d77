"""Model comparison with AICc: does the growth curve need tissue rearrangement (β > 0)?

Two nested models are fitted to the same CSV with :func:`spheroid.calibration.fit.run_fit`:
model A with β = 0 (eta, k free; m = 2) and model B with β free (eta, k, beta; m = 3).
The synthetic "measurements" come from β = 0.1, so B should win. AICc
= n ln(RSS/n) + 2m + 2m(m+1)/(n−m−1) penalises B's extra parameter; only differences
between models fitted to the same data mean anything. Akaike weights
w_i ∝ exp(−ΔAICc_i/2) give the relative support.
"""

import math

import numpy as np

import spheroid as sp
from spheroid.calibration.config import load_fit_config
from spheroid.calibration.fit import run_fit

truth = sp.parameter_set("table1-incompressible").parameters.replace(beta=0.1)
sol = sp.simulate(truth, sp.Free(), R0=60.0, t_end=20.0, output_interval=2.0)
rng = np.random.default_rng(7)
R = sol.R * (1 + 0.02 * rng.standard_normal(sol.R.size))
R[0] = sol.R[0]
with open("my_radii.csv", "w") as fh:
    fh.write("t_day,radius_um,std_um\n")
    fh.writelines(f"{t:g},{r:.2f},{0.02 * r:.2f}\n" for t, r in zip(sol.t, R, strict=True))


def fit(name, free):
    config = {
        "name": name, "model": "incompressible", "objective": "least_squares",
        "parameter_set": "table1-incompressible",
        "stage": [{"name": "main", "parameters": free,
                   "search": {"method": "multistart", "starts": 0, "max_nfev": 15,
                              "polish_maxfev": 40,
                              "init": [{"eta": 0.8, "k": 2.5, "beta": 0.02}]},
                   "curves": [{"file": "my_radii.csv", "condition": "free",
                               "load": {"kind": "free"}}]}]}
    return run_fit(load_fit_config(config), f"fit-{name}", workers=1, progress=False,
                   figures=False, check_default_solver=False)


bounds = {"eta": {"low": 0.1, "high": 5.0}, "k": {"low": 0.5, "high": 10.0}}
results = {"A (beta = 0)": fit("A", bounds),
           "B (beta free)": fit("B", dict(bounds, beta={"low": 0.0, "high": 0.5,
                                                         "scale": "linear"}))}
best = min(r["AICc"] for r in results.values())
weights = {k: math.exp(-(r["AICc"] - best) / 2) for k, r in results.items()}
total = sum(weights.values())
print(f"{'model':14s} {'m':>2s} {'ERR':>7s} {'AICc':>8s} {'dAICc':>6s} {'weight':>6s}")
for name, r in results.items():
    print(f"{name:14s} {r['m']:2d} {r['ERR']:7.4f} {r['AICc']:8.2f} {r['AICc'] - best:6.2f} "
          f"{weights[name] / total:6.3f}")
b = results["B (beta free)"]["parameters"]
print(f"model B: beta = {b['beta']:.3f} (truth 0.1), eta = {b['eta']:.3f}, k = {b['k']:.3f}")
winner = min(results, key=lambda k: results[k]["AICc"])
print(f"preferred by AICc: {winner}; fits: success")
