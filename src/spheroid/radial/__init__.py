"""The radially symmetric model: the solvers (:mod:`.solvers`), the driver
:func:`~spheroid.radial.simulate.simulate`, its :class:`~spheroid.radial.solution.Solution`,
the equilibrium radii, and the runner of one guarded simulation.
"""

from __future__ import annotations

