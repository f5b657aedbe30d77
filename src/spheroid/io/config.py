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
    # removed_at = 26.0                 # the load is removed at this time [day]
    # applied_at = 5.0                  # the load is applied at this time [day]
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

import dataclasses
import math
import tomllib
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from ..core.errors import ConfigError, ParameterError, SpheroidWarning
from ..core.schema import REQUIRED, Key
from ..core.schema import only as _only
from ..core.schema import unknown_message as _unknown_message
from ..model.growth import GrowthLaw
from ..model.loads import Free, Gel, LoadLike, LoadParameter, Pressure, Protocol
from ..model.parameters import Parameters, parameter_set
from ..radial.runner import varying_names
from ..radial.solvers.options import SolverOptions, resolve_options

__all__ = ["RunConfig", "PointSpec", "load_config", "read_toml", "load_from_table",
           "default_config_path",
           "example_config_paths", "bundled_configs", "resolve_config", "to_toml",
           "questionable_values", "growth_from_table", "GROWTH_KEYS", "read_load_table",
           "load_declaration", "switched_load", "set_load_values", "run_path", "path_of",
           "deprecated_names", "BUILTIN_LOAD_PARAMETERS", "SWITCH_KEYS", "OLD_SWITCH_KEYS",
           "PATH_TABLES"]

#: the declared parameters of the built-in loads (a plug-in declares its own: they are
#: the keys a load table takes, read by :func:`read_load_table`)
BUILTIN_LOAD_PARAMETERS = {
    "free": (),
    "pressure": (LoadParameter("P_ext", "mu", "applied compressive pressure, sigma_rr(R) = "
                               "-P_ext (required)", 0.0, (0.0, math.inf)),),
    "gel": (LoadParameter("c_H", "mu", "gel stiffness relative to the tumour's (required)",
                          0.0, (0.0, math.inf)),
            LoadParameter("R_ref", "um", "radius at which the gel is stress-free (default "
                          "R0)", 1.0, (0.0, math.inf), "log")),
}
#: the keys of a [load] table per built-in kind, and with a condition (derived from the
#: declarations; the configuration reference lists them)
_TOP_KEYS = ("model", "parameter_set", "parameters", "initial", "load", "protocol", "time",
             "output", "solver", "growth", "geometry")
_LOAD_KEYS = {kind: ("kind", *(p.name for p in decl), "applied_at", "removed_at")
              for kind, decl in BUILTIN_LOAD_PARAMETERS.items()}
_CONDITION_KEYS = ("condition", "applied_at", "removed_at")
_PARAM_KEYS = varying_names()["parameters"]  # the fields of Parameters, and L = sqrt(D)
_INITIAL_KEYS = ("R0",)
_TIME_KEYS = ("t_end", "output_interval", "times")
_OUTPUT_KEYS = ("profile_times", "fields")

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
        "output": Key("table", "profiles a sampled run keeps (below)", default="none"),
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
        "removed_at": Key("float", "the load is removed at this time (free growth after); "
                          "formerly release_time (still read, deprecated)",
                          unit="day", allowed="> applied_at"),
        "applied_at": Key("float", "the load is applied at this time (free growth before); "
                          "formerly start_time (still read, deprecated)",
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
        "times": Key("list of float", "explicit saved times instead of every "
                     "output_interval", unit="day", default="every output_interval",
                     allowed="increasing, in [0, t_end]"),
    },
    "output": {
        "profile_times": Key("list of float", "times at which the fields are kept by a "
                             "sampled run (RunConfig.sample)", unit="day", default="none",
                             allowed="in [0, t_end]"),
        "fields": Key("list of string", "profiles kept at profile_times",
                      default="none", allowed="names of spheroid.radial.solution.FIELD_INFO"),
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
#: units, defaults and bounds are declared by the law: ``spheroid.model.growth.growth_law(NAME)
#: .parameters``): key -> (type, unit, default, meaning)
GROWTH_KEYS: dict[str, tuple[type, str, str, str]] = {
    "law": (str, "", "paper", "the growth law: a shipped or registered name ('paper', "
            "'budday2015', 'garcia2017', 'araujo2004', 'yan2021', 'greenspan', or one "
            "registered by an installed package) or an import path 'package.module:NAME' "
            "of a spheroid.model.growth.GrowthLaw (imported only with --allow-import or "
            "SPHEROID_ALLOW_IMPORT; never from the current folder)"),
}


@dataclass(frozen=True)
class RunConfig:
    """The one record of one simulation (see the module docstring for the TOML form).

    Everything that determines a run: the model and its parameters, the growth law and
    its parameters, the load (or load protocol), the initial radius, the output times and
    the solver options. ``spheroid run``, sweep points, study points and each simulated
    curve of a fit are RunConfigs; :meth:`run` simulates one, :meth:`sample` runs it as
    the unit of work of sweeps, studies and fits (never raises), :meth:`with_values`
    sets values by path (:func:`run_path`), :meth:`from_toml` / :meth:`to_toml` read and
    write the TOML form.

    ``times`` are explicit sample times [day] (the run ends at ``t_end``); without them
    the saved times are every ``output_interval`` up to ``t_end``. ``profile_times`` and
    ``fields`` say which profiles :meth:`sample` keeps.
    """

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
    growth: Any = "paper"
    growth_parameters: Mapping[str, float] = field(default_factory=dict)
    times: tuple[float, ...] | None = None
    profile_times: tuple[float, ...] = ()
    fields: tuple[str, ...] = ()

    @classmethod
    def from_toml(cls, source: str | Path | dict[str, Any], *,
                  extra_sections: tuple[str, ...] = ()) -> RunConfig:
        """Read and validate a TOML file (or its parsed dict): :func:`load_config`."""
        return load_config(source, extra_sections=extra_sections)

    @property
    def growth_law(self):
        """The :class:`~spheroid.model.growth.GrowthLaw` of :attr:`growth`."""
        from ..model.growth import growth_law

        return growth_law(self.growth)

    @property
    def growth_name(self) -> str:
        """The name of the growth law (a law object gives its ``name``)."""
        return self.growth if isinstance(self.growth, str) else self.growth.name

    @property
    def sample_times(self) -> tuple[float, ...]:
        """The saved times [day]: ``times``, else every ``output_interval`` to ``t_end``."""
        if self.times is not None:
            return tuple(float(t) for t in self.times)
        from ..radial.simulate import _output_times

        return tuple(_output_times(self.t_end, self.output_interval, None).tolist())

    def replace(self, **changes: Any) -> RunConfig:
        """A copy with fields replaced (:func:`dataclasses.replace`)."""
        return dataclasses.replace(self, **changes)

    def with_values(self, values: Mapping[str, Any]) -> RunConfig:
        """A copy with the values at the given paths set (grammar: :func:`run_path`).

        Old bare names (``k``, ``c_H``, ``release_time``, ``R0``, ...) are accepted with a
        :class:`DeprecationWarning` naming the path.
        """
        return _with_values(self, values)

    def run(self, progress=None):
        """Simulate: the :class:`~spheroid.Solution` saved at :attr:`sample_times` (what
        ``spheroid run`` writes)."""
        from ..radial.simulate import simulate

        if self.times is None:
            when = {"output_interval": self.output_interval}
        else:
            when = {"output_interval": None, "t_eval": self.sample_times}
        return simulate(self.parameters, self.load, self.R0, self.t_end, model=self.model,
                        options=self.options, progress=progress, growth=self.growth,
                        growth_parameters=self.growth_parameters, **when)

    def sample(self, *, keep_solution: bool = False):
        """Run as one point of a sweep, study or fit: a
        :class:`~spheroid.radial.runner.PointResult` with R at :attr:`sample_times`; never
        raises (:func:`spheroid.radial.runner.run_point`)."""
        from ..radial.runner import run_point

        return run_point(self, keep_solution=keep_solution)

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
        if self.times is not None:
            d["time"]["times"] = [float(t) for t in self.times]
        if self.profile_times or self.fields:
            d["output"] = {"profile_times": [float(t) for t in self.profile_times],
                           "fields": list(self.fields)}
        d["solver"] = {k: v for k, v in self.options.to_dict().items() if v is not None}
        if self.geometry is not None:
            d["geometry"] = dict(self.geometry)
        if self.growth_name != "paper" or self.growth_parameters:
            d["growth"] = {"law": self.growth_name, **dict(self.growth_parameters)}
        d.update(self.extra)
        return d

    def to_toml(self) -> str:
        """The resolved configuration as TOML (read back by :meth:`from_toml` to an equal
        RunConfig)."""
        return to_toml(self.to_dict())


def default_config_path() -> Path:
    """The bundled default: Table 1 incompressible free growth, R0 = 75 µm, 30 days."""
    return Path(__file__).parents[1] / "configs" / "default.toml"


def example_config_paths() -> dict[str, Path]:
    """Bundled ``spheroid run`` configurations by name (the equilibrium-grid configs,
    which ``spheroid run`` does not accept, are in :func:`bundled_configs`)."""
    return dict(bundled_configs()["run"])


def bundled_configs() -> dict[str, dict[str, Path]]:
    """Bundled configurations by command: ``{"run": {name: path}, "equilibrium": {...},
    "fit": {...}}``. A top-level config with a ``[grid]`` or ``[equilibrium]`` table is
    an equilibrium config; ``configs/fit/`` holds the paper's fits."""
    folder = Path(__file__).parents[1] / "configs"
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
    switch (``removed_at``, ``applied_at`` or a ``[[protocol]]`` step) at or after
    ``t_end`` (it never happens), and loads far outside the range of the paper's fits
    (:func:`spheroid.model.units.load_scale_warnings`: usually a value typed in Pa).
    """
    from ..model.units import load_scale_warnings

    out = []
    if config.output_interval > config.t_end:
        out.append(f"[time] output_interval = {config.output_interval:g} day is longer than "
                   f"t_end = {config.t_end:g} day: only t = 0 and t_end are saved")
    if isinstance(config.load, Protocol):
        late = [t for t, _ in config.load.steps[1:] if t >= config.t_end]
        if late:
            out.append(f"a load switch at t = {', '.join(f'{t:g}' for t in late)} day "
                       f"(removed_at, applied_at or a [[protocol]] step) is at or after "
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
    times = None
    if "times" in ttable:
        times = _times_list(ttable["times"], "[time] times", t_end)
    otable = _table(raw, "output", required=False)
    _only(otable, _OUTPUT_KEYS, "[output]")
    profile_times = _times_list(otable.get("profile_times", []), "[output] profile_times",
                                t_end, empty=True)
    out_fields = otable.get("fields", [])
    if not isinstance(out_fields, list) or not all(isinstance(f, str) for f in out_fields):
        raise ConfigError(f"[output] fields must be a list of field names, got "
                          f"{out_fields!r}")
    if out_fields:
        from ..radial.solution import FIELD_INFO

        for f in out_fields:
            if f not in FIELD_INFO:
                raise ConfigError(_unknown_message("field in [output] fields", f,
                                                   list(FIELD_INFO)))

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
    _check_cost(t_end, output_interval, resolve_options(options, model))
    growth, growth_parameters = growth_from_table(_table(raw, "growth", required=False),
                                                  model)
    extra = {k: raw[k] for k in extra_sections if k in raw}
    return RunConfig(model=model, parameters=parameters, R0=R0, load=load, t_end=t_end,
                     output_interval=output_interval, options=options,
                     parameter_set=set_name, extra=extra, growth=growth,
                     growth_parameters=growth_parameters, geometry=geometry, times=times,
                     profile_times=profile_times, fields=tuple(out_fields))


def _times_list(value: Any, where: str, t_end: float, empty: bool = False
                ) -> tuple[float, ...]:
    """A list of times in [0, t_end], increasing."""
    if not isinstance(value, list) or (not value and not empty):
        raise ConfigError(f"{where} must be a list of times [day] in [0, t_end], got "
                          f"{value!r}")
    out = tuple(_number(v, where) for v in value)
    if any(t > t_end for t in out) or any(b <= a for a, b in zip(out, out[1:], strict=False)):
        raise ConfigError(f"{where} = {list(out)} must increase strictly within [0, t_end = "
                          f"{t_end:g}]")
    return out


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
    from ..model.growth import growth_law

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


def load_declaration(kind: str) -> tuple:
    """The :class:`~spheroid.model.loads.LoadParameter` declarations of load ``kind``: those
    a plug-in declares, or those of the built-in loads (:data:`BUILTIN_LOAD_PARAMETERS`).
    Unknown kinds are a :class:`ConfigError` listing the kinds."""
    if kind in BUILTIN_LOAD_PARAMETERS:
        return BUILTIN_LOAD_PARAMETERS[kind]
    from ..model.loads import load_plugin

    try:
        return load_plugin(kind).parameters
    except ParameterError as exc:
        raise ConfigError(str(exc)) from None


def read_load_table(table: Mapping[str, Any], where: str = "[load]",
                    what: str = "[load]") -> tuple[str | None, dict[str, Any], dict[str, Any]]:
    """The one reader of a load table: ``(kind, parameter values, switch times)``.

    Used by run configs (``[load]``, ``[[protocol]]`` steps), fit and infer curves
    (``load = {...}``) and, by paths ``load.KEY``, sweeps. The keys a load takes are those
    its declaration lists (:func:`load_declaration`), plus the switch times
    :data:`SWITCH_KEYS` (``applied_at``: the load starts then, free growth before;
    ``removed_at``: free growth after) and, in run configs, ``condition``. The old
    spellings ``start_time`` / ``release_time`` are read with a
    :class:`DeprecationWarning` naming the new one. Values are returned as given
    (numbers, or parameter names in fits); the caller checks them.
    """
    table = dict(table)
    for old, new in OLD_SWITCH_KEYS.items():
        if old in table:
            if new in table:
                raise ConfigError(f"{where} gives both {old!r} and its new spelling {new!r}")
            warnings.warn(f"{where} {old!r} is deprecated and will be refused in the next "
                          f"release; write {new!r}", DeprecationWarning, stacklevel=4)
            table[new] = table.pop(old)
    switches = {k: table.pop(k) for k in SWITCH_KEYS if k in table}
    if "condition" in table:
        return None, table, switches
    kind = table.get("kind")
    if kind is None:
        raise ConfigError(f"{where} 'kind' is required: one of 'free', 'pressure', 'gel'")
    if not isinstance(kind, str):
        raise ConfigError(f"{where} kind = {kind!r} is unknown; allowed: "
                          f"{', '.join(repr(k) for k in BUILTIN_LOAD_PARAMETERS)} or a plug-in")
    names = tuple(p.name for p in load_declaration(kind))
    _only(table, ("kind",) + names + SWITCH_KEYS, f"{where} (kind = {kind!r})")
    return kind, {k: v for k, v in table.items() if k != "kind"}, switches


def load_from_table(table: dict[str, Any], pset=None, where: str = "[load]") -> LoadLike:
    """Build a load (or an apply/remove protocol) from a ``[load]``-style table
    (:func:`read_load_table`)."""
    kind, values, switches = read_load_table(table, where)
    if kind is None:
        if pset is None:
            raise ConfigError(f"{where} 'condition' needs a top-level 'parameter_set'")
        _only(values, ("condition",), where)
        if not isinstance(values["condition"], str):
            raise ConfigError(f"{where} 'condition' must be a string (a condition of the "
                              f"parameter set: {', '.join(pset.loads)}), got "
                              f"{values['condition']!r}")
        try:
            base = pset.load(values["condition"])
        except ParameterError as exc:
            raise ConfigError(f"{where} {exc}") from None
    elif kind in BUILTIN_LOAD_PARAMETERS:
        base = _single_load(kind, values, where)
    else:
        base = _plugin_load(kind, values, where)
    return switched_load(base, switches, where)


def switched_load(base, switches: Mapping[str, Any], where: str = "[load]") -> LoadLike:
    """``base`` applied at ``applied_at`` and/or removed at ``removed_at`` [day] (free
    growth outside), as a :class:`Protocol`; ``base`` itself without switches."""
    start, release = switches.get("applied_at"), switches.get("removed_at")
    if release is None and start is None:
        return base
    t_start = 0.0 if start is None else _number(start, f"{where} applied_at", positive=True)
    steps: list[tuple[float, Any]] = []
    if t_start > 0:
        steps.append((0.0, Free()))
    steps.append((t_start, base))
    if release is not None:
        t_rel = _number(release, f"{where} removed_at", positive=True)
        if t_rel <= t_start:
            raise ConfigError(f"{where} removed_at = {t_rel} must be after applied_at = "
                              f"{t_start}")
        steps.append((t_rel, Free()))
    return Protocol(tuple(steps))


def _plugin_load(kind: str, values: dict[str, Any], where: str):
    """A plug-in load (:func:`spheroid.model.loads.load_plugin`: registered, entry point or
    ``module:NAME``) with its declared parameters as the table's keys."""
    from ..model.loads import load_plugin

    try:
        return load_plugin(kind)(**values)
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
        if set(rest) & (set(SWITCH_KEYS) | set(OLD_SWITCH_KEYS)):
            raise ConfigError(f"{where}: use further [[protocol]] steps instead of "
                              "removed_at/applied_at")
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


# ------------------------------------------------------------------ paths into a run
#: the tables a path can name, in the order of the TOML file
PATH_TABLES = ("parameters", "load", "growth", "initial", "time")
#: the switch keys of a load: applied at / removed at that time [day]
SWITCH_KEYS = ("applied_at", "removed_at")
#: old spellings of the switch keys (read for one release with a DeprecationWarning)
OLD_SWITCH_KEYS = {"start_time": "applied_at", "release_time": "removed_at"}


def run_path(name: str, law_names: tuple[str, ...] = (),
             load_names: tuple[str, ...] = ()) -> tuple[str, str, bool]:
    """``(table, key, old)`` of a path into a run configuration.

    A path is the TOML table and key of the value, joined by a dot: ``parameters.k``,
    ``parameters.L``, ``load.c_H``, ``load.P_ext``, ``load.removed_at``,
    ``load.NAME`` (a parameter a plug-in load declares), ``growth.g0`` (a parameter of
    the growth law), ``initial.R0``, ``time.t_end``. The same grammar names sweep axes,
    study axes and what a fit varies. ``old`` is True for a bare name of the previous
    spelling (``k``, ``c_H``, ``release_time``, ``R0``, ``t_end``, ``g0``), which
    :func:`deprecated_names` reports. ``law_names`` are the parameters of the run's
    growth law, ``load_names`` further load parameters (of plug-in loads). Raises
    :class:`ConfigError` naming the path and what is allowed.
    """
    if not isinstance(name, str) or not name:
        raise ConfigError(f"a path must be a string 'table.key', got {name!r}")
    load_keys = _LOAD_PATH_KEYS + tuple(k for k in load_names if k not in _LOAD_PATH_KEYS)
    allowed = {"parameters": _PARAM_KEYS, "load": load_keys + SWITCH_KEYS,
               "growth": tuple(law_names), "initial": ("R0",), "time": ("t_end",)}
    if "." in name:
        table, _, key = name.partition(".")
        if table not in allowed:
            raise ConfigError(_unknown_message(f"table of the path {name!r}", table,
                                               list(PATH_TABLES)))
        if key in OLD_SWITCH_KEYS and table == "load":
            return table, OLD_SWITCH_KEYS[key], True
        if key not in allowed[table]:
            raise ConfigError(_unknown_message(f"key of the path {name!r} in [{table}]", key,
                                               list(allowed[table])))
        return table, key, False
    if name in OLD_SWITCH_KEYS:
        return "load", OLD_SWITCH_KEYS[name], True
    for table, keys in allowed.items():
        if name in keys:
            return table, name, True
    raise ConfigError(f"cannot set {name!r}; a path is 'table.key' with table one of "
                      f"{', '.join(PATH_TABLES)}: parameters.({', '.join(_PARAM_KEYS)}), "
                      f"load.({', '.join(load_keys + SWITCH_KEYS)}), growth.("
                      f"{', '.join(law_names) or 'the growth law parameters'}), initial.R0, "
                      "time.t_end")


def path_of(name: str, law_names: tuple[str, ...] = (),
            load_names: tuple[str, ...] = ()) -> str:
    """The path (``table.key``) ``name`` stands for (a path, or an old bare name)."""
    table, key, _ = run_path(name, law_names, load_names)
    return f"{table}.{key}"


def deprecated_names(names, law_names: tuple[str, ...] = (),
                     load_names: tuple[str, ...] = (), where: str = "") -> None:
    """Warn (:class:`DeprecationWarning`) once for the old bare names among ``names``,
    naming the path to write instead."""
    old = [(n, path_of(n, law_names, load_names)) for n in names
           if run_path(n, law_names, load_names)[2]]
    if old:
        pairs = ", ".join(f"{n!r} -> {p!r}" for n, p in old)
        warnings.warn(f"{where + ': ' if where else ''}bare names are deprecated and will "
                      f"be refused in the next release; write the path 'table.key': {pairs}",
                      DeprecationWarning, stacklevel=3)


def _with_values(config: RunConfig, values: Mapping[str, Any], warn: bool = True
                 ) -> RunConfig:
    law_names = config.growth_law.parameter_names
    load_names = _plugin_parameter_names(config.load)
    if warn:
        deprecated_names(tuple(values), law_names, load_names)
    by: dict[str, dict[str, Any]] = {t: {} for t in PATH_TABLES}
    for name, value in values.items():
        table, key, _ = run_path(name, law_names, load_names)
        by[table][key] = value
    changes: dict[str, Any] = {}
    pars = {k: float(v) for k, v in by["parameters"].items()}
    if "D" in pars and "L" in pars:
        raise ConfigError("set either 'parameters.D' or 'parameters.L' (D = L^2), not both")
    if pars:
        changes["parameters"] = config.parameters.replace(**pars)
        if "K" in pars:
            changes["model"] = "compressible"
    if by["growth"]:
        law_pars = dict(config.growth_parameters)
        law_pars.update({k: float(v) for k, v in by["growth"].items()})
        changes["growth_parameters"] = law_pars
    if by["load"]:
        changes["load"] = set_load_values(config.load, by["load"])
    if by["initial"]:
        changes["R0"] = float(by["initial"]["R0"])
    if by["time"]:
        changes["t_end"] = float(by["time"]["t_end"])
    return dataclasses.replace(config, **changes) if changes else config


def _plugin_parameter_names(load: LoadLike) -> tuple[str, ...]:
    steps = load.steps if isinstance(load, Protocol) else ((0.0, load),)
    out: list[str] = []
    for _, ld in steps:
        plugin = getattr(ld, "plugin", None)
        if plugin is not None:
            out += [n for n in plugin.parameter_names if n not in out]
    return tuple(out)


#: parameters of the built-in loads a path can set (``load.KEY``)
_LOAD_PATH_KEYS = ("c_H", "R_ref", "P_ext")


def _set_single(load, ov: dict[str, float]):
    """A single load with the load parameters ``ov`` set (a free load takes the kind the
    keys belong to)."""
    from ..model.loads import PluginLoad

    gel = {k: ov[k] for k in ("c_H", "R_ref") if k in ov}
    plug = {k: v for k, v in ov.items() if k not in _LOAD_PATH_KEYS}
    if isinstance(load, PluginLoad):
        bad = sorted(set(ov) - set(load.plugin.parameter_names))
        if bad:
            raise ConfigError(f"load keys {bad} are not parameters of the load "
                              f"{load.kind!r} ({', '.join(load.plugin.parameter_names)})")
        return PluginLoad(load.plugin, {**load.values, **ov})
    if plug:
        raise ConfigError(f"load keys {sorted(plug)} need a plug-in load that declares "
                          f"them, but the configuration's load is {load!r}")
    if "P_ext" in ov and gel:
        raise ConfigError("a run cannot set both the pressure 'P_ext' and the gel keys "
                          f"{sorted(gel)}; set one kind of load")
    if gel:
        if isinstance(load, Gel):
            return dataclasses.replace(load, **gel)
        if isinstance(load, Free):
            return Gel(gel.get("c_H", 0.0), gel.get("R_ref"))
        raise ConfigError(f"load keys {sorted(gel)} need a gel (or free) load, but the "
                          f"configuration's load is {load!r}")
    if "P_ext" in ov:
        if isinstance(load, (Pressure, Free)):
            return Pressure(ov["P_ext"])
        raise ConfigError(f"load key 'P_ext' needs a pressure (or free) load, but the "
                          f"configuration's load is {load!r}")
    return load


def set_load_values(load: LoadLike, values: Mapping[str, Any]) -> LoadLike:
    """``load`` with load keys set: its parameters (``c_H``, ``R_ref``, ``P_ext``, a
    plug-in's declared ones) and the switch times ``removed_at`` / ``applied_at``.

    For a protocol the parameters change the steps whose load has them; ``removed_at``
    (and ``applied_at``) moves the second step of a two-step protocol; a single load
    becomes ``Protocol.release(load, removed_at)`` (or ``Protocol.apply``).
    """
    keys = {OLD_SWITCH_KEYS.get(k, k): float(v) for k, v in values.items()}
    if not keys:
        return load
    T_off = keys.pop("removed_at", None)
    T_on = keys.pop("applied_at", None)
    if T_off is not None and T_on is not None:
        raise ConfigError("set one switch time per run ('load.removed_at' or "
                          "'load.applied_at'); a protocol with more steps is [[protocol]]")
    T = T_off if T_off is not None else T_on
    if isinstance(load, Protocol):
        from ..model.loads import PluginLoad

        kinds = {"c_H": Gel, "R_ref": Gel, "P_ext": Pressure}
        steps, hit = [], set()
        for t, ld in load.steps:
            if isinstance(ld, PluginLoad):
                mine = {k: v for k, v in keys.items() if k in ld.plugin.parameter_names}
            else:
                mine = {k: v for k, v in keys.items() if isinstance(ld, kinds.get(k, ()))}
            hit |= set(mine)
            steps.append((t, _set_single(ld, mine) if mine else ld))
        missed = set(keys) - hit
        if missed:
            raise ConfigError(f"load key(s) {sorted(missed)} match no step of the "
                              f"configuration's protocol {load!r}")
        if T is not None:
            if len(steps) != 2:
                raise ConfigError("a switch time ('load.removed_at') needs a two-step "
                                  f"protocol (load, then release); the configuration has "
                                  f"{len(steps)} steps")
            steps[1] = (T, steps[1][1])
        return Protocol(tuple(steps))
    single = _set_single(load, keys)
    if T is None:
        return single
    return Protocol.release(single, T) if T_off is not None else Protocol.apply(single, T)


def PointSpec(parameters: Parameters, load: LoadLike, R0: float, times, model: str =
              "incompressible", options: SolverOptions | None = None,
              growth: str | GrowthLaw = "paper",
              growth_parameters: Mapping[str, float] | None = None,
              profile_times=(), fields=()):
    """The :class:`~spheroid.io.config.RunConfig` of a run sampled at ``times`` [day] (it
    ends at ``max(times)``), keeping the ``fields`` at ``profile_times``: the former
    point record, kept as a constructor with its argument order."""
    try:
        t_end = float(max(times))
    except (TypeError, ValueError):
        t_end = math.nan
    return RunConfig(model=model, parameters=parameters, R0=R0, load=load, t_end=t_end,
                     output_interval=t_end, options=SolverOptions() if options is None
                     else options, growth=growth,
                     growth_parameters=dict(growth_parameters or {}),
                     times=_as_tuple(times),
                     profile_times=tuple(profile_times), fields=tuple(fields))


def _as_tuple(times):
    try:
        return tuple(float(t) for t in times)
    except (TypeError, ValueError):
        return times
