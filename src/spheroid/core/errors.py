"""Exception hierarchy of :mod:`spheroid`.

Every error says what was received and what is allowed, so that a user can fix the
input without reading the source.
"""

from __future__ import annotations

__all__ = [
    "SpheroidError",
    "ParameterError",
    "ConfigError",
    "SolverError",
    "DataError",
    "SpheroidWarning",
]


class SpheroidError(Exception):
    """Base class of all errors raised by :mod:`spheroid`."""


class ParameterError(SpheroidError, ValueError):
    """A model parameter, load or solver option is out of its allowed range."""


class ConfigError(SpheroidError, ValueError):
    """A configuration file (TOML) is malformed: missing, unknown or bad keys."""


class SolverError(SpheroidError, RuntimeError):
    """A solver broke down; raised only when the caller asks for exceptions.

    By default solvers return a :class:`~spheroid.Solution` whose ``status`` and
    ``message`` describe the breakdown instead of raising.
    """


class DataError(SpheroidError, ValueError):
    """A dataset file is malformed (the message names the file and line)."""


class SpheroidWarning(UserWarning):
    """A valid but questionable input: e.g. a load far outside the range of the paper's
    fits (often a value typed in Pa instead of units of μ), an output interval longer
    than the run, or a load switch after the end time. The command line prints it as a
    one-line ``warning:``."""
