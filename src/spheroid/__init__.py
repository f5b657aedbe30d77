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

from .version import __version__

#: public name -> submodule that defines it. Submodules are imported on first use, so
#: ``import spheroid`` (and ``spheroid --version``) does not pay for xarray, SciPy,
#: Matplotlib or Numba until a function that needs them is called.
_LAZY: dict[str, str] = {
    "RunConfig": "config", "load_config": "config",
    "list_datasets": "data", "load_csv": "data", "load_dataset": "data",
    "EquilibriumResult": "equilibrium", "admits_equilibrium": "equilibrium",
    "equilibrium_radius": "equilibrium", "pressure_threshold": "equilibrium",
    "ConfigError": "errors", "DataError": "errors", "ParameterError": "errors",
    "SolverError": "errors", "SpheroidError": "errors", "SpheroidWarning": "errors",
    "Parameters": "parameters", "ParameterSet": "parameters",
    "parameter_set": "parameters", "parameter_sets": "parameters",
    "plot_profiles": "plotting", "plot_radius": "plotting", "plot_solution": "plotting",
    "Free": "scenarios", "Gel": "scenarios", "Pressure": "scenarios",
    "Protocol": "scenarios",
    "simulate": "simulate", "Solution": "solution", "SolverOptions": "solvers.options",
    "parameter_study": "studies", "run_sweep": "sweeps",
    "load_scale_warnings": "units", "RunStatus": "status",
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
    """The package module: importing the submodule :mod:`spheroid.simulate` must not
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
    from .config import RunConfig, load_config
    from .data import list_datasets, load_csv, load_dataset
    from .equilibrium import (
        EquilibriumResult,
        admits_equilibrium,
        equilibrium_radius,
        pressure_threshold,
    )
    from .errors import (
        ConfigError,
        DataError,
        ParameterError,
        SolverError,
        SpheroidError,
        SpheroidWarning,
    )
    from .parameters import Parameters, ParameterSet, parameter_set, parameter_sets
    from .plotting import plot_profiles, plot_radius, plot_solution
    from .scenarios import Free, Gel, Pressure, Protocol
    from .simulate import simulate
    from .solution import Solution
    from .solvers.options import SolverOptions
    from .status import RunStatus
    from .studies import parameter_study
    from .sweeps import run_sweep
    from .units import load_scale_warnings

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
