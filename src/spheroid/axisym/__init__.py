r"""Axisymmetric (r, z) finite-element solver of the growth-elasticity framework.

Beyond radial symmetry: spheroids that are not spherical (ellipsoids of revolution),
under free growth, a uniform pressure, in a gel modelled as a surrounding neo-Hookean
domain, or between rigid plates. Compressible and incompressible models; scikit-fem
assembly. :mod:`spheroid.axisym.stability` is the linear stability analysis of the
growing sphere (growth rate of each Legendre mode from a radial solution). See
``docs/axisymmetric.md`` for the formulation and the derivation of the rearrangement
tensor in this geometry.

Needs the optional extra ``axisym`` (``pip install spheroid[axisym]``: scikit-fem,
meshio).
"""

from __future__ import annotations

__all__ = ["AxisymmetricModel", "AxisymmetricResult", "section_mesh", "run_config"]


def __getattr__(name):
    if name in ("AxisymmetricModel", "AxisymmetricResult"):
        from . import solver
        return getattr(solver, name)
    if name == "section_mesh":
        from .mesh import section_mesh
        return section_mesh
    if name == "run_config":
        from .run import run_config
        return run_config
    raise AttributeError(name)
