"""Profile likelihoods on synthetic data with known parameters (docs/inference.md).

Data: a free and a 0.7 % gel curve at the Helmlinger times, simulated with
eta = 0.8, k = 2.5, gamma_c = 0.8, L = 65, c_H = 0.32 (beta = 0) and 3 % relative noise.
Five parameters are fitted and profiled. Run from the repository root:

    python tools/synthetic_profile.py docs/inference [SEED]

(the page shows seed 2024, the default).
"""

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import numpy as np

import spheroid as sp
from spheroid.calibration import FitProblem, FreeParameter, LoadSpec, Target
from spheroid.calibration.profile import profile_likelihood
from spheroid.io.data import Curve, load_dataset
from spheroid.plotting.profile import plot_profiles_likelihood

TRUTH = {"eta": 0.8, "k": 2.5, "gamma_c": 0.8, "L": 65.0, "c_H": 0.32}
out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
opts = sp.SolverOptions(N=40, dt_max=0.05)
p = sp.Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=65.0 ** 2)
ds = load_dataset("helmlinger1997-fig1a")
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 2024
rng = np.random.default_rng(seed)
targets = []
for cond, load, spec in (("free", sp.Free(), LoadSpec("free", {})),
                         ("gel-0.7%", sp.Gel(0.32), LoadSpec("gel", {"c_H": "c_H"}))):
    c = ds[cond]
    ts = c.t - c.t0
    s = sp.simulate(p, load, float(c.R0), float(ts[-1]), t_eval=ts, options=opts,
                    output_interval=None)
    R = s.radius_at(ts) * (1 + 0.03 * rng.standard_normal(ts.size))
    R[0] = c.R0
    targets.append(Target(Curve(f"synthetic/{cond}", cond, c.t, R), spec))
free = [FreeParameter("eta", 0.1, 10.0), FreeParameter("k", 0.3, 30.0),
        FreeParameter("gamma_c", 0.1, 10.0), FreeParameter("L", 10.0, 300.0),
        FreeParameter("c_H", 0.01, 5.0)]
prob = FitProblem("incompressible", targets, free, {"beta": 0.0}, options=opts,
                  name="synthetic")
res = profile_likelihood(prob, points=11, fit_starts=4, seed=1)
print(res.table())
print(f"{res.evaluations} evaluations, {res.wall_s:.0f} s")
tag = "" if seed == 2024 else f"-seed{seed}"
(out / f"synthetic-profile{tag}.json").write_text(json.dumps(
    dict(res.to_dict(), truth=TRUTH, seed=seed), indent=2) + "\n")
fig = plot_profiles_likelihood(res, title="synthetic gel data (truth: eta 0.8, k 2.5, "
                               "gamma_c 0.8, L 65, c_H 0.32 dotted; 3 % noise)", ncols=5,
                               truth=TRUTH)
fig.savefig(out / f"synthetic-profile{tag}.png", dpi=100)
