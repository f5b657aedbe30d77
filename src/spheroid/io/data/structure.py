r"""Structure data: observations of any observable, with replicates, and their readers.

An :class:`Observations` is one condition's measurements of one observable
(:mod:`spheroid.model.observables`: ``radius``, ``inhibited_fraction``, ...) at times tᵢ, one
value per measured spheroid: **replicates are kept as replicates** (several values at the
same time), so a likelihood runs over individual spheroids, not over means. It can stand
where a fit expects a :class:`~spheroid.io.data.Curve` (``R`` holds the values, whatever the
observable). A :class:`StructureDataset` groups the observations of one experiment and
records every row that was dropped, with the reason.

Readers
-------
:func:`load_long_csv`
    Long format, one measurement per row, columns (header required, any order)
    ``time`` [day], ``observable`` (a registered observable name), ``value``, and
    optional ``error`` (standard deviation of the value, same unit), ``condition``,
    ``replicate`` and ``unit``.
:func:`load_browning`
    The format of Browning et al. (2021): ``CellLine, InitialCondition, Day, R`` (live
    imaging) or ``CellLine, InitialCondition, Day, R, ϕ, η`` (confocal sections; ASCII
    ``phi``, ``eta`` accepted), one row per spheroid. ``R`` becomes ``radius`` [µm],
    ``ϕ`` ``inhibited_fraction``, ``η`` ``necrotic_fraction``; the condition is the seeding
    density (``"2500"``).

Rows that cannot be used are dropped and counted with the reason, never silently
(:attr:`StructureDataset.dropped`, printed by ``spheroid fit``/``infer`` in summary.json):
a radius of 0 (no spheroid detected), a missing value, and rows before ``min_day`` (the
aggregate is still forming: in the 983b data the median radius jumps from 14 µm to
170 µm within the first day, which is aggregation, not growth; default 2 days for the
Browning format, 0 for the long format). Bad data are refused with a
:class:`~spheroid.core.errors.DataError` naming the file, line and column: a missing column,
a non-number, a fraction outside [0, 1], a negative radius, a necrotic radius larger
than the inhibited one of the same spheroid (R_n > R_i, i.e. η > ϕ), a unit that is not
the observable's, or several units for one observable.
"""

from __future__ import annotations

import csv
import difflib
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ...core.errors import DataError

__all__ = ["Observations", "StructureDataset", "load_long_csv", "load_browning",
           "load_structure_dataset", "list_structure_datasets", "structure_dataset_info",
           "LONG_COLUMNS", "UNIT_ALIASES"]

#: required and optional columns of the long format
LONG_COLUMNS = {"required": ("time", "observable", "value"),
                "optional": ("error", "condition", "replicate", "unit")}

#: spellings accepted for the declared units of the observables
UNIT_ALIASES = {"um": ("um", "µm", "μm", "micrometre", "micrometer", "micron", "microns"),
                "1": ("1", "", "-", "fraction", "dimensionless"),
                "1/day": ("1/day", "day-1", "1/d", "per day"),
                "mu": ("mu", "μ", "units of mu")}

#: spellings of a missing value (the row is dropped and counted)
_MISSING = ("", "nan", "na", "n/a", "missing")

#: Browning-format columns -> observable
_BROWNING_VALUES = {"R": "radius", "ϕ": "inhibited_fraction", "phi": "inhibited_fraction",
                    "φ": "inhibited_fraction", "η": "necrotic_fraction",
                    "eta": "necrotic_fraction"}


def _observable(name: str):
    from ...model.observables import get_observable

    return get_observable(name)


@dataclass(frozen=True, eq=False)
class Observations:
    """One condition's measurements of one observable, replicates kept.

    Attributes
    ----------
    name, condition : str
    observable : str
        A registered observable (:func:`spheroid.model.observables.get_observable`).
    t : ndarray
        Times [day] of the experiment, sorted, ≥ 0; repeated for replicates.
    values : ndarray
        The measured values (unit of the observable).
    error : ndarray or None
        Standard deviation of each value (same unit), if the data give one.
    replicate : ndarray of str or None
        Label of the spheroid of each value.
    unit : str
        The observable's unit.
    lines : ndarray of int or None
        Line of the source file of each value (for messages).
    """

    name: str
    condition: str
    observable: str
    t: np.ndarray
    values: np.ndarray
    error: np.ndarray | None = None
    replicate: np.ndarray | None = None
    unit: str = ""
    description: str = ""
    provenance: str = ""
    lines: np.ndarray | None = None

    def __post_init__(self) -> None:
        obs = _observable(self.observable)
        t = np.array(self.t, dtype=float)
        v = np.array(self.values, dtype=float)
        if t.ndim != 1 or t.shape != v.shape or t.size == 0:
            raise DataError(f"observations {self.name!r}: 't' and 'values' must be 1-d "
                            f"arrays of equal, non-zero length, got {t.shape} and {v.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))) or (t < 0).any():
            raise DataError(f"observations {self.name!r}: times must be finite and >= 0 "
                            "and values finite")
        lo, hi = obs.bounds
        if ((v < lo) | (v > hi)).any():
            k = int(np.flatnonzero((v < lo) | (v > hi))[0])
            raise DataError(f"observations {self.name!r}: {self.observable} = {v[k]} at "
                            f"t = {t[k]} is outside [{lo:g}, {hi:g}]")
        order = np.argsort(t, kind="stable")
        arrays = {"t": t, "values": v, "error": self.error, "replicate": self.replicate,
                  "lines": self.lines}
        for key, a in arrays.items():
            if a is None:
                continue
            a = np.asarray(a)[order] if key in ("replicate", "lines") else \
                np.asarray(a, dtype=float)[order]
            if a.shape != t.shape:
                raise DataError(f"observations {self.name!r}: {key!r} has shape {a.shape}, "
                                f"expected {t.shape}")
            a.setflags(write=False)
            object.__setattr__(self, key, a)
        if self.error is not None and not (np.all(np.isfinite(self.error))
                                           and (self.error >= 0).all()):
            raise DataError(f"observations {self.name!r}: errors must be finite and >= 0")
        if not self.unit:
            object.__setattr__(self, "unit", obs.unit)

    # --- what a fit target needs (the interface of a Curve) --------------------------
    @property
    def R(self) -> np.ndarray:
        """The values (named ``R`` so that observations stand where a curve is used)."""
        return self.values

    @property
    def R_lower(self) -> np.ndarray | None:
        return None if self.error is None else self.values - self.error

    @property
    def R_upper(self) -> np.ndarray | None:
        return None if self.error is None else self.values + self.error

    @property
    def has_error_bars(self) -> bool:
        return self.error is not None

    @property
    def n(self) -> int:
        """Number of measured values (replicates counted one by one)."""
        return int(self.t.size)

    @property
    def t0(self) -> float:
        return float(self.t[0])

    @property
    def t_unique(self) -> np.ndarray:
        """The distinct measurement times (a model is evaluated once per time)."""
        return np.unique(self.t)

    @property
    def inverse(self) -> np.ndarray:
        """Index into :attr:`t_unique` of each value."""
        return np.searchsorted(self.t_unique, self.t)

    @property
    def R0(self) -> float:
        """Median radius at the first time (``radius`` only): the default initial radius."""
        if self.observable != "radius":
            raise DataError(f"observations {self.name!r} measure {self.observable!r}, not "
                            "the radius: give the initial radius R0 (a number or the name "
                            "of a fitted parameter)")
        return float(np.median(self.values[self.t == self.t[0]]))

    def from_index(self, start: int) -> Observations:
        """Without the first ``start`` values (in time order)."""
        if not isinstance(start, int) or not 0 <= start < self.n:
            raise DataError(f"observations {self.name!r}: start index must be an integer "
                            f"in [0, {self.n - 1}], got {start!r}")
        return self.select(np.arange(self.n) >= start,
                           f" First {start} value(s) dropped.")

    def select(self, mask, note: str = "") -> Observations:
        """The values where ``mask`` is true."""
        mask = np.asarray(mask, dtype=bool)
        if not mask.any():
            raise DataError(f"observations {self.name!r}: no values left")

        def cut(a):
            return None if a is None else a[mask]
        return Observations(self.name, self.condition, self.observable, self.t[mask],
                            self.values[mask], cut(self.error), cut(self.replicate),
                            self.unit, self.description, self.provenance + note,
                            cut(self.lines))

    def between(self, t_min: float | None = None, t_max: float | None = None
                ) -> Observations:
        """The values with t_min ≤ t ≤ t_max [day]."""
        m = np.ones(self.n, dtype=bool)
        if t_min is not None:
            m &= self.t >= t_min
        if t_max is not None:
            m &= self.t <= t_max
        return self.select(m, f" Restricted to days [{t_min}, {t_max}].")

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "condition": self.condition,
                "observable": self.observable, "unit": self.unit, "t": self.t.tolist(),
                "values": self.values.tolist(),
                "error": None if self.error is None else self.error.tolist()}


@dataclass(frozen=True, eq=False)
class StructureDataset:
    """The observations of one experiment, and the rows dropped on reading.

    ``dropped`` is a list of ``{"reason", "count", "lines"}`` (lines of the source file,
    the first 20 shown).
    """

    name: str
    observations: tuple[Observations, ...]
    dropped: tuple[dict[str, Any], ...] = ()
    description: str = ""
    provenance: str = ""
    citation: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "observations", tuple(self.observations))
        object.__setattr__(self, "dropped", tuple(self.dropped))
        keys = [(o.condition, o.observable) for o in self.observations]
        if len(set(keys)) != len(keys):
            raise DataError(f"dataset {self.name!r}: a (condition, observable) pair appears "
                            "twice")

    @property
    def conditions(self) -> list[str]:
        return list(dict.fromkeys(o.condition for o in self.observations))

    @property
    def observables(self) -> list[str]:
        return list(dict.fromkeys(o.observable for o in self.observations))

    @property
    def n(self) -> int:
        return sum(o.n for o in self.observations)

    def get(self, condition: str, observable: str = "radius") -> Observations:
        for o in self.observations:
            if o.condition == str(condition) and o.observable == observable:
                return o
        have = [f"{o.condition}/{o.observable}" for o in self.observations]
        raise DataError(f"dataset {self.name!r} has no {observable!r} observations of "
                        f"condition {condition!r}; available: {', '.join(have)}")

    def __getitem__(self, condition: str) -> Observations:
        return self.get(condition, "radius")

    def __iter__(self) -> Iterator[Observations]:
        return iter(self.observations)

    def __len__(self) -> int:
        return len(self.observations)

    def dropped_report(self) -> list[dict[str, Any]]:
        """The dropped rows, JSON-ready."""
        return [dict(d) for d in self.dropped]


# ------------------------------------------------------------------ reading helpers
def _read_rows(path: Path) -> tuple[list[str], list[tuple[int, list[str]]]]:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise DataError(f"data file {str(path)!r} does not exist") from None
    except UnicodeDecodeError as exc:
        raise DataError(f"{path}: not UTF-8 text ({exc})") from None
    except OSError as exc:
        raise DataError(f"cannot read data file {str(path)!r}: {exc}") from None
    header: list[str] | None = None
    rows: list[tuple[int, list[str]]] = []
    for lineno, fields_ in enumerate(csv.reader(text.splitlines()), start=1):
        if not fields_ or not "".join(fields_).strip() or fields_[0].lstrip().startswith("#"):
            continue
        fields_ = [f.strip() for f in fields_]
        if header is None:
            header = fields_
            continue
        if len(fields_) != len(header):
            raise DataError(f"{path}, line {lineno}: {len(fields_)} fields but the header "
                            f"has {len(header)} ({', '.join(header)})")
        rows.append((lineno, fields_))
    if header is None:
        raise DataError(f"{path}: empty file (expected a header line)")
    return header, rows


def _number(text: str, path: Path, lineno: int, column: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise DataError(f"{path}, line {lineno}, column {column!r}: not a number: "
                        f"{text!r}") from None
    if not math.isfinite(v):
        raise DataError(f"{path}, line {lineno}, column {column!r}: must be finite, got "
                        f"{text!r}")
    return v


def _unit_key(text: str) -> str | None:
    t = text.strip().lower()
    for key, aliases in UNIT_ALIASES.items():
        if t in (a.lower() for a in aliases):
            return key
    return None


class _Drops:
    def __init__(self) -> None:
        self.by_reason: dict[str, list[int]] = {}

    def add(self, reason: str, lineno: int) -> None:
        self.by_reason.setdefault(reason, []).append(lineno)

    def report(self) -> tuple[dict[str, Any], ...]:
        return tuple({"reason": r, "count": len(v), "lines": v[:20]}
                     for r, v in self.by_reason.items())


def _check_value(path, lineno, column, observable, value):
    obs = _observable(observable)
    lo, hi = obs.bounds
    if not lo <= value <= hi:
        what = "a fraction" if (lo, hi) == (0.0, 1.0) else observable
        raise DataError(f"{path}, line {lineno}, column {column!r}: {observable} = {value:g} "
                        f"is outside [{lo:g}, {hi:g}] ({what} must lie in it)")


def _region(got: dict[str, tuple[int, float, str]], kind: str, R: float | None):
    """(line, size, column, observable, is_fraction) of the inhibited or necrotic region of
    one spheroid; a fraction is turned into a radius when the spheroid's R is known."""
    for obs in (f"{kind}_radius", f"{kind}_fraction"):
        if obs in got:
            line, v, col = got[obs]
            frac = obs.endswith("fraction")
            if frac and R is not None:
                return line, v * R, col, obs, False
            return line, v, col, obs, frac
    return None


def _check_structure_order(path, rows: dict[tuple, dict[str, tuple[int, float, str]]],
                           radius: dict[tuple, float]) -> None:
    """R_n ≤ R_i for each spheroid measured for both (fractions or radii)."""
    for key, got in rows.items():
        i = _region(got, "inhibited", radius.get(key))
        n = _region(got, "necrotic", radius.get(key))
        if i is None or n is None or i[4] != n[4]:
            continue
        if n[1] > i[1] * (1 + 1e-12):
            raise DataError(f"{path}, line {n[0]}, column {n[2]!r}: the necrotic core "
                            f"({n[3]} = {got[n[3]][1]:g}) is larger than the inhibited "
                            f"region ({i[3]} = {got[i[3]][1]:g}, line {i[0]}, column "
                            f"{i[2]!r}) of the same spheroid: R_n > R_i is impossible "
                            "(dead cells lie inside the inhibited region)")


# ------------------------------------------------------------------ long format
def load_long_csv(path: str | Path, *, name: str | None = None, condition: str | None = None,
                  min_day: float = 0.0, description: str = "",
                  provenance: str | None = None) -> StructureDataset:
    """Read long-format observations (see the module docstring).

    Parameters
    ----------
    path : str or Path
    name : str, optional
        Dataset name (default: the file stem).
    condition : str, optional
        Condition of rows without a ``condition`` column (default: the file stem).
    min_day : float
        Rows before this day are dropped (reason reported).

    Raises
    ------
    DataError
        Naming file, line and column (see the module docstring).
    """
    path = Path(path)
    header, rows = _read_rows(path)
    cols = {h.lower(): j for j, h in enumerate(header)}
    for c in LONG_COLUMNS["required"]:
        if c not in cols:
            raise DataError(f"{path}, line 1: missing column {c!r}; the long format needs "
                            f"columns {', '.join(LONG_COLUMNS['required'])} (optional: "
                            f"{', '.join(LONG_COLUMNS['optional'])}); found "
                            f"{', '.join(header)}")
    known = set(LONG_COLUMNS["required"]) | set(LONG_COLUMNS["optional"])
    extra = [h for h in header if h.lower() not in known]
    if extra:
        raise DataError(f"{path}, line 1: unknown column(s) {', '.join(map(repr, extra))}; "
                        f"allowed: {', '.join(sorted(known))}")
    from ...model.observables import observables

    registered = observables()
    drops = _Drops()
    data: dict[tuple[str, str], dict[str, list]] = {}
    units: dict[str, tuple[str, int]] = {}
    per_spheroid: dict[tuple, dict[str, tuple[int, float, str]]] = {}
    radius_of: dict[tuple, float] = {}
    default_cond = condition or path.stem
    for lineno, f in rows:
        def get(col, f=f):
            return f[cols[col]] if col in cols else ""
        obs = get("observable")
        if obs not in registered:
            close = difflib.get_close_matches(obs, registered, n=2)
            hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
            raise DataError(f"{path}, line {lineno}, column 'observable': unknown "
                            f"observable {obs!r}{hint} Allowed: {', '.join(registered)}")
        t = _number(get("time"), path, lineno, "time")
        if t < 0:
            raise DataError(f"{path}, line {lineno}, column 'time': must be >= 0 [day], "
                            f"got {t:g}")
        if "unit" in cols:
            u = get("unit")
            key = _unit_key(u)
            want = _observable(obs).unit
            if key is None or key != want:
                raise DataError(f"{path}, line {lineno}, column 'unit': {u!r} is not the "
                                f"unit of {obs} ({want!r}; accepted spellings: "
                                f"{', '.join(UNIT_ALIASES.get(want, (want,)))})")
            if obs in units and units[obs][0] != u:
                raise DataError(f"{path}, line {lineno}, column 'unit': mixed units for "
                                f"{obs}: {u!r} here, {units[obs][0]!r} on line "
                                f"{units[obs][1]}; use one unit per observable")
            units.setdefault(obs, (u, lineno))
        if get("value").lower() in _MISSING:
            drops.add(f"{obs}: value missing", lineno)
            continue
        v = _number(get("value"), path, lineno, "value")
        if t < min_day:
            drops.add(f"before day {min_day:g} (aggregate still forming)", lineno)
            continue
        if obs == "radius" and v == 0.0:
            drops.add("radius = 0 (no spheroid detected)", lineno)
            continue
        _check_value(path, lineno, "value", obs, v)
        err = math.nan
        if "error" in cols and get("error") != "":
            err = _number(get("error"), path, lineno, "error")
            if err < 0:
                raise DataError(f"{path}, line {lineno}, column 'error': must be >= 0, got "
                                f"{err:g}")
        cond = get("condition") or default_cond
        rep = get("replicate")
        d = data.setdefault((cond, obs), {"t": [], "v": [], "e": [], "r": [], "l": []})
        d["t"].append(t)
        d["v"].append(v)
        d["e"].append(err)
        d["r"].append(rep)
        d["l"].append(lineno)
        if rep:
            key = (cond, t, rep)
            per_spheroid.setdefault(key, {})[obs] = (lineno, v, "value")
            if obs == "radius":
                radius_of[key] = v
    _check_structure_order(path, per_spheroid, radius_of)
    if not data:
        raise DataError(f"{path}: no usable rows ({sum(len(v) for v in drops.by_reason.values())}"
                        " dropped)")
    out = []
    prov = provenance if provenance is not None else f"file {path}"
    for (cond, obs), d in data.items():
        e = np.asarray(d["e"], dtype=float)
        if np.isnan(e).any() and not np.isnan(e).all():
            k = int(np.flatnonzero(np.isnan(e))[0])
            raise DataError(f"{path}, line {d['l'][k]}, column 'error': empty, but other "
                            f"{obs} rows of condition {cond!r} give an error; give all or "
                            "none")
        out.append(Observations(f"{name or path.stem}/{cond}/{obs}", cond, obs, d["t"],
                                d["v"], None if np.isnan(e).all() else e,
                                np.asarray(d["r"], dtype=str), provenance=prov,
                                description=description, lines=np.asarray(d["l"])))
    return StructureDataset(name or path.stem, tuple(out), drops.report(),
                            description=description, provenance=prov)


# ------------------------------------------------------------------ Browning format
def load_browning(path: str | Path, *, name: str | None = None, min_day: float = 2.0,
                  cell_line: str | None = None, description: str = "",
                  provenance: str | None = None, citation: str = "") -> StructureDataset:
    """Read a file in the format of Browning et al. (2021) (see the module docstring).

    Parameters
    ----------
    path : str or Path
    name : str, optional
        Dataset name (default: the file stem).
    min_day : float
        Rows before this day are dropped as forming aggregates (default 2; reported).
    cell_line : str, optional
        Keep only this ``CellLine`` (default: the file must hold one cell line).

    Raises
    ------
    DataError
        Naming file, line and column: a missing column, a non-number, a fraction outside
        [0, 1], η > ϕ (R_n > R_i), a negative radius, several cell lines in one file.
    """
    path = Path(path)
    header, rows = _read_rows(path)
    cols = {h: j for j, h in enumerate(header)}
    for c in ("CellLine", "InitialCondition", "Day", "R"):
        if c not in cols:
            raise DataError(f"{path}, line 1: missing column {c!r}; the Browning format "
                            "has columns CellLine, InitialCondition, Day, R and, for "
                            f"confocal data, ϕ and η; found {', '.join(header)}")
    value_cols = [h for h in header if h in _BROWNING_VALUES]
    extra = [h for h in header if h not in value_cols and
             h not in ("CellLine", "InitialCondition", "Day")]
    if extra:
        raise DataError(f"{path}, line 1: unknown column(s) {', '.join(map(repr, extra))}; "
                        "allowed: CellLine, InitialCondition, Day, R, ϕ (or phi), "
                        "η (or eta)")
    fracs = [h for h in value_cols if h != "R"]
    kinds = {_BROWNING_VALUES[h] for h in fracs}
    if len(kinds) != len(fracs):
        raise DataError(f"{path}, line 1: the same quantity is given twice ({fracs})")
    drops = _Drops()
    lines_seen: dict[str, int] = {}
    data: dict[tuple[str, str], dict[str, list]] = {}
    counter: dict[tuple[str, float], int] = {}
    for lineno, f in rows:
        line_name = f[cols["CellLine"]]
        if cell_line is not None:
            if line_name != cell_line:
                drops.add(f"cell line {line_name!r} (not {cell_line!r})", lineno)
                continue
        else:
            lines_seen.setdefault(line_name, lineno)
            if len(lines_seen) > 1:
                first, at = next(iter(lines_seen.items()))
                raise DataError(f"{path}, line {lineno}, column 'CellLine': cell line "
                                f"{line_name!r}, but line {at} has {first!r}; one file, one "
                                "cell line (or pass cell_line=...)")
        cond_text = f[cols["InitialCondition"]]
        try:
            cond_num = float(cond_text)
        except ValueError:
            cond_num = math.nan
        cond = (str(int(cond_num)) if math.isfinite(cond_num) and cond_num == int(cond_num)
                else cond_text)
        if not cond:
            raise DataError(f"{path}, line {lineno}, column 'InitialCondition': empty")
        day = _number(f[cols["Day"]], path, lineno, "Day")
        if day < 0:
            raise DataError(f"{path}, line {lineno}, column 'Day': must be >= 0, got {day:g}")
        k = counter.get((cond, day), 0) + 1
        counter[(cond, day)] = k
        rep = f"{cond}/d{day:g}/{k}"
        R_text = f[cols["R"]]
        if R_text.lower() in _MISSING:
            drops.add("R missing (not measured)", lineno)
            continue
        R = _number(R_text, path, lineno, "R")
        if R < 0:
            raise DataError(f"{path}, line {lineno}, column 'R': a radius must be >= 0 "
                            f"[um], got {R:g}")
        if day < min_day:
            drops.add(f"day < {min_day:g} (aggregate still forming)", lineno)
            continue
        if R == 0.0:
            drops.add("R = 0 (no spheroid detected)", lineno)
            continue
        vals = {"radius": (R, "R")}
        for h in fracs:
            text = f[cols[h]]
            if text == "":
                raise DataError(f"{path}, line {lineno}, column {h!r}: empty; a confocal "
                                "row needs all of R, ϕ, η (0 means no region visible)")
            v = _number(text, path, lineno, h)
            _check_value(path, lineno, h, _BROWNING_VALUES[h], v)
            vals[_BROWNING_VALUES[h]] = (v, h)
        if "inhibited_fraction" in vals and "necrotic_fraction" in vals:
            (phi, hp), (eta, he) = vals["inhibited_fraction"], vals["necrotic_fraction"]
            if eta > phi * (1 + 1e-12):
                raise DataError(f"{path}, line {lineno}, column {he!r}: η = {eta:g} exceeds "
                                f"ϕ = {phi:g} (column {hp!r}): the necrotic core would be "
                                "larger than the inhibited region (R_n > R_i), which is "
                                "impossible")
        for obs, (v, _) in vals.items():
            d = data.setdefault((cond, obs), {"t": [], "v": [], "r": [], "l": []})
            d["t"].append(day)
            d["v"].append(v)
            d["r"].append(rep)
            d["l"].append(lineno)
    if not data:
        raise DataError(f"{path}: no usable rows")
    ds_name = name or path.stem
    prov = provenance if provenance is not None else f"file {path} (Browning format)"
    out = [Observations(f"{ds_name}/{cond}/{obs}", cond, obs, d["t"], d["v"],
                        replicate=np.asarray(d["r"], dtype=str), provenance=prov,
                        description=description, lines=np.asarray(d["l"]))
           for (cond, obs), d in sorted(data.items(), key=lambda kv: (_num_key(kv[0][0]),
                                                                      kv[0][1]))]
    return StructureDataset(ds_name, tuple(out), drops.report(), description=description,
                            provenance=prov, citation=citation)


def _num_key(text: str):
    try:
        return (0, float(text), "")
    except ValueError:
        return (1, 0.0, text)


# ------------------------------------------------------------------ bundled datasets
_BROWNING = ("Browning, Sharp, Murphy, Gunasingh, Lawson, Burrage, Haass & Simpson (2021), "
             "Quantitative analysis of tumour spheroid structure, eLife 10:e73020, "
             "doi:10.7554/eLife.73020")
_BROWNING_SRC = ("https://github.com/ap-browning/Spheroids @ "
                 "e4432b31aa02e41c167276634e2ce2f89632289e, Data/IncucyteData.csv and "
                 "Data/AllConfocalData.csv (rows of cell line 983b, unchanged); CC BY 4.0")

_STRUCTURE: dict[str, dict[str, str]] = {
    "browning2021-983b-incucyte": {
        "file": "browning2021_983b_incucyte.csv", "citation": _BROWNING,
        "description": "melanoma 983b, free growth from 1250/2500/5000/10000 seeded cells: "
                       "outer radius of every spheroid, live imaging (Incucyte), days 0.25-24",
    },
    "browning2021-983b-confocal": {
        "file": "browning2021_983b_confocal.csv", "citation": _BROWNING,
        "description": "melanoma 983b, confocal sections of fixed spheroids (2500/5000/10000 "
                       "seeded cells, days 3-21): radius, inhibited fraction phi = R_i/R and "
                       "necrotic fraction eta = R_n/R of every spheroid",
    },
}


def list_structure_datasets() -> list[str]:
    """Names of the bundled structure datasets."""
    return list(_STRUCTURE)


def structure_dataset_info(name: str) -> dict[str, Any]:
    e = _structure_entry(name)
    return {"name": name, "citation": e["citation"], "description": e["description"],
            "file": e["file"], "source": _BROWNING_SRC, "licence": "CC BY 4.0"}


def _structure_entry(name: str) -> dict[str, str]:
    if name not in _STRUCTURE:
        close = difflib.get_close_matches(str(name), list(_STRUCTURE), n=2)
        hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
        raise DataError(f"unknown structure dataset {name!r}{hint} Available: "
                        f"{', '.join(_STRUCTURE)}")
    return _STRUCTURE[name]


def load_structure_dataset(name: str, *, min_day: float = 2.0) -> StructureDataset:
    """A bundled structure dataset (:func:`list_structure_datasets`), read with
    :func:`load_browning` (rows before ``min_day`` dropped and reported).

    Examples
    --------
    >>> ds = load_structure_dataset("browning2021-983b-confocal")
    >>> ds.conditions, ds.observables
    (['2500', '5000', '10000'], ['inhibited_fraction', 'necrotic_fraction', 'radius'])
    """
    e = _structure_entry(name)
    folder = resources.files("spheroid.io.data") / "datasets"
    with resources.as_file(folder / e["file"]) as path:
        return load_browning(path, name=name, min_day=min_day, description=e["description"],
                             provenance=f"{e['citation']}; {_BROWNING_SRC}",
                             citation=e["citation"])
