"""Sweep designs: the set of parameter points a sweep visits.

A :class:`Design` is an ordered table of points, one column per swept name and one row
per point. The point index (row number) is the identity of a point in the results store,
so a design must be reproducible: grids and lists are deterministic, and the random
designs (Latin hypercube, Sobol) are drawn from :mod:`scipy.stats.qmc` with a recorded
seed.

Designs
-------
``grid``
    Full factorial product of per-name axes; an axis is a list of values or
    ``{min, max, num, scale}`` with ``scale`` ``"linear"`` (default) or ``"log"``.
    The last name varies fastest.
``list``
    Explicit points: equal-length value lists, zipped.
``lhs``, ``sobol``
    ``samples`` points within per-name bounds ``{min, max, scale}``; a ``"log"`` scale
    samples uniformly in :math:`\\log_{10}` of the value.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..core.errors import ConfigError, SpheroidError
from ..core.schema import REQUIRED, Key

__all__ = ["Design", "grid", "from_list", "latin_hypercube", "sobol", "design_from_config",
           "DESIGNS"]

DESIGNS = ("grid", "list", "lhs", "sobol")
_SWEEP_KEYS = ("design", "parameters", "samples", "seed", "retries", "chunk")
_AXIS_KEYS = ("min", "max", "num", "scale")

# What each key of a [sweep] table means (the docs' configuration reference is generated
# from these declarations; sweepable names are spheroid.sweeps.tasks.SWEEPABLE).
_KEY_DOCS: dict[str, dict[str, Key]] = {
    "sweep": {
        "design": Key("string", "how the points are chosen", default="grid",
                      allowed='"grid" | "list" | "lhs" | "sobol"'),
        "parameters": Key("table", "PATH = values (grid, list) or PATH = {min, max[, num], "
                          "scale} (below); PATH is a path into the run (docs: Paths): "
                          "parameters.NAME (eta, k, gamma_c, D, L, beta, K), load.NAME "
                          "(c_H, P_ext, R_ref, removed_at, a plug-in's parameters), "
                          "growth.NAME, initial.R0 or time.t_end; the former bare names "
                          "(k, c_H, release_time, R0, t_end) are deprecated",
                          default=REQUIRED),
        "samples": Key("int", "lhs, sobol: number of points", default="required for lhs/sobol",
                       allowed=">= 1"),
        "seed": Key("int", "lhs, sobol: random seed", default=0, allowed=">= 0"),
        "retries": Key("int", "restarts of a point whose worker died (--retries overrides)",
                       default=2, allowed=">= 0"),
        "chunk": Key("int", "simulations sent to a worker per task (--chunk overrides)",
                     default="automatic (from the measured per-task overhead and cost "
                     "per simulation)", allowed=">= 1"),
    },
    "sweep.parameters.NAME": {
        "min": Key("float", "lower bound", default=REQUIRED),
        "max": Key("float", "upper bound", default="required", allowed="> min"),
        "num": Key("int", "grid: number of values between min and max (ignored by lhs/sobol)",
                   default="required for a grid axis", allowed=">= 1"),
        "scale": Key("string", "spacing (log: uniform in log10; needs min > 0)",
                     default="linear", allowed='"linear" | "log"'),
    },
}


@dataclass(frozen=True, eq=False)
class Design:
    """An ordered set of parameter points.

    Attributes
    ----------
    kind : str
        One of :data:`DESIGNS`.
    names : tuple of str
        Swept names (model parameters, load keys, ``R0``, ``t_end``, ...).
    values : ndarray, shape (n_points, n_names)
        The points; row ``i`` is point ``i``.
    spec : dict
        What produced the design (axes, bounds, samples, seed) — JSON-serialisable,
        recorded in the store so that a resumed sweep can check it is the same sweep.
    """

    kind: str
    names: tuple[str, ...]
    values: np.ndarray
    spec: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return self.values.shape[0]

    def point(self, index: int) -> dict[str, float]:
        """Point ``index`` as ``{name: value}``."""
        return {n: float(v) for n, v in zip(self.names, self.values[index], strict=True)}

    def points(self) -> list[dict[str, float]]:
        """All points, in index order."""
        return [self.point(i) for i in range(len(self))]

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable description (kind, names, spec, the values themselves)."""
        return {"kind": self.kind, "names": list(self.names), "spec": self.spec,
                "values": self.values.tolist()}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    def same_as(self, other: Design) -> bool:
        """Same names and the same points (to 12 significant digits)."""
        return (self.names == other.names and self.values.shape == other.values.shape
                and bool(np.allclose(self.values, other.values, rtol=1e-12, atol=0.0)))


def flatten_paths(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"parameters": {"k": v}}`` (TOML dotted keys ``parameters.k = v``) as
    ``{"parameters.k": v}``; a table of axis keys (min, max, num, scale) is a value."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping) and value and not set(value) & set(_AXIS_KEYS):
            out.update(flatten_paths(value, name + "."))
        else:
            out[name] = value
    return out


def _check_name(name: Any) -> str:
    if not isinstance(name, str) or not all(p.isidentifier() for p in name.split(".")):
        raise ConfigError(f"sweep parameter name {name!r} must be a path such as "
                          "'parameters.k' or 'load.c_H' (or a bare name such as 'k')")
    if name in ("point", "time", "status", "message", "attempts"):
        raise ConfigError(f"sweep parameter name {name!r} is reserved by the results store")
    return name


def _values(name: str, axis: Any) -> np.ndarray:
    """The values of a grid axis: a list, or ``{min, max, num, scale}``."""
    if isinstance(axis, Mapping):
        unknown = set(axis) - set(_AXIS_KEYS)
        if unknown:
            raise ConfigError(f"sweep parameter {name!r}: unknown key(s) "
                              f"{', '.join(sorted(unknown))}; a grid axis is a list of values "
                              "or {min, max, num, scale}")
        if "num" not in axis:
            raise ConfigError(f"sweep parameter {name!r}: a grid axis given by bounds needs "
                              "'num' (number of values), e.g. {min = 1, max = 5, num = 9}")
        lo, hi, scale = _bounds(name, axis)
        num = axis["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise ConfigError(f"sweep parameter {name!r}: 'num' must be an integer >= 1, "
                              f"got {num!r}")
        if scale == "log":
            return np.logspace(math.log10(lo), math.log10(hi), num)
        return np.linspace(lo, hi, num)
    return _list(name, axis)


def _list(name: str, values: Any) -> np.ndarray:
    if isinstance(values, (str, bytes)) or not isinstance(values, Sequence | np.ndarray):
        raise ConfigError(f"sweep parameter {name!r}: expected a list of numbers, "
                          f"got {values!r}")
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"sweep parameter {name!r}: values must be numbers, "
                          f"got {values!r}") from exc
    if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
        raise ConfigError(f"sweep parameter {name!r}: expected a non-empty list of finite "
                          f"numbers, got {values!r}")
    return arr


def _bounds(name: str, b: Any) -> tuple[float, float, str]:
    if not isinstance(b, Mapping) or "min" not in b or "max" not in b:
        raise ConfigError(f"sweep parameter {name!r}: bounds must be {{min = ..., max = ...}} "
                          f"(optionally scale = 'log'), got {b!r}")
    unknown = set(b) - set(_AXIS_KEYS)
    if unknown:
        raise ConfigError(f"sweep parameter {name!r}: unknown key(s) "
                          f"{', '.join(sorted(unknown))}; allowed: min, max, scale")
    lo, hi = b["min"], b["max"]
    for key, v in (("min", lo), ("max", hi)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ConfigError(f"sweep parameter {name!r}: {key!r} must be a finite number, "
                              f"got {v!r}")
    if not hi > lo:
        raise ConfigError(f"sweep parameter {name!r}: needs max > min, got min = {lo}, "
                          f"max = {hi}")
    scale = b.get("scale", "linear")
    if scale not in ("linear", "log"):
        raise ConfigError(f"sweep parameter {name!r}: scale = {scale!r} is unknown; allowed: "
                          "'linear', 'log'")
    if scale == "log" and lo <= 0:
        raise ConfigError(f"sweep parameter {name!r}: a log scale needs min > 0, got {lo}")
    return float(lo), float(hi), scale


def grid(axes: Mapping[str, Any]) -> Design:
    """Full factorial grid; the last name varies fastest.

    Parameters
    ----------
    axes : mapping name -> list of values or {min, max, num, scale}
        ``scale = "log"`` spaces values evenly in log10.

    Examples
    --------
    >>> d = grid({"k": [1.5, 2.5], "c_H": {"min": 0.1, "max": 1.0, "num": 3, "scale": "log"}})
    >>> len(d), d.point(1)["c_H"]  # doctest: +ELLIPSIS
    (6, 0.316...)
    """
    if not axes:
        raise ConfigError("a grid design needs at least one parameter in [sweep.parameters]")
    names = tuple(_check_name(n) for n in axes)
    cols = [_values(n, axes[n]) for n in names]
    values = np.array(list(itertools.product(*cols)), dtype=float).reshape(-1, len(names))
    spec = {n: (dict(a) if isinstance(a, Mapping) else [float(x) for x in a])
            for n, a in axes.items()}
    return Design("grid", names, values, {"axes": spec})


def from_list(columns: Mapping[str, Sequence[float]]) -> Design:
    """Explicit points: ``columns[name][i]`` is the value of ``name`` at point ``i``."""
    if not columns:
        raise ConfigError("a list design needs at least one parameter in [sweep.parameters]")
    names = tuple(_check_name(n) for n in columns)
    cols = [_list(n, columns[n]) for n in names]
    sizes = {n: c.size for n, c in zip(names, cols, strict=True)}
    if len(set(sizes.values())) != 1:
        raise ConfigError("a list design needs value lists of equal length (one value per "
                          f"point); got lengths {sizes}")
    values = np.column_stack(cols)
    return Design("list", names, values, {"columns": {n: c.tolist() for n, c in
                                                      zip(names, cols, strict=True)}})


def _sampled(kind: str, bounds: Mapping[str, Any], samples: int, seed: int | None) -> Design:
    from scipy.stats import qmc

    if not bounds:
        raise ConfigError(f"a {kind} design needs at least one parameter with bounds")
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise ConfigError(f"[sweep] 'samples' must be an integer >= 1, got {samples!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
        raise ConfigError(f"[sweep] 'seed' must be a non-negative integer, got {seed!r}")
    names = tuple(_check_name(n) for n in bounds)
    bs = [_bounds(n, bounds[n]) for n in names]
    d = len(names)
    if kind == "lhs":
        sampler = qmc.LatinHypercube(d=d, seed=seed)
        u = sampler.random(samples)
    else:
        sampler = qmc.Sobol(d=d, scramble=True, seed=seed)
        # Sobol balance properties hold for powers of two; other sizes are allowed
        # (scipy warns), we take the first `samples` points of the sequence.
        m = max(0, math.ceil(math.log2(samples)))
        u = sampler.random_base2(m)[:samples]
    values = np.empty_like(u)
    for j, (lo, hi, scale) in enumerate(bs):
        if scale == "log":
            values[:, j] = 10.0 ** (math.log10(lo) + u[:, j] * math.log10(hi / lo))
        else:
            values[:, j] = lo + u[:, j] * (hi - lo)
    spec = {"bounds": {n: {"min": lo, "max": hi, "scale": s}
                       for n, (lo, hi, s) in zip(names, bs, strict=True)},
            "samples": samples, "seed": seed}
    return Design(kind, names, values, spec)


def latin_hypercube(bounds: Mapping[str, Any], samples: int, seed: int | None = 0) -> Design:
    """Latin hypercube sample of ``samples`` points within ``bounds`` (scipy.stats.qmc)."""
    return _sampled("lhs", bounds, samples, seed)


def sobol(bounds: Mapping[str, Any], samples: int, seed: int | None = 0) -> Design:
    """Scrambled Sobol sample of ``samples`` points within ``bounds`` (scipy.stats.qmc).

    Uses the first ``samples`` points of a sequence of length 2^ceil(log2(samples)).
    """
    return _sampled("sobol", bounds, samples, seed)


def design_from_config(sweep: Mapping[str, Any]) -> Design:
    """The design described by a ``[sweep]`` TOML table.

    Keys: ``design`` (``"grid"``, ``"list"``, ``"lhs"``, ``"sobol"``; default ``"grid"``),
    ``parameters`` (table name -> values or bounds), ``samples`` and ``seed`` (lhs/sobol).
    A value of the wrong kind is a :class:`~spheroid.ConfigError`.
    """
    try:
        return _design_from_config(sweep)
    except (TypeError, AttributeError, ValueError) as exc:
        if isinstance(exc, SpheroidError):
            raise
        raise ConfigError(f"[sweep] a value has the wrong type or form: {exc}") from None


def _design_from_config(sweep: Mapping[str, Any]) -> Design:
    if not isinstance(sweep, Mapping):
        raise ConfigError("[sweep] must be a table")
    allowed = set(_SWEEP_KEYS)
    unknown = set(sweep) - allowed
    if unknown:
        raise ConfigError(f"[sweep]: unknown key(s) {', '.join(sorted(unknown))}; allowed: "
                          f"{', '.join(sorted(allowed))}")
    kind = sweep.get("design", "grid")
    if kind not in DESIGNS:
        raise ConfigError(f"[sweep] design = {kind!r} is unknown; allowed: "
                          f"{', '.join(map(repr, DESIGNS))}")
    params = sweep.get("parameters")
    if isinstance(params, Mapping):
        params = flatten_paths(params)
    if not isinstance(params, Mapping) or not params:
        raise ConfigError("[sweep.parameters] is missing or empty; give e.g. "
                          "k = [1.5, 2.5, 3.5] (grid/list) or k = {min = 1, max = 5} "
                          "(lhs/sobol)")
    if kind in ("lhs", "sobol"):
        if "samples" not in sweep:
            raise ConfigError(f"a {kind} design needs 'samples' (number of points) in [sweep]")
        sampler = latin_hypercube if kind == "lhs" else sobol
        return sampler(params, sweep["samples"], sweep.get("seed", 0))
    for key in ("samples", "seed"):
        if key in sweep:
            raise ConfigError(f"[sweep] {key!r} applies only to the lhs and sobol designs, "
                              f"not to design = {kind!r}")
    return grid(params) if kind == "grid" else from_list(params)
