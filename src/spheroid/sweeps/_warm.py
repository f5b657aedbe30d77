"""Load the compiled (numba) solver once, in the process executor's fork server and in
every worker of the engine's local Dask cluster.

The fork server imports this module (``set_forkserver_preload``); every worker forked
from it then starts with the solver's machine code already loaded from numba's on-disk
cache, instead of each worker (and each replacement of a dead worker) loading it on its
first point. A local Dask cluster's workers import it as a preload module
(``distributed.worker.preload``) when they start. Any failure here is ignored: the
workers would just load it themselves.
"""

from __future__ import annotations


def _warm() -> None:
    try:
        from ..model.loads import Gel
        from ..model.parameters import Parameters
        from ..radial.simulate import simulate
        from ..radial.solvers.options import SolverOptions

        simulate(Parameters(eta=0.8, k=2.5, gamma_c=0.8, D=4225.0), Gel(0.3), 50.0, 0.02,
                 options=SolverOptions(N=8), output_interval=None)
    except Exception:  # warming is an optimisation only
        pass


_warm()
