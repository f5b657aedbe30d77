"""The configuration reference, generated from the readers' own declarations.

:func:`reference_tables` walks the key declarations of every TOML reader (module-level
constants such as ``spheroid.io.config._TOP_KEYS`` and their ``_KEY_DOCS`` entries, the
fields of :class:`~spheroid.model.parameters.Parameters` and
:class:`~spheroid.radial.solvers.options.SolverOptions`, the signatures of the search and
shooting functions) and :func:`reference_markdown` renders them. A table added to a
reader is picked up from its declaration ``_<NAME>_KEYS`` (or ``_<NAME>``) and its
``_KEY_DOCS[name]`` entry; a key without a meaning is shown as *undocumented*, which the
test suite refuses.
"""

from __future__ import annotations

import inspect
import re
from dataclasses import MISSING, dataclass, fields
from types import ModuleType
from typing import Any

from ..core.schema import REQUIRED, Key

__all__ = ["Table", "reference_tables", "reference_markdown"]

UNDOCUMENTED = "*undocumented*"


@dataclass(frozen=True)
class Table:
    """One TOML table of one reader: its heading, an introduction and its keys."""

    reader: str          # "run", "fit", "equilibrium", "sweep", "scheduler"
    name: str            # TOML path, "" for the top level, e.g. "stage.curves"
    intro: str
    keys: dict[str, Key]
    heading: str = ""    # how the table is written in TOML, e.g. "[[stage.curves]]"

    @property
    def title(self) -> str:
        return self.heading or (f"[{self.name}]" if self.name else "top level")


# ------------------------------------------------------------------ helpers
def _declared(module: ModuleType, name: str) -> tuple[str, ...] | None:
    """The keys a module declares for table ``name`` (``_NAME_KEYS`` or ``_NAME``)."""
    stem = name.upper().replace(".", "_")
    for attr in (f"_{stem}_KEYS", f"{stem}_KEYS", f"_{stem}"):
        value = getattr(module, attr, None)
        if isinstance(value, (tuple, list, dict, set, frozenset)):
            return value
    return None


def _doc(module: ModuleType, table: str, key: str) -> Key:
    docs = getattr(module, "_KEY_DOCS", {}).get(table, {})
    if key in docs:
        return docs[key]
    return Key("", UNDOCUMENTED)


def _keys(module: ModuleType, table: str, names) -> dict[str, Key]:
    """Keys of a declaration: names documented in ``_KEY_DOCS``, or a dict whose values
    are :class:`Key` or ``(type, unit, default, meaning)`` tuples."""
    out = {}
    for k in names:
        value = names[k] if isinstance(names, dict) else None
        if isinstance(value, Key):
            out[k] = value
        elif isinstance(value, tuple) and len(value) == 4:
            typ, unit, default, meaning = value
            typ = {str: "string", float: "float", int: "int", bool: "bool"}.get(typ, str(typ))
            out[k] = Key(typ, meaning, unit, default)
        else:
            out[k] = _doc(module, table, k)
    return out


def _growth_law_tables(reader: str) -> list[Table]:
    """One table per registered growth law: its own parameters (``[growth]`` keys)."""
    from ..model.growth import growth_law, growth_laws

    tables = []
    for name in growth_laws():
        law = growth_law(name)
        keys = {}
        for p in law.parameters:
            lo, hi = p.bounds
            unit = p.unit.replace("um", "µm").replace("mu", "μ")
            keys[p.name] = Key("float", p.meaning, unit, p.default,
                               f"[{lo:g}, {hi:g}]" + (", log scale" if p.scale == "log"
                                                      else ""))
        models = ", ".join(getattr(law, "models", ()) or ())
        intro = f"Parameters of `law = \"{name}\"`"
        if getattr(law, "citation", ""):
            intro += f" ({law.citation})"
        if models:
            intro += f"; models: {models}"
        intro += "." if keys else "; it has no parameters of its own."
        tables.append(Table(reader, f"growth.{name}", intro, keys,
                            heading=f'[growth] law = "{name}"'))
    return tables


def _numpydoc_parameters(doc: str) -> dict[str, str]:
    """``name -> first paragraph`` of the Parameters section of a numpydoc docstring."""
    out: dict[str, str] = {}
    m = re.search(r"Parameters\n\s*-+\n(.*?)(\n\s*\n\s*[A-Z][a-z]+\n\s*-+\n|\Z)", doc, re.S)
    if not m:
        return out
    current = None
    for line in m.group(1).splitlines():
        head = re.match(r"^(\w+(?:, \w+)*) :", line)
        if head:
            current = head.group(1).split(", ")
            for c in current:
                out[c] = ""
        elif current and line.strip():
            for c in current:
                out[c] = (out[c] + " " + line.strip()).strip()
    return out


def _solver_keys(defaults: dict[str, Any] | None = None) -> dict[str, Key]:
    from ..radial.solvers.options import SolverOptions

    meanings = _numpydoc_parameters(inspect.getdoc(SolverOptions) or "")
    out = {}
    for f in fields(SolverOptions):
        default = f.default if f.default is not MISSING else REQUIRED
        if defaults and f.name in defaults:
            default = defaults[f.name]
        typ = f.type if isinstance(f.type, str) else f.type.__name__
        typ = typ.replace("str", "string").replace("None", "none")
        out[f.name] = Key(typ,
                          meanings.get(f.name, UNDOCUMENTED), default=default)
    return out


def _parameter_keys(names) -> dict[str, Key]:
    from ..model.parameters import PARAMETER_FIELDS

    out = {}
    for name in names:
        if name == "L":
            out[name] = Key("float", "nutrient diffusion length L = √D, instead of D",
                            unit="µm", allowed="> 0")
            continue
        meta = PARAMETER_FIELDS.get(name)
        if meta is None:
            out[name] = Key("", UNDOCUMENTED)
            continue
        low = meta["low"]
        allowed = (">= " if meta["low_inclusive"] else "> ") + f"{low:g}"
        default = {"beta": 0.0, "K": "none (incompressible)"}.get(name, REQUIRED)
        out[name] = Key("float", meta["meaning"], unit=meta["units"].replace("um", "µm")
                        .replace("mu", "μ"), default=default, allowed=allowed)
    return out


def _signature_defaults(func, keys: dict[str, Key]) -> dict[str, Key]:
    sig = inspect.signature(func)
    out = {}
    for name, key in keys.items():
        p = sig.parameters.get(name)
        if key.default is None and p is not None and p.default is not inspect.Parameter.empty:
            key = Key(key.type, key.meaning, key.unit, p.default, key.allowed)
        out[name] = key
    return out


# ------------------------------------------------------------------ the readers
_RUN_KNOWN = ("parameters", "initial", "load", "protocol", "time", "solver")


def _run_tables() -> list[Table]:
    from ..io import config as m

    top = _keys(m, "", m._TOP_KEYS)
    tables = [Table("run", "", "A `spheroid run` configuration (also the base of "
                    "`spheroid equilibrium` and `spheroid sweep` configurations).", top),
              Table("run", "parameters", "Tumour parameters (`spheroid.Parameters`). With "
                    "`parameter_set`, any subset; the set supplies the rest.",
                    _parameter_keys(m._PARAM_KEYS)),
              Table("run", "initial", "", _keys(m, "initial", m._INITIAL_KEYS))]
    load_names: list[str] = []
    for kind_keys in m._LOAD_KEYS.values():
        load_names += [k for k in kind_keys if k not in load_names]
    load_names += [k for k in m._CONDITION_KEYS if k not in load_names]
    load = _keys(m, "load", load_names)
    kinds = {k: [kind for kind, ks in m._LOAD_KEYS.items() if k in ks] for k in load_names}
    for k in m._CONDITION_KEYS:
        kinds[k] = kinds[k] + ["condition"]
    load = {k: Key(v.type, v.meaning + f" — with kind: {', '.join(kinds[k]) or '—'}"
                   if k not in ("kind", "condition") else v.meaning,
                   v.unit, v.default, v.allowed) for k, v in load.items()}
    tables.append(Table("run", "load", "One load for the whole run, or applied at "
                        "`applied_at` and/or removed at `removed_at`. Give `kind` and its "
                        "keys, or `condition` (a load of the `parameter_set`).", load))
    step_names = ["t"] + [k for k in load_names if k not in ("removed_at", "applied_at")]
    step = _keys(m, "protocol", ["t", "kind"])
    step.update({k: v for k, v in load.items() if k not in step and k in step_names})
    tables.append(Table("run", "protocol", "Each step starts a load at time `t` (use "
                        "instead of `[load]`); a step's keys are those of `[load]` except "
                        "`removed_at`/`applied_at`.", step, heading="[[protocol]]"))
    tables.append(Table("run", "time", "", _keys(m, "time", m._TIME_KEYS)))
    tables.append(Table("run", "solver", "`spheroid.SolverOptions` fields. `spheroid run` "
                        "switches `diagnostics` on (energy budget in `solution.nc`).",
                        _solver_keys({"diagnostics": True})))
    for name in m._TOP_KEYS:   # tables added to the reader later, found by declaration
        if name in _RUN_KNOWN:
            continue
        declared = _declared(m, name)
        if declared is not None:
            intro = ""
            if name == "growth":
                intro = ("The growth law (`spheroid.model.growth`): `law` and any of the law's own "
                         "parameters (the tables that follow); omitted ones take the law's "
                         "defaults.")
            tables.append(Table("run", name, intro, _keys(m, name, declared)))
            if name == "growth":
                tables += _growth_law_tables("run")
    return tables


_FIT_KNOWN = ("solver", "fixed", "stage", "paper")


def _fit_tables() -> list[Table]:
    from ..calibration import config as m
    from ..calibration import search
    from ..calibration.problem import LoadSpec

    tables = [Table("fit", "", "A `spheroid fit` configuration: stages of free parameters "
                    "fitted to curves (bundled datasets or your CSV).", _keys(m, "", m._TOP)),
              Table("fit", "solver", "`spheroid.SolverOptions` fields of every simulation "
                    "of the fit; `backend` defaults to the compiled path for the "
                    "incompressible model.", _solver_keys(dict(m.DEFAULT_SOLVER))),
              Table("fit", "stage", "", _keys(m, "stage", m._STAGE), heading="[[stage]]"),
              Table("fit", "stage.parameters.NAME", "In `[stage.parameters]`, "
                    "`NAME = number` fixes NAME in this stage; `NAME = { low = ..., high = "
                    "... }` frees it. NAME is a tumour parameter (eta, k, gamma_c, D, L, "
                    "beta, K) or a name used by a curve's load.",
                    _keys(m, "stage.parameters.NAME", m._FREE))]
    names: list[str] = list(m._SEARCH)
    for opts in m._SEARCH.values():
        names += [k for k in opts if k not in names]
    skeys = _keys(m, "stage.search", names)
    funcs = {"grid": search.grid_search, "de": search.de_search,
             "multistart": search.multistart_search}
    out = {}
    for k, v in skeys.items():
        if v.default is None and k not in m._SEARCH and k != "method":
            defaults = []
            for meth, f in funcs.items():
                p = inspect.signature(f).parameters.get(k)
                if p is not None and k in m._SEARCH[meth] and p.default is not None:
                    defaults.append(f"{p.default!r} ({meth})")
            if defaults:
                v = Key(v.type, v.meaning, v.unit, ", ".join(defaults), v.allowed)
        out[k] = v
    if "de" in funcs:   # the de defaults a config starts from
        for k, val in m.DEFAULT_SEARCH_OPTIONS.items():
            if k in out and k != "method":
                v = out[k]
                out[k] = Key(v.type, v.meaning, v.unit, f"{val!r} (de)" if k in ("maxiter",
                             "popsize") else v.default, v.allowed)
    tables.append(Table("fit", "stage.search", "Options may be written flat (for `method`) "
                        "or in per-method sub-tables `grid = {...}`, `de = {...}`, "
                        "`multistart = {...}`.", out))
    tables.append(Table("fit", "stage.curves", "One data curve: a bundled `dataset` + "
                        "`condition`, or your `file`.", _keys(m, "stage.curves", m._CURVE),
                        heading="[[stage.curves]]"))
    from ..io.config import SWITCH_KEYS

    load_keys = ["kind"]
    for ks in (*LoadSpec._KEYS.values(), *LoadSpec._OPTIONAL.values(), SWITCH_KEYS):
        load_keys += [k for k in ks if k not in load_keys]
    tables.append(Table("fit", "stage.curves.load", "`load = { kind = ..., ... }` of a "
                        "curve; values are numbers or names of parameters of the stage "
                        "(fitted) or of `[fixed]`.", _keys(m, "stage.curves.load", load_keys),
                        heading="load = { ... }"))
    for name in m._TOP:
        if name in _FIT_KNOWN:
            continue
        declared = _declared(m, name)
        if declared is not None and name not in ("name", "description", "model",
                                                 "objective", "parameter_set",
                                                 "release_origin", "near_optimal"):
            tables.append(Table("fit", name, "", _keys(m, name, declared)))
    return tables


def _equilibrium_tables() -> list[Table]:
    from ..radial.equilibrium import equilibrium_radius
    from . import equilibrium as m

    eq_keys = _signature_defaults(equilibrium_radius, _keys(m, "equilibrium", m._EQ_KEYS))
    eq_keys = {k: Key(v.type or m._EQ_KEYS[k].__name__, v.meaning, v.unit, v.default,
                      v.allowed) for k, v in eq_keys.items()}
    return [Table("equilibrium", "equilibrium", "A `spheroid equilibrium` configuration is a "
                  "`spheroid run` configuration (its `[time]` table is ignored; the model must "
                  "be incompressible with beta = 0 and the load a constant gel or pressure; "
                  "`[initial]` R0 is the gel's stress-free radius) plus these two optional "
                  "tables. Shooting options of `spheroid.equilibrium_radius`:", eq_keys),
            Table("equilibrium", "grid", "A phase diagram instead of one case: one `k` axis "
                  "and exactly one load axis.", _keys(m, "grid", m._GRID_KEYS))]


def _sweep_tables() -> list[Table]:
    from ..sweeps import design as m

    return [Table("sweep", "sweep", "A `spheroid sweep` configuration is a `spheroid run` "
                  "configuration plus a `[sweep]` table.", _keys(m, "sweep", m._SWEEP_KEYS)),
            Table("sweep", "sweep.parameters.NAME", "A grid axis is a list of values or "
                  "`{min, max, num, scale}`; a list design takes equal-length lists; lhs and "
                  "sobol take bounds `{min, max, scale}`.",
                  _keys(m, "sweep.parameters.NAME", m._AXIS_KEYS))]


def _scheduler_tables() -> list[Table]:
    from ..sweeps import cluster as m

    return [Table("scheduler", "scheduler", "Where `spheroid sweep`, `fit` and `infer` run "
                  "with `--scheduler KIND` (or whenever the table has a `kind`): the "
                  "optional `[scheduler]` table of their configuration. The command starts "
                  "the cluster, scales it to `jobs` jobs and tears it down.",
                  _keys(m, "scheduler", m._SCHEDULER_KEYS))]


def reference_tables() -> list[Table]:
    """Every table of every TOML reader with its documented keys."""
    return (_run_tables() + _fit_tables() + _equilibrium_tables() + _sweep_tables()
            + _scheduler_tables())


# ------------------------------------------------------------------ Markdown
_READERS = {
    "run": ("Run configuration (`spheroid run`)", "spheroid.io.config"),
    "fit": ("Fit configuration (`spheroid fit`)", "spheroid.calibration.config"),
    "equilibrium": ("Equilibrium configuration (`spheroid equilibrium`)",
                    "spheroid.cli.equilibrium"),
    "sweep": ("Sweep configuration (`spheroid sweep`)", "spheroid.sweeps.design"),
    "scheduler": ("Cluster (`[scheduler]` of sweep, fit and infer configurations)",
                  "spheroid.sweeps.cluster"),
}


def _cell(value: Any) -> str:
    if value is REQUIRED:
        return "**required**"
    if value is None or value == "":
        return ""
    if isinstance(value, str):
        if " " in value or value.startswith("["):
            return value.replace("|", "\\|")      # prose ("required for a gel")
        return f'`"{value}"`'                      # a TOML string value
    if isinstance(value, bool):
        return "`true`" if value else "`false`"
    return f"`{value!r}`"


def _text(value: str) -> str:
    """Plain cell text: reST roles and literals become Markdown code, pipes escaped."""
    value = re.sub(r":\w+:`~?([^`]+)`", r"`\1`", value or "")
    value = value.replace("``", "`")
    return value.replace("|", "\\|")


def reference_markdown() -> str:
    """The configuration reference as one Markdown page."""
    lines = ["# Configuration reference", "",
             "Every key that the TOML readers accept, with its type, unit, default and "
             "allowed values. This page is generated when the documentation is built, from "
             "the declarations the readers themselves use (`_KEY_DOCS` and the key "
             "constants in each reader, the fields of `Parameters` and `SolverOptions`, the "
             "defaults in the functions' signatures), so it cannot drift from the code. "
             "Units: length µm, time day, stresses in units of the tumour shear modulus μ.",
             ""]
    for reader, (title, module) in _READERS.items():
        lines += [f"## {title}", "", f"Read by `{module}`.", ""]
        for t in (t for t in reference_tables() if t.reader == reader):
            lines += [f"### `{t.title}` {{: #{reader}-{t.name.replace('.', '-') or 'top'} }}",
                      ""]
            if t.intro:
                lines += [t.intro, ""]
            lines += ["| key | type | unit | default | allowed | meaning |",
                      "|---|---|---|---|---|---|"]
            for name, k in t.keys.items():
                lines.append(f"| `{name}` | {_text(k.type)} | {_text(k.unit)} | "
                             f"{_cell(k.default)} | {_text(k.allowed)} | {_text(k.meaning)} |")
            lines.append("")
    return "\n".join(lines) + "\n"
