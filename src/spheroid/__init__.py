"""spheroid: chemomechanical growth of tumour spheroids.

Implements the thermodynamically consistent growth-elasticity model of Olaranont, Wei,
Lowengrub & Wu in radial symmetry (incompressible and compressible), with the paper's
loads (free growth, gel confinement, applied pressure, load protocols), calibration
against spheroid data, equilibrium radii and parameter sweeps.

Units: length 1 µm, time 1 day, stresses in units of the tumour shear modulus μ.
Sign convention: the load's traction F_ext is compressive, σ_rr(R) = −F_ext.
"""

from __future__ import annotations

__version__ = "0.1.0"

from .config import RunConfig, load_config
from .data import list_datasets, load_csv, load_dataset
from .equilibrium import (
    EquilibriumResult,
    admits_equilibrium,
    equilibrium_radius,
    pressure_threshold,
)
from .errors import ConfigError, DataError, ParameterError, SolverError, SpheroidError
from .parameters import Parameters, ParameterSet, parameter_set, parameter_sets
from .plotting import plot_profiles, plot_radius, plot_solution
from .scenarios import Free, Gel, Pressure, Protocol
from .simulate import simulate
from .solution import Solution
from .solvers.options import SolverOptions
from .studies import parameter_study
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
]
