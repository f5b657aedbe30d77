"""Fit configurations: the TOML file of ``spheroid fit``.

A fit has one or more *stages*. Each stage fits its free parameters to its curves; every
parameter a stage does not define is fixed at the best value of the earlier stages (or at
a top-level fixed value). The first stage is the *main* fit whose ERR, AICc, n and m are
reported; later stages are e.g. the paper's test group (only c_H refitted per gel)::

    model = "incompressible"            # or "compressible"
    objective = "relative"              # ERR = sum |R(t_i) - R_i| / R_i; or "least_squares"
    parameter_set = "table1-incompressible"   # optional: fixed tumour values
    load_times = "experiment"           # applied_at/removed_at on the day axis of the data
                                        # ("simulation": counted from the first point)
    [solver]                            # SolverOptions of the search (coarse by default)
    N = 40
    dt_max = 0.05
    # backend = "numba"                 # default: numba (the compiled loop of either model)
    [fixed]                             # optional fixed values (any parameter)
    beta = 0.0

    [[stage]]
    name = "fit"
    [stage.parameters]                  # number = fixed; table = free
    eta = { low = 0.1, high = 10.0 }                        # log scale by default
    beta = { low = 0.0, high = 0.5, scale = "linear", grid = [0.0, 0.1, 0.3] }
    c_H_07 = { low = 0.01, high = 5.0 }
    [stage.search]
    method = "de"                       # "grid" (paper) | "de" (differential evolution)
    maxiter = 30                        # de: generations; popsize, seed, tol, polish
    # points = 3, levels = 2, refine_points = 3     # grid
    [[stage.curves]]
    dataset = "helmlinger1997-fig1a"    # bundled (spheroid.io.data.list_datasets())
    condition = "gel-0.7%"
    load = { kind = "gel", c_H = "c_H_07" }   # numbers or parameter names
    [[stage.curves]]
    file = "my_spheroid.csv"            # a user's CSV (relative to the config file), read
                                        # by its header, e.g. t_day,diameter_um,sd_um
    # columns = ["t_day", "diameter_um"] # names of a file without a header line
    # kind = "diameter"                 # what a 'value' column holds (default radius)
    error_order = "lower-upper"         # order of errbar_a, errbar_b columns
    condition = "mine"
    R0 = 100.0                          # optional stated initial radius [um]
    start_index = 0                     # optional: drop the first points
    load = { kind = "gel", c_H = 0.5, removed_at = "T_mine" }

Loads: as in run configurations (``free``; ``gel``: c_H, R_ref; ``pressure``: P_ext; a
plug-in's declared keys; ``applied_at`` / ``removed_at``), read by the same reader; the
former ``kind = "release"`` with ``T`` is read as a gel with ``removed_at`` (deprecated).

Growth law: a ``[growth]`` table as in run configurations (``law = "NAME"`` and fixed
values of the law's parameters); the law's parameters are fitted like any other by
naming them in ``[stage.parameters]`` (e.g. ``g0 = { low = 0.01, high = 0.5 }``), with
bounds inside the law's declared range. Tumour parameters a law does not read must still
be fixed (they are reported as ignored in summary.json).

An optional ``[inference]`` table is read by ``spheroid infer`` (its keys are declared in
:data:`spheroid.calibration.infer_settings.INFERENCE_KEYS`); ``spheroid fit`` ignores it.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

from ..core.errors import ConfigError, DataError, ParameterError, SpheroidWarning
from ..core.schema import REQUIRED, Key
from ..core.schema import number as _num
from ..core.schema import only as _only
from ..core.schema import unknown_message as _unknown_message
from ..io.config import read_toml
from ..io.data import load_csv, load_dataset
from ..model.parameters import parameter_set
from ..radial.solvers.options import SolverOptions
from .problem import LOAD_KINDS, FreeParameter, LoadSpec, Target

__all__ = ["FitConfig", "StageConfig", "load_fit_config", "paper_fit_names",
           "paper_fit_path", "DEFAULT_SEARCH_OPTIONS"]

_TOP = ("name", "description", "model", "objective", "parameter_set", "load_times",
        "release_origin",
        "solver", "fixed", "stage", "near_optimal", "paper", "growth", "inference",
        "scheduler", "sensitivity", "design", "profile")
_STAGE = ("name", "parameters", "search", "curves", "description")
_CURVE = ("dataset", "condition", "file", "kind", "error_order", "R0", "start_index", "load",
          "name", "observable", "observation", "format", "t_start", "min_day", "t_min",
          "t_max", "columns")
#: ``format`` of a curve file: a growth curve (t, value[, errors]) or structure data
FILE_FORMATS = ("curve", "long", "browning")
_SEARCH = {"grid": ("method", "points", "levels", "refine_points"),
           "de": ("method", "maxiter", "popsize", "seed", "tol", "polish", "polish_maxfev",
                  "init"),
           "multistart": ("method", "starts", "seed", "max_nfev", "fd_step", "polish",
                          "polish_maxfev", "init")}
_FREE = ("low", "high", "scale", "grid")
DEFAULT_SEARCH_OPTIONS = {"method": "de", "maxiter": 30, "popsize": 8, "seed": 0}
#: search option -> (kind, smallest allowed, largest allowed); checked before any search
_SEARCH_BOUNDS = {"points": (int, 1, 10_000), "levels": (int, 0, 100),
                  "refine_points": (int, 1, 10_000), "maxiter": (int, 0, 1_000_000),
                  "popsize": (int, 1, 10_000), "seed": (int, 0, 2**32 - 1),
                  "starts": (int, 0, 100_000), "max_nfev": (int, 1, 10_000_000),
                  "polish_maxfev": (int, 0, 10_000_000), "tol": (float, 0.0, 1e6),
                  "fd_step": (float, 1e-12, 1.0), "polish": (bool, None, None)}


#: keys of a fit configuration's ``[profile]`` table (options of
#: :func:`profile_likelihood` read by ``spheroid fit --profile`` and
#: ``spheroid infer --profile``): name -> (type, meaning)
PROFILE_KEYS = {
    "points": (int, "grid values per parameter (default 11)"),
    "max_nfev": (int, "least-squares iterations per start of each reduced fit (default "
                      "max(20, 10 m), m free parameters)"),
    "best_max_nfev": (int, "iterations of the re-fit of the best point before the walk "
                           "(default 100 m: run to the optimiser's own tolerance)"),
    "refine": (int, "bisections where a profile crosses the threshold (default 2)"),
    "starts": (int, "random starts of each reduced fit besides the warm start (default 0)"),
    "level": (float, "confidence level of the intervals (default 0.95)"),
    "stop_factor": (float, "a side stops beyond min + stop_factor x threshold (default 2)"),
    "parameters": (list, "profile only these free parameters (default: all)"),
}
#: the smallest float above 0 (a bound "> 0")
_POSITIVE = math.ulp(0.0)
#: profile option -> (kind, smallest allowed, largest allowed), as ``_SEARCH_BOUNDS``
_PROFILE_BOUNDS = {"points": (int, 2, math.inf), "max_nfev": (int, 1, math.inf),
                   "best_max_nfev": (int, 1, math.inf), "refine": (int, 0, math.inf),
                   "starts": (int, 0, math.inf), "level": (float, _POSITIVE, math.inf),
                   "stop_factor": (float, _POSITIVE, math.inf),
                   "parameters": (list, None, None)}


def _within(value: Any, kind: type, low: float | None, high: float | None) -> bool:
    """Whether ``value`` is a TOML value of ``kind`` in [low, high]: ``bool``, ``int``,
    ``float`` (a boolean is not a number; a float must be finite) or ``list`` (of
    strings; no bounds). The one check of the bounded option tables."""
    if kind is bool:
        return isinstance(value, bool)
    if kind is list:
        return isinstance(value, list) and all(isinstance(v, str) for v in value)
    if isinstance(value, bool):
        return False
    ok = isinstance(value, int) if kind is int else (
        isinstance(value, (int, float)) and math.isfinite(value))
    return ok and low <= value <= high


def profile_settings(table: dict[str, Any] | None, where: str = "[profile]"
                     ) -> dict[str, Any]:
    """The ``[profile]`` table of a fit configuration, checked: keyword arguments of
    :func:`profile_likelihood` (unknown keys and wrong types are refused, naming the
    key, the value and what is allowed)."""
    out: dict[str, Any] = {}
    for key, value in dict(table or {}).items():
        if key not in PROFILE_KEYS:
            raise ConfigError(f"{where}: unknown key {key!r}; allowed: "
                              f"{', '.join(PROFILE_KEYS)}")
        meaning = PROFILE_KEYS[key][1]
        kind, low, high = _PROFILE_BOUNDS[key]
        if not _within(value, kind, low, high):
            raise ConfigError(f"{where}: {key} = {value!r} is not allowed; {key}: "
                              f"{_allowed(kind, low, high)}; {meaning}")
        out[key] = value
    return out


def _allowed(kind: type, low: float | None, high: float | None) -> str:
    """What :func:`_within` allows, as a user reads it."""
    if kind is bool:
        return "true or false"
    if kind is list:
        return "a list of strings"
    what = "an integer" if kind is int else "a number"
    if low == _POSITIVE and high == math.inf:
        return f"{what} > 0"
    if high == math.inf:
        return f"{what} >= {low:g}"
    return f"{what} in [{low:g}, {high:g}]"


def _check_search_options(opts: dict[str, Any], where: str) -> None:
    if opts.get("method") == "multistart" and opts.get("starts", 4) == 0 and \
            not opts.get("init"):
        raise ConfigError(f"{where} starts = 0 needs 'init' points to start from")
    for key, value in opts.items():
        if key not in _SEARCH_BOUNDS:
            continue
        kind, low, high = _SEARCH_BOUNDS[key]
        if not _within(value, kind, low, high):
            raise ConfigError(f"{where} {key} must be {_allowed(kind, low, high)}, got "
                              f"{value!r}")


DEFAULT_SOLVER = {"N": 40, "dt_max": 0.05}

# What each key means (the docs' configuration reference is generated from the
# declarations above, these entries, SolverOptions and the search functions' defaults).
_KEY_DOCS: dict[str, dict[str, Key]] = {
    "": {
        "name": Key("string", "name of the fit (in summary.json)", default="fit"),
        "description": Key("string", "free text, kept in summary.json", default=""),
        "model": Key("string", "which model is fitted", default="incompressible",
                     allowed='"incompressible" | "compressible"'),
        "objective": Key("string", "what the search minimises: ERR = Σ|R(tᵢ) − Rᵢ|/Rᵢ "
                         "(the paper's) or RSS = Σ(R(tᵢ) − Rᵢ)²", default="relative",
                         allowed='"relative" | "least_squares"'),
        "parameter_set": Key("string", "a bundled parameter set whose values are fixed "
                             "unless a stage frees them", allowed="spheroid.parameter_sets()"),
        "load_times": Key("string", "time axis of the curves' applied_at / removed_at: "
                          "the day axis of the data, or counted from each curve's "
                          "simulation start", default="experiment",
                          allowed='"experiment" | "simulation"'),
        "release_origin": Key("string", "deprecated spelling of load_times (\"first_point\" "
                              "= \"simulation\")", default="experiment",
                              allowed='"experiment" | "first_point"'),
        "solver": Key("table", "SolverOptions of the simulations (coarser than `spheroid "
                      "run`'s by default: N = 40, dt_max = 0.05)"),
        "fixed": Key("table", "parameter = number: values held fixed (any tumour parameter "
                     "eta, k, gamma_c, D, L, beta, K, or a load parameter name)"),
        "stage": Key("array of tables", "the stages, fitted in order; the first is the main "
                     "fit (ERR, AICc, n, m reported)", default=REQUIRED),
        "near_optimal": Key("float", "sets within this fraction of the best objective are "
                            "'near-optimal' (bands, violins)", default=0.10, allowed="> 0"),
        "paper": Key("table", "reference values printed next to the fit (bundled paper fits: "
                     "the paper's parameters and ERR)"),
        "growth": Key("table", "the growth law: `law` and fixed values of its own "
                      "parameters, as the `[growth]` table of `spheroid run` "
                      "configurations; a law parameter is fitted by naming it in "
                      "`[stage.parameters]` (bounds inside the law's range)",
                      default='law = "paper"'),
        "inference": Key("table", "settings of `spheroid infer` (sampler, noise model, "
                         "priors, budget); ignored by `spheroid fit`"),
        "scheduler": Key("table", "where the simulations run with `--scheduler` (a "
                         "SLURM / PBS / local Dask cluster); read by the command line, see "
                         "the `[scheduler]` table below"),
        "profile": Key("table", "settings of the profile likelihoods of `spheroid fit "
                       "--profile` and `spheroid infer --profile` (points, max_nfev, "
                       "best_max_nfev, refine, starts, level, stop_factor, parameters; "
                       "spheroid.calibration.config.PROFILE_KEYS)"),
        "sensitivity": Key("table", "settings of `spheroid sensitivity` (method, samples, "
                           "box); ignored by the other commands"),
        "design": Key("table", "settings of `spheroid design` (current knowledge, "
                      "parameters of interest, candidate experiments); ignored by the "
                      "other commands"),
    },
    "stage": {
        "name": Key("string", "stage name (unique)", default="stage1, stage2, ..."),
        "description": Key("string", "free text"),
        "parameters": Key("table", "NAME = number (fixed in this stage) or NAME = {low, high, "
                          "...} (free); at least one free", default=REQUIRED),
        "search": Key("table", "the search method and its options (below)",
                      default='method = "de"'),
        "curves": Key("array of tables", "the data curves fitted together (below)",
                      default=REQUIRED),
    },
    "stage.parameters.NAME": {
        "low": Key("float", "lower bound", default=REQUIRED),
        "high": Key("float", "upper bound", default=REQUIRED),
        "scale": Key("string", "search coordinate", default="log",
                     allowed='"log" | "linear"'),
        "grid": Key("list of floats", "explicit values for the grid search's coarse grid"),
    },
    "stage.search": {
        "method": Key("string", "search method", default="de",
                      allowed='"grid" | "de" | "multistart"'),
        "grid": Key("table", "options of the grid method (lets one stage configure several "
                    "methods; `spheroid fit --search` picks)"),
        "de": Key("table", "options of the de method"),
        "multistart": Key("table", "options of the multistart method"),
        "points": Key("int", "grid: values per parameter of the coarse grid"),
        "levels": Key("int", "grid: refinement levels around the best point"),
        "refine_points": Key("int", "grid: values per parameter of each finer grid"),
        "maxiter": Key("int", "de: generations"),
        "popsize": Key("int", "de: population = popsize × free parameters"),
        "tol": Key("float", "de: relative convergence tolerance"),
        "seed": Key("int", "de, multistart: random seed (a rerun asks for the same points, "
                    "which the cache serves)"),
        "polish": Key("bool", "de, multistart: bounded Nelder–Mead from the best point"),
        "polish_maxfev": Key("int", "de, multistart: evaluations of the polish"),
        "init": Key("list of tables", "de, multistart: start points [{NAME = value, ...}]; "
                    "missing names take the middle of their bounds"),
        "starts": Key("int", "multistart: Latin-hypercube starts after the init points"),
        "max_nfev": Key("int", "multistart: least-squares evaluations per start"),
        "fd_step": Key("float", "multistart: finite-difference step (unit coordinates)"),
    },
    "stage.curves": {
        "dataset": Key("string", "a bundled dataset (spheroid.io.data.list_datasets())",
                       default="dataset or file required"),
        "condition": Key("string", "the dataset's condition (required with dataset); a "
                         "label for a file", allowed='e.g. "free", "gel-0.7%", "2000Pa"'),
        "file": Key("string", "your CSV, read by its header: t [day], radius or diameter "
                    "[µm] and optional err or lower, upper (units in the names, e.g. "
                    "t_day, diameter_um); relative to the config file",
                    default="dataset or file required"),
        "columns": Key("array of strings", "file only: the column names of a CSV without "
                       "a header line (the names a header would have)",
                       default="the file's header", allowed='e.g. ["t_day", "radius_um"]'),
        "kind": Key("string", "file only: what a 'value' column holds (diameters are "
                    "halved); must agree with a radius or diameter header",
                    default="from the header (radius for 'value')",
                    allowed='"radius" | "diameter"'),
        "error_order": Key("string", "file only: order of errbar_a, errbar_b columns",
                           default="lower-upper", allowed='"lower-upper" | "upper-lower"'),
        "name": Key("string", "file only: the curve's name", default="file name"),
        "R0": Key("float", "stated initial radius (instead of the first data point)",
                  unit="µm", default="first data radius", allowed="> 0"),
        "start_index": Key("int", "drop the points before this index", default=0,
                           allowed=">= 0"),
        "load": Key("table or string", "the curve's load: {kind, ...} with numbers or "
                    "names of fitted/fixed parameters (below)", default='{ kind = "free" }'),
        "observable": Key("string", "what the data measure (spheroid.model.observables): the "
                          "radius, the inhibited or necrotic radius or fraction, a profile "
                          "value; structure data (format long/browning, structure "
                          "datasets) hold several", default="radius",
                          allowed='"radius" | "inhibited_fraction" | "necrotic_fraction" | '
                          '... | "package.module:NAME"'),
        "observation": Key("table", "the observable's parameters: NAME = number or the name "
                           "of a fitted/fixed parameter (default: a parameter of the same "
                           "name if any, else the declared default)",
                           allowed='e.g. { c_n = "c_N" } (the greenspan law\'s threshold)'),
        "format": Key("string", "file only: a growth curve, long-format observations "
                      "(time, observable, value[, error, condition, replicate, unit]) or "
                      "the Browning et al. format (CellLine, InitialCondition, Day, R[, ϕ, "
                      "η])", default="curve", allowed='"curve" | "long" | "browning"'),
        "t_start": Key("float", "day the simulation starts, R(t_start) = R0; curves with "
                       "the same t_start, load and R0 share one simulation",
                       unit="day", default="first data time", allowed=">= 0"),
        "min_day": Key("float", "structure data: rows before this day are dropped as forming "
                       "aggregates (counted and reported)", unit="day",
                       default="2 (browning), 0 (long)"),
        "t_min": Key("float", "structure data: use values at t >= t_min only", unit="day"),
        "t_max": Key("float", "structure data: use values at t <= t_max only", unit="day"),
    },
    "stage.curves.load": {
        "kind": Key("string", "the load; the keys are those of a run's [load] (numbers or "
                    "parameter names)", default="free",
                    allowed='"free" | "gel" | "pressure" | a plug-in load | "release" '
                    '(deprecated: gel with removed_at)'),
        "c_H": Key("float or name", "gel stiffness (gel)", unit="μ"),
        "R_ref": Key("float or name", "radius at which the gel is stress-free (gel)",
                     unit="µm", default="R0"),
        "P_ext": Key("float or name", "applied pressure (pressure)", unit="μ"),
        "applied_at": Key("float or name", "the load is applied at this day (see "
                          "load_times)", unit="day"),
        "removed_at": Key("float or name", "the load is removed at this day (see "
                          "load_times); formerly release's T", unit="day"),
        "T": Key("float or name", "deprecated (kind = \"release\"): removed_at", unit="day"),
    },
}
# the [profile] table's keys, documented from their one declaration
_KEY_DOCS["profile"] = {
    key: Key({int: "integer", float: "number", list: "list of strings"}[kind], meaning,
             allowed=_allowed(*_PROFILE_BOUNDS[key]))
    for key, (kind, meaning) in PROFILE_KEYS.items()}


@dataclass(frozen=True, eq=False)
class StageConfig:
    """One stage: its targets, free parameters, stage-level fixed values and search."""

    name: str
    targets: tuple[Target, ...]
    free: tuple[FreeParameter, ...]
    fixed: dict[str, float]
    search: dict[str, Any]


@dataclass(frozen=True, eq=False)
class FitConfig:
    """A validated fit configuration (see the module docstring)."""

    name: str
    model: str
    objective: str
    options: SolverOptions
    fixed: dict[str, float]
    stages: tuple[StageConfig, ...]
    near_optimal: float = 0.10
    description: str = ""
    paper: dict[str, Any] = field(default_factory=dict)
    source: str = ""
    growth: str = "paper"
    #: the ``[inference]`` table, validated by ``spheroid.calibration.infer_settings``
    inference: dict[str, Any] = field(default_factory=dict)
    #: structure data read: per source the values used and the rows dropped, with reasons
    data_report: tuple[dict[str, Any], ...] = ()
    #: the ``[profile]`` table, checked by :func:`profile_settings`
    profile: dict[str, Any] = field(default_factory=dict)
    #: the ``[sensitivity]`` table (``spheroid.calibration.sensitivity``)
    sensitivity: dict[str, Any] = field(default_factory=dict)
    #: the ``[design]`` table (``spheroid.calibration``)
    design: dict[str, Any] = field(default_factory=dict)

    @property
    def law(self):
        """The growth law (:class:`~spheroid.model.growth.GrowthLaw`) of the fit."""
        from ..model.growth import growth_law

        return growth_law(self.growth)


def print_data_report(config: FitConfig, file=None) -> None:
    """One line per dropped-row reason of the structure data of ``config`` (stderr)."""
    import sys

    file = sys.stderr if file is None else file
    for d in config.data_report:
        for r in d["rows_dropped"]:
            print(f"[data] {d['source']}: {r['count']} row(s) dropped: {r['reason']}",
                  file=file, flush=True)


def paper_fit_names() -> list[str]:
    """Names of the bundled paper fits (``spheroid fit --paper NAME``)."""
    folder = resources.files("spheroid") / "configs" / "fit"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def paper_fit_path(name: str) -> Path:
    names = paper_fit_names()
    if name not in names:
        raise ConfigError(_unknown_message("paper fit", name, names))
    return Path(str(resources.files("spheroid") / "configs" / "fit" / f"{name}.toml"))




def _free(name: str, table: dict, where: str) -> FreeParameter:
    _only(table, _FREE, where)
    if "low" not in table or "high" not in table:
        raise ConfigError(f"{where} needs 'low' and 'high' bounds")
    grid = table.get("grid")
    if grid is not None and not isinstance(grid, list):
        raise ConfigError(f"{where} 'grid' must be a list of numbers")
    return FreeParameter(name, _num(table["low"], f"{where} low"),
                         _num(table["high"], f"{where} high"),
                         scale=table.get("scale", "log"),
                         grid=None if grid is None else tuple(_num(g, f"{where} grid")
                                                              for g in grid))


def _structure_data(table: dict, where: str, base: Path | None, loaded: dict):
    """The structure dataset of a curve (bundled or file), read once per source."""
    from ..io.data.structure import load_browning, load_long_csv, load_structure_dataset

    fmt = table.get("format", "curve")
    min_day = table.get("min_day")
    if min_day is not None:
        min_day = _num(min_day, f"{where} min_day")
    if "dataset" in table:
        name = table["dataset"]
        key = ("dataset", name, min_day)
        if key not in loaded:
            kw = {} if min_day is None else {"min_day": min_day}
            loaded[key] = load_structure_dataset(name, **kw)
        return loaded[key]
    path = Path(table["file"])
    if not path.is_absolute() and base is not None:
        path = base / path
    key = (fmt, str(path), min_day)
    if key not in loaded:
        if fmt == "browning":
            loaded[key] = load_browning(path, **({} if min_day is None
                                                 else {"min_day": min_day}))
        else:
            loaded[key] = load_long_csv(path, min_day=0.0 if min_day is None else min_day)
    return loaded[key]


def _is_structure(table: dict) -> bool:
    from ..io.data.structure import list_structure_datasets

    if "dataset" in table:
        return table["dataset"] in list_structure_datasets()
    return table.get("format", "curve") in ("long", "browning")


def _curve(table: dict, where: str, base: Path | None, origin: str,
           loaded: dict | None = None) -> Target:
    _only(table, _CURVE, where)
    loaded = {} if loaded is None else loaded
    if ("dataset" in table) == ("file" in table):
        raise ConfigError(f"{where} needs exactly one of 'dataset' (bundled) or 'file' (CSV)")
    fmt = table.get("format", "curve")
    if fmt not in FILE_FORMATS:
        raise ConfigError(f"{where} format must be one of {', '.join(FILE_FORMATS)}, got "
                          f"{fmt!r}")
    observable = table.get("observable", "radius")
    if not isinstance(observable, str):
        raise ConfigError(f"{where} observable must be a name, got {observable!r}")
    from ..model.observables import get_observable

    try:
        get_observable(observable)
    except ParameterError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    structure = _is_structure(table)
    if not structure:
        for key in ("min_day", "t_min", "t_max"):
            if key in table:
                raise ConfigError(f"{where} '{key}' applies to structure data only (format "
                                  "= \"long\" or \"browning\", or a structure dataset)")
        if observable != "radius":
            raise ConfigError(f"{where}: a growth-curve file or dataset holds radii; "
                              f"observable {observable!r} needs structure data (format = "
                              "\"long\" or \"browning\", or a structure dataset)")
    try:
        if structure:
            for key in ("kind", "error_order", "columns"):
                if key in table:
                    raise ConfigError(f"{where} '{key}' applies to growth-curve files only")
            if "condition" not in table:
                raise ConfigError(f"{where} needs 'condition' (a condition of the data)")
            ds = _structure_data(table, where, base, loaded)
            curve = ds.get(str(table["condition"]), observable)
            if "t_min" in table or "t_max" in table:
                curve = curve.between(
                    None if "t_min" not in table else _num(table["t_min"], f"{where} t_min"),
                    None if "t_max" not in table else _num(table["t_max"], f"{where} t_max"))
        elif "dataset" in table:
            if fmt != "curve":
                raise ConfigError(f"{where} 'format' applies to 'file' curves only")
            for key in ("kind", "error_order", "columns"):
                if key in table:
                    raise ConfigError(f"{where} '{key}' applies to 'file' curves only")
            if "condition" not in table:
                raise ConfigError(f"{where} needs 'condition' (a condition of the dataset)")
            curve = load_dataset(table["dataset"])[table["condition"]]
        else:
            path = Path(table["file"])
            if not path.is_absolute() and base is not None:
                path = base / path
            columns = table.get("columns")
            if columns is not None and (not isinstance(columns, list) or not all(
                    isinstance(c, str) for c in columns)):
                raise ConfigError(f"{where} 'columns' must be a list of column names, e.g. "
                                  f'["t_day", "radius_um"], got {columns!r}')
            curve = load_csv(path, kind=table.get("kind"),
                             error_order=table.get("error_order", "lower-upper"),
                             condition=table.get("condition"), name=table.get("name"),
                             columns=columns)
        if "start_index" in table:
            curve = curve.from_index(table["start_index"])
    except DataError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    load = table.get("load", {"kind": "free"})
    if isinstance(load, str):
        load = {"kind": load}
    if not isinstance(load, dict) or not isinstance(load.get("kind"), str):
        raise ConfigError(f"{where} 'load' must be a table with kind one of "
                          f"{', '.join(LOAD_KINDS)} or a plug-in load, got {load!r}")
    spec = load_spec(load, f"{where} load")
    R0 = table.get("R0")
    if R0 is not None and not isinstance(R0, str):
        R0 = _num(R0, f"{where} R0")
        if R0 <= 0:
            raise ConfigError(f"{where} R0 must be > 0 [um] or a parameter name, got {R0}")
    observation = table.get("observation", {})
    if not isinstance(observation, dict):
        raise ConfigError(f"{where} observation must be a table NAME = number or name")
    t_start = table.get("t_start")
    if t_start is not None:
        t_start = _num(t_start, f"{where} t_start")
    try:
        return Target(curve, spec, R0, release_origin=origin, observable=observable,
                      observation=dict(observation), t_start=t_start)
    except DataError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def load_spec(table: dict, where: str) -> LoadSpec:
    """A curve's load table read by the run configurations' one load reader
    (:func:`spheroid.io.config.read_load_table`: the kinds' declared keys and the switch
    times ``applied_at`` / ``removed_at``), values numbers or parameter names. The former
    ``kind = "release"`` with ``c_H`` and ``T`` is read as ``kind = "gel"`` with
    ``removed_at = T``, with a :class:`DeprecationWarning`."""
    from ..io.config import read_load_table

    table = dict(table)
    if table.get("kind") == "release":
        warnings.warn(f"{where}: kind = \"release\" with T is deprecated and will be refused "
                      "in the next release; write kind = \"gel\" with removed_at = T",
                      DeprecationWarning, stacklevel=4)
        table["kind"] = "gel"
        if "T" in table:
            table["removed_at"] = table.pop("T")
        if "removed_at" not in table:
            raise ConfigError(f"{where}: a released gel needs 'removed_at' (formerly 'T')")
    if "condition" in table:
        raise ConfigError(f"{where}: 'condition' is for run configurations; give kind and "
                          "its keys")
    try:
        kind, values, switches = read_load_table(table, where)
    except ConfigError as exc:
        raise ConfigError(f"{exc} (numbers or parameter names)") from None
    values = {**values, **switches}
    for k, v in values.items():
        if isinstance(v, bool) or not isinstance(v, (int, float, str)):
            raise ConfigError(f"{where} '{k}' must be a number or a parameter name")
    return LoadSpec(kind, values)


def _search(table: dict, where: str, method: str | None = None) -> dict[str, Any]:
    """Search options; ``grid``/``de``/``multistart`` sub-tables hold per-method options;
    ``method`` (or the ``method`` argument, e.g. from ``--search``) picks one.

    An override ``method`` always applies. When it differs from the stage's configured
    method, the stage's options of that method (its sub-table, if any) are used, else the
    method's defaults, and a :class:`~spheroid.SpheroidWarning` says what was replaced.
    """
    _only(table, set().union(*_SEARCH.values(), _SEARCH), where)
    configured = table.get("method", "de")
    if not isinstance(configured, str) or configured not in _SEARCH:
        raise ConfigError(f"{where} method must be one of {', '.join(_SEARCH)}, got "
                          f"{configured!r}")
    if method is not None and method not in _SEARCH:
        raise ConfigError(f"search method override must be one of {', '.join(_SEARCH)}, got "
                          f"{method!r}")
    if method is not None and method != configured:
        own = (f"its {method} sub-table" if method in table
               else f"the default {method} options")
        warnings.warn(f"{where}: --search {method} replaces the configured method "
                      f"{configured!r} (using {own}; the {configured} options are not used)",
                      SpheroidWarning, stacklevel=3)
    method = method or configured
    if method not in _SEARCH:
        raise ConfigError(f"{where} method must be one of {', '.join(_SEARCH)}, got "
                          f"{method!r}")
    flat = {k: v for k, v in table.items() if k not in _SEARCH and k != "method"}
    sub = table.get(method, {})
    _only(sub, _SEARCH[method], f"{where}.{method}")
    opts = dict(DEFAULT_SEARCH_OPTIONS) if method == "de" else {"method": method}
    if configured == method:
        opts.update(flat)
    opts.update(sub)
    opts["method"] = method
    _only(opts, _SEARCH[method], f"{where} (method = {method!r})")
    _check_search_options(opts, where)
    return opts


def load_fit_config(source: str | Path | dict, *,
                    override_fixed: dict[str, float] | None = None,
                    method: str | None = None) -> FitConfig:
    """Read and validate a fit configuration (TOML path or parsed dict).

    ``override_fixed`` replaces fixed values (e.g. parameters of a previous fit);
    ``method`` ("grid" or "de") overrides the search method of every stage.

    Raises
    ------
    ConfigError
        Naming the file, the key and what is allowed.
    """
    base = None
    where = "fit configuration"
    if isinstance(source, dict):
        raw = source
    else:
        path = Path(source)
        raw = read_toml(path, "fit configuration")
        base, where = path.parent, str(path)
    try:
        return _parse(raw, base, override_fixed or {}, where, method)
    except (ConfigError, ParameterError) as exc:
        raise ConfigError(f"{where}: {exc}") from None
    except (TypeError, AttributeError) as exc:
        # a value of the wrong kind (a list or table where a name or number belongs)
        # reached code that assumes the right one: still the file's fault, say where
        raise ConfigError(f"{where}: a value has the wrong type (a list, table or "
                          f"number where another kind is expected): {exc}") from None


def _short_names(table: dict, where: str) -> dict:
    """A fit's parameter table with the run paths ``parameters.NAME`` and ``growth.NAME``
    (TOML dotted keys: nested tables) written as the names the fit uses (``NAME``);
    other names (load parameters such as ``c_H_07``) are the fit's own."""
    if not isinstance(table, dict):
        raise ConfigError(f"{where} must be a table of NAME = number or {{low, high}}")
    out: dict = {}
    for key, value in table.items():
        if key in ("parameters", "growth") and isinstance(value, dict) \
                and "low" not in value:
            items = value.items()
        else:
            items = ((key, value),)
        for k, v in items:
            if k in out:
                raise ConfigError(f"{where} names {k!r} twice")
            out[k] = v
    return out


#: a fit's ``load_times`` and the Target's ``release_origin`` they stand for
LOAD_TIMES = {"experiment": "experiment", "simulation": "first_point"}


def _load_times(raw: dict) -> str:
    """The time axis of the curves' switch times (``load_times``; the former
    ``release_origin`` with a :class:`DeprecationWarning`) as a Target release_origin."""
    if "release_origin" in raw:
        if "load_times" in raw:
            raise ConfigError("give 'load_times' only (it replaces 'release_origin')")
        old = raw["release_origin"]
        new = {v: k for k, v in LOAD_TIMES.items()}.get(old, old)
        warnings.warn(f"'release_origin' is deprecated and will be refused in the next "
                      f"release; write load_times = {new!r}", DeprecationWarning,
                      stacklevel=4)
        return old
    value = raw.get("load_times", "experiment")
    if value not in LOAD_TIMES:
        raise ConfigError(f"load_times = {value!r} is unknown; allowed: "
                          f"{', '.join(map(repr, LOAD_TIMES))}")
    return LOAD_TIMES[value]


def _parse(raw: dict, base: Path | None, override: dict, where: str,
           method: str | None) -> FitConfig:
    _only(raw, _TOP, "the top level")
    model = raw.get("model", "incompressible")
    objective = raw.get("objective", "relative")
    origin = _load_times(raw)
    fixed: dict[str, float] = {}

    def put(k: str, v: float) -> None:  # keep diffusion as L = sqrt(D) only
        if k == "D":
            k, v = "L", float(v) ** 0.5
        fixed[k] = float(v)

    if "parameter_set" in raw:
        ps = parameter_set(raw["parameter_set"])
        for k, v in ps.parameters.to_dict().items():
            if v is not None:
                put(k, v)
    ftab = raw.get("fixed", {})
    if not isinstance(ftab, dict):
        raise ConfigError("[fixed] must be a table of parameter = number")
    for k, v in _short_names(ftab, "[fixed]").items():
        put(k, _num(v, f"[fixed] {k}"))
    # [growth]: law = NAME and fixed values of its parameters (as in run configs); its
    # parameters may also be fitted, like any other, in [stage.parameters]
    gtab = raw.get("growth", {})
    if not isinstance(gtab, dict):
        raise ConfigError("[growth] must be a table (law = NAME and the law's parameters)")
    growth = _growth_law_name(gtab, model)
    law_names = _law_parameter_names(growth)
    for k, v in gtab.items():
        if k != "law":
            fixed[k] = _num(v, f"[growth] {k}")
    for k, v in override.items():
        put(k, v)
    solver = dict(DEFAULT_SOLVER, **raw.get("solver", {}))
    if "backend" not in solver:
        # the compiled path of either model agrees with the NumPy reference loop to
        # round-off, also in the stiff corners of the bundled boxes (large ηK), and is
        # 20-50x faster there
        solver["backend"] = "numba"
    names = [f.name for f in fields(SolverOptions)]
    _only(solver, names, "[solver]")
    try:
        options = SolverOptions(**solver)
    except (ParameterError, TypeError) as exc:
        raise ConfigError(f"[solver] {exc}") from None
    stages_raw = raw.get("stage")
    if not isinstance(stages_raw, list) or not stages_raw:
        raise ConfigError("at least one [[stage]] with [[stage.curves]] is required")
    stages = []
    loaded: dict = {}
    for i, st in enumerate(stages_raw):
        sw = f"[[stage]] {i + 1}"
        _only(st, _STAGE, sw)
        name = st.get("name", f"stage{i + 1}")
        if not isinstance(name, str) or not name.strip():
            raise ConfigError(f"{sw} 'name' must be a non-empty string, got {name!r}")
        sw = f"[[stage]] {name!r}"
        free, sfixed = [], {}
        for pname, v in _short_names(st.get("parameters", {}), f"{sw} parameters").items():
            if isinstance(v, dict):
                free.append(_free(pname, v, f"{sw} parameters.{pname}"))
                if pname in law_names:
                    _check_law_bounds(growth, free[-1], f"{sw} parameters.{pname}")
            else:
                sfixed[pname] = _num(v, f"{sw} parameters.{pname}")
        if not free:
            raise ConfigError(f"{sw} has no free parameter (give a table with low/high)")
        curves = st.get("curves")
        if not isinstance(curves, list) or not curves:
            raise ConfigError(f"{sw} needs at least one [[stage.curves]]")
        targets = tuple(_curve(c, f"{sw} curve {j + 1}", base, origin, loaded)
                        for j, c in enumerate(curves))
        stages.append(StageConfig(name, targets, tuple(free), sfixed,
                                  _search(st.get("search", {}), f"{sw} [stage.search]",
                                          method)))
    if len({s.name for s in stages}) != len(stages):
        raise ConfigError("stage names must be unique")
    near = _num(raw.get("near_optimal", 0.10), "near_optimal")
    for key in ("name", "description"):
        if key in raw and not isinstance(raw[key], str):
            raise ConfigError(f"'{key}' must be a string, got {raw[key]!r}")
    return FitConfig(name=raw.get("name", "fit"), model=model, objective=objective,
                     options=options, fixed=fixed, stages=tuple(stages), near_optimal=near,
                     description=raw.get("description", ""), paper=raw.get("paper", {}),
                     source=where, growth=growth,
                     inference=raw.get("inference", {}),
                     data_report=tuple({"source": ds.name, "values_kept": ds.n,
                                        "rows_dropped": ds.dropped_report()}
                                       for ds in loaded.values()),
                     sensitivity=raw.get("sensitivity", {}), design=raw.get("design", {}),
                     profile=profile_settings(raw.get("profile", {})))


def _growth_law_name(table: dict, model: str) -> str:
    """The law of a fit's ``[growth]`` table, validated like a run configuration's."""
    from ..io.config import growth_from_table

    name, _ = growth_from_table(table, model)
    return name


def _law_parameter_names(growth: str) -> tuple[str, ...]:
    from ..model.growth import growth_law

    return growth_law(growth).parameter_names


def _check_law_bounds(growth: str, free: FreeParameter, where: str) -> None:
    """A fitted law parameter must search inside the law's declared bounds."""
    from ..model.growth import growth_law

    par = {p.name: p for p in growth_law(growth).parameters}[free.name]
    lo, hi = par.bounds
    if free.low < lo or free.high > hi:
        raise ConfigError(f"{where}: bounds [{free.low:g}, {free.high:g}] leave the range "
                          f"[{lo:g}, {hi:g}] of growth-law parameter {free.name!r} "
                          f"({par.unit}; {par.meaning})")
