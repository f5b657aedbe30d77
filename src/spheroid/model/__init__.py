"""The physics, independent of any discretisation: constitutive formulas, growth laws,
loads, parameters and units, and the observables computed from a solution.
"""

from __future__ import annotations

