"""Column headers read by name: aliases and units in the name.

A header cell is a *name* and optionally a *unit*: ``radius``, ``radius_um``,
``Radius (µm)``, ``diameter [mm]``, ``t_day``, ``time/h``. :func:`resolve_columns` maps
each cell of a header line to one of the ``accepted`` quantities (:class:`Quantity`,
matched by its name or an alias, case-insensitive, with spaces and hyphens read as
``_``) and to the factor that converts its unit to the package's units (µm, day). A
cell that matches nothing, or a unit that does not fit the quantity, is refused naming
the cell, the closest accepted name and every accepted one. Readers of other table
layouts use the same function with their own quantities.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from ...core.errors import DataError

__all__ = ["Quantity", "Column", "resolve_columns", "parse_header_cell", "UNITS"]

#: units by dimension: name -> factor to the package unit (µm for lengths, day for times)
UNITS: dict[str, dict[str, float]] = {
    "length": {"um": 1.0, "µm": 1.0, "μm": 1.0, "micron": 1.0, "microns": 1.0,
               "micrometer": 1.0, "micrometre": 1.0, "micrometers": 1.0,
               "micrometres": 1.0, "mm": 1000.0, "cm": 10000.0},
    "time": {"day": 1.0, "days": 1.0, "d": 1.0, "h": 1.0 / 24.0, "hr": 1.0 / 24.0,
             "hrs": 1.0 / 24.0, "hour": 1.0 / 24.0, "hours": 1.0 / 24.0},
    "none": {},
}
#: the package unit of each dimension
BASE_UNIT = {"length": "um", "time": "day", "none": ""}


@dataclass(frozen=True)
class Quantity:
    """A column a reader accepts: its name, other names for it, its dimension."""

    name: str
    aliases: tuple[str, ...] = ()
    dimension: str = "none"
    meaning: str = ""

    def names(self) -> tuple[str, ...]:
        return (self.name,) + tuple(self.aliases)


@dataclass(frozen=True)
class Column:
    """One resolved header cell."""

    header: str          # as written in the file
    name: str            # the accepted quantity's name
    unit: str            # the unit written ("" when none: the package unit is assumed)
    factor: float        # multiply the values by this to get µm / day


def _norm(text: str) -> str:
    return re.sub(r"[\s\-]+", "_", text.strip().lower()).strip("_")


def parse_header_cell(cell: str) -> tuple[str, str]:
    """``(name, unit)`` of a header cell: ``"Radius (µm)"`` -> ``("radius", "µm")``,
    ``"t_day"`` -> ``("t", "day")``; the unit is ``""`` when none is written in brackets
    (a trailing ``_unit`` is split off by :func:`resolve_columns`, which knows the
    names)."""
    text = cell.strip().strip('"').strip("'")
    m = re.fullmatch(r"(.*?)[\s_]*[\[(]\s*([^\])]*)\s*[\])]\s*", text)
    if m:
        return _norm(m.group(1)), m.group(2).strip().lower()
    if "/" in text:
        name, _, unit = text.rpartition("/")
        return _norm(name), unit.strip().lower()
    return _norm(text), ""


def _lookup(name: str, index: Mapping[str, Quantity]) -> tuple[Quantity, str] | None:
    """The quantity of ``name``; a trailing ``_UNIT`` (or a unit glued to a one-letter
    name is not split) is tried when the whole name is unknown."""
    if name in index:
        return index[name], ""
    head, sep, tail = name.rpartition("_")
    if sep and head in index:
        return index[head], tail
    return None


def resolve_columns(header: Sequence[str], accepted: Sequence[Quantity], *,
                    where: str = "") -> list[Column]:
    """Resolve every cell of a header line (see the module docstring).

    Parameters
    ----------
    header : sequence of str
        The cells of the header line.
    accepted : sequence of Quantity
        What this reader understands.
    where : str
        Prefix of error messages (e.g. ``"data.csv, line 2"``).

    Raises
    ------
    DataError
        A cell no quantity matches (naming the closest accepted name and all of them), a
        unit that is unknown or does not fit the quantity's dimension, or a quantity
        given twice.
    """
    index: dict[str, Quantity] = {}
    for q in accepted:
        for n in q.names():
            index[_norm(n)] = q
    prefix = f"{where}: " if where else ""
    out: list[Column] = []
    seen: dict[str, str] = {}
    for i, cell in enumerate(header):
        name, unit = parse_header_cell(cell)
        hit = _lookup(name, index)
        if hit is None:
            head, sep, tail = name.rpartition("_")
            units = {u for table in UNITS.values() for u in table}
            close = []
            if sep and tail in units:  # a misspelt name with a unit: compare the name
                close = [f"{c}_{tail}" for c in
                         difflib.get_close_matches(head, list(index), n=1, cutoff=0.6)]
            close = close or difflib.get_close_matches(name, list(index), n=1, cutoff=0.6)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise DataError(f"{prefix}column {i + 1} header {cell.strip()!r} is not a "
                            f"known column{hint}; accepted: {accepted_text(accepted)}")
        q, glued = hit
        unit = unit or glued
        table = UNITS[q.dimension]
        if unit and unit not in table:
            allowed = ", ".join(sorted(table)) or "none"
            raise DataError(f"{prefix}column {i + 1} header {cell.strip()!r}: unit {unit!r} "
                            f"is not a {q.dimension} unit this reader knows; allowed: "
                            f"{allowed}")
        if q.name in seen:
            raise DataError(f"{prefix}columns {seen[q.name]!r} and {cell.strip()!r} both "
                            f"give {q.name!r}; keep one")
        seen[q.name] = cell.strip()
        out.append(Column(cell.strip(), q.name, unit, table.get(unit, 1.0) if unit else 1.0))
    return out


def accepted_text(accepted: Sequence[Quantity]) -> str:
    """The accepted names for a message, e.g. ``t, time, day; radius, r; ... (any case;
    a unit may follow: _um, _mm, _day, _h)``."""
    names = "; ".join(", ".join(q.names()[:5]) for q in accepted)
    dims = {q.dimension for q in accepted}
    units = [u for d, us in (("length", "_um, _mm"), ("time", "_day, _h")) if d in dims
             for u in [us]]
    tail = f" (any case; a unit may follow: {', '.join(units)})" if units else " (any case)"
    return names + tail
