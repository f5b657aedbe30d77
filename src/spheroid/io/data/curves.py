"""Growth curves (time, radius, error bars) and the CSV reader for users' own data.

A :class:`Curve` is one measured radius series R_i at times t_i (days, µm), optionally with
lower/upper error bars; a :class:`Dataset` is a named group of curves (one figure of a
paper, or a user's files). All lengths are **radii**: a file of diameters is halved on
reading (``kind="diameter"``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...core.errors import DataError
from .columns import Column, Quantity, accepted_text, resolve_columns

__all__ = ["Curve", "Dataset", "load_csv", "KINDS", "ERROR_ORDERS", "CURVE_COLUMNS"]

KINDS = ("radius", "diameter")
ERROR_ORDERS = ("lower-upper", "upper-lower")


@dataclass(frozen=True, eq=False)
class Curve:
    """One measured growth curve.

    Attributes
    ----------
    name : str
        Identifier, e.g. ``"helmlinger1997-fig1a/gel-0.7%"``.
    condition : str
        Experimental condition, e.g. ``"free"``, ``"gel-0.7%"``, ``"500Pa"``.
    t : ndarray
        Times t_i [day], strictly increasing, ≥ 0 (day of the experiment).
    R : ndarray
        Radii R_i [µm], > 0.
    R_lower, R_upper : ndarray or None
        Lower and upper ends of the error bars [µm] (``None`` when not given).
    description : str
        What the curve shows.
    provenance : str
        Where the numbers come from (paper, figure, file, conversions).
    """

    name: str
    condition: str
    t: np.ndarray
    R: np.ndarray
    R_lower: np.ndarray | None = None
    R_upper: np.ndarray | None = None
    description: str = ""
    provenance: str = ""

    def __post_init__(self) -> None:
        for attr in ("t", "R", "R_lower", "R_upper"):
            v = getattr(self, attr)
            if v is not None:
                a = np.array(v, dtype=float)
                a.setflags(write=False)
                object.__setattr__(self, attr, a)
        if self.t.shape != self.R.shape or self.t.ndim != 1 or self.t.size == 0:
            raise DataError(f"curve {self.name!r}: 't' and 'R' must be 1-d arrays of equal, "
                            f"non-zero length, got {self.t.shape} and {self.R.shape}")
        for attr in ("R_lower", "R_upper"):
            v = getattr(self, attr)
            if v is not None and v.shape != self.R.shape:
                raise DataError(f"curve {self.name!r}: {attr!r} has shape {v.shape}, "
                                f"expected {self.R.shape}")
        if not (np.all(np.isfinite(self.t)) and np.all(np.isfinite(self.R))):
            raise DataError(f"curve {self.name!r}: times and radii must be finite")
        if (self.t < 0).any() or (self.R <= 0).any():
            raise DataError(f"curve {self.name!r}: times must be >= 0 and radii > 0")
        if self.t.size > 1 and not np.all(np.diff(self.t) > 0):
            raise DataError(f"curve {self.name!r}: times must increase strictly")

    @property
    def n(self) -> int:
        """Number of data points."""
        return int(self.t.size)

    @property
    def t0(self) -> float:
        """Time of the first data point [day]."""
        return float(self.t[0])

    @property
    def R0(self) -> float:
        """Radius at the first data point [µm]."""
        return float(self.R[0])

    @property
    def has_error_bars(self) -> bool:
        return self.R_lower is not None and self.R_upper is not None

    def from_index(self, start: int) -> Curve:
        """The curve without its first ``start`` points (e.g. the paper's ``f07(3:end)``)."""
        if not isinstance(start, int) or not 0 <= start < self.n:
            raise DataError(f"curve {self.name!r}: start index must be an integer in "
                            f"[0, {self.n - 1}], got {start!r}")
        if start == 0:
            return self
        cut = slice(start, None)
        return Curve(
            name=self.name, condition=self.condition, t=self.t[cut], R=self.R[cut],
            R_lower=None if self.R_lower is None else self.R_lower[cut],
            R_upper=None if self.R_upper is None else self.R_upper[cut],
            description=self.description,
            provenance=self.provenance + f" First {start} point(s) dropped.")

    def to_dict(self) -> dict:
        return {"name": self.name, "condition": self.condition, "t": self.t.tolist(),
                "R": self.R.tolist(),
                "R_lower": None if self.R_lower is None else self.R_lower.tolist(),
                "R_upper": None if self.R_upper is None else self.R_upper.tolist()}


@dataclass(frozen=True, eq=False)
class Dataset:
    """A named group of curves (e.g. one figure of a paper).

    Index by condition: ``ds["gel-0.7%"]``; iterate over the curves.
    """

    name: str
    curves: tuple[Curve, ...]
    description: str = ""
    provenance: str = ""
    citation: str = ""
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "curves", tuple(self.curves))
        conds = [c.condition for c in self.curves]
        if len(set(conds)) != len(conds):
            raise DataError(f"dataset {self.name!r}: duplicate conditions in {conds}")

    @property
    def conditions(self) -> list[str]:
        return [c.condition for c in self.curves]

    @property
    def n(self) -> int:
        """Total number of data points."""
        return sum(c.n for c in self.curves)

    def __getitem__(self, condition: str) -> Curve:
        for c in self.curves:
            if c.condition == condition:
                return c
        raise DataError(f"dataset {self.name!r} has no condition {condition!r}; "
                        f"available: {', '.join(self.conditions)}")

    def __iter__(self) -> Iterator[Curve]:
        return iter(self.curves)

    def __len__(self) -> int:
        return len(self.curves)


def _parse_float(text: str, path: Path, lineno: int, column: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise DataError(f"{path}, line {lineno}: column {column!r} is not a number: "
                        f"{text.strip()!r}") from None
    if not math.isfinite(value):
        raise DataError(f"{path}, line {lineno}: column {column!r} must be finite, "
                        f"got {text.strip()!r}")
    return value


#: the columns of a growth-curve CSV (:func:`load_csv`), by name or alias
CURVE_COLUMNS = (
    Quantity("t", ("time", "day", "days"), "time", "time"),
    Quantity("radius", ("r", "rad"), "length", "radius"),
    Quantity("diameter", ("d", "diam"), "length", "diameter, halved to a radius"),
    Quantity("value", (), "length", "radius or diameter, as 'kind' says"),
    Quantity("err", ("error", "sd", "std", "sem", "se", "errbar", "err_bar"), "length",
             "symmetric half-width of the error bar"),
    Quantity("lower", ("low", "lo", "min", "r_lower", "lower_bar"), "length",
             "lower end of the error bar"),
    Quantity("upper", ("high", "hi", "max", "r_upper", "upper_bar"), "length",
             "upper end of the error bar"),
    Quantity("errbar_a", (), "length", "first error-bar end, in the order error_order"),
    Quantity("errbar_b", (), "length", "second error-bar end, in the order error_order"),
)
_BARS = ({"err"}, {"lower", "upper"}, {"errbar_a", "errbar_b"})


def _read_text(path: Path) -> str:
    """The file as text; a binary or undecodable file is refused naming the line."""
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise DataError(f"data file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise DataError(f"data file {str(path)!r} is a folder, not a CSV file") from None
    except OSError as exc:
        raise DataError(f"cannot read data file {str(path)!r}: {exc}") from None
    nul = data.find(b"\x00")
    if nul >= 0:
        line = data.count(b"\n", 0, nul) + 1
        raise DataError(f"{path}, line {line}: not a text file "
                        f"(a NUL byte at byte {nul}); give a CSV text file")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise DataError(f"{path}, line {line}: not UTF-8 text (byte 0x{data[exc.start]:02x} "
                        f"at byte {exc.start} of the file); save the file as UTF-8 CSV") \
            from None


def _layout(cols: list[Column], kind: str | None, where: str) -> tuple[str, str]:
    """``(kind, bars)`` of resolved columns: what the value column holds and which
    error-bar columns there are ("", "err", "lower", "errbar_a")."""
    names = [c.name for c in cols]
    if "t" not in names:
        raise DataError(f"{where}: no time column (t, time or day, e.g. 't_day')")
    values = [c for c in cols if c.name in ("radius", "diameter", "value")]
    if len(values) != 1:
        got = ", ".join(repr(c.header) for c in values) or "none"
        raise DataError(f"{where}: give exactly one of radius, diameter or value (got "
                        f"{got})")
    v = values[0].name
    said = None if v == "value" else v
    if said is not None and kind is not None and kind != said:
        raise DataError(f"{where}: the header says {values[0].header!r} ({said}) but "
                        f"kind = {kind!r}; drop 'kind' or correct the header")
    bars = set(names) - {"t", "radius", "diameter", "value"}
    if bars and bars not in _BARS:
        raise DataError(f"{where}: error-bar columns {sorted(bars)} do not fit together; "
                        "give either err (a symmetric half-width), or lower and upper (the "
                        "ends of the bar), or errbar_a and errbar_b (ends in error_order)")
    bar = "" if not bars else ("err" if "err" in bars else
                               "lower" if "lower" in bars else "errbar_a")
    return said or kind or "radius", bar


def load_csv(path: str | Path, *, kind: str | None = None,
             error_order: str = "lower-upper", condition: str | None = None,
             name: str | None = None, description: str = "", provenance: str | None = None,
             columns: Sequence[str] | None = None) -> Curve:
    """Read a user's growth curve from a CSV file, by column name.

    Format: comma-separated UTF-8 text; lines starting with ``#`` and blank lines are
    ignored; the first other line is the **header**, naming the columns (any order,
    case-insensitive; :data:`CURVE_COLUMNS` lists the names and aliases):

    * time: ``t``, ``time`` or ``day`` [day];
    * one of ``radius`` (``r``), ``diameter`` (``d``) or ``value`` (a radius, or a
      diameter with ``kind="diameter"``) [µm];
    * optional error bars: ``err`` (``sd``, ``sem``, ...: a symmetric half-width), or
      ``lower`` and ``upper`` (the ends), or ``errbar_a`` and ``errbar_b`` (the ends in
      the order ``error_order``).

    A unit may follow the name: ``radius_um``, ``diameter (mm)``, ``t [h]``, ``time/h``;
    lengths in µm (``um``, ``micron``), ``mm`` or ``cm``, times in days (``day``, ``d``)
    or hours (``h``); without a unit µm and day are assumed. Values in other units are
    converted, and diameters (with their bars) halved, each with a
    :class:`~spheroid.SpheroidWarning` saying so. An unknown header is refused with the
    closest accepted name and all of them. A file without a header line is read only
    when ``columns`` names its columns.

    Parameters
    ----------
    path : str or Path
        The CSV file.
    kind : {"radius", "diameter"}, optional
        What a ``value`` column holds (default radius); when the header says radius or
        diameter, ``kind`` must agree with it.
    error_order : {"lower-upper", "upper-lower"}
        Order of ``errbar_a`` / ``errbar_b``.
    condition, name : str, optional
        Condition label (default: the file stem) and curve name (default: the path).
    description, provenance : str, optional
        Free text stored with the curve.
    columns : sequence of str, optional
        The column names of a file without a header line (the same names as a header,
        e.g. ``["t_day", "diameter_um", "sd_um"]``); they replace a header line the file
        has, with a warning.

    Raises
    ------
    DataError
        With the file and line number: an unknown, missing or conflicting header, no
        header and no ``columns``, a binary or non-UTF-8 file, missing or extra columns,
        non-numeric, non-finite or negative values, unsorted or duplicate times, error
        bars not enclosing the value.
    """
    path = Path(path)
    if kind is not None and kind not in KINDS:
        raise DataError(f"'kind' must be one of {', '.join(KINDS)}, got {kind!r}")
    if error_order not in ERROR_ORDERS:
        raise DataError(f"'error_order' must be one of {', '.join(ERROR_ORDERS)}, "
                        f"got {error_order!r}")
    text = _read_text(path)
    lines = [(n, raw.strip()) for n, raw in enumerate(text.splitlines(), start=1)]
    lines = [(n, ln) for n, ln in lines if ln and not ln.startswith("#")]
    if not lines:
        raise DataError(f"{path}: no data lines (expected a header such as 't_day,"
                        "radius_um' and rows of numbers)")
    head_no, head = lines[0]
    cells = [f.strip() for f in head.split(",")]
    try:
        float(cells[0])
        has_header = False
    except ValueError:
        has_header = True
    if has_header and len(cells) == 1 and (";" in head or "\t" in head):
        raise DataError(f"{path}, line {head_no}: the columns are separated by "
                        f"{'semicolons' if ';' in head else 'tabs'}; use commas")
    notes: list[str] = []
    if columns is not None:
        if isinstance(columns, str) or not all(isinstance(c, str) for c in columns):
            raise DataError(f"'columns' must be a list of column names, got {columns!r}")
        cols = resolve_columns(list(columns), CURVE_COLUMNS, where=f"{path}: columns")
        where = f"{path}: columns = {list(columns)}"
        if has_header:
            import warnings

            from ...core.errors import SpheroidWarning

            warnings.warn(f"{path}, line {head_no}: the header {head!r} is replaced by "
                          f"columns = {list(columns)}", SpheroidWarning, stacklevel=2)
            lines = lines[1:]
    elif has_header:
        cols = resolve_columns(cells, CURVE_COLUMNS, where=f"{path}, line {head_no}")
        where = f"{path}, line {head_no}"
        lines = lines[1:]
    else:
        raise DataError(f"{path}, line {head_no}: no header line naming the columns; add "
                        "one (e.g. 't_day,radius_um,err_um') or give columns = [...] in "
                        "the configuration (columns= in load_csv); accepted names: "
                        f"{accepted_text(CURVE_COLUMNS)}")
    kind, bar = _layout(cols, kind, where)
    ncol = len(cols)
    by_name = {c.name: j for j, c in enumerate(cols)}
    rows: list[tuple[int, list[float]]] = []
    for lineno, line in lines:
        fields_ = [f.strip() for f in line.split(",")]
        if len(fields_) != ncol:
            raise DataError(f"{path}, line {lineno}: has {len(fields_)} columns but the "
                            f"header names {ncol} ({', '.join(c.header for c in cols)}): "
                            f"{line!r}")
        values = [_parse_float(f, path, lineno, c.header) for f, c in zip(fields_, cols,
                                                                           strict=True)]
        for v, c in zip(values, cols, strict=True):
            if v < 0:
                raise DataError(f"{path}, line {lineno}: column {c.header!r} must be >= 0, "
                                f"got {v}")
        rows.append((lineno, values))
    if not rows:
        raise DataError(f"{path}: no data lines after the header (expected rows 't, "
                        f"{kind}[, errors]')")
    arr = np.array([v for _, v in rows])
    iv = next(j for j, c in enumerate(cols) if c.name in ("radius", "diameter", "value"))
    half = 0.5 if kind == "diameter" else 1.0
    it = by_name["t"]
    t = arr[:, it] * cols[it].factor
    value = arr[:, iv] * cols[iv].factor * half
    for k, (lineno, vals) in enumerate(rows):
        if value[k] <= 0:
            raise DataError(f"{path}, line {lineno}: the {kind} must be > 0, got {vals[iv]}")
        if k and t[k] <= t[k - 1]:
            what = "duplicate" if t[k] == t[k - 1] else "unsorted"
            raise DataError(f"{path}, line {lineno}: {what} time {vals[it]} (previous data "
                            f"line {rows[k - 1][0]} has t = {rows[k - 1][1][it]}); times "
                            "must increase strictly")

    def col(nm: str) -> np.ndarray:
        j = by_name[nm]
        return arr[:, j] * cols[j].factor * half

    lower = upper = None
    if bar == "err":
        err = col("err")
        lower, upper = value - err, value + err
    elif bar:
        a, b = (col("lower"), col("upper")) if bar == "lower" else \
            (col("errbar_a"), col("errbar_b"))
        lower, upper = (a, b) if bar == "lower" or error_order == "lower-upper" else (b, a)
        tol = 1e-9 * np.maximum(1.0, value)
        for (lineno, _), lo, v, up, eps in zip(rows, lower, value, upper, tol, strict=True):
            if lo > v + eps or up < v - eps:
                order = f" (error_order={error_order!r}; check the column order)" \
                    if bar == "errbar_a" else ""
                raise DataError(f"{path}, line {lineno}: error bar [{lo:g}, {up:g}] does "
                                f"not enclose the value {v:g}{order}")
    said_diameter = cols[iv].name == "diameter"
    for c in cols:
        if c.factor != 1.0:
            notes.append(f"column {c.header!r} in {c.unit}: converted to "
                         f"{'day' if c.name == 't' else 'um'} (x {c.factor:g})")
    if said_diameter:
        notes.append(f"column {cols[iv].header!r} holds diameters: halved to radii")
    if notes:
        import warnings

        from ...core.errors import SpheroidWarning

        warnings.warn(f"{path}: " + "; ".join(notes), SpheroidWarning, stacklevel=2)
    conv = (" Diameters halved to radii." if kind == "diameter" else "") + \
        "".join(f" {n[0].upper()}{n[1:]}." for n in notes if "converted" in n)
    return Curve(name=name or str(path), condition=condition or path.stem, t=t, R=value,
                 R_lower=lower, R_upper=upper, description=description,
                 provenance=(provenance if provenance is not None else f"file {path}") + conv)
