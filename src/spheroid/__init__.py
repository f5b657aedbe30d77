"""spheroid: chemomechanical growth of tumour spheroids.

Implements the thermodynamically consistent growth-elasticity model of Olaranont, Wei,
Lowengrub & Wu in radial symmetry (incompressible and compressible), with the paper's
loads (free growth, gel confinement, applied pressure, load protocols), calibration
against spheroid data, equilibrium radii and parameter sweeps.

Units: length 1 µm, time 1 day, stresses in units of the tumour shear modulus μ.
Sign convention: the load's traction F_ext is compressive, σ_rr(R) = −F_ext.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING

from .core.version import __version__

#: public name -> submodule that defines it. Submodules are imported on first use, so
#: ``import spheroid`` (and ``spheroid --version``) does not pay for xarray, SciPy,
#: Matplotlib or Numba until a function that needs them is called.
_LAZY: dict[str, str] = {
    "RunConfig": "io.config", "load_config": "io.config",
    "list_datasets": "io.data", "load_csv": "io.data", "load_dataset": "io.data",
    "EquilibriumResult": "radial.equilibrium", "admits_equilibrium": "radial.equilibrium",
    "equilibrium_radius": "radial.equilibrium", "pressure_threshold": "radial.equilibrium",
    "ConfigError": "core.errors", "DataError": "core.errors", "ParameterError": "core.errors",
    "SolverError": "core.errors", "SpheroidError": "core.errors", "SpheroidWarning": "core.errors",
    "Parameters": "model.parameters", "ParameterSet": "model.parameters",
    "parameter_set": "model.parameters", "parameter_sets": "model.parameters",
    "plot_profiles": "plotting", "plot_radius": "plotting", "plot_solution": "plotting",
    "Free": "model.loads", "Gel": "model.loads", "Pressure": "model.loads",
    "Protocol": "model.loads",
    "simulate": "radial.simulate", "Solution": "radial.solution",
    "SolverOptions": "radial.solvers.options",
    "parameter_study": "analysis.studies", "run_sweep": "sweeps",
    "load_scale_warnings": "model.units", "RunStatus": "core.status",
}


def __getattr__(name: str):
    """Import the submodule that defines ``name`` on first access (PEP 562)."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'spheroid' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


class _Package(types.ModuleType):
    """The package module: importing the submodule :mod:`spheroid.radial.simulate` must not
    replace the function ``spheroid.simulate`` (the import system sets the parent's
    attribute to the submodule), as it did not while the function was imported eagerly."""

    def __setattr__(self, name: str, value) -> None:
        if name in _SHADOWED and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


#: public functions named like the submodule that defines them
_SHADOWED = frozenset({"simulate"})
sys.modules[__name__].__class__ = _Package


if TYPE_CHECKING:  # for type checkers and IDEs; not executed
    from .analysis.studies import parameter_study
    from .core.errors import (
        ConfigError,
        DataError,
        ParameterError,
        SolverError,
        SpheroidError,
        SpheroidWarning,
    )
    from .core.status import RunStatus
    from .io.config import RunConfig, load_config
    from .io.data import list_datasets, load_csv, load_dataset
    from .model.loads import Free, Gel, Pressure, Protocol
    from .model.parameters import Parameters, ParameterSet, parameter_set, parameter_sets
    from .model.units import load_scale_warnings
    from .plotting import plot_profiles, plot_radius, plot_solution
    from .radial.equilibrium import (
        EquilibriumResult,
        admits_equilibrium,
        equilibrium_radius,
        pressure_threshold,
    )
    from .radial.simulate import simulate
    from .radial.solution import Solution
    from .radial.solvers.options import SolverOptions
    from .sweeps import run_sweep

__all__ = [
    "__version__",
    # parameters and loads
    "Parameters",
    "ParameterSet",
    "parameter_set",
    "parameter_sets",
    "Free",
    "Gel",
    "Pressure",
    "Protocol",
    # solving
    "SolverOptions",
    "simulate",
    "Solution",
    "RunStatus",
    # configuration
    "RunConfig",
    "load_config",
    # plots
    "plot_radius",
    "plot_profiles",
    "plot_solution",
    # data, studies, sweeps
    "load_dataset",
    "list_datasets",
    "load_csv",
    "parameter_study",
    "run_sweep",
    # equilibrium (incompressible, beta = 0)
    "equilibrium_radius",
    "EquilibriumResult",
    "pressure_threshold",
    "admits_equilibrium",
    # errors
    "SpheroidError",
    "ParameterError",
    "ConfigError",
    "SolverError",
    "DataError",
    "SpheroidWarning",
    # units
    "load_scale_warnings",
]
