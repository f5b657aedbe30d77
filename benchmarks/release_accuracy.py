r"""Accuracy of the compressible model after a load switch (gel release), run as a user.

The Table 1 compressible gel-release cases (parameter set ``table1-compressible``,
R0 = 50 µm, gel c_H = 0.34 removed at T = 32 day, c_H = 0.87 at T = 26 day, t_end = 40)
are run at the default settings (N = 100, dt_max = 0.05) with

* ``switch_response="elastic"`` (default: Newton jump to the new elastic equilibrium) and
* ``switch_response="damped"`` (the traction relaxed by the damped force balance over
  ~1/β̃, the behaviour before the jump existed),

and compared with an **independent** reference that does not use the Newton jump: the
damped formulation with a tiny step (dt_max = 2e-4, hence β̃ = 1/dt_max = 5000 /day, a
relaxation lag of 2e-4 day) on a finer grid (N = 200). Reported: the relative error of
R(T⁺) (compared with the reference at T + 0.003 day minus its growth over that time,
:math:`R_{ref}(T+\delta) - \delta\,\dot R_{ref}`, δ = 15/β̃), and of R(t) at T + 0.05,
T + 1 and t_end.

``python benchmarks/release_accuracy.py`` (about a minute on a loaded 2-core machine).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from spheroid import SolverOptions, simulate  # noqa: E402
from spheroid.model.loads import Gel, Protocol  # noqa: E402
from spheroid.model.parameters import parameter_set  # noqa: E402

CASES = (("gel-0.7%", 0.34, 32.0), ("gel-1%", 0.87, 26.0))


def main() -> int:
    P = parameter_set("table1-compressible").parameters
    worst = 0.0
    for name, c_H, T in CASES:
        proto = Protocol.release(Gel(c_H), T)
        t0 = time.perf_counter()
        ref = simulate(P, proto, 50.0, 40.0, options=SolverOptions(
            N=200, dt_max=2e-4, switch_response="damped", mechanics="damped"),
            output_interval=None)
        t_ref = time.perf_counter() - t0
        delta = 15.0 / 5000.0
        Rd = ref.radius_at([T + delta, T + 2 * delta])
        R_plus_ref = Rd[0] - delta * (Rd[1] - Rd[0]) / delta
        checks = [T + 0.05, T + 1.0, 40.0]
        R_ref = ref.radius_at(checks)
        print(f"{name}: reference (damped, N=200, dt_max=2e-4) {t_ref:.1f} s, "
              f"R(T+) ~ {R_plus_ref:.6f} um")
        for sw in ("elastic", "damped"):
            sol = simulate(P, proto, 50.0, 40.0, options=SolverOptions(switch_response=sw,
                                                                       mechanics="damped"))
            if sw == "elastic":
                sw_rec = sol.stats["switches"][0]
                e_plus = sw_rec["R_plus"] / R_plus_ref - 1.0
            else:
                e_plus = sol.radius_at([T])[0] / R_plus_ref - 1.0
            errs = sol.radius_at(checks) / R_ref - 1.0
            line = ", ".join(f"R({t:g}) {e:+.2e}" for t, e in zip(checks, errs, strict=True))
            print(f"  {sw:8s} default settings: R(T+) {e_plus:+.2e}, {line}")
            if sw == "elastic":
                worst = max(worst, abs(e_plus), float(np.max(np.abs(errs))))
    print(f"largest relative error of the default (elastic) runs: {worst:.2e} "
          f"({'within' if worst <= 2e-3 else 'NOT within'} 2e-3)")
    return 0 if worst <= 2e-3 else 1


if __name__ == "__main__":
    raise SystemExit(main())
