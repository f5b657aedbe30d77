"""Make the synthetic second cell line ``SYN7`` in the format of Browning et al. (2021).

A cell line the package has not seen, from known parameters (the paper's law), for the
test that the bundled 983b structure configurations load and fit another file with only
the file names changed. Same seeding densities as 983b (1250, 2500, 5000, 10000 cells),
simulated from day 2 (R0 per density below):

* ``incucyte_SYN7.csv``: R on days 0.5 (forming aggregates, dropped by the reader), 2,
  3, ..., 16; three spheroids a day, 3 % relative noise;
* ``confocal_SYN7.csv``: R, ϕ, η on days 4, 8, 12, 16 for 2500, 5000, 10000 cells;
  four sections a day, absolute noise 0.03 (clipped to [0, 1], η ≤ ϕ).

Run from the repository: ``python tests/data/browning_syn/make_fixture.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import spheroid as sp
from spheroid.model.observables import get_observable
from spheroid.radial.solvers.options import SolverOptions

TRUTH = {"eta": 0.4, "k": 4.0, "gamma_c": 1.2, "L": 70.0, "c_i": 0.55, "c_n": 0.3}
R0 = {1250: 60.0, 2500: 110.0, 5000: 150.0, 10000: 200.0}
HERE = Path(__file__).resolve().parent


def main() -> None:
    rng = np.random.default_rng(7)
    p = sp.Parameters(eta=TRUTH["eta"], k=TRUTH["k"], gamma_c=TRUTH["gamma_c"], beta=0.0,
                      D=TRUTH["L"] ** 2)
    days_R = np.arange(2.0, 17.0)
    days_S = np.array([4.0, 8.0, 12.0, 16.0])
    inc = ["CellLine,InitialCondition,Day,R"]
    con = ["CellLine,InitialCondition,Day,R,ϕ,η"]
    for cond, r0 in R0.items():
        inc += [f"SYN7,{cond},0.5,{0.3 * r0 * (1 + 0.1 * rng.standard_normal()):.6g}"
                for _ in range(3)]
        t_sim = np.unique(np.concatenate([[0.0], days_R - 2.0, days_S - 2.0]))
        sol = sp.simulate(p, sp.Free(), r0, float(t_sim[-1]), t_eval=t_sim,
                          options=SolverOptions(N=80, dt_max=0.01))
        R = get_observable("radius").evaluate(sol, days_R - 2.0)
        for d, r in zip(days_R, R, strict=True):
            inc += [f"SYN7,{cond},{d:g},{r * (1 + 0.03 * rng.standard_normal()):.6g}"
                    for _ in range(3)]
        if cond == 1250:
            continue
        RS = get_observable("radius").evaluate(sol, days_S - 2.0)
        phi = get_observable("inhibited_fraction").evaluate(sol, days_S - 2.0, TRUTH)
        eta = get_observable("necrotic_fraction").evaluate(sol, days_S - 2.0, TRUTH)
        for d, r, f, e in zip(days_S, RS, phi, eta, strict=True):
            for _ in range(4):
                fi = float(np.clip(f + 0.03 * rng.standard_normal(), 0.0, 1.0))
                ei = float(np.clip(e + 0.03 * rng.standard_normal(), 0.0, fi))
                con.append(f"SYN7,{cond},{d:g},{r * (1 + 0.03 * rng.standard_normal()):.6g},"
                           f"{fi:.6g},{ei:.6g}")
    (HERE / "incucyte_SYN7.csv").write_text("\n".join(inc) + "\n", encoding="utf-8")
    (HERE / "confocal_SYN7.csv").write_text("\n".join(con) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
