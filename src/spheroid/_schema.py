"""Declarations of configuration keys: what a TOML key means, its type, unit and default.

The readers of the TOML files (:mod:`spheroid.config`, :mod:`spheroid.fitting.config`,
:mod:`spheroid.cli.equilibrium`, :mod:`spheroid.sweeps.design`) accept the keys they
declare in module-level constants. A constant is either a tuple of names (documented
by a :class:`Key` of the same name in the module's ``_KEY_DOCS``) or a dict
``name -> Key``. The documentation's configuration reference is generated from these
declarations (``tools/docs/hooks.py``), so the reference and the readers cannot drift.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["Key", "REQUIRED"]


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
