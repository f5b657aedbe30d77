"""Run configurations: the TOML file of ``spheroid run``, validated before any computation.

A configuration names the model, the parameters (a bundled set and/or explicit values),
the initial radius, the load or load protocol, the time span and the solver options::

    model = "incompressible"            # or "compressible"
    parameter_set = "table1-incompressible"   # optional: supplies missing parameters
    [parameters]                        # any subset; the named set supplies the rest
    eta = 0.8
    k = 2.5
    gamma_c = 0.8
    D = 4225.0                          # um^2/day (= L^2); or L = 65.0
    beta = 0.0
    [initial]
    R0 = 50.0                           # um
    [load]
    kind = "gel"                        # "free" | "pressure" | "gel"
    c_H = 0.32                          # gel only; R_ref defaults to R0
    # P_ext = 0.65                      # pressure only
    # release_time = 26.0               # the load is removed at this time [day]
    # start_time = 5.0                  # the load is applied at this time [day]
    # condition = "gel-0.7%"            # or: take the load from the parameter set
    [time]
    t_end = 25.0                        # days
    output_interval = 1.0               # days
    [solver]                            # optional: SolverOptions fields
    N = 100
    [growth]                            # optional: the growth law (default "paper")
    law = "garcia2017"                  # a registered law, or "package.module:NAME"
    g0 = 0.05                           # the law's own parameters (defaults if omitted)
    g_sigma = 0.0

Instead of ``[load]`` a multi-step protocol may be given as an array of tables::

    [[protocol]]
    t = 0.0
    kind = "gel"
    c_H = 0.32
    [[protocol]]
    t = 26.0
    kind = "free"
"""

from __future__ import annotations

import math
import tomllib
import warnings
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from ._schema import REQUIRED, Key
from ._schema import only as _only
from ._schema import unknown_message as _unknown_message
from .errors import ConfigError, ParameterError, SpheroidWarning
from .parameters import Parameters, parameter_set
from .runner import varying_names
from .scenarios import Free, Gel, LoadLike, Pressure, Protocol
from .solvers.options import SolverOptions

__all__ = ["RunConfig", "load_config", "read_toml", "load_from_table", "default_config_path",
           "example_config_paths", "bundled_configs", "resolve_config", "to_toml",
           "questionable_values", "growth_from_table", "GROWTH_KEYS"]

_TOP_KEYS = ("model", "parameter_set", "parameters", "initial", "load", "protocol", "time",
             "solver", "growth", "geometry")
_LOAD_KEYS = {
    "free": ("kind", "release_time", "start_time"),
    "pressure": ("kind", "P_ext", "release_time", "start_time"),
    "gel": ("kind", "c_H", "R_ref", "release_time", "start_time"),
}
_PARAM_KEYS = varying_names()["parameters"]  # the fields of Parameters, and L = sqrt(D)
_CONDITION_KEYS = ("condition", "release_time", "start_time")
_INITIAL_KEYS = ("R0",)
_TIME_KEYS = ("t_end", "output_interval")

# What each key means (the documentation's configuration reference is generated from the
# declarations above and these entries; [parameters] and [solver] are documented by the
# fields of Parameters and SolverOptions).
_KEY_DOCS: dict[str, dict[str, Key]] = {
    "": {
        "model": Key("string", "which model to solve", default="incompressible",
                     allowed='"incompressible" | "compressible"'),
        "parameter_set": Key("string", "a bundled, cited parameter set (`spheroid info`); it "
                             "supplies the parameters [parameters] omits and the loads of "
                             "[load] condition", allowed="a name of spheroid.parameter_sets()"),
        "parameters": Key("table", "tumour parameters (below)",
                          default="required unless parameter_set"),
        "initial": Key("table", "initial condition (below)", default=REQUIRED),
        "load": Key("table", "one load, optionally applied late or removed (below)",
                    default="[load] or [[protocol]] required"),
        "protocol": Key("array of tables", "loads switched on at given times (below); "
                        "instead of [load]"),
        "time": Key("table", "time span and output (below)", default=REQUIRED),
        "solver": Key("table", "discretisation and time stepping (below)",
                      default="SolverOptions defaults"),
        "growth": Key("table", "the growth law and its parameters (below)",
                      default='law = "paper"'),
        "geometry": Key("table", "the geometry: radially symmetric (default) or an "
                        "axisymmetric sphere/ellipsoid solved by finite elements (below; "
                        "docs/axisymmetric.md)", default='kind = "radial"'),
    },
    "initial": {
        "R0": Key("float", "initial radius; a gel is stress-free at R0 unless R_ref is given",
                  unit="µm", default=REQUIRED, allowed="> 0"),
    },
    "load": {
        "kind": Key("string", "the load; a plug-in load (e.g. \"capsule\", or "
                    "\"module:NAME\") takes its declared parameters as further keys "
                    "(`spheroid info` lists them)", default="required unless condition",
                    allowed='"free" | "pressure" | "gel" | a plug-in load'),
        "P_ext": Key("float", "applied compressive pressure, σ_rr(R) = −P_ext (kind = "
                     "\"pressure\"; the paper's 500/2000/5000 Pa are fitted values, see "
                     "Theory)", unit="μ", default="required for a pressure", allowed=">= 0"),
        "c_H": Key("float", "gel stiffness (kind = \"gel\")", unit="μ",
                   default="required for a gel", allowed=">= 0"),
        "R_ref": Key("float", "radius at which the gel is stress-free (kind = \"gel\")",
                     unit="µm", default="R0 (stress-free at the initial radius)",
                     allowed="> 0"),
        "condition": Key("string", "take the load from the parameter set instead of kind "
                         "(needs parameter_set)",
                         allowed='a condition of the set, e.g. "gel-1%", "2000Pa"'),
        "release_time": Key("float", "the load is removed at this time (free growth after)",
                            unit="day", allowed="> start_time"),
        "start_time": Key("float", "the load is applied at this time (free growth before)",
                          unit="day", default="0 (from the start)",
                          allowed="> 0"),
    },
    "protocol": {
        "t": Key("float", "time at which this step's load starts; the first step at t = 0",
                 unit="day", default=REQUIRED, allowed="increasing"),
        "kind": Key("string", "the step's load, with its keys P_ext / c_H / R_ref as in "
                    "[load]; or condition",
                    allowed='"free" | "pressure" | "gel" | a plug-in load'),
    },
    "time": {
        "t_end": Key("float", "end time", unit="day", default=REQUIRED, allowed="> 0"),
        "output_interval": Key("float", "interval between saved times", unit="day",
                               default=1.0, allowed="> 0"),
    },
}

#: ``[geometry]`` table: key -> (type, unit, default, meaning). Without the table (or with
#: kind = "radial") the radially symmetric solvers run; kind = "axisymmetric" runs the
#: finite-element solver of :mod:`spheroid.axisym` (compressible model).
_GEOMETRY_KEYS: dict[str, tuple[type, str, Any, str]] = {
    "kind": (str, "", "radial", "'radial' (radially symmetric solvers) or 'axisymmetric' "
             "((r, z) finite elements, spheroid.axisym)"),
    "shape": (str, "", "sphere", "'sphere' (radius [initial] R0) or 'ellipsoid' (semi-axes "
              "a, c)"),
    "a": (float, "um", None, "ellipsoid semi-axis along r (the equatorial radius)"),
    "c": (float, "um", None, "ellipsoid semi-axis along z (the symmetry axis)"),
    "h": (float, "um", None, "mesh size (default: the larger semi-axis / 8)"),
    "h_surface": (float, "um", None, "mesh size at the surface, graded inward to h (default "
                  "h)"),
    "wall_z": (float, "um", None, "rigid frictionless plates at z = +-wall_z (optional)"),
    "gel_extent": (float, "", 30.0, "outer boundary of the gel domain / tumour size (gel "
                   "loads)"),
    "gel_K": (float, "", 100.0, "gel bulk modulus / gel shear modulus c_H (gel loads)"),
}
#: keys of the ``[growth]`` table besides the chosen law's own parameters (whose names,
#: units, defaults and bounds are declared by the law: ``spheroid.growth.growth_law(NAME)
#: .parameters``): key -> (type, unit, default, meaning)
GROWTH_KEYS: dict[str, tuple[type, str, str, str]] = {
    "law": (str, "", "paper", "the growth law: a shipped or registered name ('paper', "
            "'budday2015', 'garcia2017', 'araujo2004', 'yan2021', 'greenspan', or one "
            "registered by an installed package) or an import path 'package.module:NAME' "
            "of a spheroid.growth.GrowthLaw (imported only with --allow-import or "
            "SPHEROID_ALLOW_IMPORT; never from the current folder)"),
}


@dataclass(frozen=True)
class RunConfig:
    """A validated run configuration (see the module docstring for the TOML form)."""

    model: str
    parameters: Parameters
    R0: float
    load: LoadLike
    t_end: float
    output_interval: float
    options: SolverOptions
    parameter_set: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    geometry: dict[str, Any] | None = None
    growth: str = "paper"
    growth_parameters: dict[str, float] = field(default_factory=dict)

    @property
    def growth_law(self):
        """The :class:`~spheroid.growth.GrowthLaw` of :attr:`growth`."""
        from .growth import growth_law

        return growth_law(self.growth)

    def to_dict(self) -> dict[str, Any]:
        """A plain dict in the TOML layout (fully resolved: no set lookup needed)."""
        params = {k: v for k, v in self.parameters.to_dict().items() if v is not None}
        d: dict[str, Any] = {"model": self.model}
        if self.parameter_set:
            d["parameter_set"] = self.parameter_set
        d["parameters"] = params
        d["initial"] = {"R0": self.R0}
        if isinstance(self.load, Protocol):
            d["protocol"] = [dict(t=t, **ld.to_dict()) for t, ld in self.load.steps]
        else:
            d["load"] = self.load.to_dict()
        d["time"] = {"t_end": self.t_end, "output_interval": self.output_interval}
        d["solver"] = {k: v for k, v in self.options.to_dict().items() if v is not None}
        if self.geometry is not None:
            d["geometry"] = dict(self.geometry)
        if self.growth != "paper" or self.growth_parameters:
            d["growth"] = {"law": self.growth, **self.growth_parameters}
        d.update(self.extra)
        return d

    def to_toml(self) -> str:
        """The resolved configuration as TOML (loadable by :func:`load_config`)."""
        return to_toml(self.to_dict())


def default_config_path() -> Path:
    """The bundled default: Table 1 incompressible free growth, R0 = 75 µm, 30 days."""
    return Path(__file__).parent / "configs" / "default.toml"


def example_config_paths() -> dict[str, Path]:
    """Bundled ``spheroid run`` configurations by name (the equilibrium-grid configs,
    which ``spheroid run`` does not accept, are in :func:`bundled_configs`)."""
    return dict(bundled_configs()["run"])


def bundled_configs() -> dict[str, dict[str, Path]]:
    """Bundled configurations by command: ``{"run": {name: path}, "equilibrium": {...},
    "fit": {...}}``. A top-level config with a ``[grid]`` or ``[equilibrium]`` table is
    an equilibrium config; ``configs/fit/`` holds the paper's fits."""
    folder = Path(__file__).parent / "configs"
    out: dict[str, dict[str, Path]] = {"run": {}, "equilibrium": {}, "fit": {}}
    for path in sorted(folder.glob("*.toml")):
        raw = tomllib.loads(path.read_text())
        kind = "equilibrium" if ("grid" in raw or "equilibrium" in raw) else "run"
        out[kind][path.stem] = path
    out["fit"] = {p.stem: p for p in sorted((folder / "fit").glob("*.toml"))}
    return out


def resolve_config(source: str | Path, command: str = "run") -> Path:
    """The file ``source`` names: an existing path, or the name of a bundled ``command``
    configuration (``spheroid run gel-1``); a name bundled for another command or unknown
    is a :class:`ConfigError` listing the valid names."""
    path = Path(source)
    if path.exists() or path.suffix == ".toml" or len(path.parts) > 1:
        return path
    name = str(source)
    bundled = bundled_configs()
    if name in bundled[command]:
        return bundled[command][name]
    for other, names in bundled.items():
        if name in names:
            verb = {"fit": "spheroid fit --paper", "equilibrium": "spheroid equilibrium",
                    "run": "spheroid run"}[other]
            raise ConfigError(f"{name!r} is a bundled {other} configuration, not a {command} "
                              f"configuration; use `{verb} {name}`")
    raise ConfigError(_unknown_message(f"configuration file or bundled {command} config",
                                       name, list(bundled[command])) +
                      " (`spheroid info` lists them)")


def load_config(source: str | Path | dict[str, Any], *,
                extra_sections: tuple[str, ...] = ()) -> RunConfig:
    """Read and validate a run configuration.

    Parameters
    ----------
    source : path or dict
        A TOML file, or the already-parsed dict.
    extra_sections : tuple of str
        Further top-level tables a command accepts (e.g. ``("sweep",)``); they are kept,
        unvalidated, in :attr:`RunConfig.extra`.

    Raises
    ------
    ConfigError
        Naming the key and what is allowed, for missing, unknown or invalid entries.
    """
    if isinstance(source, dict):
        raw = source
        where = "configuration"
    else:
        raw = read_toml(source)
        where = str(source)
    try:
        config = _parse(raw, extra_sections)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None
    except (TypeError, AttributeError) as exc:
        # a value of the wrong kind reached code that assumes the right one
        raise ConfigError(f"{where}: a value has the wrong type (a list, table or number "
                          f"where another kind is expected): {exc}") from None
    for message in questionable_values(config):
        warnings.warn(f"{where}: {message}", SpheroidWarning, stacklevel=2)
    return config


def questionable_values(config: RunConfig) -> list[str]:
    """Valid but questionable settings of ``config``, one message each.

    Flags an output interval longer than the run (only t = 0 and t_end are saved), a load
    switch (``release_time``, ``start_time`` or a ``[[protocol]]`` step) at or after
    ``t_end`` (it never happens), and loads far outside the range of the paper's fits
    (:func:`spheroid.units.load_scale_warnings`: usually a value typed in Pa).
    """
    from .units import load_scale_warnings

    out = []
    if config.output_interval > config.t_end:
        out.append(f"[time] output_interval = {config.output_interval:g} day is longer than "
                   f"t_end = {config.t_end:g} day: only t = 0 and t_end are saved")
    if isinstance(config.load, Protocol):
        late = [t for t, _ in config.load.steps[1:] if t >= config.t_end]
        if late:
            out.append(f"a load switch at t = {', '.join(f'{t:g}' for t in late)} day "
                       f"(release_time, start_time or a [[protocol]] step) is at or after "
                       f"t_end = {config.t_end:g} day, so it never happens; raise [time] "
                       "t_end or move the switch")
    out.extend(load_scale_warnings(config.parameters, config.load))
    return out


def read_toml(path: str | Path, what: str = "configuration file") -> dict[str, Any]:
    """Parse a TOML file; a missing file or bad TOML is a :class:`ConfigError`."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{what} {str(path)!r} does not exist")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a UTF-8 text file (TOML): {exc.reason} at byte "
                          f"{exc.start}") from None


def _parse(raw: dict[str, Any], extra_sections: tuple[str, ...]) -> RunConfig:
    allowed = tuple(_TOP_KEYS) + tuple(extra_sections)
    for key in raw:
        if key not in allowed:
            raise ConfigError(_unknown_message("top-level key", key, list(allowed)))
    set_name = raw.get("parameter_set")
    pset = None
    if set_name is not None:
        if not isinstance(set_name, str):
            raise ConfigError(f"'parameter_set' must be a string, got {set_name!r}")
        try:
            pset = parameter_set(set_name)
        except ParameterError as exc:
            raise ConfigError(str(exc)) from None
    model = raw.get("model", pset.model if pset else "incompressible")
    if model not in ("incompressible", "compressible"):
        raise ConfigError(f"'model' = {model!r} is unknown; allowed: 'incompressible', "
                          "'compressible'")

    # parameters
    ptable = _table(raw, "parameters", required=pset is None)
    for key in ptable:
        if key not in _PARAM_KEYS:
            raise ConfigError(_unknown_message("key in [parameters]", key, list(_PARAM_KEYS)))
    values: dict[str, Any] = {}
    if pset is not None:
        values.update({k: v for k, v in pset.parameters.to_dict().items() if v is not None})
        if "L" in ptable:
            values.pop("D", None)
    for key, value in ptable.items():
        _magnitude(value, f"[parameters] {key}")
    values.update(ptable)
    if model == "incompressible":
        if "K" in ptable:
            raise ConfigError("[parameters] 'K' (bulk modulus) is only used by the "
                              "compressible model; remove it or set model = \"compressible\"")
        values.pop("K", None)
    elif "K" not in values:
        raise ConfigError("the compressible model needs [parameters] 'K' (bulk modulus, "
                          "units of mu, > 0)")
    try:
        parameters = Parameters.from_dict(values)
    except ParameterError as exc:
        raise ConfigError(f"[parameters] {exc}") from None

    geometry = _geometry(raw)
    # initial radius (an ellipsoid's default: its volume-equivalent radius)
    itable = _table(raw, "initial", required=geometry is None or geometry["shape"] == "sphere")
    _only(itable, _INITIAL_KEYS, "[initial]")
    if "R0" in itable:
        R0 = _number(itable["R0"], "[initial] R0 (um)", positive=True, low=MIN_RADIUS)
    elif geometry is not None and geometry["shape"] == "ellipsoid":
        R0 = (geometry["a"] ** 2 * geometry["c"]) ** (1.0 / 3.0)
    else:
        raise ConfigError("[initial] 'R0' (initial radius, um, > 0) is required")

    # load
    if "load" in raw and "protocol" in raw:
        raise ConfigError("give either [load] or [[protocol]], not both")
    if "protocol" in raw:
        load = _protocol(raw["protocol"], pset)
    elif "load" in raw:
        load = load_from_table(_table(raw, "load", required=True), pset, "[load]")
    else:
        raise ConfigError("a [load] table (kind = \"free\" | \"pressure\" | \"gel\") or "
                          "[[protocol]] steps are required")

    # time
    ttable = _table(raw, "time", required=True)
    _only(ttable, _TIME_KEYS, "[time]")
    if "t_end" not in ttable:
        raise ConfigError("[time] 't_end' (end time, days, > 0) is required")
    t_end = _number(ttable["t_end"], "[time] t_end", positive=True)
    output_interval = _number(ttable.get("output_interval", 1.0), "[time] output_interval",
                              positive=True)

    # solver
    stable = _table(raw, "solver", required=False)
    names = [f.name for f in fields(SolverOptions)]
    for key in stable:
        if key not in names:
            raise ConfigError(_unknown_message("key in [solver]", key, names))
    # `spheroid run` saves the energy budget and force-balance diagnostics by default
    stable = {"diagnostics": True, **stable}
    try:
        options = SolverOptions(**stable)
    except ParameterError as exc:
        raise ConfigError(f"[solver] {exc}") from None
    except TypeError as exc:
        raise ConfigError(f"[solver] {exc}") from None
    _check_cost(t_end, output_interval, options)
    growth, growth_parameters = growth_from_table(_table(raw, "growth", required=False),
                                                  model)
    extra = {k: raw[k] for k in extra_sections if k in raw}
    return RunConfig(model=model, parameters=parameters, R0=R0, load=load, t_end=t_end,
                     output_interval=output_interval, options=options,
                     parameter_set=set_name, extra=extra, growth=growth,
                     growth_parameters=growth_parameters, geometry=geometry)


def _geometry(raw: dict[str, Any]) -> dict[str, Any] | None:
    """The validated ``[geometry]`` table (see :data:`_GEOMETRY_KEYS`), or None."""
    table = _table(raw, "geometry", required=False)
    if not table:
        return None
    _only(table, tuple(_GEOMETRY_KEYS), "[geometry]")
    g: dict[str, Any] = {}
    for key, (typ, _unit, default, _meaning) in _GEOMETRY_KEYS.items():
        value = table.get(key, default)
        if value is None:
            continue
        if typ is str:
            if not isinstance(value, str):
                raise ConfigError(f"[geometry] {key} must be a string, got {value!r}")
            g[key] = value
        else:
            g[key] = _number(value, f"[geometry] {key}", positive=True)
    if g["kind"] not in ("radial", "axisymmetric"):
        raise ConfigError(f"[geometry] kind = {g['kind']!r} is unknown; allowed: 'radial', "
                          "'axisymmetric'")
    if g["shape"] not in ("sphere", "ellipsoid"):
        raise ConfigError(f"[geometry] shape = {g['shape']!r} is unknown; allowed: "
                          "'sphere', 'ellipsoid'")
    if g["shape"] == "ellipsoid":
        for key in ("a", "c"):
            if key not in g:
                raise ConfigError(f"[geometry] shape = 'ellipsoid' needs '{key}' (semi-axis "
                                  f"along {'r' if key == 'a' else 'z'}, um, > 0)")
    elif "a" in g or "c" in g:
        raise ConfigError("[geometry] 'a' and 'c' are for shape = 'ellipsoid'; a sphere "
                          "takes its radius from [initial] R0")
    if g["kind"] == "radial" and (g["shape"] != "sphere" or set(table) - {"kind", "shape"}):
        raise ConfigError("[geometry] kind = 'radial' is the radially symmetric sphere; "
                          "other shapes and mesh keys need kind = 'axisymmetric'")
    if g["kind"] == "radial":
        return None
    return g




def growth_from_table(table: dict[str, Any], model: str,
                      where: str = "[growth]") -> tuple[str, dict[str, float]]:
    """``(law name, all its parameter values)`` from a ``[growth]`` table.

    The table holds ``law`` (:data:`GROWTH_KEYS`) and any of the law's own parameters;
    omitted ones take the law's defaults. Refuses an unknown law, an unknown or
    out-of-range parameter and a law that does not apply to ``model``, with a
    :class:`ConfigError` saying why.
    """
    from .growth import growth_law

    name = table.get("law", GROWTH_KEYS["law"][2])
    if not isinstance(name, str) or not name:
        raise ConfigError(f"{where} 'law' must be a string (a growth-law name or "
                          f"'package.module:NAME'), got {name!r}")
    try:
        law = growth_law(name)
        values = {k: v for k, v in table.items() if k != "law"}
        unknown = sorted(set(values) - set(law.parameter_names))
        if unknown:
            allowed = ["law", *law.parameter_names]
            raise ConfigError(_unknown_message(f"key in {where} (law = {name!r})",
                                               unknown[0], allowed))
        theta = law.theta(values)
        law.require_model(model)
    except ParameterError as exc:
        raise ConfigError(f"{where} {exc}") from None
    return name, {p: float(v) for p, v in zip(law.parameter_names, theta, strict=True)}


#: most saved times and grid intervals a run configuration may ask for
MAX_SAVED_TIMES = 1_000_000
MAX_GRID_INTERVALS = 100_000


def _check_cost(t_end: float, output_interval: float, options: SolverOptions) -> None:
    """Refuse a run that cannot finish: more saved times or grid intervals than memory
    allows, or fewer allowed steps than the step size needs."""
    n_saved = t_end / output_interval
    if n_saved > MAX_SAVED_TIMES:
        raise ConfigError(f"[time] t_end / output_interval = {n_saved:.3g} saved times is more "
                          f"than {MAX_SAVED_TIMES:,}; raise output_interval")
    if options.N > MAX_GRID_INTERVALS:
        raise ConfigError(f"[solver] N = {options.N} grid intervals is more than "
                          f"{MAX_GRID_INTERVALS:,}; the default N = 100 is accurate to ~1e-4")
    step = options.dt if options.dt is not None else options.dt_max
    if t_end / step > options.max_steps:
        raise ConfigError(f"[time] t_end = {t_end:g} day needs at least t_end / "
                          f"{'dt' if options.dt is not None else 'dt_max'} = "
                          f"{t_end / step:.3g} steps, more than [solver] max_steps = "
                          f"{options.max_steps}; raise max_steps or the step, or shorten "
                          "the run")


def load_from_table(table: dict[str, Any], pset=None, where: str = "[load]") -> LoadLike:
    """Build a load (or a release/apply protocol) from a ``[load]``-style table."""
    if "condition" in table:
        if pset is None:
            raise ConfigError(f"{where} 'condition' needs a top-level 'parameter_set'")
        _only(table, _CONDITION_KEYS, where)
        if not isinstance(table["condition"], str):
            raise ConfigError(f"{where} 'condition' must be a string (a condition of the "
                              f"parameter set: {', '.join(pset.loads)}), got "
                              f"{table['condition']!r}")
        try:
            base = pset.load(table["condition"])
        except ParameterError as exc:
            raise ConfigError(f"{where} {exc}") from None
    else:
        kind = table.get("kind")
        if kind is None:
            raise ConfigError(f"{where} 'kind' is required: one of 'free', 'pressure', 'gel'")
        if isinstance(kind, str) and kind not in _LOAD_KEYS:  # a plug-in load
            base = _plugin_load(kind, table, where)
        else:
            if not isinstance(kind, str):
                raise ConfigError(f"{where} kind = {kind!r} is unknown; allowed: "
                                  f"{', '.join(repr(k) for k in _LOAD_KEYS)} or a plug-in")
            _only(table, _LOAD_KEYS[kind], f"{where} (kind = {kind!r})")
            base = _single_load(kind, table, where)
    release = table.get("release_time")
    start = table.get("start_time")
    if release is None and start is None:
        return base
    t_start = 0.0 if start is None else _number(start, f"{where} start_time", positive=True)
    steps: list[tuple[float, Any]] = []
    if t_start > 0:
        steps.append((0.0, Free()))
    steps.append((t_start, base))
    if release is not None:
        t_rel = _number(release, f"{where} release_time", positive=True)
        if t_rel <= t_start:
            raise ConfigError(f"{where} release_time = {t_rel} must be after start_time = "
                              f"{t_start}")
        steps.append((t_rel, Free()))
    return Protocol(tuple(steps))


def _plugin_load(kind: str, table: dict[str, Any], where: str):
    """A plug-in load (:func:`spheroid.scenarios.load_plugin`: registered, entry point or
    ``module:NAME``) with its declared parameters as the table's keys."""
    from .scenarios import load_plugin

    try:
        plugin = load_plugin(kind)
    except ParameterError as exc:
        raise ConfigError(f"{where} {exc}") from None
    _only(table, ("kind", "release_time", "start_time") + plugin.parameter_names,
          f"{where} (kind = {kind!r})")
    try:
        return plugin(**{k: v for k, v in table.items() if k in plugin.parameter_names})
    except ParameterError as exc:
        raise ConfigError(f"{where} {exc}") from None


def _single_load(kind: str, table: dict[str, Any], where: str):
    try:
        if kind == "free":
            return Free()
        if kind == "pressure":
            if "P_ext" not in table:
                raise ConfigError(f"{where} kind = 'pressure' needs 'P_ext' (units of mu, >= 0)")
            return Pressure(_number(table["P_ext"], f"{where} P_ext"))
        if "c_H" not in table:
            raise ConfigError(f"{where} kind = 'gel' needs 'c_H' (gel stiffness / mu, >= 0)")
        R_ref = table.get("R_ref")
        return Gel(_number(table["c_H"], f"{where} c_H"),
                   None if R_ref is None else _number(R_ref, f"{where} R_ref (um)", positive=True,
                                                  low=MIN_RADIUS))
    except ParameterError as exc:
        raise ConfigError(f"{where} {exc}") from None


def _protocol(steps_raw: Any, pset) -> Protocol:
    if not isinstance(steps_raw, list) or not steps_raw:
        raise ConfigError("[[protocol]] must be a non-empty array of tables with 't' and 'kind'")
    steps = []
    for i, st in enumerate(steps_raw):
        where = f"[[protocol]] step {i + 1}"
        if not isinstance(st, dict):
            raise ConfigError(f"{where} must be a table")
        if "t" not in st:
            raise ConfigError(f"{where} needs 't' (start time, days)")
        t = _number(st["t"], f"{where} t")
        rest = {k: v for k, v in st.items() if k != "t"}
        if "release_time" in rest or "start_time" in rest:
            raise ConfigError(f"{where}: use further [[protocol]] steps instead of "
                              "release_time/start_time")
        steps.append((t, load_from_table(rest, pset, where)))
    try:
        return Protocol(tuple(steps))
    except ParameterError as exc:
        raise ConfigError(f"[[protocol]] {exc}") from None


def _table(raw: dict[str, Any], name: str, *, required: bool) -> dict[str, Any]:
    if name not in raw:
        if required:
            raise ConfigError(f"the [{name}] table is required")
        return {}
    value = raw[name]
    if not isinstance(value, dict):
        raise ConfigError(f"[{name}] must be a table, got {value!r}")
    return value


#: no number of a run configuration is larger in magnitude (in the package's units:
#: µm, day, μ); beyond it the model's powers of R overflow and the value is a typo
MAX_MAGNITUDE = 1e12


def _magnitude(value: Any, where: str) -> None:
    if isinstance(value, (int, float)) and not isinstance(value, bool) and \
            math.isfinite(value) and abs(value) > MAX_MAGNITUDE:
        raise ConfigError(f"{where} = {value!r} is too large (|value| <= {MAX_MAGNITUDE:g} "
                          "allowed); check the units: lengths in um, times in days, "
                          "stresses in units of the shear modulus mu")


#: smallest radius (R0, R_ref) a run configuration accepts [µm]
MIN_RADIUS = 1e-6


def _number(value: Any, where: str, *, positive: bool = False, low: float = 0.0) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where} must be a finite number, got {value!r}")
    _magnitude(value, where)
    if positive and value <= 0:
        raise ConfigError(f"{where} must be > 0, got {value!r}")
    if not positive and value < 0:
        raise ConfigError(f"{where} must be >= 0, got {value!r}")
    if low and value < low:
        raise ConfigError(f"{where} = {value!r} is too small (>= {low:g} allowed)")
    return float(value)


# ------------------------------------------------------------------------- TOML writer
def to_toml(d: dict[str, Any]) -> str:
    """Serialise a configuration dict (scalars, lists, tables, arrays of tables) to TOML."""
    lines: list[str] = []
    scalars = {k: v for k, v in d.items() if not isinstance(v, (dict, list)) or
               (isinstance(v, list) and not (v and isinstance(v[0], dict)))}
    for k, v in scalars.items():
        lines.append(f"{k} = {_toml_value(v)}")
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append("")
            lines.extend(_toml_table(k, v))
        elif isinstance(v, list) and v and isinstance(v[0], dict):
            for item in v:
                lines.append("")
                lines.append(f"[[{k}]]")
                for kk, vv in item.items():
                    lines.append(f"{kk} = {_toml_value(vv)}")
    return "\n".join(lines) + "\n"


def _toml_table(name: str, d: dict[str, Any]) -> list[str]:
    lines = [f"[{name}]"]
    sub = []
    for k, v in d.items():
        if isinstance(v, dict):
            sub.append((k, v))
        else:
            lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
    for k, v in sub:
        lines.append("")
        lines.extend(_toml_table(f"{name}.{_toml_key(k)}", v))
    return lines


def _toml_key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else f'"{k}"'


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf") if not \
            math.isnan(v) else "nan"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise ConfigError(f"cannot write {v!r} to TOML")
