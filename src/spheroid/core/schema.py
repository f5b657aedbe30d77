"""Declarations of configuration keys (what a TOML key means, its type, unit and
default), and the checks and messages every reader of a configuration shares.

The readers of the TOML files (:mod:`spheroid.io.config`, :mod:`spheroid.calibration.config`,
:mod:`spheroid.cli.equilibrium`, :mod:`spheroid.sweeps.design`) accept the keys they
declare in module-level constants. A constant is either a tuple of names (documented
by a :class:`Key` of the same name in the module's ``_KEY_DOCS``) or a dict
``name -> Key``. The documentation's configuration reference is generated from these
declarations (``tools/docs/hooks.py``), so the reference and the readers cannot drift.

A reader refuses a key it does not declare with :func:`only`, a value that is not a
number with :func:`number`, and words every refusal of an unknown name (a key, a
parameter, a parameter set, a bundled file) with :func:`unknown_message`.
"""

from __future__ import annotations

import difflib
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any

from .errors import ConfigError

__all__ = ["Key", "REQUIRED", "only", "number", "unknown_message"]


def unknown_message(kind: str, name: str, valid: list[str]) -> str:
    """``unknown KIND 'NAME'; did you mean ...? Valid: ...``: the one wording of the
    refusal of an unknown name (the close matches ignore case first)."""
    close = [v for v in valid if v.lower() == name.lower()]
    close += [c for c in difflib.get_close_matches(name, valid, n=3) if c not in close]
    hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
    return f"unknown {kind} {name!r}{hint} Valid: {', '.join(valid)}"


def only(table: Any, allowed: Collection[str], where: str) -> None:
    """Refuse a ``table`` that is not a table, or that has a key not in ``allowed``
    (:class:`ConfigError` naming ``where``, the key and the allowed keys)."""
    if not isinstance(table, Mapping):
        raise ConfigError(f"{where} must be a table, got {table!r}")
    for key in table:
        if key not in allowed:
            raise ConfigError(unknown_message(f"key in {where}", key, list(allowed)))


def number(value: Any, where: str) -> float:
    """``value`` as a float; a :class:`ConfigError` naming ``where`` if it is not a TOML
    number (a boolean is not one)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where} must be a number, got {value!r}")
    return float(value)


class _Required:
    def __repr__(self) -> str:
        return "required"


#: the default of a key that must be given
REQUIRED: Any = _Required()


@dataclass(frozen=True)
class Key:
    """One configuration key.

    Parameters
    ----------
    type : str
        TOML type as a user writes it (``"float"``, ``"int"``, ``"string"``, ``"bool"``,
        ``"table"``, ``"array of tables"``, ``"list of floats"``, ...).
    meaning : str
        One line: what the key does.
    unit : str
        Unit of the value (``"µm"``, ``"day"``, ``"μ"``, ...), empty if none.
    default : object
        The value used when the key is omitted; :data:`REQUIRED` if it must be given,
        ``None`` if omitting it has a meaning stated in ``meaning``.
    allowed : str
        The allowed values or range, as a user reads them (``"> 0"``,
        ``'"grid" | "de"'``).
    """

    type: str
    meaning: str
    unit: str = ""
    default: Any = None
    allowed: str = ""
