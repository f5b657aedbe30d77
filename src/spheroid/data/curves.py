"""Growth curves (time, radius, error bars) and the CSV reader for users' own data.

A :class:`Curve` is one measured radius series R_i at times t_i (days, µm), optionally with
lower/upper error bars; a :class:`Dataset` is a named group of curves (one figure of a
paper, or a user's files). All lengths are **radii**: a file of diameters is halved on
reading (``kind="diameter"``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import DataError

__all__ = ["Curve", "Dataset", "load_csv", "KINDS", "ERROR_ORDERS"]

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


def load_csv(path: str | Path, *, kind: str = "radius", error_order: str = "lower-upper",
             condition: str | None = None, name: str | None = None,
             description: str = "", provenance: str | None = None) -> Curve:
    """Read a user's growth curve from a CSV file.

    Format: comma-separated, lines starting with ``#`` and blank lines ignored, an optional
    header line (first non-comment line whose first field is not a number). Columns, in
    order:

    * ``t`` — time [day], ≥ 0, strictly increasing;
    * ``value`` — radius (``kind="radius"``) or diameter (``kind="diameter"``) [µm], > 0;
    * optional: one column ``err`` (symmetric half-width of the error bar) or two columns
      with the ends of the error bar, in the order given by ``error_order``.

    Diameters and their error bars are halved, so the returned curve always holds radii.

    Parameters
    ----------
    path : str or Path
        The CSV file.
    kind : {"radius", "diameter"}
        What the value column holds.
    error_order : {"lower-upper", "upper-lower"}
        Order of two error-bar columns.
    condition, name : str, optional
        Condition label (default: the file stem) and curve name (default: the path).
    description, provenance : str, optional
        Free text stored with the curve.

    Raises
    ------
    DataError
        With the file and line number: missing or extra columns, non-numeric, non-finite
        or negative values, unsorted or duplicate times, error bars not enclosing the value.
    """
    path = Path(path)
    if kind not in KINDS:
        raise DataError(f"'kind' must be one of {', '.join(KINDS)}, got {kind!r}")
    if error_order not in ERROR_ORDERS:
        raise DataError(f"'error_order' must be one of {', '.join(ERROR_ORDERS)}, "
                        f"got {error_order!r}")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DataError(f"data file {str(path)!r} does not exist") from None
    except OSError as exc:
        raise DataError(f"cannot read data file {str(path)!r}: {exc}") from None
    rows: list[tuple[int, list[float]]] = []
    ncol: int | None = None
    first = True
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        fields_ = [f.strip() for f in line.split(",")]
        if first:
            first = False
            try:
                float(fields_[0])
            except ValueError:
                continue  # header line
        if len(fields_) not in (2, 3, 4):
            raise DataError(f"{path}, line {lineno}: expected 2 columns (t, {kind}), 3 "
                            f"(t, {kind}, err) or 4 (t, {kind}, two error-bar ends); "
                            f"got {len(fields_)}: {line!r}")
        if ncol is None:
            ncol = len(fields_)
        elif len(fields_) != ncol:
            raise DataError(f"{path}, line {lineno}: has {len(fields_)} columns but the "
                            f"file started with {ncol}: {line!r}")
        names = ["t", kind, "err", "err"] if len(fields_) == 3 else \
            ["t", kind] + (error_order.split("-") if len(fields_) == 4 else [])
        values = [_parse_float(f, path, lineno, n) for f, n in zip(fields_, names,
                                                                   strict=False)]
        for v, n in zip(values, names, strict=False):
            if v < 0:
                raise DataError(f"{path}, line {lineno}: column {n!r} must be >= 0, got {v}")
        if values[1] <= 0:
            raise DataError(f"{path}, line {lineno}: the {kind} must be > 0, got {values[1]}")
        if rows and values[0] <= rows[-1][1][0]:
            what = "duplicate" if values[0] == rows[-1][1][0] else "unsorted"
            raise DataError(f"{path}, line {lineno}: {what} time {values[0]} (previous data "
                            f"line {rows[-1][0]} has t = {rows[-1][1][0]}); times must "
                            "increase strictly")
        rows.append((lineno, values))
    if not rows:
        raise DataError(f"{path}: no data lines (expected rows 't, {kind}[, errors]')")
    arr = np.array([v for _, v in rows])
    scale = 0.5 if kind == "diameter" else 1.0
    t, value = arr[:, 0], arr[:, 1] * scale
    lower = upper = None
    if arr.shape[1] == 3:
        err = arr[:, 2] * scale
        lower, upper = value - err, value + err
    elif arr.shape[1] == 4:
        a, b = arr[:, 2] * scale, arr[:, 3] * scale
        lower, upper = (a, b) if error_order == "lower-upper" else (b, a)
        tol = 1e-9 * np.maximum(1.0, value)
        for (lineno, _), lo, v, up, eps in zip(rows, lower, value, upper, tol, strict=True):
            if lo > v + eps or up < v - eps:
                raise DataError(f"{path}, line {lineno}: error bar [{lo}, {up}] does not "
                                f"enclose the value {v} (error_order={error_order!r}; "
                                "check the column order)")
    conv = " Diameters halved to radii." if kind == "diameter" else ""
    return Curve(name=name or str(path), condition=condition or path.stem, t=t, R=value,
                 R_lower=lower, R_upper=upper, description=description,
                 provenance=(provenance if provenance is not None else f"file {path}") + conv)
