"""The benchmark cases: the paper's Table 1 and Table 2 set-ups.

Each case is a plain record; :func:`run_case` runs it through the public
:func:`spheroid.simulate` with the given grid ``N``, largest time step ``dt_max`` and
backend, so the benchmark times exactly what a user calls.
"""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import dataclass
from pathlib import Path

# benchmark the checkout this file belongs to, not whatever spheroid is installed
_SRC = Path(__file__).resolve().parent.parent / "src"
if (_SRC / "spheroid").is_dir() and str(_SRC) not in sys.path:
    sys.path.insert(0, str(_SRC))

import spheroid as sp  # noqa: E402
from spheroid.radial.solvers.options import SolverOptions  # noqa: E402


@dataclass(frozen=True)
class Case:
    name: str
    model: str
    parameter_set: str
    condition: str
    R0: float  # um
    t_end: float  # day
    beta: float | None = None  # override of the set's rearrangement rate
    source: str = ""

    def parameters(self):
        par = sp.parameter_set(self.parameter_set).parameters
        return par if self.beta is None else par.replace(beta=self.beta)

    def load(self):
        return sp.parameter_set(self.parameter_set).load(self.condition)

    def available(self) -> bool:
        if self.model == "incompressible":
            return True
        return importlib.util.find_spec("spheroid.radial.solvers.compressible") is not None


CASES = [
    Case("t1-inc-free", "incompressible", "table1-incompressible", "free", 75.0, 30.0,
         source="Table 1, incompressible, free growth, R0 = 75 um, 30 days"),
    Case("t1-comp-free", "compressible", "table1-compressible", "free", 75.0, 30.0,
         source="Table 1, compressible (K = 10), free growth, R0 = 75 um, 30 days"),
    Case("t1-inc-gel0.7", "incompressible", "table1-incompressible", "gel-0.7%", 50.0, 25.0,
         source="Table 1, incompressible, 0.7 % agarose gel (c_H = 0.32), R0 = 50 um, 25 days"),
    Case("t2-inc-5000Pa", "incompressible", "table2-incompressible", "5000Pa", 100.0, 12.0,
         source="Table 2, incompressible, 5000 Pa (P_ext = 0.65), R0 = 100 um, 12 days"),
    Case("t1-inc-free-beta0.1-100d", "incompressible", "table1-incompressible", "free", 75.0,
         100.0, beta=0.1,
         source="Table 1 incompressible with beta = 0.1 /day, free growth, R0 = 75 um, 100 days"),
]
CASE_BY_NAME = {c.name: c for c in CASES}


def options_for(case: Case, N: int, dt_max: float, backend: str = "numba") -> SolverOptions:
    return SolverOptions(N=int(N), dt_max=float(dt_max), backend=backend)


def run_case(case: Case, N: int, dt_max: float, backend: str = "numba",
             output_interval: float = 1.0):
    """Simulate ``case`` at grid N and largest step dt_max; returns the Solution."""
    return sp.simulate(case.parameters(), case.load(), case.R0, case.t_end,
                       model=case.model, options=options_for(case, N, dt_max, backend),
                       output_interval=output_interval)
